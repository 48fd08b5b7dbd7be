"""MCAP bags in the rosbag2 layout: write them with rclpy, read them without it.

Layout (docs/bags.md, the MCAP `ros2` profile, rosbag2_storage_mcap): header profile
`ros2`; one schema per type, encoding `ros2msg`, whose data is the type's .msg text followed,
for each dependency (sorted, depth first, each once), by a line of 80 `=`, `MSG: pkg/Type`
and that type's .msg text; one channel per topic, message encoding `cdr`, metadata
`offered_qos_profiles` (the YAML rosbag2 writes) and `topic_type_hash`; log_time =
publish_time = the header stamp in ns. Such a file plays with `ros2 bag play FILE`.

The reader imports no rclpy. It decodes the four types it knows straight from their CDR
bytes (little-endian XCDR1, as ROS 2 publishes), falls back to `mcap_ros2`'s dynamic decoder
for anything else, and survives damage: a truncated file, a corrupt chunk, a wrong type on a
topic or an undecodable message each become a one-line entry in `problems` while all the
readable data before and after is still returned. Only a file that is not MCAP at all (or
cannot be opened) raises `BagError`.
"""
from __future__ import annotations

import json
import math
import mmap
import os
import re
import struct
import sys
import zlib
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path
from typing import Iterator

import lz4.frame
import numpy as np
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, ChunkIndex, Footer, Schema
from mcap.well_known import MessageEncoding, Profile, SchemaEncoding

from roll_monitor import __version__
from roll_monitor.core import config as params

IMU_TYPE = "sensor_msgs/msg/Imu"
SPEED_TYPE = "geometry_msgs/msg/TwistStamped"
FLOAT_TYPE = "std_msgs/msg/Float64"

# Topic keys of the API -> (params default topic, expected type).
def _in_root_namespace(topic: str) -> str:
    """A bag records fully qualified names: the node's relative defaults (`imu/data`) resolve
    in the root namespace (`/imu/data`)."""
    return topic if topic.startswith("/") else "/" + topic


DEFAULT_TOPICS = {name.split(".", 1)[1]: _in_root_namespace(spec.default) for name, spec in params.TOPICS.items()}
TOPIC_TYPES = {"imu": IMU_TYPE, "speed": SPEED_TYPE, "heading": FLOAT_TYPE,
               "wave_period": FLOAT_TYPE, "wave_direction": FLOAT_TYPE}

# What rosbag2 (Jazzy, qos.cpp, YAML version 9) records for a publisher seen on the graph:
# reliable, volatile, infinite durations (RMW_DURATION_INFINITE = 9223372036 s 854775807 ns).
# `ros2 bag play` offers the recorded reliability, so reliable reaches every subscriber.
_INFINITE = "\n    sec: 9223372036\n    nsec: 854775807"
OFFERED_QOS_PROFILES = (
    "- history: unknown\n  depth: 0\n  reliability: reliable\n  durability: volatile\n"
    f"  deadline:{_INFINITE}\n  lifespan:{_INFINITE}\n  liveliness: automatic\n"
    f"  liveliness_lease_duration:{_INFINITE}\n  avoid_ros_namespace_conventions: false")

_CDR_LE = b"\x00\x01"  # encapsulation kind CDR little-endian (XCDR1), options 0
_DELIMITER = "=" * 80
_MAX_DETAILED = 5  # undecodable messages reported one by one per topic, then counted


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


def _split_stamp(t_s: float) -> tuple[int, int]:
    """Seconds since the epoch -> (sec, nanosec); the fraction is taken before scaling so a
    1.7e9 s stamp keeps its full float resolution."""
    if not math.isfinite(t_s):
        raise ValueError(f"time stamp must be finite, got {t_s!r}")
    sec = math.floor(t_s)
    nsec = round((t_s - sec) * 1e9)
    if nsec == 1_000_000_000:
        sec, nsec = sec + 1, 0
    return sec, nsec


def _stamp_s(sec, nsec):
    """(sec, nanosec) -> float seconds; the same arithmetic for scalars and numpy arrays."""
    return sec + nsec * 1e-9


# --- message definitions (writer side) ----------------------------------------------------

# rosbag2 LocalMessageDefinitionSource: the first word of a line is a field type.
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
               "int32", "uint32", "int64", "uint64", "string"}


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

    def __init__(self, path, topics: dict | None = None, compression: str = "zstd", *,
                 chunk_size: int = 1 << 20):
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
        self._writer = Writer(self._file, chunk_size=chunk_size,
                              compression=CompressionType[self._COMPRESSION[compression]])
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
                    name=type_name, encoding=SchemaEncoding.ROS2,
                    data=message_definition(type_name).encode())
            channel = self._writer.register_channel(
                topic=topic, message_encoding=MessageEncoding.CDR, schema_id=self._schemas[type_name],
                metadata={"offered_qos_profiles": OFFERED_QOS_PROFILES, "topic_type_hash": type_hash(type_name)})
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
        self._writer.add_message(channel_id=channel, log_time=stamp_ns, publish_time=stamp_ns,
                                 data=data, sequence=sequence)

    @staticmethod
    def _stamped(message, stamp, frame_id):
        message.header.stamp.sec, message.header.stamp.nanosec = stamp
        message.header.frame_id = frame_id
        return message

    def write_imu(self, t_s, orientation_xyzw, angular_velocity=(0.0, 0.0, 0.0),
                  linear_acceleration=(0.0, 0.0, 9.80665), frame_id="imu_link", has_orientation=True):
        """sensor_msgs/Imu; has_orientation=False (or no quaternion), and None for a vector, write
        that field's covariance[0] = -1, REP-145's "not provided"."""
        from sensor_msgs.msg import Imu

        stamp = _split_stamp(t_s)
        message = self._stamped(Imu(), stamp, frame_id)
        if orientation_xyzw is None:
            has_orientation, orientation_xyzw = False, (0.0, 0.0, 0.0, 0.0)
        q = message.orientation
        q.x, q.y, q.z, q.w = (float(v) for v in orientation_xyzw)
        if not has_orientation:
            message.orientation_covariance[0] = -1.0
        for vector, field, covariance in ((angular_velocity, message.angular_velocity, message.angular_velocity_covariance),
                                          (linear_acceleration, message.linear_acceleration,
                                           message.linear_acceleration_covariance)):
            if vector is None:
                covariance[0] = -1.0
            else:
                field.x, field.y, field.z = (float(v) for v in vector)
        self._write("imu", message, stamp)

    def write_speed(self, t_s, vx_mps, vy_mps=0.0):
        """geometry_msgs/TwistStamped with twist.linear = (vx, vy, 0), frame `base_link`."""
        from geometry_msgs.msg import TwistStamped

        stamp = _split_stamp(t_s)
        message = self._stamped(TwistStamped(), stamp, "base_link")
        message.twist.linear.x, message.twist.linear.y = float(vx_mps), float(vy_mps)
        self._write("speed", message, stamp)

    def _write_float(self, key, t_s, value):
        from std_msgs.msg import Float64

        self._write(key, Float64(data=float(value)), _split_stamp(t_s))

    def write_heading(self, t_s, heading_deg):
        """std_msgs/Float64, deg true; its time is the log time (Float64 has no header)."""
        self._write_float("heading", t_s, heading_deg)

    def write_wave(self, t_s, period_s, from_deg):
        """Two std_msgs/Float64: the wave period (s) and where the waves come from (deg true)."""
        self._write_float("wave_period", t_s, period_s)
        self._write_float("wave_direction", t_s, from_deg)


# --- CDR decoding (reader side, no rclpy) -------------------------------------------------

class _NotFastPath(ValueError):
    """The bytes are not the plain little-endian layout: let mcap_ros2 try."""


def _after_header(data) -> tuple[float, int]:
    """Parse std_msgs/Header; return (stamp in s, offset of the next 8-aligned field).

    CDR alignment is relative to the byte after the 4-byte encapsulation header.
    """
    if len(data) < 17 or data[:2] != _CDR_LE:
        raise _NotFastPath("not little-endian XCDR1")
    sec, nsec, length = struct.unpack_from("<iII", data, 4)
    end = 16 + length  # the string includes its NUL
    if length == 0 or end > len(data) or data[end - 1] != 0:
        raise _NotFastPath("bad frame_id string")
    return _stamp_s(sec, nsec), 4 + (end - 4 + 7) // 8 * 8


def _fast_imu(data) -> ImuRecord:
    t_s, start = _after_header(data)
    if len(data) < start + 37 * 8:
        raise _NotFastPath("short Imu payload")
    v = struct.unpack_from("<37d", data, start)
    # REP-145: covariance[0] == -1 marks a field the IMU does not provide
    return ImuRecord(t_s, None if v[4] == -1.0 else v[0:4], None if v[16] == -1.0 else v[13:16],
                     None if v[28] == -1.0 else v[25:28])


def _fast_speed(data) -> SpeedRecord:
    t_s, start = _after_header(data)
    if len(data) < start + 6 * 8:
        raise _NotFastPath("short TwistStamped payload")
    vx, vy = struct.unpack_from("<2d", data, start)
    return SpeedRecord(t_s, math.hypot(vx, vy))


def _fast_float(data) -> float:
    if len(data) < 12 or data[:2] != _CDR_LE:
        raise _NotFastPath("not a little-endian Float64")
    return struct.unpack_from("<d", data, 4)[0]


def _from_decoded(key: str, m, log_time_s: float):
    """Turn an mcap_ros2 decoded message into our record (the slow, general path)."""
    if key == "imu":
        stamp = _stamp_s(m.header.stamp.sec, m.header.stamp.nanosec)
        q, w, a = m.orientation, m.angular_velocity, m.linear_acceleration
        orientation = None if m.orientation_covariance[0] == -1.0 else (q.x, q.y, q.z, q.w)
        return ImuRecord(stamp, orientation, None if m.angular_velocity_covariance[0] == -1.0 else (w.x, w.y, w.z),
                         None if m.linear_acceleration_covariance[0] == -1.0 else (a.x, a.y, a.z))
    if key == "speed":
        linear = m.twist.linear
        return SpeedRecord(_stamp_s(m.header.stamp.sec, m.header.stamp.nanosec), math.hypot(linear.x, linear.y))
    return _FLOAT_RECORDS[key](log_time_s, float(m.data))


_FLOAT_RECORDS = {"heading": HeadingRecord, "wave_period": WavePeriodRecord, "wave_direction": WaveDirectionRecord}


def _fast_decode(key: str, data, log_time_s: float):
    if key == "imu":
        return _fast_imu(data)
    if key == "speed":
        return _fast_speed(data)
    return _FLOAT_RECORDS[key](log_time_s, _fast_float(data))


# --- tolerant MCAP scanning ---------------------------------------------------------------

_MAGIC = b"\x89MCAP0\r\n"
_FOOTER_SIZE = 1 + 8 + 20  # opcode, length, summary_start, summary_offset_start, summary_crc
_KNOWN_OPCODES = {op.value for op in Opcode}
_MESSAGE_HEADER = struct.Struct("<HIQQ")  # channel_id, sequence, log_time, publish_time


def _parse(record_class, body):
    return record_class.read(ReadDataStream(BytesIO(bytes(body))))


def _chunk_records(chunk: Chunk) -> bytes:
    """The chunk's uncompressed records, checked against its size and CRC."""
    if chunk.compression == "zstd":
        data = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=chunk.uncompressed_size)
    elif chunk.compression == "lz4":
        data = lz4.frame.decompress(chunk.data)
    elif chunk.compression == "":
        data = chunk.data
    else:
        raise ValueError(f"unsupported compression {chunk.compression!r}")
    if len(data) != chunk.uncompressed_size:
        raise ValueError(f"{len(data)} bytes after decompression, expected {chunk.uncompressed_size}")
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise ValueError("CRC mismatch")
    return data


class _Scan:
    """Walk an MCAP file record by record, keeping what can be read.

    `messages()` yields every message in file order. Schemas and channels come from the
    summary section when the footer is intact (so messages after a lost chunk keep their
    channel) and from the data section as they appear.
    """

    def __init__(self, path, problems: list | None):
        self.problems = problems if problems is not None else []
        try:
            with open(path, "rb") as file:
                size = os.fstat(file.fileno()).st_size
                if size < len(_MAGIC):
                    raise BagError(f"{path}: not an MCAP file ({size} bytes)")
                self.buf = mmap.mmap(file.fileno(), 0, access=mmap.ACCESS_READ)
        except OSError as error:
            raise BagError(f"{path}: cannot open: {error.strerror or error}") from None
        if self.buf[:len(_MAGIC)] != _MAGIC:
            self.buf.close()
            raise BagError(f"{path}: not an MCAP file (bad magic)")
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.chunk_starts: list[int] = []
        self._read_summary()

    def problem(self, text: str):
        self.problems.append(text)

    def _read_summary(self):
        size = len(self.buf)
        footer_at = size - len(_MAGIC) - _FOOTER_SIZE
        if footer_at < len(_MAGIC) or self.buf[size - len(_MAGIC):] != _MAGIC \
                or self.buf[footer_at] != Opcode.FOOTER:
            return  # no footer: truncated, or being written; the data scan says so
        footer = _parse(Footer, self.buf[footer_at + 9:footer_at + _FOOTER_SIZE])
        if not footer.summary_start:
            return
        covered = self.buf[footer.summary_start:footer_at + _FOOTER_SIZE - 4]
        if footer.summary_crc and zlib.crc32(covered) != footer.summary_crc:
            self.problem("summary section CRC mismatch: summary ignored")
            return
        schemas, channels, chunk_starts = {}, {}, []
        try:
            for _, opcode, body in _records_in(self.buf, footer.summary_start, footer_at):
                if opcode == Opcode.SCHEMA:
                    schema = _parse(Schema, body)
                    schemas[schema.id] = schema
                elif opcode == Opcode.CHANNEL:
                    channel = _parse(Channel, body)
                    channels[channel.id] = channel
                elif opcode == Opcode.CHUNK_INDEX:
                    chunk_starts.append(_parse(ChunkIndex, body).chunk_start_offset)
        except _DAMAGE as error:
            self.problem(f"summary section unreadable ({error}): summary ignored")
            return
        self.schemas, self.channels, self.chunk_starts = schemas, channels, sorted(chunk_starts)

    def _register(self, opcode: int, body) -> None:
        if opcode == Opcode.SCHEMA:
            schema = _parse(Schema, body)
            self.schemas[schema.id] = schema
        elif opcode == Opcode.CHANNEL:
            channel = _parse(Channel, body)
            self.channels[channel.id] = channel

    def _inner(self, records: bytes) -> list:
        """Message bodies inside one chunk, in order (its schemas and channels registered)."""
        bodies = []
        for _, opcode, body in _records_in(records, 0, len(records)):
            if opcode == Opcode.MESSAGE:
                bodies.append(body)
            else:
                self._register(opcode, body)
        return bodies

    def messages(self) -> Iterator[tuple[Channel | None, int, int, memoryview]]:
        """(channel or None if unknown, channel_id, log_time_ns, payload) in file order."""
        pos, size = len(_MAGIC), len(self.buf)
        while True:
            try:
                for pos, opcode, body in _records_in(self.buf, pos, size):
                    if opcode in (Opcode.DATA_END, Opcode.FOOTER):
                        return
                    if opcode == Opcode.CHUNK:
                        yield from self._chunk_messages(pos, body)
                        continue
                    try:
                        if opcode == Opcode.MESSAGE:
                            yield self._message(body)
                        else:
                            self._register(opcode, body)
                    except _DAMAGE as error:
                        self.problem(f"unreadable {Opcode(opcode).name} record at byte {pos} ({error}): skipped")
                self.problem(f"truncated after {size} bytes (no end-of-data record)")
                return
            except _Broken as broken:
                resume = next((start for start in self.chunk_starts if start > broken.pos), None)
                if resume is not None:
                    self.problem(f"unreadable record at byte {broken.pos}; resuming at the chunk at byte {resume}")
                    pos = resume
                elif broken.truncated:
                    self.problem(f"truncated after {size} bytes: the record at byte {broken.pos} "
                                 "runs past the end; what follows is lost")
                    return
                else:
                    self.problem(f"unreadable record at byte {broken.pos} (opcode {broken.opcode:#04x}); "
                                 "the rest of the file is skipped")
                    return

    def _chunk_messages(self, pos: int, body):
        try:
            messages = [self._message(m) for m in self._inner(_chunk_records(_parse(Chunk, body)))]
        except _DAMAGE as error:
            self.problem(f"corrupt chunk at byte {pos} ({error}); its messages are skipped")
            return
        yield from messages

    def _message(self, body):
        """(channel or None, channel_id, log_time, payload) of a Message record; struct.error if short."""
        channel_id, _, log_time, _ = _MESSAGE_HEADER.unpack_from(body, 0)
        return self.channels.get(channel_id), channel_id, log_time, body[_MESSAGE_HEADER.size:]


class _Broken(Exception):
    """A record whose framing cannot be trusted: unknown opcode or running past the end."""

    def __init__(self, pos: int, opcode: int | None, truncated: bool):
        super().__init__(f"record at byte {pos}")
        self.pos, self.opcode, self.truncated = pos, opcode, truncated


# What damaged bytes raise while parsing (UnicodeDecodeError is a ValueError; lz4 raises
# RuntimeError; mcap's readers raise McapError subclasses such as EndOfFile).
# OverflowError: a corrupt length field (2**63) that Python cannot even use as a read size.
_DAMAGE = (_Broken, McapError, ValueError, struct.error, RuntimeError, OverflowError, zstandard.ZstdError)


def _records_in(buf, start: int, stop: int) -> Iterator[tuple[int, int, memoryview]]:
    """(offset, opcode, body) of each MCAP record (opcode u8, length u64, body) in buf[start:stop]."""
    view, pos = memoryview(buf), start
    while pos < stop:
        if pos + 9 > stop:
            raise _Broken(pos, None, truncated=True)
        opcode, length = struct.unpack_from("<BQ", buf, pos)
        if opcode not in _KNOWN_OPCODES:
            raise _Broken(pos, opcode, truncated=False)
        if pos + 9 + length > stop:
            raise _Broken(pos, opcode, truncated=True)
        yield pos, opcode, view[pos + 9:pos + 9 + length]
        pos += 9 + length


class _Decoding:
    """Per-channel decisions (topic kind, schema check, decoder) and problem bookkeeping."""

    def __init__(self, scan: _Scan, topics: dict | None, only: set | None = None):
        self.scan = scan
        by_topic = {topic: key for key, topic in resolve_topics(topics).items()}
        self.by_topic = {t: k for t, k in by_topic.items() if only is None or k in only}
        self.kinds: dict[int, str | None] = {}
        self.fallbacks: dict[int, object] = {}
        self.failures: dict[str, int] = {}
        self.lost: set[int] = set()

    def kind(self, channel: Channel | None, channel_id: int) -> str | None:
        """The topic key of a channel we read, or None (ignored or unusable: said once)."""
        if channel_id in self.kinds:
            return self.kinds[channel_id]
        if channel is None:  # not cached: its channel record may still come
            if channel_id not in self.lost:
                self.lost.add(channel_id)
                self.scan.problem(f"messages on channel id {channel_id}, whose channel record is lost: skipped")
            return None
        key = None
        if channel.topic in self.by_topic:
            key = self.by_topic[channel.topic]
            schema = self.scan.schemas.get(channel.schema_id)
            name = schema.name if schema else "(no schema)"
            if name != TOPIC_TYPES[key] or channel.message_encoding != MessageEncoding.CDR:
                self.scan.problem(f"{channel.topic} has type {name} ({channel.message_encoding}), "
                                  f"expected {TOPIC_TYPES[key]} (cdr): its messages are skipped")
                key = None
        self.kinds[channel_id] = key
        return key

    def decode(self, key: str, channel: Channel, log_time: int, data):
        """Fast path, then mcap_ros2; None (and a problem line) if neither can read it."""
        log_time_s = _stamp_s(*divmod(log_time, 1_000_000_000))
        try:
            return _fast_decode(key, data, log_time_s)
        except (_NotFastPath, struct.error):
            pass
        try:
            return _from_decoded(key, self._fallback(channel)(bytes(data)), log_time_s)
        except Exception as error:  # mcap_ros2 raises assorted errors on bad bytes
            count = self.failures.get(channel.topic, 0) + 1
            self.failures[channel.topic] = count
            if count <= _MAX_DETAILED:
                self.scan.problem(f"{channel.topic}: undecodable message at log time {log_time_s:.9f} s "
                                  f"({type(error).__name__}: {error}): skipped")
            return None

    def _fallback(self, channel: Channel):
        decoder = self.fallbacks.get(channel.id)
        if decoder is None:
            from mcap_ros2.decoder import DecoderFactory

            decoder = DecoderFactory().decoder_for(channel.message_encoding, self.scan.schemas[channel.schema_id])
            self.fallbacks[channel.id] = decoder
        return decoder

    def finish(self):
        for topic, count in self.failures.items():
            if count > _MAX_DETAILED:
                self.scan.problem(f"{topic}: {count} undecodable messages in all, skipped")


def read_bag(path, topics: dict | None = None, problems: list | None = None, on_message=None) -> Iterator:
    """Records (ImuRecord, SpeedRecord, HeadingRecord, WavePeriodRecord, WaveDirectionRecord)
    in file order. t_s is header.stamp for stamped messages and the log time for Float64.
    `on_message()`, if given, is called for every message read on the wanted topics (progress).

    Raises BagError at once if the file is missing or not MCAP; any damage after that is
    appended to `problems` (one line each) and skipped.
    """
    scan = _Scan(path, problems)
    return _records(scan, _Decoding(scan, topics), on_message)


def _records(scan: _Scan, decoding: _Decoding, on_message):
    for channel, channel_id, log_time, data in scan.messages():
        key = decoding.kind(channel, channel_id)
        if key is not None:
            record = decoding.decode(key, channel, log_time, data)
            if on_message is not None:
                on_message()
            if record is not None:
                yield record
    decoding.finish()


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


def read_batches(path, topics: dict | None = None, problems: list | None = None, on_message=None,
                 max_batch: int = 4096) -> Iterator:
    """`read_bag`'s records in the same order and with the same problem lines, but each run of
    IMU messages comes as ImuBatch (at most `max_batch` long, decoded in bulk by numpy over
    the concatenated payloads) instead of one ImuRecord per message."""
    scan = _Scan(path, problems)
    return _batches(scan, _Decoding(scan, topics), on_message, max_batch)


def _batches(scan: _Scan, decoding: _Decoding, on_message, max_batch: int):
    imu, others = [], []  # IMU messages not decoded yet; (IMU messages before it, record)
    for channel, channel_id, log_time, data in scan.messages():
        key = decoding.kind(channel, channel_id)
        if key is None:
            continue
        if key == "imu":
            imu.append((channel, log_time, data))
        else:
            record = decoding.decode(key, channel, log_time, data)
            if record is not None:
                others.append((len(imu), record))
        if on_message is not None:
            on_message()
        if len(imu) >= max_batch:
            yield from _in_file_order(imu, others, decoding)
            imu, others = [], []
    yield from _in_file_order(imu, others, decoding)
    decoding.finish()


def _in_file_order(imu, others, decoding: _Decoding):
    """The decoded IMU rows cut into ImuBatch runs around the other records."""
    arrays, decoded = _imu_batch(imu, decoding)
    rows_before = np.concatenate(([0], np.cumsum(decoded)))  # undecodable messages have no row
    cuts = [0, *(int(rows_before[at]) for at, _ in others), int(rows_before[-1])]
    for i, (a, b) in enumerate(zip(cuts, cuts[1:])):
        if b > a:
            yield ImuBatch(**{name: column[a:b] for name, column in arrays.items()})
        if i < len(others):
            yield others[i][1]


def summary_counts(path, topics: dict | None = None) -> tuple[int | None, int]:
    """(messages on the wanted topics, chunks) from the MCAP summary; (None, 0) without one
    (a truncated file has no footer)."""
    wanted = set(resolve_topics(topics).values())
    try:
        with open(path, "rb") as file:
            summary = make_reader(file).get_summary()
    except Exception:  # noqa: BLE001 - no footer or a damaged summary: no total
        return None, 0
    if summary is None or summary.statistics is None:
        return None, 0
    counts = summary.statistics.channel_message_counts
    total = sum(n for cid, n in counts.items() if cid in summary.channels and summary.channels[cid].topic in wanted)
    return total, summary.statistics.chunk_count


@dataclass(frozen=True)
class RawMessage:
    topic: str
    type_name: str  # the schema name, e.g. sensor_msgs/msg/Imu ("" without a schema)
    message_encoding: str  # "cdr" for rosbag2
    log_time_ns: int
    data: bytes


def read_raw(path, problems: list | None = None) -> Iterator[RawMessage]:
    """Every message of every topic, undecoded, in file order (for `roll-monitor play`).

    Same damage handling as `read_bag`; raises BagError at once if the file is not MCAP.
    """
    scan = _Scan(path, problems)
    return _raw(scan)


def _raw(scan: _Scan):
    lost = set()
    for channel, channel_id, log_time, data in scan.messages():
        if channel is None:
            if channel_id not in lost:
                lost.add(channel_id)
                scan.problem(f"messages on channel id {channel_id}, whose channel record is lost: skipped")
            continue
        schema = scan.schemas.get(channel.schema_id)
        yield RawMessage(channel.topic, schema.name if schema else "", channel.message_encoding, log_time, bytes(data))


# --- bulk IMU decoding (fast replay) ------------------------------------------------------

_BATCH = 65536  # payloads decoded per numpy pass: bounded memory on long voyages


def read_imu_arrays(path, topic: str | None = None, problems: list | None = None) -> dict:
    """All IMU messages of `topic` (default the params default) as numpy arrays:
    t_s (N,), orientation (N, 4) xyzw, angular_velocity (N, 3), linear_acceleration (N, 3), each
    NaN where the message does not provide it, and has_orientation, has_angular_velocity,
    has_linear_acceleration (N,) bool (REP-145: the field's covariance[0] is not -1).

    Same values, order and problem lines as `read_bag`, decoded with numpy: payloads of equal
    length with the same frame_id length share one fixed layout, read as one (n, 37) float64
    array; anything else goes through `read_bag`'s per-message decoder.
    """
    scan = _Scan(path, problems)
    decoding = _Decoding(scan, {"imu": topic} if topic else None, only={"imu"})
    parts, batch = [], []
    for channel, channel_id, log_time, data in scan.messages():
        if decoding.kind(channel, channel_id) == "imu":
            batch.append((channel, log_time, data))
            if len(batch) >= _BATCH:
                parts.append(_imu_batch(batch, decoding)[0])
                batch = []
    parts.append(_imu_batch(batch, decoding)[0])
    decoding.finish()
    return {name: np.concatenate([part[name] for part in parts]) for name in parts[0]}


# sensor_msgs/Imu after the header, in float64 words: (field, first word, width); the
# field's covariance follows it, and covariance[0] == -1 means "not provided" (REP-145)
_IMU_FIELDS = (("orientation", 0, 4), ("angular_velocity", 13, 3), ("linear_acceleration", 25, 3))


def _imu_batch(batch, decoding: _Decoding) -> tuple[dict, np.ndarray]:
    """(the arrays of the decodable messages, which of `batch` they are: bool mask)."""
    n = len(batch)
    t_s = np.full(n, np.nan)
    values = np.full((n, 37), np.nan)
    ok = np.zeros(n, bool)
    by_length: dict[int, list[int]] = {}
    for i, (_, _, data) in enumerate(batch):
        by_length.setdefault(len(data), []).append(i)
    for length, indices in by_length.items():
        if length < 17:
            continue
        rows_at = np.array(indices)
        table = np.frombuffer(b"".join(batch[i][2] for i in indices), np.uint8).reshape(len(indices), length)
        string_length = table[:, 12:16].copy().view("<u4")[:, 0].astype(np.int64)
        start = 4 + (12 + string_length + 7) // 8 * 8
        layout = ((table[:, 0] == 0) & (table[:, 1] == 1) & (string_length > 0)
                  & (start + 37 * 8 <= length))
        for first in np.unique(start[layout]):
            same = np.flatnonzero(layout & (start == first))
            same = same[table[same, 15 + string_length[same]] == 0]  # the frame_id's NUL is there
            fields = table[same]
            sec = fields[:, 4:8].copy().view("<i4")[:, 0]
            nsec = fields[:, 8:12].copy().view("<u4")[:, 0]
            rows = rows_at[same]
            t_s[rows] = _stamp_s(sec.astype(np.float64), nsec.astype(np.float64))
            values[rows] = fields[:, first:first + 37 * 8].copy().view("<f8")
            ok[rows] = True
    for i in np.flatnonzero(~ok):  # other layouts: the per-message path, with its problem lines
        channel, log_time, data = batch[i]
        record = decoding.decode("imu", channel, log_time, data)
        if record is not None:
            t_s[i] = record.t_s
            vectors = (record.orientation_xyzw, record.angular_velocity, record.linear_acceleration)
            for vector, (_, at, width) in zip(vectors, _IMU_FIELDS):
                values[i, at:at + width] = np.nan if vector is None else vector
                values[i, at + width] = -1.0 if vector is None else 0.0  # its covariance[0]
            ok[i] = True
    values, t_s = values[ok], t_s[ok]
    columns = {"t_s": t_s}
    for name, at, width in _IMU_FIELDS:
        given = values[:, at + width] != -1.0  # the field's covariance[0] (REP-145: -1 = not provided)
        column = values[:, at:at + width].copy()
        column[~given] = np.nan
        columns[name], columns[f"has_{name}"] = column, given
    return columns, ok
