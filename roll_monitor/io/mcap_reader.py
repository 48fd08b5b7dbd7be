"""Read MCAP bags in the rosbag2 layout without rclpy, surviving damage.

A truncated file, a corrupt chunk, a wrong type on a topic or an undecodable message each
become a one-line entry in `problems` while all the readable data before and after is still
returned. Only a file that is not MCAP at all (or cannot be opened) raises `BagError`.
The record walk is `roll_monitor.io.mcap_scan`'s (or `db3_reader`'s for rosbag2 sqlite3
files, the same interface), decoding is `roll_monitor.io.cdr`'s.
"""

from __future__ import annotations

import itertools
import struct
from collections.abc import Iterator

import numpy as np
from mcap.reader import make_reader
from mcap.records import Channel
from mcap.well_known import MessageEncoding

from roll_monitor.core.estimation.attitude import quaternions_to_rpy
from roll_monitor.io.cdr import (
    NotFastPath,
    fallback_decoder,
    fast_decode,
    float64_fixed_layout,
    from_decoded,
    imu_batch,
    twist_fixed_layout,
)
from roll_monitor.io.db3_reader import Db3Error, Db3Scan, is_db3
from roll_monitor.io.mcap_index import IndexedReader, NotIndexed
from roll_monitor.io.mcap_scan import McapScan
from roll_monitor.io.records import (
    IMU_TYPE,
    MAX_CHANNELS_PER_TOPIC,
    MAX_PROBLEM_LINES,
    TOPIC_TYPES,
    BagError,
    HeadingRecord,
    ImuBatch,
    ImuRecord,
    ImuSpan,
    RawMessage,
    SpeedRecord,
    WaveDirectionRecord,
    WavePeriodRecord,
    resolve_topics,
    stamp_s,
)
from roll_monitor.core.inputs import speed_from_twist

# What a reader's caller needs: the readers, the records they return, and the one error.
__all__ = [
    "IMU_TYPE",
    "MAX_PROBLEM_LINES",
    "BagError",
    "HeadingRecord",
    "ImuBatch",
    "ImuRecord",
    "ImuSpan",
    "RawMessage",
    "SpeedRecord",
    "WaveDirectionRecord",
    "WavePeriodRecord",
    "first_stamp_ns",
    "read_bag",
    "read_batches",
    "read_imu_arrays",
    "read_raw",
    "resolve_topics",
    "summary_counts",
    "topics_of_type",
]

_MAX_DETAILED = 5  # undecodable messages reported one by one per topic, then counted


class _Decoding:
    """Per-channel decisions (topic kind, schema check, decoder) and problem bookkeeping."""

    def __init__(self, scan: McapScan, topics: dict | None, only: set | None = None):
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
                self.scan.problem(
                    f"{channel.topic}: more than {MAX_CHANNELS_PER_TOPIC} channels on one topic: "
                    "the messages of the others are skipped"
                )
        elif channel.topic in self.by_topic:
            key = self.by_topic[channel.topic]
            schema = self.scan.schemas.get(channel.schema_id)
            name = schema.name if schema else "(no schema)"
            if name != TOPIC_TYPES[key] or channel.message_encoding != MessageEncoding.CDR:
                if (channel.topic, name, channel.message_encoding) not in self.wrong_types:
                    self.wrong_types.add((channel.topic, name, channel.message_encoding))
                    self.scan.problem(
                        f"{channel.topic} has type {name} ({channel.message_encoding}), "
                        f"expected {TOPIC_TYPES[key]} (cdr): its messages are skipped"
                    )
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
                self.scan.problem(
                    f"{channel.topic}: undecodable message at log time {log_time_s:.9f} s "
                    f"({type(error).__name__}: {error}): skipped"
                )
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
    `on_message(1)`, if given, is called for every message read on the wanted topics (progress).

    Raises BagError at once if the file is missing or not MCAP; any damage after that is
    appended to `problems` (one line each) and skipped.
    """
    scan = _open_scan(path, problems)
    return _records(scan, _Decoding(scan, topics), on_message)


def _records(scan: McapScan, decoding: _Decoding, on_message):
    for channel, channel_id, log_time, data in scan.messages():
        key = decoding.kind(channel, channel_id)
        if key is not None:
            record = decoding.decode(key, channel, log_time, data)
            if on_message is not None:
                on_message(1)
            if record is not None:
                yield record
    decoding.finish()


def read_batches(
    path,
    topics: dict | None = None,
    problems: list | None = None,
    on_message=None,
    max_batch: int = 4096,
    spans: bool = False,
) -> Iterator:
    """`read_bag`'s records in the same order and with the same problem lines, but each run of
    IMU messages comes as ImuBatch (at most `max_batch` long, or one MCAP chunk's, decoded in
    bulk by numpy) instead of one ImuRecord per message. Chunks are found through the MCAP
    summary and message index where the file allows it (`mcap_index`), by the scan elsewhere.
    With `spans`, such an indexed chunk comes whole, as one ImuSpan: its IMU messages and the
    speed, heading and wave messages between them (decoded in bulk too), instead of the runs
    and records. `on_message(count)`, if given, is told of the messages read on the wanted topics."""
    scan = _open_scan(path, problems)
    return _batches(path, scan, _Decoding(scan, topics), on_message, max_batch, spans)


def _indexed(path, scan, decoding: _Decoding) -> IndexedReader | None:
    if not isinstance(scan, McapScan):
        return None
    try:
        return IndexedReader(path, scan, decoding)
    except (NotIndexed, OSError):
        return None


def _batches(path, scan, decoding: _Decoding, on_message, max_batch: int, spans: bool = False):
    start = None
    indexed = _indexed(path, scan, decoding)
    if indexed is not None:
        for chunk in indexed.chunks():
            if on_message is not None:
                on_message(len(chunk.imu["t_s"]) + len(chunk.other_rows))
            if spans:
                yield _chunk_span(chunk, decoding)
            else:
                yield from _chunk_batches(chunk, decoding)
        if indexed.resume_at is None:
            decoding.finish()
            return
        start = indexed.resume_at  # that chunk and the rest: the scan
    imu, others = [], []  # IMU messages not decoded yet; (IMU messages before it, record)
    for channel, channel_id, log_time, data in scan.messages() if start is None else scan.messages(start):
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
            on_message(1)
        if len(imu) >= max_batch:
            yield from _in_file_order(imu, others, decoding)
            imu, others = [], []
    yield from _in_file_order(imu, others, decoding)
    decoding.finish()


_SLOW_RECORDS = {
    "speed": (SpeedRecord, "speed_mps"),
    "heading": (HeadingRecord, "heading_deg"),
    "wave_period": (WavePeriodRecord, "period_s"),
    "wave_direction": (WaveDirectionRecord, "from_deg"),
}  # topic key -> (its record, the record's field holding the value in the message's unit)


def _chunk_attitude(chunk):
    with np.errstate(all="ignore"):  # the engine's conversion, once for the chunk instead of once per run
        return quaternions_to_rpy(chunk.imu["orientation"])


def _chunk_span(chunk, decoding: _Decoding) -> ImuSpan:
    rpy, status = _chunk_attitude(chunk)
    return ImuSpan(ImuBatch(**chunk.imu, attitude=(rpy, status)), _slow_inputs(chunk, decoding))


def _chunk_batches(chunk, decoding: _Decoding):
    """An indexed chunk's records in file order: its Imu rows cut into ImuBatch runs around the others."""
    rpy, status = _chunk_attitude(chunk)
    start = 0
    for rows_before, key, t_s, value in _slow_inputs(chunk, decoding):
        if rows_before > start:
            yield _imu_run(chunk.imu, rpy, status, start, rows_before)
            start = rows_before
        yield _SLOW_RECORDS[key][0](t_s, value)
    if len(chunk.imu["t_s"]) > start:
        yield _imu_run(chunk.imu, rpy, status, start, len(chunk.imu["t_s"]))


def _slow_inputs(chunk, decoding: _Decoding) -> list[tuple[int, str, float, float]]:
    """An indexed chunk's messages other than Imu, decoded, in file order: (Imu rows before it,
    topic key, t_s, value in the message's unit). Payloads of one channel and length in the plain
    layout are read as one numpy table (`cdr.float64_fixed_layout`, `cdr.twist_fixed_layout`, the
    numbers `fast_decode` gives); any other goes through `decode`, and is left out if undecodable."""
    count = len(chunk.other_rows)
    t_s, value, ok = np.full(count, np.nan), np.full(count, np.nan), np.zeros(count, bool)
    keys: list[str | None] = [None] * count
    buf = np.frombuffer(chunk.records, np.uint8)
    channels, lengths = chunk.other_channels, chunk.other_lengths
    for channel_id in np.unique(channels).tolist():
        key = decoding.kind(decoding.scan.channels[channel_id], channel_id)
        mine = np.flatnonzero(channels == channel_id)
        for i in mine.tolist():
            keys[i] = key
        for length in np.unique(lengths[mine]).tolist():
            if length < 12:  # shorter than any of these messages: each says why on its own
                continue
            rows = mine[lengths[mine] == length]
            table = np.lib.stride_tricks.sliding_window_view(buf, length)[chunk.other_starts[rows]]
            if key == "speed":
                t_s[rows], vx, vy, ok[rows] = twist_fixed_layout(table)
                value[rows] = [speed_from_twist(x, y) for x, y in zip(vx.tolist(), vy.tolist(), strict=True)]
            else:
                value[rows], ok[rows] = float64_fixed_layout(table)
                sec, nsec = np.divmod(chunk.other_log_times[rows], 1_000_000_000)
                t_s[rows] = stamp_s(sec.astype(np.float64), nsec.astype(np.float64))
    inputs = []
    for i, (rows_before, good, key, t, v) in enumerate(
        zip(chunk.other_rows.tolist(), ok.tolist(), keys, t_s.tolist(), value.tolist(), strict=True)
    ):
        if not good:  # not the plain layout: the per-message path, with its problem lines
            channel_id = int(chunk.other_channels[i])
            channel, log_time = decoding.scan.channels[channel_id], int(chunk.other_log_times[i])
            record = decoding.decode(key, channel, log_time, chunk.other_payload(i))
            if record is None:
                continue
            t, v = record.t_s, getattr(record, _SLOW_RECORDS[key][1])
        inputs.append((rows_before, key, t, v))
    return inputs


def _imu_run(columns: dict, rpy, status, a: int, b: int) -> ImuBatch:
    return ImuBatch(**{name: column[a:b] for name, column in columns.items()}, attitude=(rpy[a:b], status[a:b]))


def _in_file_order(imu, others, decoding: _Decoding):
    """The decoded IMU rows cut into ImuBatch runs around the other records."""
    arrays, decoded = imu_batch(imu, decoding)
    rows_before = np.concatenate(([0], np.cumsum(decoded)))  # undecodable messages have no row
    cuts = [0, *(int(rows_before[at]) for at, _ in others), int(rows_before[-1])]
    for i, (a, b) in enumerate(itertools.pairwise(cuts)):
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
    return McapScan(path, problems)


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


def _raw(scan: McapScan):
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
    if isinstance(scan, McapScan) and not scan.channels:  # no summary: the channels as they come
        for _ in scan.messages():
            pass
    return sorted(
        {
            c.topic
            for c in scan.channels.values()
            if c.schema_id in scan.schemas and scan.schemas[c.schema_id].name == type_name
        }
    )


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
    parts, batch, start = [], [], None
    indexed = _indexed(path, scan, decoding)
    if indexed is not None:
        parts.extend(chunk.imu for chunk in indexed.chunks())
        start = indexed.resume_at
    messages = scan.messages() if indexed is None else scan.messages(start) if start is not None else ()
    for channel, channel_id, log_time, data in messages:
        if decoding.kind(channel, channel_id) == "imu":
            batch.append((channel, log_time, data))
            if len(batch) >= _BATCH:
                parts.append(imu_batch(batch, decoding)[0])
                batch = []
    parts.append(imu_batch(batch, decoding)[0])
    decoding.finish()
    return {name: np.concatenate([part[name] for part in parts]) for name in parts[0]}
