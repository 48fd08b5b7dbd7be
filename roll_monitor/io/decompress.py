"""Bounded decompression of MCAP chunks: never more bytes than the chunk declares.

A chunk record states its uncompressed size. Each codec is read as a stream and stopped one
byte past that size, so a frame that expands further (a "decompression bomb") or that has no
content size in its header costs at most the declared size in memory, never what the frame
would expand to. A declared size above `MAX_CHUNK_BYTES` is refused before any decompression:
MCAP writers make chunks of about 1 MiB (the MCAP C++ writer that rosbag2_storage_mcap uses
defaults to 768 KiB, the Python writer to 1 MiB), so 128 MiB marks a damaged or hostile
header, not a recording, and keeps the reader's peak memory near 300 MB on any file.
"""

from __future__ import annotations

import zlib

import lz4.frame
import zstandard

MAX_CHUNK_BYTES = 128 << 20
_STEP = 1 << 20  # bytes read from a decompressing stream at a time


class ChunkError(ValueError):
    """The chunk cannot be trusted: too large, the wrong size after decompression, or a bad CRC."""


def _mib(n: int) -> str:
    return f"{n / (1 << 20):,.0f} MiB" if n >= 1 << 20 else f"{n:,} bytes"


def _read_bounded(read, limit: int, readinto=None) -> bytearray:
    """At most limit + 1 bytes from read(n) (the +1 tells 'more than declared'), into one buffer
    allocated once: the peak is the declared size, never a multiple of it. With `readinto(view)`
    (a stream that can write into the buffer) the bytes go there directly instead of through read()."""
    records = bytearray(limit + 1)  # zero pages: memory is used only as it is written
    size = 0
    with memoryview(records) as view:
        while size <= limit:
            step = min(_STEP, limit + 1 - size)
            if readinto is not None:
                got = readinto(view[size : size + step])
            else:
                part = read(step)
                got = len(part)
                view[size : size + got] = part
            if not got:
                break
            size += got
    del records[size:]
    return records


def _lz4_reader(data):
    """read(n) over an LZ4 frame: at most n bytes of output per call, b"" at its end."""
    frame, pending = lz4.frame.LZ4FrameDecompressor(), [data]

    def read(n: int) -> bytes:
        return b"" if frame.eof else frame.decompress(pending.pop() if pending else b"", max_length=n)

    return read


def chunk_records(compression: str, data, uncompressed_size: int, uncompressed_crc: int) -> bytearray:
    """The chunk's uncompressed records, checked against its declared size and CRC (ChunkError)."""
    if len(data) > MAX_CHUNK_BYTES:
        raise ChunkError(f"holds {_mib(len(data))} of compressed records, above the {_mib(MAX_CHUNK_BYTES)} cap")
    if uncompressed_size > MAX_CHUNK_BYTES:
        raise ChunkError(f"declares {_mib(uncompressed_size)} uncompressed, above the {_mib(MAX_CHUNK_BYTES)} cap")
    if compression == "zstd":
        with zstandard.ZstdDecompressor().stream_reader(data) as reader:
            records = _read_bounded(reader.read, uncompressed_size, reader.readinto)
    elif compression == "lz4":
        records = _read_bounded(_lz4_reader(data), uncompressed_size)
    elif compression == "":
        records = bytearray(data)
    else:
        raise ChunkError(f"unsupported compression {compression!r}")
    if len(records) > uncompressed_size:
        raise ChunkError(f"expands past its declared {_mib(uncompressed_size)}")
    if len(records) != uncompressed_size:
        raise ChunkError(f"{len(records)} bytes after decompression, expected {uncompressed_size}")
    if uncompressed_crc and zlib.crc32(records) != uncompressed_crc:
        raise ChunkError("CRC mismatch")
    return records
