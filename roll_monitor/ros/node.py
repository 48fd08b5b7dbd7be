"""`roll_monitor_node`: the ROS 2 adapter around the RollMonitor engine.

Subscriptions hand each sample to the engine (times from header.stamp; std_msgs/Float64
has none, so the node clock's now): IMU messages in batches, taken from their queue every
node.imu_poll_period_s (steady clock), the other inputs as they come. A timer
(node.publish_period_s, default 1 Hz) takes a snapshot and publishes /diagnostics, the
typed estimate topics (SI, only when estimated) and the latched ~/risk and ~/advisory
statuses. Every parameter comes from the one table (roll_monitor.ros.node_config.ALL_SPECS:
the engine components' typed configs, then the node's own node.* and topics.*); a change at
run time is validated, all or none, before any is applied.
"""

from __future__ import annotations

import copy
import functools
import math
import sys

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import CallbackGroup
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy._rclpy_pybind11 import RCLError  # rclpy raises it and exports it nowhere else
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidHandle
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    QoSCompatibility,
    QoSProfile,
    ReliabilityPolicy,
    qos_check_compatible,
    qos_profile_sensor_data,
)
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64

from roll_monitor.core import config as params
from roll_monitor.core.inputs import feed_input
from roll_monitor.core.monitor import RollMonitor
from roll_monitor.ros import parameters as node_params
from roll_monitor.ros.node_config import ALL_SPECS, NODE_SPECS
from roll_monitor.ros import diagnostics as ros_convert
from roll_monitor.ros.diagnostics import InputState
from roll_monitor.core.results import ERROR, WARN

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

# ~/<topic>: Snapshot field (SI: s, -, m, s, rad).
ESTIMATE_TOPICS = {
    "natural_period": lambda s: s.natural_period_s,
    "damping": lambda s: s.damping.D if s.damping else None,
    "gm": lambda s: s.stability.gm_m,
    "encounter_period": lambda s: s.encounter_period_s,
    "roll_amplitude": lambda s: s.roll_amplitude_rad,
}


class PolledGroup(CallbackGroup):
    """A callback group the executor never runs: the node drains its subscription from a timer.

    rclpy's Python executors (SingleThreaded, MultiThreaded) honour it; the experimental
    EventsExecutor ignores callback groups and would call the subscription per message."""

    def can_execute(self, entity) -> bool:
        return False

    def beginning_execution(self, entity) -> bool:
        return False

    def ending_execution(self, entity) -> None:
        pass


class RollMonitorNode(Node):
    """Node `roll_monitor`; keyword arguments go to rclpy.node.Node (context, overrides...)."""

    def __init__(self, **node_kwargs):
        super().__init__(params.NODE_NAME, **node_kwargs)
        values = node_params.declare(self, ALL_SPECS)
        node_params.check_no_unknown(self)
        engine_values, node_values = params.split_node_settings(values)
        self.engine = RollMonitor(params.validate(engine_values))
        self._node_settings = params.validate(node_values, specs=NODE_SPECS)
        self.add_pre_set_parameters_callback(node_params.floats_from_ints(ALL_SPECS))
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self.inputs = {name: InputState() for name in ("imu", "speed", "heading", "wave_period", "wave_direction")}
        self.callback_errors = 0
        self.imu_queue_full = 0
        self._reported = {}  # rejected_* counters, callback_errors and imu_queue_full at the last status
        self._messages = {}  # latched AlertKind -> message of its latest level change
        self._notices = {}  # one-off AlertKind -> (receipt time, latest Alert)
        self._frame_id = ""
        self._imu_stamp_lag_s = None
        self._imu_used_rx_s = None  # receipt time (node clock) of the last IMU sample the engine used
        self._last_stamp_s = 0.0  # latest header stamp (IMU or speed)
        self._started_s = self._now_s() or None  # None: simulated time has not started yet
        self._last_tick_s = self._started_s
        self._counts_at_tick = {name: 0 for name in self.inputs}

        topic = {name: values[f"topics.{name}"] for name in self.inputs}
        imu_qos = copy.copy(qos_profile_sensor_data)  # best effort, volatile; a deeper queue rides out bursts
        imu_qos.depth = values["node.imu_queue_depth"]
        self._on_imu_guarded = self._guard(self._on_imu)
        self._drain_imu_guarded = self._guard(self._drain_imu)
        self._imu_subscription = self._subscription(
            Imu, topic["imu"], self._on_imu_guarded, imu_qos, callback_group=PolledGroup()
        )  # _drain_imu takes its messages
        # Steady clock: the queue fills in wall time, whatever the ROS time (use_sim_time) does.
        self.create_timer(
            values["node.imu_poll_period_s"], self._drain_imu_guarded, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        self._input_subscriptions = [
            self._imu_subscription,
            self._subscription(TwistStamped, topic["speed"], self._guard(self._on_speed), 10),
        ]
        for name in ("heading", "wave_period", "wave_direction"):
            callback = self._guard(functools.partial(self._on_float, name), f"_on_{name}")
            self._input_subscriptions.append(self._subscription(Float64, topic[name], callback, 10))

        self._diagnostics = self._publisher(DiagnosticArray, "/diagnostics", 10)
        self._estimates = {name: self._publisher(Float64, f"~/{name}", 10) for name in ESTIMATE_TOPICS}
        self._risk = self._publisher(DiagnosticStatus, "~/risk", LATCHED)
        self._advisory = self._publisher(DiagnosticStatus, "~/advisory", LATCHED)
        self.create_timer(values["node.publish_period_s"], self._guard(self._on_timer))
        self._inputs_level = None
        ship = ", ".join(
            f"{n.split('.')[1]} {values[n]:g}"
            for n in ("ship.beam_m", "ship.length_m", "ship.draught_m", "ship.rolling_coefficient")
        )
        self.get_logger().info(f"inputs: {', '.join(self.resolve_topic_name(t) for t in topic.values())}; {ship}")
        self._topics = {name: self.resolve_topic_name(t) for name, t in topic.items()}
        self._never_received_logged: set[str] = set()
        self._startup_warnings = ros_convert.startup_warnings(values, getattr(self, "_parameter_overrides", {}))
        for line in self._startup_warnings:
            self.get_logger().warn(line)

    # rclpy gives every publisher and subscription default QoS-event handlers (a log line on
    # incompatible QoS or type). Each is a waitable that the executor polls on every IMU message,
    # about a third of the node's CPU at 1 kHz; the node leaves them out and checks its inputs'
    # publishers against the ROS graph at each status instead (`_mismatched_publishers`), which
    # also puts the mismatch on /diagnostics. Subscribers to the outputs are warned on their side.
    def _subscription(self, message_type, topic, callback, qos, callback_group=None):
        return self.create_subscription(
            message_type,
            topic,
            callback,
            qos,
            callback_group=callback_group,
            event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False),
        )

    def _publisher(self, message_type, topic, qos):
        return self.create_publisher(
            message_type, topic, qos, event_callbacks=PublisherEventCallbacks(use_default_callbacks=False)
        )

    def _mismatched_publishers(self) -> list[str]:
        """Publishers on an input topic that cannot reach this node: another message type, or a
        QoS the subscription cannot match (e.g. a best-effort speed publisher; /speed is reliable)."""
        found = []
        for subscription in self._input_subscriptions:
            wanted = f"{subscription.msg_type.__module__.split('.')[0]}/msg/{subscription.msg_type.__name__}"
            for info in self.get_publishers_info_by_topic(subscription.topic_name):
                if info.topic_type != wanted:
                    found.append(
                        f"{subscription.topic_name} from {info.node_name} is {info.topic_type}, expected {wanted}"
                    )
                    continue
                compatibility, reason = qos_check_compatible(info.qos_profile, subscription.qos_profile)
                if compatibility == QoSCompatibility.ERROR:
                    why = reason.removeprefix("ERROR:").strip(" ;")
                    found.append(f"{subscription.topic_name} from {info.node_name}: incompatible QoS ({why})")
        return found

    # -- inputs ---------------------------------------------------------------------------
    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _guard(self, callback, label: str | None = None):
        """Wrap a callback: an unexpected exception is logged and counted, never fatal."""
        label = label or callback.__name__

        def guarded(*args):
            try:
                callback(*args)
            except Exception as error:  # noqa: BLE001 - the node must survive any input
                self.callback_errors += 1
                self.get_logger().error(f"{label}: {type(error).__name__}: {error}", throttle_duration_sec=5.0)

        return guarded

    def _received(self, name: str, value: float | None = None) -> float:
        """Count a message and return its receipt time; before simulated time starts (clock 0,
        use_sim_time with no /clock yet) the latest header stamp stands in for it."""
        state, now = self.inputs[name], self._now_s() or self._last_stamp_s
        state.count += 1
        state.last_rx_s = now
        state.value = value
        return now

    def _drain_imu(self) -> None:
        """Take what the IMU queue holds (at most its depth) and hand each message to _on_imu.

        One executor wake per poll instead of one per message: rclpy's executor costs more per
        wake than the engine per sample (at 1 kHz, 48 % of a core before, 13 % with 20 ms polls).
        Taking a whole queue means it may have overflowed since the last poll: counted.
        """
        subscription = self._imu_subscription
        try:
            with subscription.handle:
                for _ in range(subscription.qos_profile.depth):
                    taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
                    if taken is None:
                        return
                    self._on_imu_guarded(taken[0])
        except InvalidHandle:  # destroy_node() has begun: nothing more to take (as rclpy's executor)
            return
        self.imu_queue_full += 1

    def _on_imu(self, msg: Imu) -> None:
        sample = ros_convert.imu_sample(msg)
        self._last_stamp_s = sample["t_s"]
        now = self._received("imu")
        self._frame_id = msg.header.frame_id
        self._imu_stamp_lag_s = now - sample["t_s"]
        if self.engine.add_imu(**sample):
            self._imu_used_rx_s = now

    def _on_speed(self, msg: TwistStamped) -> None:
        speed = ros_convert.speed_mps(msg)
        self._last_stamp_s = ros_convert.stamp_s(msg.header.stamp)
        self._received("speed", speed)
        feed_input(self.engine, "speed", self._last_stamp_s, speed)

    def _on_float(self, name: str, msg: Float64) -> None:
        now = self._received(name, msg.data)
        feed_input(self.engine, name, now, msg.data)

    # -- parameters -----------------------------------------------------------------------
    @property
    def settings(self) -> dict:
        """The current flat parameters: the engine's, then the node's own (node.*, topics.*)."""
        return {**self.engine.parameters, **self._node_settings}

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        """The engine validates all changes before applying any (ROS built-ins such as
        use_sim_time are not in the table and pass untouched)."""
        engine_changes, node_changes = params.split_node_settings(
            {p.name: p.value for p in parameters if p.name in ALL_SPECS}
        )
        try:
            node_settings = params.validate(node_changes, base=self._node_settings, specs=NODE_SPECS)
            if engine_changes:
                self.engine.set_parameters(engine_changes)
            self._node_settings = node_settings
        except params.ParameterError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    # -- outputs --------------------------------------------------------------------------
    def _on_timer(self) -> None:
        self._drain_imu_guarded()  # the status covers every IMU message received so far
        now = self._now_s()
        if self._started_s is None:
            self._started_s = self._last_tick_s = now
        self.engine.advance(now)  # the node clock: inputs older than inputs.timeout_s drop out
        snap = self.engine.snapshot()
        self._log_events(self.engine.pop_events(), now)
        self._update_rates(now)
        settings = self.settings

        node_counts = {"callback_errors": self.callback_errors, "imu_queue_full": self.imu_queue_full}
        # The receive clock referees the time base: no sample used for node.imu_timeout_s, whatever arrives.
        imu_used_age = now - (self._imu_used_rx_s if self._imu_used_rx_s is not None else self._started_s)
        stale = imu_used_age > settings["node.imu_timeout_s"]
        parts = {
            p.name: p
            for p in (
                ros_convert.stability_part(snap),
                ros_convert.roll_part(snap),
                ros_convert.resonance_part(snap),
                ros_convert.advisory_part(snap),
                ros_convert.inputs_part(
                    snap.health,
                    self.inputs,
                    now,
                    self._started_s,
                    settings["node.imu_timeout_s"],
                    settings["inputs.timeout_s"],
                    self._reported,
                    node_counts,
                    self._imu_stamp_lag_s,
                    self._mismatched_publishers(),
                    imu_used_age,
                ),
            )
        }
        self._reported = {**ros_convert.rejected_counts(snap.health), **node_counts}
        ros_convert.apply_levels(parts, snap.alert_levels, self._messages)
        ros_convert.apply_notices(parts["inputs"], self._notices, now, settings["node.event_hold_s"])
        self._no_silent_defaults(parts, now, settings["inputs.timeout_s"])
        if stale:
            ros_convert.mark_stale(parts, imu_used_age)
        self._log_inputs_change(parts["inputs"])

        hardware_id = settings["node.hardware_id"] or self._frame_id or params.NODE_NAME
        statuses = {name: ros_convert.to_msg(part, hardware_id) for name, part in parts.items()}
        array = DiagnosticArray(status=list(statuses.values()))
        array.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics.publish(array)
        self._risk.publish(statuses["resonance"])
        self._advisory.publish(statuses["advisory"])
        for name, field in ESTIMATE_TOPICS.items():
            value = None if stale else field(snap)  # an estimate no sample supports is not republished
            if value is not None and math.isfinite(value):
                self._estimates[name].publish(Float64(data=float(value)))

    def _no_silent_defaults(self, parts, now: float, timeout_s: float) -> None:
        """The statuses say what the node was never given: parameters (stability: the particulars
        GM needs), speed or heading within inputs.timeout_s of the start (inputs; each logged once,
        when first found)."""
        for line in self._startup_warnings:
            if line.startswith(ros_convert.NO_PARAMETERS):
                parts["stability"].raise_to(WARN, line)
        for name, line in ros_convert.never_received(
            self.inputs, ("speed", "heading"), now, self._started_s, timeout_s, self._topics
        ).items():
            parts["inputs"].raise_to(WARN, line)
            if name not in self._never_received_logged:
                self._never_received_logged.add(name)
                self.get_logger().warn(f"inputs: {line}")

    def _log_events(self, events, now: float) -> None:
        for alert in events:
            if alert.kind.latched:
                self._messages[alert.kind] = alert.message
            else:
                self._notices[alert.kind] = (now, alert)
            self._log(alert.level, f"{alert.kind.value}: {alert.message}")

    def _log(self, level: int, line: str) -> None:
        # One call site per severity: rclpy refuses a severity change at the same call site.
        if level >= ERROR:
            self.get_logger().error(line)
        elif level == WARN:
            self.get_logger().warn(line)
        else:
            self.get_logger().info(line)

    def _log_inputs_change(self, part) -> None:
        """Log the inputs status when its level changes (IMU lost, stale, back)."""
        if part.level != self._inputs_level:
            self._inputs_level = part.level
            self._log(part.level, f"inputs: {part.message}")

    def _update_rates(self, now: float) -> None:
        elapsed = now - self._last_tick_s
        if elapsed <= 0.0:
            return
        for name, state in self.inputs.items():
            state.rate_hz = (state.count - self._counts_at_tick[name]) / elapsed
            self._counts_at_tick[name] = state.count
        self._last_tick_s = now


USAGE = """usage: roll_monitor_node [--ros-args --params-file FILE -r FROM:=TO -p NAME:=VALUE ...]

The roll_monitor ROS 2 node: watches the ship's roll on imu/data (sensor_msgs/Imu), with
speed, heading, wave/period and wave/direction when available, and publishes T0, D, GM,
the resonance risk and advice on /diagnostics and ~/... topics. Stop with Ctrl-C.
Parameters: config/roll_monitor.yaml (installed in share/roll_monitor/config), every one
described by `ros2 param describe /roll_monitor NAME`. Exit codes: 0 stopped, 2 bad
parameters or arguments (the log line says which)."""


# ROS arguments that rclpy ignores, silently, outside a --ros-args section.
ROS_ONLY_ARGUMENTS = ("--params-file", "-p", "--param", "-r", "--remap")


def outside_ros_args(args: list[str]) -> list[str]:
    """The ROS-only arguments of `args` (argv without the program) that stand outside every
    `--ros-args ... [--]` section, where ROS would ignore them."""
    found, inside = [], False
    for arg in args:
        if arg == "--ros-args":
            inside = True
        elif arg == "--" and inside:
            inside = False
        elif not inside and arg.split("=", 1)[0] in ROS_ONLY_ARGUMENTS:
            found.append(arg)
    return found


def main(argv=None) -> int:
    """Console script `roll_monitor_node`: spin until SIGINT; exit 0, or 2 on bad parameters."""
    args = sys.argv if argv is None else argv
    before_ros_args = args[1 : args.index("--ros-args")] if "--ros-args" in args else args[1:]
    if "-h" in before_ros_args or "--help" in before_ros_args:
        print(USAGE)
        return 0
    ignored = outside_ros_args(args[1:])
    if ignored:
        print(
            f"roll_monitor_node: {' '.join(ignored)} outside --ros-args would be ignored by ROS (the node "
            "would run on the defaults); write: roll_monitor_node --ros-args --params-file FILE",
            file=sys.stderr,
        )
        return 2
    try:
        rclpy.init(args=args)
    except RCLError as error:  # e.g. a params file that is missing or not YAML
        print(f"roll_monitor_node: cannot start: {str(error).splitlines()[0]}", file=sys.stderr)
        return 2
    node = None
    try:
        node = RollMonitorNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        if rclpy.ok():
            raise
        # SIGINT/SIGTERM: rclpy's handler shut the context down as the executor began its next
        # wait, which then fails on the dead context: a clean stop all the same
    except params.ParameterError as error:
        rclpy.logging.get_logger(params.NODE_NAME).fatal(f"cannot start: {error}")
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
