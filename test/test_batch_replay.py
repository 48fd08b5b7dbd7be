"""Fast replay (IMU decoded in bulk, fed with add_imu_batch) == the per-record replay.

The per-record path (`on_record` set) is the reference: it feeds every bag record through
`replay.feed`, exactly as the node feeds live messages. The batched path must give the same
final estimates (1e-9 relative: the quaternions convert with numpy instead of math) and the
same events, in the same order, on the shipped bags and on a bag with undecodable and
big-endian IMU messages between the speed/heading records.
"""

import math
import struct
from dataclasses import asdict
from pathlib import Path

import pytest
from mcap.reader import make_reader

from compare import assert_same
from roll_monitor.io import bag_writer, mcap_reader, records
from roll_monitor.core import config as params
from roll_monitor.io import replay

REPO = Path(__file__).resolve().parent.parent
T0 = 1_700_000_000.0


def both(paths, parameters):
    batched = replay.replay(paths, parameters)
    seen = []
    per_record = replay.replay(paths, parameters, on_record=lambda engine, record: seen.append(record))
    return batched, per_record, seen


def assert_same_replay(batched, per_record):
    assert (batched.start_s, batched.end_s, batched.imu_messages, batched.problems) == (
        per_record.start_s,
        per_record.end_s,
        per_record.imu_messages,
        per_record.problems,
    )
    assert_same(asdict(batched.snapshot), asdict(per_record.snapshot), "snapshot")
    assert [(e.time_s, e.kind, e.level) for e in batched.events] == [
        (e.time_s, e.kind, e.level) for e in per_record.events
    ]
    assert_same([asdict(e) for e in batched.events], [asdict(e) for e in per_record.events], "events")


@pytest.mark.parametrize("name", ["kvlcc2_decay_21337", "harbour_decay", "beam_sea_synchronous", "head_sea_parametric"])
def test_batch_equals_per_record_on_shipped_bags(name):
    path = REPO / "bags" / f"{name}.mcap"
    batched, per_record, seen = both([path], params.load_yaml(REPO / "bags" / f"{name}.params.yaml"))
    assert_same_replay(batched, per_record)
    assert batched.snapshot.health.samples > 1000 and batched.snapshot.natural_period_s is not None
    assert batched.imu_messages == sum(isinstance(r, records.ImuRecord) for r in seen)


def test_two_bags_as_one_voyage():
    paths = [REPO / "bags/harbour_decay.mcap", REPO / "bags/beam_sea_synchronous.mcap"]
    batched, per_record, _ = both(paths, params.load_yaml(REPO / "bags/beam_sea_synchronous.params.yaml"))
    assert_same_replay(batched, per_record)


def _big_endian_imu(t_s, roll):
    sec, nsec = bag_writer.split_stamp(t_s)
    head = b"\x00\x00\x00\x00" + struct.pack(">iII", sec, nsec, 4) + b"imu\x00"
    values = [math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2)] + [0.0] * 33
    return head + struct.pack(">37d", *values)


@pytest.fixture(scope="module")
def damaged(tmp_path_factory):
    """120 s of 20 Hz roll with 1 Hz speed/heading; every 7th second an undecodable IMU
    payload and every 5th a big-endian one (mcap_ros2 fallback), in small chunks."""
    path = tmp_path_factory.mktemp("batch") / "damaged.mcap"
    with bag_writer.BagWriter(path, chunk_size=16 * 1024) as writer:
        imu_channel = writer._channel(records.DEFAULT_TOPICS["imu"], records.IMU_TYPE)
        for i in range(120 * 20):
            t = T0 + i / 20
            roll = 0.1 * math.exp(-0.02 * i / 20) * math.cos(2 * math.pi * i / 20 / 8.0)
            if i % 20 == 0:
                writer.write_speed(t, 5.0)
                writer.write_heading(t, 90.0)
            if i % 140 == 70:
                data = b"\x00\x01\x00\x00garbage"
            elif i % 100 == 30:
                data = _big_endian_imu(t, roll)
            else:
                writer.write_imu(t, (math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2)))
                continue
            ns = round(t * 1e9)
            writer._writer.add_message(channel_id=imu_channel, log_time=ns, publish_time=ns, data=data)
    return path


def test_batch_equals_per_record_with_undecodable_messages(damaged):
    batched, per_record, _ = both([damaged], params.defaults())
    assert_same_replay(batched, per_record)
    assert any("undecodable" in p for p in batched.problems)
    assert batched.imu_messages == 120 * 20 - len(range(70, 2400, 140))  # big-endian ones decoded
    assert batched.snapshot.natural_period_s == pytest.approx(8.0, rel=0.01)


def test_progress_records_once_per_chunk_and_complete(damaged):
    with open(damaged, "rb") as file:
        statistics = make_reader(file).get_summary().statistics
    calls = []
    replay.replay([damaged], params.defaults(), progress_records=lambda done, total: calls.append((done, total)))
    assert len(calls) >= statistics.chunk_count > 5
    assert calls[-1] == (statistics.message_count, statistics.message_count)  # all topics are replayed topics
    assert [done for done, _ in calls] == sorted(done for done, _ in calls)
    per_record = []
    replay.replay(
        [damaged],
        params.defaults(),
        on_record=lambda e, r: None,
        progress_records=lambda done, total: per_record.append((done, total)),
    )
    assert len(per_record) >= statistics.chunk_count


def test_progress_records_without_summary(damaged, tmp_path):
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(damaged.read_bytes()[: damaged.stat().st_size // 2])
    calls = []
    result = replay.replay([cut], params.defaults(), progress_records=lambda done, total: calls.append((done, total)))
    assert calls and all(total is None for _, total in calls)
    assert calls[-1][0] > 0 and any("truncated" in p for p in result.problems)


def test_fields_an_imu_does_not_provide_are_read_alike_by_replay_and_node(tmp_path):
    """REP-145: covariance[0] = -1 marks a field as not provided. An IMU with neither
    orientation nor gyro gives no roll: both replay paths and the node's converter reject
    every sample as `rejected_no_attitude` instead of integrating zeros."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import Imu

    from roll_monitor.ros import diagnostics as ros_convert
    from roll_monitor.core.monitor import RollMonitor

    path = tmp_path / "no_gyro.mcap"
    with bag_writer.BagWriter(path) as writer:
        for i in range(200):
            writer.write_imu(T0 + i / 20, None, angular_velocity=None)
    batched, per_record, _ = both([path], params.defaults())
    assert_same_replay(batched, per_record)
    assert batched.snapshot.health.rejected_no_attitude == 200 and batched.snapshot.health.samples == 0
    node_engine = RollMonitor()
    for message in mcap_reader.read_raw(path):
        node_engine.add_imu(**ros_convert.imu_sample(deserialize_message(message.data, Imu)))
    assert node_engine.health.rejected_no_attitude == 200
