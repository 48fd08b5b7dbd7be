"""roll_monitor_node with real rclpy and Fast DDS on localhost.

The node runs in-process under simulated time: a probe node publishes /clock together with
synthetic IMU samples (stamps from a synthetic epoch), so the test runs faster than real time,
a 10 s IMU gap costs no wall time, and each sample is published only after the node counted
the previous one (no loss from the depth-5 sensor queue). Truth: a linear free decay
phi(t) = phi_a exp(-D w0 t) cos(wd t), wd = w0 sqrt(1 - D^2) (docs/method.md), T0 = 2.0 s, D = 0.03.
"""

import math
import os
import threading
import time
from pathlib import Path

import pytest
import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64

from roll_monitor.core import config as params
from roll_monitor.ros.node import LATCHED, RollMonitorNode

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config" / "roll_monitor.yaml"
DOMAIN = 10 + os.getpid() % 90  # private DDS domains: other test runs on this host stay apart

T0, DAMPING, RATE_HZ, AMPLITUDE = 2.0, 0.03, 50.0, math.radians(10.0)
W0 = 2 * math.pi / T0
WD = W0 * math.sqrt(1 - DAMPING**2)
EPOCH = 1000.0  # synthetic stamps, s
BEAM, COEFFICIENT = 1.5, 0.4
GM_TRUE = (2 * COEFFICIENT * BEAM / T0) ** 2  # IMO A.749: T0 = 2 C B / sqrt(GM) -> 0.36 m
G = 9.80665


def decay_roll(t):
    """Free decay about the start of the synthetic record: roll (rad) and roll rate (rad/s)."""
    envelope = AMPLITUDE * math.exp(-DAMPING * W0 * t)
    return (envelope * math.cos(WD * t), envelope * (-DAMPING * W0 * math.cos(WD * t) - WD * math.sin(WD * t)))


def stamp(t_s):
    sec = math.floor(t_s)
    return Time(sec=int(sec), nanosec=int(round((t_s - sec) * 1e9)) % 1_000_000_000)


def imu_msg(t_s, roll, rate=0.0, quaternion=None):
    """Pure roll in the REP-103 body frame: q = (sin(phi/2), 0, 0, cos(phi/2)), gravity (0, g sin, g cos)."""
    msg = Imu()
    msg.header.stamp = stamp(t_s)
    msg.header.frame_id = "imu_link"
    x, y, z, w = quaternion or (math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2))
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = x, y, z, w
    msg.angular_velocity.x = rate
    msg.linear_acceleration.y = G * math.sin(roll)
    msg.linear_acceleration.z = G * math.cos(roll)
    return msg


def statuses(array):
    """DiagnosticArray -> {name: (level int, message, {key: value})}."""
    return {s.name: (s.level[0], s.message, {kv.key: kv.value for kv in s.values}) for s in array.status}


def wait_for(predicate, what, timeout=10.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        result = predicate()
        if result:
            return result
        time.sleep(0.001)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


class Harness:
    """The node under test, a probe node, one executor thread, and a synthetic clock."""

    def __init__(self, context):
        overrides = [
            Parameter("use_sim_time", value=True),
            Parameter("ship.beam_m", value=BEAM),
            Parameter("ship.rolling_coefficient", value=COEFFICIENT),
            Parameter("ship.gm_minimum_m", value=0.05),
            Parameter("node.imu_poll_period_s", value=0.002),
        ]  # the lockstep probe waits for each sample
        self.node = RollMonitorNode(context=context, parameter_overrides=overrides)
        self.probe = rclpy.create_node("roll_monitor_probe", context=context)
        self.imu = self.probe.create_publisher(Imu, "/imu/data", qos_profile_sensor_data)
        self.clock = self.probe.create_publisher(Clock, "/clock", 10)
        self.speed = self.probe.create_publisher(TwistStamped, "/speed", 10)
        self.floats = {
            name: self.probe.create_publisher(Float64, topic, 10)
            for name, topic in (
                ("heading", "/heading"),
                ("wave_period", "/wave/period"),
                ("wave_direction", "/wave/direction"),
            )
        }
        self.diagnostics = []
        self.probe.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, 10)
        self.estimates = {}
        for name in ("natural_period", "damping", "gm", "encounter_period", "roll_amplitude"):
            self.probe.create_subscription(
                Float64, f"/roll_monitor/{name}", lambda msg, name=name: self.estimates.__setitem__(name, msg.data), 10
            )
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.executor.add_node(self.probe)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()
        for publisher in (self.imu, self.clock, self.speed, *self.floats.values()):
            wait_for(lambda p=publisher: p.get_subscription_count() > 0, f"a subscriber on {publisher.topic_name}")
        wait_for(
            lambda: self.node.count_publishers("/diagnostics") and self.diagnostics_subscribed(), "/diagnostics matched"
        )
        self.t = self.clock_t = EPOCH
        self.set_clock(EPOCH)

    def diagnostics_subscribed(self):
        return self.node._diagnostics.get_subscription_count() > 0

    def set_clock(self, t_s):
        """Publish /clock (never backwards) and wait until the node's clock shows it."""
        t_s = max(t_s, self.clock_t)
        self.clock_t = t_s
        self.clock.publish(Clock(clock=stamp(t_s)))
        wait_for(
            lambda: self.node.get_clock().now().nanoseconds >= stamp(t_s).sec * 10**9 + stamp(t_s).nanosec,
            f"node clock at {t_s}",
        )

    def publish_imu(self, msg):
        before = self.node.inputs["imu"].count
        self.imu.publish(msg)
        wait_for(lambda: self.node.inputs["imu"].count > before, "the IMU sample to be handled", timeout=3.0)

    def step(self):
        """One more sample of the decay (released at EPOCH); the clock follows every 5 samples."""
        self.t = round(self.t + 1.0 / RATE_HZ, 6)
        if round((self.t - EPOCH) * RATE_HZ) % 5 == 0:
            self.set_clock(self.t)
        self.publish_imu(imu_msg(self.t, *decay_roll(self.t - EPOCH)))

    def decay(self, duration_s):
        for _ in range(round(duration_s * RATE_HZ)):
            self.step()
        self.set_clock(self.t)

    def status(self, imu=True, timeout=10.0):
        """The next /diagnostics computed after everything published so far.

        imu=True: the decay goes on until the node's next tick; False: only the clock advances.
        """
        seen, since = len(self.diagnostics), self.clock_t

        def found():
            for array in self.diagnostics[seen:]:
                s = array.header.stamp
                if s.sec + s.nanosec * 1e-9 > since + 1e-6:
                    return statuses(array)
            return None

        period = self.node.settings["node.publish_period_s"]
        if imu:
            for _ in range(round(2 * period * RATE_HZ)):
                if found():
                    break
                self.step()
        else:
            self.set_clock(since + period)
        return wait_for(found, f"/diagnostics after {since}", timeout)

    def close(self):
        self.executor.shutdown()
        self.thread.join(timeout=5.0)
        self.node.destroy_node()
        self.probe.destroy_node()


@pytest.fixture(scope="module")
def ros():
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    harness = Harness(context)
    harness.decay(13 * T0)  # 13 cycles: 10 deg down to 0.9 deg
    yield harness
    harness.close()
    rclpy.try_shutdown(context=context)


def number(values, key):
    assert key in values, f"{key} missing from {sorted(values)}"
    return float(values[key])


def test_natural_period_damping_and_gm_from_a_free_decay(ros):
    status = ros.status(imu=False)
    level, message, values = status["roll_monitor: stability"]
    t0 = number(values, "natural_period_s")
    assert abs(t0 - T0) <= 0.01 * T0, (t0, message)
    assert abs(number(values, "damping_D") - DAMPING) <= 0.1 * DAMPING
    assert abs(number(values, "gm_m") - GM_TRUE) <= 0.025 * GM_TRUE  # GM ~ T0^-2: twice T0's error
    assert number(values, "natural_period_std_s") < 0.01 * T0
    assert level == DiagnosticStatus.OK[0], message
    assert {s.hardware_id for s in ros.diagnostics[-1].status} == {"imu_link"}  # the IMU's frame_id
    for name in ("stability", "roll", "resonance", "advisory", "inputs"):
        assert f"roll_monitor: {name}" in status
    inputs = status["roll_monitor: inputs"][2]
    assert abs(number(inputs, "imu_rate_hz") - RATE_HZ) < 0.5
    assert int(inputs["samples"]) == round(13 * T0 * RATE_HZ)
    # The typed topics carry the same numbers, SI.
    wait_for(lambda: "gm" in ros.estimates and "roll_amplitude" in ros.estimates, "estimate topics")
    assert ros.estimates["natural_period"] == pytest.approx(t0, rel=1e-5)
    assert ros.estimates["gm"] == pytest.approx(number(values, "gm_m"), rel=1e-5)
    assert 0.0 < ros.estimates["roll_amplitude"] < math.radians(1.5)  # rad: the decay ended near 0.9 deg


def set_parameters(ros, *parameters):
    client = AsyncParameterClient(ros.probe, "/roll_monitor")
    assert client.wait_for_services(timeout_sec=5.0)
    future = client.set_parameters(list(parameters))
    wait_for(future.done, "set_parameters response")
    return future.result().results


def test_parameter_changes_are_validated_and_applied_without_restart(ros):
    (negative,) = set_parameters(ros, Parameter("ship.beam_m", value=-1.0))
    assert not negative.successful and "ship.beam_m" in negative.reason
    # Passes the descriptor ranges, fails the engine's cross-check: the engine's reason.
    (crossed,) = set_parameters(ros, Parameter("limits.roll_alarm_deg", value=10.0))
    assert not crossed.successful and "roll_warn_deg" in crossed.reason
    (read_only,) = set_parameters(ros, Parameter("topics.imu", value="/other"))
    assert not read_only.successful and "read-only" in read_only.reason
    assert ros.node.engine.parameters["ship.beam_m"] == BEAM
    # An int for a float parameter is accepted as a float; GM ~ B^2 follows at once.
    (doubled,) = set_parameters(ros, Parameter("ship.beam_m", value=3))
    assert doubled.successful, doubled.reason
    assert ros.node.engine.parameters["ship.beam_m"] == 3.0
    gm = number(ros.status()["roll_monitor: stability"][2], "gm_m")
    assert gm == pytest.approx(4 * GM_TRUE, rel=0.025)
    (restored,) = set_parameters(ros, Parameter("ship.beam_m", value=BEAM))
    assert restored.successful


def test_a_misspelt_parameter_is_refused_at_start(ros):
    with pytest.raises(params.ParameterError, match="ship.beem_m: unknown parameter"):
        RollMonitorNode(context=ros.node.context, parameter_overrides=[Parameter("ship.beem_m", value=5.0)])


def test_parameters_carry_the_table_descriptors(ros):
    client = AsyncParameterClient(ros.probe, "/roll_monitor")
    assert client.wait_for_services(timeout_sec=5.0)
    future = client.describe_parameters(["ship.beam_m", "estimation.min_cycles", "topics.imu", "node.imu_timeout_s"])
    wait_for(future.done, "describe_parameters response")
    beam, cycles, imu, timeout = future.result().descriptors
    spec = params.SPECS["ship.beam_m"]
    assert beam.description == spec.description and not beam.read_only
    assert (beam.floating_point_range[0].from_value, beam.floating_point_range[0].to_value) == (0.0, 200.0)
    assert (cycles.integer_range[0].from_value, cycles.integer_range[0].to_value) == (2, 100)
    assert imu.read_only and timeout.floating_point_range[0].from_value == 0.01


def publish_seaway(ros, speed_mps, heading_deg, wave_period_s, waves_from_deg):
    """Speed (stamped with the node clock, as a navigation system would), heading and waves once."""
    twist = TwistStamped()
    twist.header.stamp = stamp(ros.clock_t)
    twist.twist.linear.x, twist.twist.linear.y = 0.6 * speed_mps, 0.8 * speed_mps
    counts = {name: state.count for name, state in ros.node.inputs.items()}
    ros.speed.publish(twist)
    for name, value in (("heading", heading_deg), ("wave_period", wave_period_s), ("wave_direction", waves_from_deg)):
        ros.floats[name].publish(Float64(data=value))
    wait_for(
        lambda: all(
            ros.node.inputs[n].count > counts[n] for n in ("speed", "heading", "wave_period", "wave_direction")
        ),
        "speed, heading and waves handled",
    )


def test_stale_speed_heading_and_waves_degrade_the_encounter_period(ros):
    """Beam seas (heading 010, waves from 100): mu = 270 deg, cos(mu) = 0, so Te = Tw = 3.0 s at
    any speed (docs/method.md). Once older than inputs.timeout_s (set to 0.5 s at run time), the engine
    no longer uses them; the IMU has no pitch, so Te has no source left. No IMU sample follows the
    inputs: only the node clock moves, so they age through engine.advance(node clock)."""
    publish_seaway(ros, 5.0, 10.0, 3.0, 100.0)
    level, message, values = ros.status(imu=False)["roll_monitor: resonance"]
    assert values["encounter_source"] == "waves", message
    assert number(values, "encounter_period_s") == pytest.approx(3.0, rel=1e-6)
    assert number(values, "tuning_ratio") == pytest.approx(T0 / 3.0, rel=0.01)
    results = set_parameters(
        ros, Parameter("inputs.timeout_s", value=0.5), Parameter("node.imu_timeout_s", value=5.0)
    )  # the IMU pause is not the point
    assert all(r.successful for r in results), results
    assert ros.node.engine.parameters["inputs.timeout_s"] == 0.5
    status = ros.status(imu=False)  # one more publish period on the node clock
    level, message, values = status["roll_monitor: resonance"]
    assert values["encounter_source"] == "none" and values["encounter_period_s"] == "n/a", message
    assert level == DiagnosticStatus.STALE[0], message
    assert status["roll_monitor: advisory"][0] == DiagnosticStatus.STALE[0]  # no speed, heading, waves
    level, message, values = status["roll_monitor: inputs"]
    assert level == DiagnosticStatus.WARN[0], message
    for name in ("speed", "heading", "wave_period", "wave_direction"):
        assert f"{name} " in message.split("stale: ")[1], message
        assert number(values, f"{name}_age_s") > 0.5
    assert number(values, "heading_deg") == 10.0  # the last value is still shown
    # The estimates that need no slow input go on.
    assert number(status["roll_monitor: stability"][2], "natural_period_s") == pytest.approx(T0, rel=0.01)
    results = set_parameters(ros, Parameter("inputs.timeout_s", value=30.0), Parameter("node.imu_timeout_s", value=2.0))
    assert all(r.successful for r in results), results
    ros.decay(2.5)  # the IMU stamps catch up with the clock, without a gap


def test_resonance_inputs_raise_the_latched_risk(ros):
    # Beam seas (heading 010, waves from 100): mu = 270 deg, Te = Tw whatever the speed. Tw = T0.
    publish_seaway(ros, 5.0, 10.0, T0, 100.0)
    ros.decay(2 * T0)  # the decay's tail keeps the IMU fresh
    status = ros.status()
    level, message, values = status["roll_monitor: resonance"]
    assert number(values, "encounter_period_s") == pytest.approx(T0, rel=0.01), message
    assert number(values, "tuning_ratio") == pytest.approx(1.0, abs=0.02)
    assert level >= DiagnosticStatus.WARN[0], message
    inputs = status["roll_monitor: inputs"][2]
    assert number(inputs, "speed_kn") == pytest.approx(5.0 * 3600 / 1852, rel=1e-4)
    # A display that subscribes late still gets the current risk and advice (transient local).
    latched = {"risk": [], "advisory": []}
    for name, received in latched.items():
        ros.probe.create_subscription(DiagnosticStatus, f"/roll_monitor/{name}", received.append, LATCHED)
    risk = wait_for(lambda: latched["risk"] and latched["risk"][-1], "the latched risk status")
    assert risk.name == "roll_monitor: resonance" and risk.level[0] >= DiagnosticStatus.WARN[0]
    advice = wait_for(lambda: latched["advisory"] and latched["advisory"][-1], "the latched advisory")
    values = {kv.key: kv.value for kv in advice.values}
    assert advice.level[0] >= DiagnosticStatus.WARN[0] and values["recommended_level"] == "OK", advice.message
    assert float(values["current_heading_deg"]) == pytest.approx(10.0)  # deg true in, deg true out
    # The recommended heading/speed's Te, from the deep-water encounter formula (docs/method.md):
    # mu = (beta + 180 - psi) mod 360, we = w - w^2 V cos(mu) / g, Te = 2 pi / |we|.
    heading, speed = float(values["recommended_heading_deg"]), float(values["recommended_speed_kn"]) * 1852 / 3600
    mu = math.radians((100.0 + 180.0 - heading) % 360.0)
    w = 2 * math.pi / T0
    te = 2 * math.pi / abs(w - w**2 * speed * math.cos(mu) / G)
    assert float(values["recommended_encounter_period_s"]) == pytest.approx(te, rel=1e-4)
    assert abs(te / T0 - 1.0) > params.SPECS["resonance.synchronous_warn_band"].default  # out of the band


def test_nan_storm_and_bad_stamps_are_counted_and_survived(ros):
    before = ros.status(imu=False)["roll_monitor: inputs"][2]
    t_good = ros.t
    for i in range(100):
        ros.publish_imu(imu_msg(t_good + (i + 1) / RATE_HZ, 0.0, quaternion=(math.nan, 0.0, 0.0, math.nan)))
    for i in range(10):
        ros.publish_imu(imu_msg(t_good + (101 + i) / RATE_HZ, 0.0, quaternion=(0.0, 0.0, 0.0, 0.0)))
    for _ in range(5):
        ros.publish_imu(imu_msg(t_good, 0.0))  # duplicate stamp of the last good sample
    for _ in range(5):
        ros.publish_imu(imu_msg(t_good - 0.5, 0.0))  # time going backwards
    ros.publish_imu(imu_msg(t_good + 2 * 86400.0, 0.0))  # a corrupt stamp two days ahead
    level, message, after = ros.status(imu=False)["roll_monitor: inputs"]

    def delta(*keys):
        return sum(int(after[k]) - int(before[k]) for k in keys)

    assert delta("rejected_nonfinite", "rejected_bad_quaternion") == 110
    assert delta("rejected_duplicate") == 5
    assert delta("rejected_time_backwards") == 5
    assert delta("rejected_time_jump") == 1
    assert delta("samples") == 0
    assert level == DiagnosticStatus.WARN[0] and "rejected since the last status: " in message, message
    assert "5 duplicate IMU stamps" in message and "5 IMU stamps going backwards" in message, message
    # Still estimating: the decay goes on after the storm; no NaN anywhere.
    ros.t = t_good + 110 / RATE_HZ
    ros.decay(2 * T0)
    status = ros.status()
    assert number(status["roll_monitor: stability"][2], "natural_period_s") == pytest.approx(T0, rel=0.01)
    assert not any(v.lower() == "nan" for _, _, values in status.values() for v in values.values())


def test_a_burst_beyond_the_sensor_queue_is_survived(ros):
    """50 samples at once into the best-effort queue: some may be dropped (by DDS, unseen), none
    may break the node; a marker sample published after them shows all survivors handled."""
    before = ros.status(imu=False)["roll_monitor: inputs"][2]
    received = ros.node.inputs["imu"].count
    for _ in range(50):
        ros.t = round(ros.t + 1.0 / RATE_HZ, 6)
        ros.imu.publish(imu_msg(ros.t, *decay_roll(ros.t - EPOCH)))
    ros.step()  # the marker: DDS keeps one writer's order, so once it is in, the survivors are too
    wait_for(lambda: ros.node.engine.health.last_imu_time_s == ros.t, "the marker sample")
    after = ros.status(imu=False)
    accepted = int(after["roll_monitor: inputs"][2]["samples"]) - int(before["samples"])
    assert 1 <= accepted <= 51 and accepted == ros.node.inputs["imu"].count - received
    assert number(after["roll_monitor: stability"][2], "natural_period_s") == pytest.approx(T0, rel=0.01)


def test_a_queue_too_shallow_for_the_poll_period_is_named_on_diagnostics(ros):
    """A second node (namespace burst, /diagnostics remapped) whose 5-deep IMU queue is taken
    every 0.5 s: 40 samples at once overfill it, and its inputs status says so and what to change."""
    overrides = [
        Parameter("node.imu_queue_depth", value=5),
        Parameter("node.imu_poll_period_s", value=0.5),
        Parameter("node.publish_period_s", value=0.25),
    ]
    node = RollMonitorNode(
        context=ros.node.context,
        namespace="burst",
        parameter_overrides=overrides,
        cli_args=["--ros-args", "-r", "/diagnostics:=/burst/diagnostics"],
    )
    imu = ros.probe.create_publisher(Imu, "/burst/imu/data", qos_profile_sensor_data)
    seen = []
    listener = ros.probe.create_subscription(DiagnosticArray, "/burst/diagnostics", seen.append, 10)
    executor = SingleThreadedExecutor(context=ros.node.context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        wait_for(lambda: imu.get_subscription_count() > 0 and seen, "the burst node matched")
        for i in range(40):
            imu.publish(imu_msg(EPOCH + i / RATE_HZ, *decay_roll(i / RATE_HZ)))
        wait_for(lambda: node.imu_queue_full > 0, "a poll that finds the queue full", timeout=3.0)

        def queue_full_status():
            found = (statuses(a)["roll_monitor: inputs"] for a in seen)
            return next((status for status in found if "IMU queue found full" in status[1]), None)

        level, message, values = wait_for(queue_full_status, "the inputs status naming it", timeout=3.0)
        assert level == DiagnosticStatus.WARN[0] and "node.imu_queue_depth" in message, message
        assert int(values["imu_queue_full"]) >= 1 and 5 <= node.inputs["imu"].count < 40
    finally:
        executor.shutdown()
        thread.join(timeout=5.0)
        ros.probe.destroy_subscription(listener)
        ros.probe.destroy_publisher(imu)
        node.destroy_node()


def test_a_callback_exception_is_logged_counted_and_survived(ros, monkeypatch):
    def broken(**_):
        raise RuntimeError("engine fault injected by the test")

    monkeypatch.setattr(ros.node.engine, "add_imu", broken)
    ros.publish_imu(imu_msg(ros.t + 1.0 / RATE_HZ, 0.0))
    monkeypatch.undo()
    assert ros.node.callback_errors == 1  # and none before, from anything else
    level, message, values = ros.status()["roll_monitor: inputs"]
    assert values["callback_errors"] == "1" and level >= DiagnosticStatus.WARN[0]


def test_imu_gap_makes_inputs_error_with_its_age_then_recovers(ros):
    errors = ros.node.callback_errors
    last_rx = ros.node.inputs["imu"].last_rx_s
    for _ in range(20):  # 10 s of clock, no IMU
        ros.set_clock(ros.clock_t + 0.5)
    level, message, values = ros.status(imu=False)["roll_monitor: inputs"]
    assert level == DiagnosticStatus.ERROR[0] and "no IMU data for" in message, message
    assert 10.0 <= number(values, "imu_age_s") <= 11.2  # the gap + one publish period
    assert ros.node.inputs["imu"].last_rx_s == last_rx
    gaps = int(values["gaps"])
    ros.t = ros.clock_t  # the IMU comes back now, 10 s after its last sample
    ros.decay(1.0)
    level, message, values = ros.status()["roll_monitor: inputs"]
    assert level < DiagnosticStatus.ERROR[0], message
    assert int(values["gaps"]) == gaps + 1 and number(values, "imu_age_s") < 1.5
    stability = ros.status()["roll_monitor: stability"][2]
    assert number(stability, "natural_period_s") == pytest.approx(T0, rel=0.01)  # degraded, not lost
    assert ros.node.callback_errors == errors


def test_imu_without_orientation_falls_back_to_gyro_and_gravity(ros):
    """REP-145: orientation_covariance[0] = -1 means 'no orientation'; the (here zero) quaternion
    must not be used, so the samples are accepted, not rejected as bad quaternions."""
    before = ros.status(imu=False)["roll_monitor: inputs"][2]
    for _ in range(50):
        ros.t = round(ros.t + 1.0 / RATE_HZ, 6)
        msg = imu_msg(ros.t, *decay_roll(ros.t - EPOCH), quaternion=(0.0, 0.0, 0.0, 0.0))
        msg.orientation_covariance[0] = -1.0
        ros.publish_imu(msg)
    after = ros.status(imu=False)["roll_monitor: inputs"][2]
    assert int(after["samples"]) - int(before["samples"]) == 50
    assert after["rejected_bad_quaternion"] == before["rejected_bad_quaternion"]
