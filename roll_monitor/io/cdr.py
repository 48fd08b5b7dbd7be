"""CDR decoding of the four message types roll_monitor reads, without rclpy.

The fast path reads the plain little-endian XCDR1 layout ROS 2 publishes straight from the
bytes (one message with `struct`, or a batch of Imu payloads as one numpy array); anything else
goes to `mcap_ros2`'s dynamic decoder. REP-145: a field's covariance[0] == -1 marks a field the
sensor does not provide.
"""

from __future__ import annotations

import struct

import numpy as np

from roll_monitor.core.inputs import provided, provided_array, speed_from_twist

from roll_monitor.io.records import (
    HeadingRecord,
    ImuRecord,
    SpeedRecord,
    WaveDirectionRecord,
    WavePeriodRecord,
    stamp_s,
)

_CDR_LE = b"\x00\x01"  # encapsulation kind CDR little-endian (XCDR1), options 0


class NotFastPath(ValueError):
    """The bytes are not the plain little-endian layout: let mcap_ros2 try."""


def _after_header(data) -> tuple[float, int]:
    """Parse std_msgs/Header; return (stamp in s, offset of the next 8-aligned field).

    CDR alignment is relative to the byte after the 4-byte encapsulation header.
    """
    if len(data) < 17 or data[:2] != _CDR_LE:
        raise NotFastPath("not little-endian XCDR1")
    sec, nsec, length = struct.unpack_from("<iII", data, 4)
    end = 16 + length  # the string includes its NUL
    if length == 0 or end > len(data) or data[end - 1] != 0:
        raise NotFastPath("bad frame_id string")
    return stamp_s(sec, nsec), 4 + (end - 4 + 7) // 8 * 8


def _fast_imu(data) -> ImuRecord:
    t_s, start = _after_header(data)
    if len(data) < start + 37 * 8:
        raise NotFastPath("short Imu payload")
    v = struct.unpack_from("<37d", data, start)
    # REP-145: covariance[0] == -1 marks a field the IMU does not provide
    return ImuRecord(
        t_s,
        v[0:4] if provided(v[4]) else None,
        v[13:16] if provided(v[16]) else None,
        v[25:28] if provided(v[28]) else None,
    )


def _fast_speed(data) -> SpeedRecord:
    t_s, start = _after_header(data)
    if len(data) < start + 6 * 8:
        raise NotFastPath("short TwistStamped payload")
    vx, vy = struct.unpack_from("<2d", data, start)
    return SpeedRecord(t_s, speed_from_twist(vx, vy))


def _fast_float(data) -> float:
    if len(data) < 12 or data[:2] != _CDR_LE:
        raise NotFastPath("not a little-endian Float64")
    return struct.unpack_from("<d", data, 4)[0]


def from_decoded(key: str, m, log_time_s: float):
    """Turn an mcap_ros2 decoded message into our record (the slow, general path)."""
    if key == "imu":
        stamp = stamp_s(m.header.stamp.sec, m.header.stamp.nanosec)
        q, w, a = m.orientation, m.angular_velocity, m.linear_acceleration
        orientation = (q.x, q.y, q.z, q.w) if provided(m.orientation_covariance[0]) else None
        return ImuRecord(
            stamp,
            orientation,
            (w.x, w.y, w.z) if provided(m.angular_velocity_covariance[0]) else None,
            (a.x, a.y, a.z) if provided(m.linear_acceleration_covariance[0]) else None,
        )
    if key == "speed":
        linear = m.twist.linear
        return SpeedRecord(stamp_s(m.header.stamp.sec, m.header.stamp.nanosec), speed_from_twist(linear.x, linear.y))
    return _FLOAT_RECORDS[key](log_time_s, float(m.data))


_FLOAT_RECORDS = {"heading": HeadingRecord, "wave_period": WavePeriodRecord, "wave_direction": WaveDirectionRecord}


def fast_decode(key: str, data, log_time_s: float):
    if key == "imu":
        return _fast_imu(data)
    if key == "speed":
        return _fast_speed(data)
    return _FLOAT_RECORDS[key](log_time_s, _fast_float(data))


# sensor_msgs/Imu after the header, in float64 words: (field, first word, width); the
# field's covariance follows it, and covariance[0] == -1 means "not provided" (REP-145)
_IMU_FIELDS = (("orientation", 0, 4), ("angular_velocity", 13, 3), ("linear_acceleration", 25, 3))


def imu_fixed_layout(table: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t_s, the 37 float64 words after the header, ok) of an (n, length) uint8 table of Imu
    payloads of one length: ok where a row is plain little-endian XCDR1 with a NUL-terminated
    frame_id and room for the 37 words (the other rows' values are NaN)."""
    n, length = table.shape
    t_s = np.full(n, np.nan)
    values = np.full((n, 37), np.nan)
    ok = np.zeros(n, bool)
    if length < 17:
        return t_s, values, ok
    string_length = table[:, 12:16].copy().view("<u4")[:, 0].astype(np.int64)
    start = 4 + (12 + string_length + 7) // 8 * 8
    layout = (table[:, 0] == 0) & (table[:, 1] == 1) & (string_length > 0) & (start + 37 * 8 <= length)
    firsts = np.unique(start[layout])
    if len(firsts) == 1 and layout.all() and (table[np.arange(n), 15 + string_length] == 0).all():
        first = int(firsts[0])  # the usual case, one frame_id for all: the rows as they are, no copy of the table
        sec = table[:, 4:8].copy().view("<i4")[:, 0]
        nsec = table[:, 8:12].copy().view("<u4")[:, 0]
        values = table[:, first : first + 37 * 8].copy().view("<f8")
        return stamp_s(sec.astype(np.float64), nsec.astype(np.float64)), values, np.ones(n, bool)
    for first in firsts:
        same = np.flatnonzero(layout & (start == first))
        same = same[table[same, 15 + string_length[same]] == 0]  # the frame_id's NUL is there
        fields = table[same]
        sec = fields[:, 4:8].copy().view("<i4")[:, 0]
        nsec = fields[:, 8:12].copy().view("<u4")[:, 0]
        t_s[same] = stamp_s(sec.astype(np.float64), nsec.astype(np.float64))
        values[same] = fields[:, first : first + 37 * 8].copy().view("<f8")
        ok[same] = True
    return t_s, values, ok


def _words(table: np.ndarray, at, count: int, dtype: str) -> np.ndarray:
    """`count` little-endian words of `dtype` from byte `at` of each row (`at` one int or one per row)."""
    size = np.dtype(dtype).itemsize
    columns = np.asarray(at).reshape(-1, 1) + np.arange(count * size)
    rows = np.arange(len(table)).reshape(-1, 1)
    return table[rows, columns].copy().view(dtype)


def float64_fixed_layout(table: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(data, ok) of an (n, length) uint8 table of std_msgs/Float64 payloads of one length, as
    `fast_decode` reads each: ok where the row is little-endian XCDR1 and holds the float64."""
    n, length = table.shape
    if length < 12:
        return np.full(n, np.nan), np.zeros(n, bool)
    ok = (table[:, 0] == 0) & (table[:, 1] == 1)
    return _words(table, 4, 1, "<f8")[:, 0], ok


def twist_fixed_layout(table: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(t_s, linear.x, linear.y, ok) of an (n, length) uint8 table of geometry_msgs/TwistStamped
    payloads of one length, as `fast_decode` reads each: ok where the row is little-endian XCDR1
    with a NUL-terminated frame_id and room for the twist's six float64 after it."""
    n, length = table.shape
    t_s, vx, vy, ok = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan), np.zeros(n, bool)
    if length < 17:
        return t_s, vx, vy, ok
    string_length = _words(table, 12, 1, "<u4")[:, 0].astype(np.int64)
    end = 16 + string_length
    start = 4 + (end - 4 + 7) // 8 * 8
    rows = np.flatnonzero(
        (table[:, 0] == 0) & (table[:, 1] == 1) & (string_length > 0) & (end <= length) & (start + 6 * 8 <= length)
    )
    rows = rows[table[rows, end[rows] - 1] == 0]  # the frame_id's NUL is there
    sec = _words(table[rows], 4, 1, "<i4")[:, 0]
    nsec = _words(table[rows], 8, 1, "<u4")[:, 0]
    t_s[rows] = stamp_s(sec.astype(np.float64), nsec.astype(np.float64))
    velocity = _words(table[rows], start[rows], 2, "<f8")
    vx[rows], vy[rows], ok[rows] = velocity[:, 0], velocity[:, 1], True
    return t_s, vx, vy, ok


def imu_columns(t_s: np.ndarray, values: np.ndarray) -> dict:
    """The `read_imu_arrays` columns of decoded rows (t_s and the 37 words after the header)."""
    columns = {"t_s": t_s}
    for name, at, width in _IMU_FIELDS:
        given = provided_array(values[:, at + width])  # the field's covariance[0] (REP-145)
        column = values[:, at : at + width].copy()
        column[~given] = np.nan
        columns[name], columns[f"has_{name}"] = column, given
    return columns


def imu_batch(batch, decoding) -> tuple[dict, np.ndarray]:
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
        rows = np.array(indices)
        table = np.frombuffer(b"".join(batch[i][2] for i in indices), np.uint8).reshape(len(indices), length)
        t_s[rows], values[rows], ok[rows] = imu_fixed_layout(table)
    for i in np.flatnonzero(~ok):  # other layouts: the per-message path, with its problem lines
        channel, log_time, data = batch[i]
        record = decoding.decode("imu", channel, log_time, data)
        if record is not None:
            t_s[i] = record.t_s
            vectors = (record.orientation_xyzw, record.angular_velocity, record.linear_acceleration)
            for vector, (_, at, width) in zip(vectors, _IMU_FIELDS, strict=True):
                values[i, at : at + width] = np.nan if vector is None else vector
                values[i, at + width] = -1.0 if vector is None else 0.0  # its covariance[0]
            ok[i] = True
    return imu_columns(t_s[ok], values[ok]), ok


# --- the general path: mcap_ros2's dynamic decoder, behind a size and length check ---------

MAX_MESSAGE_BYTES = 64 << 10  # an Imu is 320 bytes; a message on an input topic 200 times that is damage
_PRIMITIVE_BYTES = {
    "bool": 1,
    "byte": 1,
    "char": 1,
    "int8": 1,
    "uint8": 1,
    "int16": 2,
    "uint16": 2,
    "int32": 4,
    "uint32": 4,
    "float32": 4,
    "int64": 8,
    "uint64": 8,
    "float64": 8,
}
_STRING_UNIT = {"string": 1, "wstring": 2}


class LengthError(ValueError):
    """A declared sequence or string length that the message's bytes cannot hold."""


class _LengthCheck:
    """Walk CDR bytes by their schema without building anything; a sequence of n elements of at
    least b bytes each needs n * b bytes after its length (OMG CDR, XCDR1: lengths are uint32,
    each primitive aligned to its size from the byte after the 4-byte encapsulation header)."""

    def __init__(self, data, msgdefs: dict):
        self.data, self.at, self.msgdefs = data, 4, msgdefs
        self.length = struct.Struct("<I" if data[1] & 1 else ">I")

    def _skip(self, n: int, align: int = 1):
        self.at += (-(self.at - 4)) % align + n
        if self.at > len(self.data):
            raise LengthError(f"message ends at byte {len(self.data)}, its fields need {self.at}")

    def _count(self, element_bytes: int, name: str) -> int:
        self._skip(4, 4)
        (n,) = self.length.unpack_from(self.data, self.at - 4)
        left = len(self.data) - self.at
        if n * element_bytes > left:
            raise LengthError(f"{name} declares {n:,} elements, {left:,} bytes left")
        return n

    def _elements(self, kind, element_bytes: int, name: str) -> int:
        """How many values a field holds: 1, its fixed array size, or its sequence length."""
        if not kind.is_array:
            return 1
        return kind.array_size if kind.is_fixed_size_array() else self._count(element_bytes, name)

    def message(self, msgdef):
        if not msgdef.fields:
            self._skip(1)  # ROS 2 serialises an empty message as one uint8
        for field in msgdef.fields:
            kind = field.type
            if kind.is_primitive_type() and kind.type in _STRING_UNIT:
                unit = _STRING_UNIT[kind.type]
                for _ in range(self._elements(kind, 4, field.name)):  # each string: a length, then its bytes
                    self._skip(self._count(unit, field.name) * unit)
            elif kind.is_primitive_type():
                size = _PRIMITIVE_BYTES[kind.type]
                self._skip(self._elements(kind, size, field.name) * size, size)
            else:
                nested = self.msgdefs.get(f"{kind.pkg_name}/{kind.type}")
                if nested is None:
                    raise LengthError(f"{field.name}: no definition of {kind.pkg_name}/{kind.type} in the schema")
                for _ in range(self._elements(kind, 1, field.name)):  # every message takes a byte at least
                    self.message(nested)


def fallback_decoder(schema_name: str, schema_text: str):
    """decode(data) for one `ros2msg` schema: refuses a message larger than MAX_MESSAGE_BYTES
    or one whose sequence and string lengths exceed its bytes (LengthError) before
    `mcap_ros2` builds a single object from it, then decodes it with `mcap_ros2`."""
    from mcap_ros2._dynamic import TimeDefinition, _for_each_msgdef, generate_dynamic

    decoders = generate_dynamic(schema_name, schema_text)
    if schema_name not in decoders:
        raise ValueError(f"schema parsing failed for {schema_name!r}")
    msgdefs = {"builtin_interfaces/Time": TimeDefinition, "builtin_interfaces/Duration": TimeDefinition}
    _for_each_msgdef(
        schema_name, schema_text, lambda name, short, msgdef: msgdefs.update({name: msgdef, short: msgdef})
    )
    root, decoder = msgdefs[schema_name], decoders[schema_name]

    def decode(data):
        if len(data) > MAX_MESSAGE_BYTES:
            raise LengthError(f"{len(data):,} bytes, above the {MAX_MESSAGE_BYTES:,} byte cap for an input message")
        if len(data) < 4:
            raise LengthError(f"{len(data)} bytes, shorter than the CDR header")
        _LengthCheck(data, msgdefs).message(root)
        return decoder(bytes(data))

    return decode
