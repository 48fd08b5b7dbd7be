"""The indexed MCAP read: chunks found through the summary, messages through each chunk's index.

MCAP (mcap.dev/spec): the summary's Chunk Index records give each chunk's offset, length and
the offset of one Message Index record per channel after it; a Message Index holds the
(log_time u64, offset u64) of every message of its channel in the chunk's uncompressed records,
and a Message record there is opcode 0x05, length u64, channel_id u16, sequence u32,
log_time u64, publish_time u64, then the payload. So the Imu payloads of a chunk are found
with a few numpy operations over the index instead of one Python step per record, and chunks
that hold none of the wanted channels are not read at all.

It is a shortcut, never a second reader: it answers only where it can prove that it yields
exactly what `McapScan.messages()` yields. The file must have a summary that the scan accepted
(no problem line), one Message Index for every channel of every chunk, only chunks and their
indexes between the magic and the end-of-data record, and the wanted topics must carry their
expected types. In a chunk, the indexed messages must tile its records exactly (so no message
is left out) and every wanted Imu payload must have the plain layout `cdr.imu_fixed_layout`
reads; the chunk is decompressed through `decompress.chunk_records` (its caps and CRC). The
first chunk that fails a check, and everything after it, is read by the scan instead.
"""

from __future__ import annotations

import os
import struct
from dataclasses import dataclass

import numpy as np
from mcap.opcode import Opcode
from mcap.records import Schema

from roll_monitor.io.cdr import imu_columns, imu_fixed_layout
from roll_monitor.io.decompress import MAX_CHUNK_BYTES
from roll_monitor.io.mcap_scan import (
    DAMAGE,
    MESSAGE_HEADER,
    McapScan,
    _chunk_records,
    _parse,
    _parse_channel,
    records_in,
)
from roll_monitor.io.records import MAX_CHANNELS_PER_TOPIC, TOPIC_TYPES

_RECORD_HEAD = struct.Struct("<BQ")  # opcode, length
_MESSAGE_INDEX_HEAD = struct.Struct("<BQHI")  # opcode, length, channel_id, records length
_PAYLOAD_AT = _RECORD_HEAD.size + MESSAGE_HEADER.size  # a Message record's payload, from its opcode
_MAX_READ = MAX_CHUNK_BYTES + (1 << 16)  # a chunk record: its compressed records and its header


class NotIndexed(Exception):
    """This file or chunk cannot be read through its index: the scan reads it."""


@dataclass
class IndexedChunk:
    """The wanted messages of one chunk in file order: the Imu rows decoded (`read_imu_arrays`
    columns), and the other messages undecoded, as arrays with one entry per message in file
    order: the Imu rows before it, its channel id, log time, and where its payload lies in
    `records` (the chunk's uncompressed records: offset and length)."""

    imu: dict
    other_rows: np.ndarray
    other_channels: np.ndarray
    other_log_times: np.ndarray
    other_starts: np.ndarray
    other_lengths: np.ndarray
    records: bytearray

    def other_payload(self, i: int) -> memoryview:
        start = int(self.other_starts[i])
        return memoryview(self.records)[start : start + int(self.other_lengths[i])]


class IndexedReader:
    """`chunks()` yields an IndexedChunk per chunk holding wanted messages, then `resume_at`
    says where the scan must take over (None: the whole file was read)."""

    def __init__(self, path, scan: McapScan, decoding):
        self.scan, self.decoding = scan, decoding
        self.resume_at: int | None = None
        self._check_file_layout(path)

    def _check_file_layout(self, path):
        scan = self.scan
        if scan.reported or not scan.chunk_indexes:
            raise NotIndexed("no summary")
        on_topic: dict[str, int] = {}
        for channel in scan.channels.values():
            key = self.decoding.by_topic.get(channel.topic)
            if key is None:
                continue
            on_topic[channel.topic] = on_topic.get(channel.topic, 0) + 1
            schema = scan.schemas.get(channel.schema_id)
            if (
                schema is None
                or schema.name != TOPIC_TYPES[key]
                or channel.message_encoding != "cdr"
                or on_topic[channel.topic] > MAX_CHANNELS_PER_TOPIC
            ):
                raise NotIndexed(f"{channel.topic}: the scan's problem line")
        for index in scan.chunk_indexes:
            if not index.message_index_offsets or any(c not in scan.channels for c in index.message_index_offsets):
                raise NotIndexed("a chunk without its message index")
        with open(path, "rb") as file:
            self.fd = os.dup(file.fileno())
            self.size = os.fstat(self.fd).st_size
        try:
            self._walk_data_section()
        except (NotIndexed, *DAMAGE):
            os.close(self.fd)
            raise NotIndexed("data section") from None

    def _read(self, at: int, length: int) -> bytes:
        """Bytes [at, at + length) of the file: never more than a chunk's cap at once (a larger
        record goes to the scan, which reports it), never past the file's end."""
        if at + length > self.size or length > _MAX_READ:
            raise NotIndexed("a record larger than a chunk's cap, or past the end")
        data = os.pread(self.fd, length, at)
        if len(data) != length:
            raise NotIndexed("short read")
        return data

    def _walk_data_section(self):
        """Only chunks (where the summary puts them), their message indexes, and records the
        scan ignores or holds already, up to the end-of-data record."""
        chunks = iter(self.scan.chunk_indexes)
        expected = next(chunks)
        pos = 8  # after the magic
        while True:
            opcode, length = _RECORD_HEAD.unpack(self._read(pos, _RECORD_HEAD.size))
            if opcode == Opcode.DATA_END:
                break
            if opcode == Opcode.CHUNK:
                if (
                    expected is None
                    or pos != expected.chunk_start_offset
                    or _RECORD_HEAD.size + length != expected.chunk_length
                ):
                    raise NotIndexed("a chunk the summary does not place")
                expected = next(chunks, None)
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                self._same_as_summary(opcode, self._read(pos + _RECORD_HEAD.size, length))
            elif opcode not in (Opcode.HEADER, Opcode.MESSAGE_INDEX, Opcode.METADATA, Opcode.ATTACHMENT):
                raise NotIndexed(f"a {opcode:#04x} record in the data section")
            pos += _RECORD_HEAD.size + length
        if expected is not None:
            raise NotIndexed("a chunk of the summary is missing")

    def _same_as_summary(self, opcode: int, body):
        """A schema or channel record that the summary holds as it is (registering it changes nothing)."""
        record = _parse(Schema, body) if opcode == Opcode.SCHEMA else _parse_channel(body)
        held = self.scan.schemas if opcode == Opcode.SCHEMA else self.scan.channels
        if held.get(record.id) != record:
            raise NotIndexed("a schema or channel the summary does not hold")

    def chunks(self):
        try:
            for index in self.scan.chunk_indexes:
                kinds = {c: self._kind(c) for c in index.message_index_offsets}
                if not any(kinds.values()):
                    continue  # none of the wanted channels: not read
                try:
                    chunk = self._chunk(index, kinds)
                except (NotIndexed, *DAMAGE):
                    self.resume_at = index.chunk_start_offset
                    return
                yield chunk
        finally:
            os.close(self.fd)

    def _kind(self, channel_id: int) -> str | None:
        channel = self.scan.channels[channel_id]
        return self.decoding.by_topic.get(channel.topic)

    def _message_indexes(self, index) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(offset, channel_id, log_time) of every message in the chunk, from its Message Index records."""
        region_at = index.chunk_start_offset + index.chunk_length
        region = self._read(region_at, index.message_index_length)
        offsets, channels, times = [], [], []
        for channel_id, at in index.message_index_offsets.items():
            at -= region_at
            if at < 0 or at + _MESSAGE_INDEX_HEAD.size > len(region):
                raise NotIndexed("a message index outside its region")
            opcode, length, indexed_channel, records_length = _MESSAGE_INDEX_HEAD.unpack_from(region, at)
            if (
                opcode != Opcode.MESSAGE_INDEX
                or indexed_channel != channel_id
                or records_length % 16
                or records_length + 6 != length
                or at + _RECORD_HEAD.size + length > len(region)
            ):
                raise NotIndexed("a damaged message index")
            pairs = np.frombuffer(region, "<u8", records_length // 8, at + _MESSAGE_INDEX_HEAD.size).reshape(-1, 2)
            times.append(pairs[:, 0])
            offsets.append(pairs[:, 1])
            channels.append(np.full(len(pairs), channel_id, np.int64))
        offsets = np.concatenate(offsets).astype(np.int64)
        order = np.argsort(offsets, kind="stable")
        return offsets[order], np.concatenate(channels)[order], np.concatenate(times)[order]

    def _chunk(self, index, kinds: dict) -> IndexedChunk:
        offsets, channels, times = self._message_indexes(index)
        opcode, length = _RECORD_HEAD.unpack(self._read(index.chunk_start_offset, _RECORD_HEAD.size))
        if opcode != Opcode.CHUNK:
            raise NotIndexed("no chunk where the summary puts one")
        body = self._read(index.chunk_start_offset + _RECORD_HEAD.size, length)
        records = _chunk_records(body)
        del body
        buf = np.frombuffer(records, np.uint8)
        lengths = self._check_tiling(records, buf, offsets, channels, times)
        is_imu = np.isin(channels, [c for c, kind in kinds.items() if kind == "imu"])
        is_other = np.isin(channels, [c for c, kind in kinds.items() if kind not in (None, "imu")])
        imu_at = np.flatnonzero(is_imu)
        t_s = np.empty(len(imu_at))
        values = np.empty((len(imu_at), 37))
        payload_lengths = lengths[imu_at] - MESSAGE_HEADER.size
        payload_length_values = np.unique(payload_lengths)
        for payload_length in payload_length_values:
            rows = np.flatnonzero(payload_lengths == payload_length)
            starts = offsets[imu_at[rows]] + _PAYLOAD_AT
            table = np.lib.stride_tricks.sliding_window_view(buf, int(payload_length))[starts]  # rows copied once
            if len(payload_length_values) == 1:  # all of one length: the arrays as decoded
                t_s, values, ok = imu_fixed_layout(table)
            else:
                t_s[rows], values[rows], ok = imu_fixed_layout(table)
            if not ok.all():
                raise NotIndexed("an Imu payload outside the plain layout")
        other_at = np.flatnonzero(is_other)
        rows_before = (np.cumsum(is_imu) - is_imu)[other_at]
        return IndexedChunk(
            imu_columns(t_s, values),
            rows_before,
            channels[other_at],
            times[other_at],
            offsets[other_at] + _PAYLOAD_AT,
            lengths[other_at] - MESSAGE_HEADER.size,
            records,
        )

    def _check_tiling(self, records, buf, offsets, channels, times) -> np.ndarray:
        """The record lengths of the indexed messages, after checking that they are Message records
        of their channel and log time and that, with the schema and channel records the summary
        holds, they cover the chunk's records exactly: no message of the chunk is left out."""
        size = len(records)
        if len(offsets) == 0 or offsets[0] < 0 or offsets[-1] + _PAYLOAD_AT > size:
            raise NotIndexed("an offset outside the chunk")
        head = np.lib.stride_tricks.sliding_window_view(buf, _PAYLOAD_AT)[offsets]
        lengths = head[:, 1:9].copy().view("<u8")[:, 0]
        if not (
            (head[:, 0] == Opcode.MESSAGE).all()
            and (head[:, 9:11].copy().view("<u2")[:, 0] == channels).all()
            and (head[:, 15:23].copy().view("<u8")[:, 0] == times).all()
            and (lengths >= MESSAGE_HEADER.size).all()
            and (lengths <= size).all()
        ):
            raise NotIndexed("an index entry that is not its message")
        lengths = lengths.astype(np.int64)
        ends = offsets + _RECORD_HEAD.size + lengths
        gaps_from = np.concatenate(([0], ends))
        gaps_to = np.concatenate((offsets, [size]))
        if (gaps_to < gaps_from).any():
            raise NotIndexed("overlapping messages")
        for a, b in zip(gaps_from[gaps_to > gaps_from].tolist(), gaps_to[gaps_to > gaps_from].tolist(), strict=True):
            for _, opcode, body in records_in(records, a, b):
                if opcode == Opcode.MESSAGE:
                    raise NotIndexed("a message the index leaves out")
                if opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                    self._same_as_summary(opcode, body)
        return lengths
