"""Read MCAP bags in the rosbag2 layout without rclpy, surviving damage.

A truncated file, a corrupt chunk, a wrong type on a topic or an undecodable message each
become a one-line entry in `problems` while all the readable data before and after is still
returned. Only a file that is not MCAP at all (or cannot be opened) raises `BagError`.
Decoding is `roll_monitor.io.cdr`'s.
"""
from __future__ import annotations

import mmap
import os
import struct
import zlib
from io import BytesIO
from typing import Iterator

import numpy as np
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel, ChunkIndex, Footer, Schema
from mcap.well_known import MessageEncoding

from roll_monitor.io.cdr import NotFastPath, fallback_decoder, fast_decode, from_decoded, imu_batch
from roll_monitor.io.decompress import ChunkError, chunk_records
from roll_monitor.io.db3_reader import Db3Error, Db3Scan, is_db3
from roll_monitor.io.records import (IMU_TYPE, MAX_PROBLEM_LINES, TOPIC_TYPES, BagError, HeadingRecord, ImuBatch, ImuRecord,
                                     ProblemLines, RawMessage, SpeedRecord, WaveDirectionRecord, WavePeriodRecord,
                                     resolve_topics, stamp_s)

# What a reader's caller needs: the readers, the records they return, and the one error.
__all__ = ["IMU_TYPE", "BagError", "HeadingRecord", "ImuBatch", "ImuRecord", "RawMessage", "SpeedRecord", "WaveDirectionRecord",
           "WavePeriodRecord", "read_bag", "read_batches", "read_imu_arrays", "read_raw", "resolve_topics",
           "summary_counts", "first_stamp_ns", "topics_of_type", "MAX_PROBLEM_LINES"]

_MAX_DETAILED = 5  # undecodable messages reported one by one per topic, then counted
MAX_CHANNELS_PER_TOPIC = 16  # rosbag2 records one channel per topic: more is damage


# --- tolerant MCAP scanning ---------------------------------------------------------------

_MAGIC = b"\x89MCAP0\r\n"
_FOOTER_SIZE = 1 + 8 + 20  # opcode, length, summary_start, summary_offset_start, summary_crc
_KNOWN_OPCODES = {op.value for op in Opcode}
_MESSAGE_HEADER = struct.Struct("<HIQQ")  # channel_id, sequence, log_time, publish_time


def _parse(record_class, body):
    return record_class.read(ReadDataStream(BytesIO(bytes(body))))


_CHUNK_HEAD = struct.Struct("<QQQII")  # start, end, uncompressed_size, uncompressed_crc, compression length


def _chunk_records(body) -> bytearray:
    """The chunk's uncompressed records (`decompress.chunk_records`), read from the record's
    body in place: the compressed bytes are not copied before the size checks."""
    _, _, uncompressed_size, crc, name_length = _CHUNK_HEAD.unpack_from(body, 0)
    at = _CHUNK_HEAD.size + name_length
    compression = bytes(body[_CHUNK_HEAD.size:at]).decode()
    (length,) = struct.unpack_from("<Q", body, at)
    if at + 8 + length > len(body):
        raise ChunkError(f"its records ({length} bytes) run past the record's end")
    return chunk_records(compression, body[at + 8:at + 8 + length], uncompressed_size, crc)


class _Scan(ProblemLines):
    """Walk an MCAP file record by record, keeping what can be read.

    `messages()` yields every message in file order. Schemas and channels come from the
    summary section when the footer is intact (so messages after a lost chunk keep their
    channel) and from the data section as they appear.
    """

    def __init__(self, path, problems: list | None):
        super().__init__(problems)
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
            messages = [self._message(m) for m in self._inner(_chunk_records(body))]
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
        self.channels_on: dict[str, int] = {}  # wanted topic -> channels seen on it
        self.wrong_types: set[tuple] = set()  # (topic, type, encoding) said once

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
        seen = self.channels_on[channel.topic] = self.channels_on.get(channel.topic, 0) + 1
        if channel.topic in self.by_topic and seen > MAX_CHANNELS_PER_TOPIC:
            if seen == MAX_CHANNELS_PER_TOPIC + 1:
                self.scan.problem(f"{channel.topic}: more than {MAX_CHANNELS_PER_TOPIC} channels on one topic: "
                                  "the messages of the others are skipped")
        elif channel.topic in self.by_topic:
            key = self.by_topic[channel.topic]
            schema = self.scan.schemas.get(channel.schema_id)
            name = schema.name if schema else "(no schema)"
            if name != TOPIC_TYPES[key] or channel.message_encoding != MessageEncoding.CDR:
                if (channel.topic, name, channel.message_encoding) not in self.wrong_types:
                    self.wrong_types.add((channel.topic, name, channel.message_encoding))
                    self.scan.problem(f"{channel.topic} has type {name} ({channel.message_encoding}), "
                                      f"expected {TOPIC_TYPES[key]} (cdr): its messages are skipped")
                key = None
        self.kinds[channel_id] = key
        return key

    def decode(self, key: str, channel: Channel, log_time: int, data):
        """Fast path, then mcap_ros2; None (and a problem line) if neither can read it."""
        log_time_s = stamp_s(*divmod(log_time, 1_000_000_000))
        try:
            return fast_decode(key, data, log_time_s)
        except (NotFastPath, struct.error):
            pass
        try:
            return from_decoded(key, self._fallback(channel)(data), log_time_s)
        except Exception as error:  # mcap_ros2 raises assorted errors on bad bytes
            count = self.failures.get(channel.topic, 0) + 1
            self.failures[channel.topic] = count
            if count <= _MAX_DETAILED:
                self.scan.problem(f"{channel.topic}: undecodable message at log time {log_time_s:.9f} s "
                                  f"({type(error).__name__}: {error}): skipped")
            return None

    def _fallback(self, channel: Channel):
        """The general decoder of the channel's schema, made once per schema."""
        decoder = self.fallbacks.get(channel.schema_id)
        if decoder is None:
            schema = self.scan.schemas[channel.schema_id]
            if schema.encoding != "ros2msg":
                raise ValueError(f"schema encoding {schema.encoding!r} is not ros2msg")
            try:
                decoder = fallback_decoder(schema.name, bytes(schema.data).decode())
            except Exception as error:  # noqa: BLE001 - a damaged schema: every message of it says why
                decoder = _refusing(error)
            self.fallbacks[channel.schema_id] = decoder
        return decoder

    def finish(self):
        for topic, count in self.failures.items():
            if count > _MAX_DETAILED:
                self.scan.problem(f"{topic}: {count} undecodable messages in all, skipped")
        self.scan.finish()


def _refusing(error: Exception):
    def decode(data):
        raise error

    return decode


def read_bag(path, topics: dict | None = None, problems: list | None = None, on_message=None) -> Iterator:
    """Records (ImuRecord, SpeedRecord, HeadingRecord, WavePeriodRecord, WaveDirectionRecord)
    in file order. t_s is header.stamp for stamped messages and the log time for Float64.
    `on_message()`, if given, is called for every message read on the wanted topics (progress).

    Raises BagError at once if the file is missing or not MCAP; any damage after that is
    appended to `problems` (one line each) and skipped.
    """
    scan = _open_scan(path, problems)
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



def read_batches(path, topics: dict | None = None, problems: list | None = None, on_message=None,
                 max_batch: int = 4096) -> Iterator:
    """`read_bag`'s records in the same order and with the same problem lines, but each run of
    IMU messages comes as ImuBatch (at most `max_batch` long, decoded in bulk by numpy over
    the concatenated payloads) instead of one ImuRecord per message."""
    scan = _open_scan(path, problems)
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
    arrays, decoded = imu_batch(imu, decoding)
    rows_before = np.concatenate(([0], np.cumsum(decoded)))  # undecodable messages have no row
    cuts = [0, *(int(rows_before[at]) for at, _ in others), int(rows_before[-1])]
    for i, (a, b) in enumerate(zip(cuts, cuts[1:])):
        if b > a:
            yield ImuBatch(**{name: column[a:b] for name, column in arrays.items()})
        if i < len(others):
            yield others[i][1]


def _open_scan(path, problems: list | None):
    """The scan of an MCAP file, or of a rosbag2 sqlite3 (.db3) one: the same interface."""
    if is_db3(path):
        try:
            return Db3Scan(path, problems)
        except Db3Error as error:
            raise BagError(str(error)) from None
    return _Scan(path, problems)


def summary_counts(path, topics: dict | None = None) -> tuple[int | None, int]:
    """(messages on the wanted topics, chunks) from the MCAP summary; (None, 0) without one
    (a truncated file has no footer). A .db3 bag counts its messages table (no chunks)."""
    wanted = set(resolve_topics(topics).values())
    if is_db3(path):
        try:
            return Db3Scan(path, None).counts(wanted), 0
        except Exception:  # noqa: BLE001 - damaged: no total, the read says why
            return None, 0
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




def read_raw(path, problems: list | None = None) -> Iterator[RawMessage]:
    """Every message of every topic, undecoded, in file order (for `roll-monitor play`).

    Same damage handling as `read_bag`; raises BagError at once if the file is not MCAP.
    """
    scan = _open_scan(path, problems)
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
    scan.finish()


def first_stamp_ns(path) -> int | None:
    """The log time of the file's first message (the MCAP summary's message_start_time when
    it has one), None without messages; BagError if it is not a bag."""
    scan = _open_scan(path, [])
    if isinstance(scan, Db3Scan):
        return scan.first_stamp_ns()
    try:
        with open(path, "rb") as file:
            statistics = make_reader(file).get_summary().statistics
        if statistics is not None and statistics.message_count:
            return statistics.message_start_time
    except Exception:  # noqa: BLE001 - no usable summary: the first message says it
        pass
    return next((log_time for _, _, log_time, _ in scan.messages()), None)


def topics_of_type(path, type_name: str) -> list[str]:
    """The topics of `type_name` the bag holds (e.g. its sensor_msgs/msg/Imu topics), sorted."""
    scan = _open_scan(path, [])
    if isinstance(scan, _Scan) and not scan.channels:  # no summary: the channels as they come
        for _ in scan.messages():
            pass
    return sorted({c.topic for c in scan.channels.values()
                   if c.schema_id in scan.schemas and scan.schemas[c.schema_id].name == type_name})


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
    scan = _open_scan(path, problems)
    decoding = _Decoding(scan, {"imu": topic} if topic else None, only={"imu"})
    parts, batch = [], []
    for channel, channel_id, log_time, data in scan.messages():
        if decoding.kind(channel, channel_id) == "imu":
            batch.append((channel, log_time, data))
            if len(batch) >= _BATCH:
                parts.append(imu_batch(batch, decoding)[0])
                batch = []
    parts.append(imu_batch(batch, decoding)[0])
    decoding.finish()
    return {name: np.concatenate([part[name] for part in parts]) for name in parts[0]}


# sensor_msgs/Imu after the header, in float64 words: (field, first word, width); the
