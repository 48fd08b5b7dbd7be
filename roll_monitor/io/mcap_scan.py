"""The tolerant MCAP scan: walk a file record by record, keeping whatever can be read.

MCAP framing (the MCAP specification, mcap.dev/spec): magic, then records of opcode u8,
length u64 and body, a chunk holding compressed records, a footer pointing at the summary
section. A truncated file, a corrupt chunk or a record that cannot be parsed become one
problem line each; the scan resumes at the next chunk the summary knows, or stops.
"""

from __future__ import annotations

import mmap
import os
import struct
import zlib
from io import BytesIO
from collections.abc import Iterator

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, ChunkIndex, Footer, Schema

from roll_monitor.io.decompress import ChunkError, chunk_records
from roll_monitor.io.records import BagError, ProblemLines

_MAGIC = b"\x89MCAP0\r\n"
_FOOTER_SIZE = 1 + 8 + 20  # opcode, length, summary_start, summary_offset_start, summary_crc
_KNOWN_OPCODES = {op.value for op in Opcode}
MESSAGE_HEADER = struct.Struct("<HIQQ")  # channel_id, sequence, log_time, publish_time


def _parse(record_class, body):
    return record_class.read(ReadDataStream(BytesIO(bytes(body))))


def _string_at(body, at: int) -> tuple[str, int]:
    (length,) = struct.unpack_from("<I", body, at)
    if at + 4 + length > len(body):
        raise ValueError(f"a string of {length} bytes runs past its record")
    return bytes(body[at + 4 : at + 4 + length]).decode(), at + 4 + length


def _parse_channel(body) -> Channel:
    """A Channel record (MCAP spec: id u16, schema_id u16, topic, message_encoding, metadata
    map<string, string>), read with struct: a bag may hold tens of thousands of them."""
    channel_id, schema_id = struct.unpack_from("<HH", body, 0)
    topic, at = _string_at(body, 4)
    encoding, at = _string_at(body, at)
    (map_length,) = struct.unpack_from("<I", body, at)
    at, end, metadata = at + 4, at + 4 + map_length, {}
    if end > len(body):
        raise ValueError(f"a metadata map of {map_length} bytes runs past its record")
    while at < end:
        key, at = _string_at(body, at)
        metadata[key], at = _string_at(body, at)
    return Channel(id=channel_id, topic=topic, message_encoding=encoding, metadata=metadata, schema_id=schema_id)


_CHUNK_HEAD = struct.Struct("<QQQII")  # start, end, uncompressed_size, uncompressed_crc, compression length


def _chunk_records(body) -> bytearray:
    """The chunk's uncompressed records (`decompress.chunk_records`), read from the record's
    body in place: the compressed bytes are not copied before the size checks."""
    _, _, uncompressed_size, crc, name_length = _CHUNK_HEAD.unpack_from(body, 0)
    at = _CHUNK_HEAD.size + name_length
    compression = bytes(body[_CHUNK_HEAD.size : at]).decode()
    (length,) = struct.unpack_from("<Q", body, at)
    if at + 8 + length > len(body):
        raise ChunkError(f"its records ({length} bytes) run past the record's end")
    return chunk_records(compression, body[at + 8 : at + 8 + length], uncompressed_size, crc)


class McapScan(ProblemLines):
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
        if self.buf[: len(_MAGIC)] != _MAGIC:
            self.buf.close()
            raise BagError(f"{path}: not an MCAP file (bad magic)")
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.chunk_starts: list[int] = []
        self.chunk_indexes: list[ChunkIndex] = []  # the summary's, in file order
        self._read_summary()

    def _read_summary(self):
        size = len(self.buf)
        footer_at = size - len(_MAGIC) - _FOOTER_SIZE
        if footer_at < len(_MAGIC) or self.buf[size - len(_MAGIC) :] != _MAGIC or self.buf[footer_at] != Opcode.FOOTER:
            return  # no footer: truncated, or being written; the data scan says so
        footer = _parse(Footer, self.buf[footer_at + 9 : footer_at + _FOOTER_SIZE])
        if not footer.summary_start:
            return
        covered = self.buf[footer.summary_start : footer_at + _FOOTER_SIZE - 4]
        if footer.summary_crc and zlib.crc32(covered) != footer.summary_crc:
            self.problem("summary section CRC mismatch: summary ignored")
            return
        schemas, channels, chunk_indexes = {}, {}, []
        try:
            for _, opcode, body in records_in(self.buf, footer.summary_start, footer_at):
                if opcode == Opcode.SCHEMA:
                    schema = _parse(Schema, body)
                    schemas[schema.id] = schema
                elif opcode == Opcode.CHANNEL:
                    channel = _parse_channel(body)
                    channels[channel.id] = channel
                elif opcode == Opcode.CHUNK_INDEX:
                    chunk_indexes.append(_parse(ChunkIndex, body))
        except DAMAGE as error:
            self.problem(f"summary section unreadable ({error}): summary ignored")
            return
        self.schemas, self.channels = schemas, channels
        self.chunk_indexes = sorted(chunk_indexes, key=lambda index: index.chunk_start_offset)
        self.chunk_starts = [index.chunk_start_offset for index in self.chunk_indexes]

    def _register(self, opcode: int, body) -> None:
        if opcode == Opcode.SCHEMA:
            schema = _parse(Schema, body)
            self.schemas[schema.id] = schema
        elif opcode == Opcode.CHANNEL:
            channel = _parse_channel(body)
            self.channels[channel.id] = channel

    def _inner(self, records: bytes) -> list:
        """Message bodies inside one chunk, in order (its schemas and channels registered)."""
        bodies = []
        for _, opcode, body in records_in(records, 0, len(records)):
            if opcode == Opcode.MESSAGE:
                bodies.append(body)
            else:
                self._register(opcode, body)
        return bodies

    def messages(self, start: int | None = None) -> Iterator[tuple[Channel | None, int, int, memoryview]]:
        """(channel or None if unknown, channel_id, log_time_ns, payload) in file order, from the
        record at byte `start` (a chunk the summary knows) or from the first."""
        pos, size = start or len(_MAGIC), len(self.buf)
        while True:
            try:
                for record_pos, opcode, body in records_in(self.buf, pos, size):
                    pos = record_pos  # where a damaged record is reported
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
                    except DAMAGE as error:
                        self.problem(f"unreadable {Opcode(opcode).name} record at byte {pos} ({error}): skipped")
                self.problem(f"truncated after {size} bytes (no end-of-data record)")
                return
            except Broken as broken:
                resume = next((start for start in self.chunk_starts if start > broken.pos), None)
                if resume is not None:
                    self.problem(f"unreadable record at byte {broken.pos}; resuming at the chunk at byte {resume}")
                    pos = resume
                elif broken.truncated:
                    self.problem(
                        f"truncated after {size} bytes: the record at byte {broken.pos} "
                        "runs past the end; what follows is lost"
                    )
                    return
                else:
                    self.problem(
                        f"unreadable record at byte {broken.pos} (opcode {broken.opcode:#04x}); "
                        "the rest of the file is skipped"
                    )
                    return

    def _chunk_messages(self, pos: int, body):
        try:
            records = _chunk_records(body)
            self._release(pos, 9 + len(body))
            messages = [self._message(m) for m in self._inner(records)]
        except DAMAGE as error:
            self.problem(f"corrupt chunk at byte {pos} ({error}); its messages are skipped")
            return
        yield from messages

    def _release(self, pos: int, length: int):
        """Drop the mapped file pages of a chunk once it is decompressed: the process's resident
        memory stays that of one chunk, whatever the file's length (they fault in again if read)."""
        first = pos // mmap.PAGESIZE * mmap.PAGESIZE
        if pos + length - first >= mmap.PAGESIZE:
            self.buf.madvise(mmap.MADV_DONTNEED, first, (pos + length - first) // mmap.PAGESIZE * mmap.PAGESIZE)

    def _message(self, body):
        """(channel or None, channel_id, log_time, payload) of a Message record; struct.error if short."""
        channel_id, _, log_time, _ = MESSAGE_HEADER.unpack_from(body, 0)
        return self.channels.get(channel_id), channel_id, log_time, body[MESSAGE_HEADER.size :]


class Broken(Exception):
    """A record whose framing cannot be trusted: unknown opcode or running past the end."""

    def __init__(self, pos: int, opcode: int | None, truncated: bool):
        super().__init__(f"record at byte {pos}")
        self.pos, self.opcode, self.truncated = pos, opcode, truncated


# What damaged bytes raise while parsing (UnicodeDecodeError is a ValueError; lz4 raises
# RuntimeError; mcap's readers raise McapError subclasses such as EndOfFile).
# OverflowError: a corrupt length field (2**63) that Python cannot even use as a read size.
DAMAGE = (Broken, McapError, ValueError, struct.error, RuntimeError, OverflowError, zstandard.ZstdError)


def records_in(buf, start: int, stop: int) -> Iterator[tuple[int, int, memoryview]]:
    """(offset, opcode, body) of each MCAP record (opcode u8, length u64, body) in buf[start:stop]."""
    view, pos = memoryview(buf), start
    while pos < stop:
        if pos + 9 > stop:
            raise Broken(pos, None, truncated=True)
        opcode, length = struct.unpack_from("<BQ", buf, pos)
        if opcode not in _KNOWN_OPCODES:
            raise Broken(pos, opcode, truncated=False)
        if pos + 9 + length > stop:
            raise Broken(pos, opcode, truncated=True)
        yield pos, opcode, view[pos + 9 : pos + 9 + length]
        pos += 9 + length
