"""The IMU's mounting and inputs that never arrive, on extra roll_monitor nodes (their own
namespaces, /diagnostics remapped) in the context of test_node's harness, over real DDS on
localhost: a turned IMU reads roll as roll once its mounting is given, one on its side without it
is named, speed and heading never received are named after the timeout, and publishers the node
cannot hear are named. No silent defaults."""

import math
import re
import threading

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu
from std_msgs.msg import Float32
from test_node import BEAM, DOMAIN, EPOCH, RATE_HZ, G, Harness, decay_roll, imu_msg, statuses, wait_for

from roll_monitor.core.alerts import AlertKind
from roll_monitor.core.results import OK
from roll_monitor.ros.node import RollMonitorNode


@pytest.fixture(scope="module")
def ros():
    """test_node's harness (its node and probe), with no decay run: the extra nodes are the ones tested."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    harness = Harness(context)
    yield harness
    harness.close()
    rclpy.try_shutdown(context=context)


class ExtraNode:
    """A second node in the test's context: namespace `namespace`, /diagnostics remapped to
    /<namespace>/diagnostics, wall-clock timers; `imu` publishes to its IMU topic."""

    def __init__(self, ros, namespace, overrides):
        self.ros, self.namespace = ros, namespace
        overrides = [Parameter("node.publish_period_s", value=0.2), *overrides]
        self.node = RollMonitorNode(
            context=ros.node.context,
            namespace=namespace,
            parameter_overrides=overrides,
            cli_args=["--ros-args", "-r", f"/diagnostics:=/{namespace}/diagnostics"],
        )
        self.imu = ros.probe.create_publisher(Imu, f"/{namespace}/imu/data", qos_profile_sensor_data)
        self.speed = ros.probe.create_publisher(TwistStamped, f"/{namespace}/speed", 10)
        self.seen = []
        self.listener = ros.probe.create_subscription(
            DiagnosticArray, f"/{namespace}/diagnostics", self.seen.append, 10
        )
        self.executor = SingleThreadedExecutor(context=ros.node.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()
        wait_for(lambda: self.imu.get_subscription_count() > 0 and self.seen, f"the {namespace} node matched")

    def publish_imu(self, msg):
        before = self.node.inputs["imu"].count
        self.imu.publish(msg)
        wait_for(lambda: self.node.inputs["imu"].count > before, "the IMU sample to be handled", timeout=3.0)

    def status_where(self, predicate, what, timeout=10.0, after=0):
        """The latest status array (of those from index `after` on) that satisfies `predicate`."""

        def found():
            for array in reversed(self.seen[after:]):
                status = statuses(array)
                if predicate(status):
                    return status
            return None

        return wait_for(found, what, timeout)

    def close(self):
        self.executor.shutdown()
        self.thread.join(timeout=5.0)
        for entity in (self.listener, self.imu, self.speed):
            if entity is self.listener:
                self.ros.probe.destroy_subscription(entity)
            else:
                self.ros.probe.destroy_publisher(entity)
        self.node.destroy_node()


def turned_imu_msg(t_s, roll, rate, sensor_mount_deg):
    """The ship rolling at `roll` (rad), `rate` (rad/s), as an IMU mounted at `sensor_mount_deg` (its
    frame's roll, pitch, yaw in the body frame, intrinsic Z-Y-X) reports it: q_ws = q_wb ⊗ q_bs,
    ω_s = R_bs^T ω_b, f_s = R_ws^T (0, 0, g) (REP-145: +g up at rest)."""
    from scipy.spatial.transform import Rotation

    r_bs = Rotation.from_euler("ZYX", [math.radians(a) for a in reversed(sensor_mount_deg)])
    q_ws = Rotation.from_euler("x", roll) * r_bs
    msg = imu_msg(t_s, roll, rate, quaternion=tuple(q_ws.as_quat()))
    (msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z) = r_bs.inv().apply([rate, 0.0, 0.0])
    (msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z) = q_ws.inv().apply([0.0, 0.0, G])
    return msg


def roll_angle(status, key):
    """roll_deg or pitch_deg of the roll status, NaN while there is none."""
    value = status["roll_monitor: roll"][2][key]
    return math.nan if value == "n/a" else float(value)


def publish_turned_decay(extra, sensor_mount_deg, duration_s=2.0):
    for i in range(round(duration_s * RATE_HZ)):
        t = i / RATE_HZ
        extra.publish_imu(turned_imu_msg(EPOCH + t, *decay_roll(t), sensor_mount_deg))
    return decay_roll((round(duration_s * RATE_HZ) - 1) / RATE_HZ)[0]


def test_an_imu_turned_90_degrees_reads_roll_as_roll_once_its_mounting_is_given(ros):
    """IMU turned 90 deg about its vertical (its x axis to port), imu.mount_yaw_deg 90: /diagnostics'
    roll is the ship's roll and pitch stays 0; without the mounting the same IMU gives the roll as
    pitch (gravity cannot tell a turn about the vertical, so no warning there)."""
    mounted = ExtraNode(
        ros, "mounted", [Parameter("imu.mount_yaw_deg", value=90.0), Parameter("imu.gravity_check_s", value=1.0)]
    )
    try:
        last_roll = publish_turned_decay(mounted, (0.0, 0.0, 90.0))
        status = mounted.status_where(
            lambda s: abs(roll_angle(s, "roll_deg") - math.degrees(last_roll)) < 1e-3, "the last roll on /diagnostics"
        )
        assert abs(roll_angle(status, "pitch_deg")) < 1e-6
        inputs = mounted.status_where(lambda s: True, "a status")["roll_monitor: inputs"]
        assert "mounting disagrees" not in inputs[1], inputs
    finally:
        mounted.close()
    unmounted = ExtraNode(ros, "unmounted", [Parameter("imu.gravity_check_s", value=1.0)])
    try:
        last_roll = publish_turned_decay(unmounted, (0.0, 0.0, 90.0))
        status = unmounted.status_where(
            lambda s: abs(roll_angle(s, "pitch_deg") + math.degrees(last_roll)) < 1e-3, "the roll read as pitch"
        )
        assert abs(roll_angle(status, "roll_deg")) < 1e-6
    finally:
        unmounted.close()


def test_an_imu_on_its_side_without_its_mounting_is_named_on_the_inputs_status(ros):
    """IMU mounted on its side (its frame rolled 90 deg), imu.mount_* left at 0: after
    imu.gravity_check_s the inputs status WARNs that the mounting disagrees with gravity, with the
    angle (90 deg); with imu.mount_roll_deg 90 the same IMU agrees and reads the roll."""
    sideways = ExtraNode(ros, "sideways", [Parameter("imu.gravity_check_s", value=1.0)])
    try:
        publish_turned_decay(sideways, (90.0, 0.0, 0.0))
        level, message, values = sideways.status_where(
            lambda s: "mounting disagrees" in s["roll_monitor: inputs"][1], "the mounting warning"
        )["roll_monitor: inputs"]
        assert level >= DiagnosticStatus.WARN[0], message
        assert re.search(r"mean specific force 9[01] deg from the body's up axis", message), message
        assert values["alert_mounting_check_level"] == "WARN"
    finally:
        sideways.close()
    mounted = ExtraNode(
        ros,
        "sideways_mounted",
        [Parameter("imu.mount_roll_deg", value=90.0), Parameter("imu.gravity_check_s", value=1.0)],
    )
    try:
        last_roll = publish_turned_decay(mounted, (90.0, 0.0, 0.0))
        status = mounted.status_where(
            lambda s: abs(roll_angle(s, "roll_deg") - math.degrees(last_roll)) < 1e-3, "the roll"
        )
        assert "mounting disagrees" not in status["roll_monitor: inputs"][1]
        assert mounted.node.engine.snapshot().alert_levels[AlertKind.MOUNTING_CHECK] == OK
    finally:
        mounted.close()


def test_speed_and_heading_that_never_arrive_are_named_after_the_timeout(ros):
    """inputs.timeout_s 0.5 s: no speed and no heading since start make the inputs status say so;
    a speed then clears its line (heading stays named)."""
    bare = ExtraNode(
        ros,
        "bare",
        [
            Parameter("inputs.timeout_s", value=0.5),
            Parameter("ship.beam_m", value=BEAM),
            Parameter("node.imu_timeout_s", value=3600.0),
        ],
    )  # no IMU: WARN, not ERROR
    try:
        level, message, _ = bare.status_where(
            lambda s: "no speed received" in s["roll_monitor: inputs"][1], "the never-received inputs"
        )["roll_monitor: inputs"]
        assert level >= DiagnosticStatus.WARN[0]
        assert "no speed received on /bare/speed since start" in message, message
        assert "no heading received on /bare/heading since start" in message, message
        twist = TwistStamped()
        twist.twist.linear.x = 3.0
        bare.speed.publish(twist)
        wait_for(lambda: bare.node.inputs["speed"].count > 0, "the speed handled")
        level, message, _ = bare.status_where(
            lambda s: "no speed received" not in s["roll_monitor: inputs"][1],
            "the speed line cleared",
            after=len(bare.seen),
        )["roll_monitor: inputs"]
        assert "no heading received" in message
    finally:
        bare.close()


def test_a_publisher_the_node_cannot_hear_is_named_on_diagnostics(ros):
    """A best-effort /speed publisher (the subscription is reliable) and a Float32 /heading
    never reach the node: the inputs status says which publisher and why, then clears."""
    best_effort = ros.probe.create_publisher(TwistStamped, "/speed", qos_profile_sensor_data)
    other = rclpy.Context()  # a participant of its own: DDS allows one type per topic per participant
    rclpy.init(context=other, domain_id=DOMAIN)
    wrong_node = rclpy.create_node("roll_monitor_wrong_type", context=other)
    wrong_node.create_publisher(Float32, "/heading", 10)
    try:

        def flagged():
            level, message, _ = ros.status()["roll_monitor: inputs"]
            return (
                level == DiagnosticStatus.WARN[0]
                and "incompatible QoS" in message
                and "std_msgs/msg/Float32" in message
                and message
            )

        message = wait_for(flagged, "the mismatched publishers on /diagnostics", timeout=20.0)
        # the publisher's node name may show only once discovery has it: not asserted
        assert re.search(
            r"/speed from \S+: incompatible QoS \(Best effort publisher and reliable subscription\)", message
        ), message
        assert re.search(r"/heading from \S+ is std_msgs/msg/Float32, expected std_msgs/msg/Float64", message), message
    finally:
        ros.probe.destroy_publisher(best_effort)
        wrong_node.destroy_node()
        rclpy.try_shutdown(context=other)
    wait_for(
        lambda: "incompatible" not in ros.status()["roll_monitor: inputs"][1], "the warning to clear", timeout=20.0
    )
