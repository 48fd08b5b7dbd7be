"""The node's own settings (`node.*`, `topics.*`): typed, with the rows they add to the parameter table.

Pure (no rclpy), so `roll-monitor analyze` checks a params file's node section as the node would.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from roll_monitor.core.config import SPECS as ENGINE_SPECS
from roll_monitor.core.config import ParamSpec, Section, param
from roll_monitor.core.inputs import TOPIC_DEFAULTS


@dataclass(frozen=True)
class NodeConfig(Section):
    SECTION: ClassVar[str] = "node"
    imu_timeout_s: float = param(
        2.0,
        "No IMU sample used for longer than this (none arrived, or all rejected) makes the inputs "
        "status ERROR and the estimates STALE, s.",
        0.01,
        3600.0,
    )
    imu_queue_depth: int = param(
        100, "IMU subscription depth (best effort); deeper rides out bursts and pauses.", 1, 10000, True
    )
    imu_poll_period_s: float = param(
        0.02,
        "The node takes the queued IMU messages this often, s (node.imu_queue_depth must hold a period's worth).",
        0.001,
        1.0,
        True,
    )
    publish_period_s: float = param(
        1.0, "Period of /diagnostics and the estimate topics, s (1.0 = 1 Hz).", 0.05, 60.0, True
    )
    event_hold_s: float = param(
        60.0, "A one-off input warning keeps the inputs status at WARN this long, s.", 0.0, 86400.0
    )
    hardware_id: str = param("", "hardware_id of the /diagnostics statuses (empty = the IMU's header.frame_id).")


@dataclass(frozen=True)
class TopicsConfig(Section):
    """Input topics (also remappable with ROS remapping; the bag reader uses the same names)."""

    SECTION: ClassVar[str] = "topics"
    imu: str = param(TOPIC_DEFAULTS["imu"], "sensor_msgs/Imu input (REP-103 FLU body frame).", read_only=True)
    speed: str = param(
        TOPIC_DEFAULTS["speed"], "geometry_msgs/TwistStamped: speed = |(linear.x, linear.y)|, m/s.", read_only=True
    )
    heading: str = param(
        TOPIC_DEFAULTS["heading"], "std_msgs/Float64 ship heading, deg true (absent: IMU yaw).", read_only=True
    )
    wave_period: str = param(TOPIC_DEFAULTS["wave_period"], "std_msgs/Float64 wave period, s.", read_only=True)
    wave_direction: str = param(
        TOPIC_DEFAULTS["wave_direction"], "std_msgs/Float64 direction waves come from, deg true.", read_only=True
    )


NODE_SPECS: dict[str, ParamSpec] = {**NodeConfig.specs(), **TopicsConfig.specs()}
# Every parameter the node declares: the engine's, then its own.
ALL_SPECS: dict[str, ParamSpec] = {**ENGINE_SPECS, **NODE_SPECS}
