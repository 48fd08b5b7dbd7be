"""Write MCAP bags in the rosbag2 layout with rclpy (what `ros2 bag record` writes).

Layout (docs/bags.md, the MCAP `ros2` profile, rosbag2_storage_mcap): header profile
`ros2`; one schema per type, encoding `ros2msg`, whose data is the type's .msg text followed,
for each dependency (sorted, depth first, each once), by a line of 80 `=`, `MSG: pkg/Type`
and that type's .msg text; one channel per topic, message encoding `cdr`, metadata
`offered_qos_profiles` (the YAML rosbag2 writes) and `topic_type_hash`; log_time =
publish_time = the header stamp in ns. Such a file plays with `ros2 bag play FILE`.
"""

from __future__ import annotations

import json
import math
import os
import re
import struct
import sys
from pathlib import Path

from mcap.well_known import MessageEncoding, Profile, SchemaEncoding

from roll_monitor import __version__
from roll_monitor.io.records import FLOAT_TYPE, TOPIC_TYPES, resolve_topics

# What rosbag2 (Jazzy, qos.cpp, YAML version 9) records for a publisher seen on the graph:
# reliable, volatile, infinite durations (RMW_DURATION_INFINITE = 9223372036 s 854775807 ns).
# `ros2 bag play` offers the recorded reliability, so reliable reaches every subscriber.
_INFINITE = "\n    sec: 9223372036\n    nsec: 854775807"
OFFERED_QOS_PROFILES = (
    "- history: unknown\n  depth: 0\n  reliability: reliable\n  durability: volatile\n"
    f"  deadline:{_INFINITE}\n  lifespan:{_INFINITE}\n  liveliness: automatic\n"
    f"  liveliness_lease_duration:{_INFINITE}\n  avoid_ros_namespace_conventions: false"
)
_DELIMITER = "=" * 80


def split_stamp(t_s: float) -> tuple[int, int]:
    """Seconds since the epoch -> (sec, nanosec); the fraction is taken before scaling so a
    1.7e9 s stamp keeps its full float resolution."""
    if not math.isfinite(t_s):
        raise ValueError(f"time stamp must be finite, got {t_s!r}")
    sec = math.floor(t_s)
    nsec = round((t_s - sec) * 1e9)
    if nsec == 1_000_000_000:
        sec, nsec = sec + 1, 0
    return sec, nsec


# --- message definitions (writer side) ----------------------------------------------------

# rosbag2 LocalMessageDefinitionSource: the first word of a line is a field type.
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = {
    "bool",
    "byte",
    "char",
    "float32",
    "float64",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "string",
}


def _interface_file(type_name: str, extension: str) -> Path:
    """`pkg/msg/Type` or `pkg/Type` -> share/pkg/msg/Type<extension> under an ament prefix."""
    package, *_, name = type_name.split("/")
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    for prefix in [*prefixes, sys.prefix]:
        path = Path(prefix, "share", package, "msg", name + extension)
        if path.is_file():
            return path
    raise FileNotFoundError(f"no {package}/msg/{name}{extension} under {prefixes + [sys.prefix]}")


def message_definition(type_name: str) -> str:
    """The `ros2msg` schema text rosbag2 writes for `type_name` (e.g. sensor_msgs/msg/Imu)."""
    seen = set()

    def full_text(name: str) -> str:
        text = _interface_file(name, ".msg").read_text()
        package = name.split("/")[0]
        dependencies = set()
        for field_type in _FIELD_TYPE.findall(text):
            if field_type not in _PRIMITIVES:
                dependencies.add(field_type if "/" in field_type else f"{package}/{field_type}")
        for dependency in sorted(dependencies):
            if dependency not in seen:
                seen.add(dependency)
                text += f"\n{_DELIMITER}\nMSG: {dependency}\n" + full_text(dependency)
        return text

    return full_text(type_name)


def type_hash(type_name: str) -> str:
    """The RIHS01 type hash (rosidl's Type.json), as rosbag2 stores in `topic_type_hash`."""
    try:
        hashes = json.loads(_interface_file(type_name, ".json").read_text())["type_hashes"]
    except (FileNotFoundError, KeyError, ValueError):
        return ""
    return next((h["hash_string"] for h in hashes if h["type_name"] == type_name), "")


def _zero_header_padding(data: bytes) -> bytes:
    """Zero the alignment bytes after a leading std_msgs/Header's frame_id: Fast CDR leaves
    them uninitialised, which would make two runs of a generator differ byte for byte."""
    end = 16 + struct.unpack_from("<I", data, 12)[0]
    start = 4 + (end - 4 + 7) // 8 * 8
    return data[:end] + bytes(start - end) + data[start:]


# --- writer -------------------------------------------------------------------------------


class BagWriter:
    """Write roll_monitor inputs as a rosbag2 MCAP file (needs rclpy and the message wheels).

    `with BagWriter(path) as bag: bag.write_imu(t_s, (x, y, z, w))`. Times are seconds since
    the epoch (float); each becomes the header stamp and the log/publish time in ns. Channels
    are created on first use, so the bag holds only the topics written.
    """

    _COMPRESSION = {"zstd": "ZSTD", "lz4": "LZ4", "none": "NONE"}

    def __init__(self, path, topics: dict | None = None, compression: str = "zstd", *, chunk_size: int = 1 << 20):
        from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, Writer
        from rclpy.serialization import serialize_message

        if compression not in self._COMPRESSION:
            raise ValueError(f"compression must be one of {sorted(self._COMPRESSION)}, got {compression!r}")
        self._serialize = serialize_message
        self._topics = resolve_topics(topics)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._sequence: dict[int, int] = {}
        self._file = open(path, "wb")
        self._writer = Writer(
            self._file, chunk_size=chunk_size, compression=CompressionType[self._COMPRESSION[compression]]
        )
        self._writer.start(profile=Profile.ROS2, library=f"roll_monitor {__version__}; {LIBRARY_IDENTIFIER}")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        if self._file.closed:
            return
        try:
            self._writer.finish()
        finally:
            self._file.close()

    def _channel(self, topic: str, type_name: str) -> int:
        channel = self._channels.get(topic)
        if channel is None:
            if type_name not in self._schemas:
                self._schemas[type_name] = self._writer.register_schema(
                    name=type_name, encoding=SchemaEncoding.ROS2, data=message_definition(type_name).encode()
                )
            channel = self._writer.register_channel(
                topic=topic,
                message_encoding=MessageEncoding.CDR,
                schema_id=self._schemas[type_name],
                metadata={"offered_qos_profiles": OFFERED_QOS_PROFILES, "topic_type_hash": type_hash(type_name)},
            )
            self._channels[topic] = channel
        return channel

    def _write(self, key: str, message, stamp: tuple[int, int]):
        channel = self._channel(self._topics[key], TOPIC_TYPES[key])
        sequence = self._sequence.get(channel, 0) + 1
        self._sequence[channel] = sequence
        stamp_ns = stamp[0] * 1_000_000_000 + stamp[1]
        data = self._serialize(message)
        if TOPIC_TYPES[key] != FLOAT_TYPE:
            data = _zero_header_padding(data)
        self._writer.add_message(
            channel_id=channel, log_time=stamp_ns, publish_time=stamp_ns, data=data, sequence=sequence
        )

    @staticmethod
    def _stamped(message, stamp, frame_id):
        message.header.stamp.sec, message.header.stamp.nanosec = stamp
        message.header.frame_id = frame_id
        return message

    def write_imu(
        self,
        t_s,
        orientation_xyzw,
        angular_velocity=(0.0, 0.0, 0.0),
        linear_acceleration=(0.0, 0.0, 9.80665),
        frame_id="imu_link",
        has_orientation=True,
    ):
        """sensor_msgs/Imu; has_orientation=False (or no quaternion), and None for a vector, write
        that field's covariance[0] = -1, REP-145's "not provided"."""
        from sensor_msgs.msg import Imu

        stamp = split_stamp(t_s)
        message = self._stamped(Imu(), stamp, frame_id)
        if orientation_xyzw is None:
            has_orientation, orientation_xyzw = False, (0.0, 0.0, 0.0, 0.0)
        q = message.orientation
        q.x, q.y, q.z, q.w = (float(v) for v in orientation_xyzw)
        if not has_orientation:
            message.orientation_covariance[0] = -1.0
        for vector, field, covariance in (
            (angular_velocity, message.angular_velocity, message.angular_velocity_covariance),
            (linear_acceleration, message.linear_acceleration, message.linear_acceleration_covariance),
        ):
            if vector is None:
                covariance[0] = -1.0
            else:
                field.x, field.y, field.z = (float(v) for v in vector)
        self._write("imu", message, stamp)

    def write_speed(self, t_s, vx_mps, vy_mps=0.0):
        """geometry_msgs/TwistStamped with twist.linear = (vx, vy, 0), frame `base_link`."""
        from geometry_msgs.msg import TwistStamped

        stamp = split_stamp(t_s)
        message = self._stamped(TwistStamped(), stamp, "base_link")
        message.twist.linear.x, message.twist.linear.y = float(vx_mps), float(vy_mps)
        self._write("speed", message, stamp)

    def _write_float(self, key, t_s, value):
        from std_msgs.msg import Float64

        self._write(key, Float64(data=float(value)), split_stamp(t_s))

    def write_heading(self, t_s, heading_deg):
        """std_msgs/Float64, deg true; its time is the log time (Float64 has no header)."""
        self._write_float("heading", t_s, heading_deg)

    def write_wave(self, t_s, period_s, from_deg):
        """Two std_msgs/Float64: the wave period (s) and where the waves come from (deg true)."""
        self._write_float("wave_period", t_s, period_s)
        self._write_float("wave_direction", t_s, from_deg)
