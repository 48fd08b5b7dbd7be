"""What the bag reader returns, and the names it shares with the writer.

Topic keys (`imu`, `speed`, `heading`, `wave_period`, `wave_direction`) map to the node's
default topics resolved in the root namespace, each with its one expected ROS type.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roll_monitor.core.inputs import TOPIC_DEFAULTS

IMU_TYPE = "sensor_msgs/msg/Imu"
SPEED_TYPE = "geometry_msgs/msg/TwistStamped"
FLOAT_TYPE = "std_msgs/msg/Float64"


def _in_root_namespace(topic: str) -> str:
    """A bag records fully qualified names: the node's relative defaults (`imu/data`) resolve
    in the root namespace (`/imu/data`)."""
    return topic if topic.startswith("/") else "/" + topic


# Topic key -> its default topic, and -> its expected type.
DEFAULT_TOPICS = {name: _in_root_namespace(topic) for name, topic in TOPIC_DEFAULTS.items()}
TOPIC_TYPES = {
    "imu": IMU_TYPE,
    "speed": SPEED_TYPE,
    "heading": FLOAT_TYPE,
    "wave_period": FLOAT_TYPE,
    "wave_direction": FLOAT_TYPE,
}


class BagError(Exception):
    """The file cannot be opened or read at all (missing, not MCAP)."""


@dataclass(frozen=True)
class ImuRecord:
    t_s: float
    orientation_xyzw: tuple | None  # None when orientation_covariance[0] == -1 (REP-145)
    angular_velocity: tuple
    linear_acceleration: tuple


@dataclass(frozen=True)
class SpeedRecord:
    t_s: float
    speed_mps: float  # |(linear.x, linear.y)|


@dataclass(frozen=True)
class HeadingRecord:
    t_s: float
    heading_deg: float


@dataclass(frozen=True)
class WavePeriodRecord:
    t_s: float
    period_s: float


@dataclass(frozen=True)
class WaveDirectionRecord:
    t_s: float
    from_deg: float


def resolve_topics(topics: dict | None) -> dict:
    """Topic key -> fully qualified topic name, the defaults for the keys not given."""
    unknown = set(topics or {}) - DEFAULT_TOPICS.keys()
    if unknown:
        raise ValueError(f"unknown topic keys {sorted(unknown)}; known: {sorted(DEFAULT_TOPICS)}")
    return {key: _in_root_namespace(name) for key, name in {**DEFAULT_TOPICS, **(topics or {})}.items()}


def stamp_s(sec, nsec):
    """(sec, nanosec) -> float seconds; the same arithmetic for scalars and numpy arrays."""
    return sec + nsec * 1e-9


@dataclass(frozen=True)
class ImuBatch:
    """Successive IMU messages with no other record between them, as the arrays of
    `read_imu_arrays` (orientation NaN where has_orientation is False)."""

    t_s: np.ndarray
    orientation: np.ndarray
    has_orientation: np.ndarray
    angular_velocity: np.ndarray
    has_angular_velocity: np.ndarray
    linear_acceleration: np.ndarray
    has_linear_acceleration: np.ndarray
    attitude: tuple | None = None  # (rpy, status) of quaternions_to_rpy(orientation), when converted for a longer span


@dataclass(frozen=True)
class ImuSpan:
    """One MCAP chunk's IMU messages as an ImuBatch, with the speed, heading and wave messages
    read between them: (rows of `batch` before it, topic key, t_s, value in the message's unit),
    in file order (`read_batches(..., spans=True)`)."""

    batch: ImuBatch
    inputs: list


@dataclass(frozen=True)
class RawMessage:
    topic: str
    type_name: str  # the schema name, e.g. sensor_msgs/msg/Imu ("" without a schema)
    message_encoding: str  # "cdr" for rosbag2
    log_time_ns: int
    data: bytes


MAX_CHANNELS_PER_TOPIC = 16  # rosbag2 records one channel per topic: more is damage
MAX_PROBLEM_LINES = 20  # problem lines of one file; the rest are counted in one more line


class ProblemLines:
    """The one-line problems of reading one file, appended to the caller's list: the first
    MAX_PROBLEM_LINES, then (at `finish()`) one line counting the others."""

    def __init__(self, problems: list | None):
        self.problems = problems if problems is not None else []
        self.reported = 0

    def problem(self, text: str):
        self.reported += 1
        if self.reported <= MAX_PROBLEM_LINES:
            self.problems.append(text)

    def finish(self):
        if self.reported > MAX_PROBLEM_LINES:
            self.problems.append(f"{self.reported - MAX_PROBLEM_LINES:,} more problems in this file, not shown")
        self.reported = 0
