"""roll-monitor play: a subprocess publishes a bag; an in-process rclpy node receives it."""

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from raw_mcap import write_raw

from roll_monitor.io import bag_writer, mcap_reader, records
from roll_monitor.cli import play

T0 = 1_700_000_000.0
REPO = Path(__file__).resolve().parent.parent
DURATION_S = 1.0
N_IMU = 100


@pytest.fixture(scope="module")
def small_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("play") / "small.mcap"
    with bag_writer.BagWriter(path) as writer:
        for i in range(N_IMU):
            t = T0 + i * DURATION_S / N_IMU
            writer.write_imu(t, (0.001 * i, 0.0, 0.0, 1.0), (0.5, -0.01 * i, 0.0), (0.0, 1.0, 9.7))
            if i % 10 == 0:
                writer.write_heading(t, 10.0 * i)
                writer.write_speed(t, 4.0, 3.0)
    return path


@pytest.fixture
def ros():
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node("test_play_listener", context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    yield node, executor
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def _start(path, *options):
    return subprocess.Popen(
        [sys.executable, "-m", "roll_monitor.cli.play", str(path), *options],
        cwd=REPO,
        env={**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _spin_until(executor, done, timeout_s=30.0):
    deadline = time.monotonic() + timeout_s
    while not done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return done()


def test_play_delivers_every_message_with_its_values(small_bag, ros):
    from geometry_msgs.msg import TwistStamped
    from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu
    from std_msgs.msg import Float64

    node, executor = ros
    got = {"imu": [], "imu_best_effort": [], "heading": [], "speed": [], "clock": []}
    reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(Imu, "/imu/data", lambda m: got["imu"].append((time.monotonic(), m)), reliable)
    node.create_subscription(Imu, "/imu/data", lambda m: got["imu_best_effort"].append(m), qos_profile_sensor_data)
    node.create_subscription(Float64, "/heading", lambda m: got["heading"].append(m.data), reliable)
    node.create_subscription(TwistStamped, "/speed", lambda m: got["speed"].append(m), reliable)
    node.create_subscription(Clock, "/clock", lambda m: got["clock"].append(m), reliable)

    process = _start(small_bag, "--wait-for-subscribers", "--clock", "100")
    try:
        assert _spin_until(
            executor,
            lambda: (
                len(got["imu"]) == N_IMU and len(got["heading"]) == N_IMU // 10 and len(got["speed"]) == N_IMU // 10
            ),
        ), {k: len(v) for k, v in got.items()}
        assert process.wait(timeout=20) == 0, process.stderr.read()
    finally:
        process.kill()
    _spin_until(executor, lambda: False, timeout_s=0.2)  # nothing more arrives
    assert len(got["imu"]) == N_IMU and len(got["heading"]) == N_IMU // 10

    want = [r for r in mcap_reader.read_bag(small_bag) if isinstance(r, records.ImuRecord)]
    for (_, m), w in zip(got["imu"], want, strict=True):
        assert m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 == pytest.approx(w.t_s, abs=1e-6)
        assert (m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w) == w.orientation_xyzw
        assert (m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z) == w.angular_velocity
        assert m.header.frame_id == "imu_link"
    assert got["heading"] == [10.0 * i for i in range(0, N_IMU, 10)]
    assert all((m.twist.linear.x, m.twist.linear.y) == (4.0, 3.0) for m in got["speed"])
    # RELIABLE offered also reaches a best-effort (sensor data) subscriber.
    assert len(got["imu_best_effort"]) > 0
    # The recorded pace: a player may run late, never early (0.99 s of bag time at rate 1).
    arrivals = [t for t, _ in got["imu"]]
    assert 0.9 * 0.99 < arrivals[-1] - arrivals[0] < 5.0
    clock = [m.clock.sec + m.clock.nanosec * 1e-9 for m in got["clock"]]
    assert len(clock) >= 20 and all(T0 - 1e-6 <= c <= T0 + DURATION_S for c in clock)
    assert clock == sorted(clock)


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["ctrl_c", "sigterm"])
def test_ctrl_c_stops_a_looping_player_cleanly(small_bag, ros, stop):
    """Stopped while publishing, the player exits 0. It handles the signal in Python (rclpy's
    handler off): rclpy's shuts the context down at once, so a publish() in flight when the
    signal came could raise on the dead context and exit 1, a race that CPU load widens."""
    from sensor_msgs.msg import Imu

    node, executor = ros
    got = []
    node.create_subscription(Imu, "/imu/data", got.append, 10)
    process = _start(small_bag, "--loop", "--rate", "4", "--topics", "/imu/data", "--wait-for-subscribers")
    try:
        assert _spin_until(executor, lambda: len(got) > N_IMU)  # publishing, into the second loop
        process.send_signal(stop)
        assert process.wait(timeout=10) == 0
        assert "Traceback" not in process.stderr.read()
    finally:
        process.kill()


def _split(bag, folder, names):
    """The bag's messages cut into len(names) consecutive files, the first part in names[0]."""
    messages = list(mcap_reader.read_raw(bag))
    size = -(-len(messages) // len(names))
    for number, name in enumerate(names):
        write_raw(folder / name, messages[number * size : (number + 1) * size])


def test_play_accepts_a_recording_folder_in_recording_order(small_bag, ros, tmp_path):
    """b.mcap holds the first half, a.mcap the second: name order would play them backwards."""
    from sensor_msgs.msg import Imu

    node, executor = ros
    got = []
    node.create_subscription(Imu, "/imu/data", got.append, 1000)
    _split(small_bag, tmp_path, ["b.mcap", "a.mcap"])
    process = _start(tmp_path, "--rate", "4", "--topics", "/imu/data", "--wait-for-subscribers")
    try:
        assert _spin_until(executor, lambda: len(got) == N_IMU), len(got)
        assert process.wait(timeout=20) == 0, process.stderr.read()
    finally:
        process.kill()
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in got]
    assert stamps == sorted(stamps) and stamps[0] == pytest.approx(T0, abs=1e-6)


def test_not_a_bag_fails_before_ros_starts(tmp_path, capsys):
    path = tmp_path / "x.mcap"
    path.write_text("not a bag")
    args = argparse.Namespace(bag=str(path))
    assert play.run(args) == 2  # a missing or non-MCAP file is a bad argument
    assert "not an MCAP file" in capsys.readouterr().err


def test_selected_applies_topics_and_start_offset():
    messages = [
        records.RawMessage(topic, "std_msgs/msg/Float64", "cdr", int(1e9) * 100 + i * 10**8, b"")
        for i, topic in enumerate(["/a", "/b"] * 10)
    ]
    chosen = list(play.selected(iter(messages), {"/a"}, start_offset_s=0.5))
    assert [m.log_time_ns for m in chosen] == [100 * 10**9 + i * 10**8 for i in range(6, 20, 2)]
    assert list(play.selected(iter(messages), None, 0.0)) == messages


def test_message_class_and_arguments():
    from sensor_msgs.msg import Imu

    assert play.message_class("sensor_msgs/msg/Imu") is Imu
    parser = argparse.ArgumentParser()
    play.add_parser(parser.add_subparsers())
    args = parser.parse_args(["play", "b.mcap", "--clock", "--rate", "2"])
    assert (args.clock, args.rate, args.loop, args.topics, args.start_offset) == (40.0, 2.0, False, None, 0.0)
    with pytest.raises(SystemExit):
        parser.parse_args(["play", "b.mcap", "--rate", "0"])
