"""Generate the hostile-input corpus: files that once crashed `roll-monitor analyze` or exhausted
the machine (decompression bombs, lying length fields, aliases in YAML, ...).

    .venv/bin/python bench/make_hostile.py OUT_DIR [--small]

Each case is (name, files written, `roll-monitor` arguments, documented exit code, small?).
`--small` writes only the cases that generate in well under a second (the CI set of
test/test_hostile_files.py); the bench (bench/hostile_bench.py) runs them all in subprocesses
and measures peak RSS and wall time. MCAP records are written by hand (opcode u8, length u64,
body; the MCAP specification, mcap.dev/spec) because the point is to write what no honest
writer would.
"""

from __future__ import annotations

import argparse
import struct
import sys
from dataclasses import dataclass
from pathlib import Path

import lz4.frame
import zstandard

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
from roll_monitor.io.decompress import MAX_CHUNK_BYTES  # noqa: E402

GOOD_BAG = REPO / "bags" / "harbour_decay.mcap"
EXIT_NOTHING_USABLE, EXIT_BAD_ARGUMENTS = 1, 2
IMU = "sensor_msgs/msg/Imu"
GIB = 1 << 30


@dataclass(frozen=True)
class Case:
    name: str
    args: tuple  # after `roll-monitor analyze`; "{dir}" is the corpus folder
    exit_code: int
    small: bool
    what: str


def _string(text: str) -> bytes:
    data = text.encode()
    return struct.pack("<I", len(data)) + data


def _record(opcode: int, body: bytes) -> bytes:
    return struct.pack("<BQ", opcode, len(body)) + body


def _header() -> bytes:
    return _record(0x01, _string("ros2") + _string("roll_monitor hostile corpus"))


def _schema(schema_id: int, name: str, text: str) -> bytes:
    data = text.encode()
    return _record(
        0x03, struct.pack("<H", schema_id) + _string(name) + _string("ros2msg") + struct.pack("<I", len(data)) + data
    )


def _channel(channel_id: int, schema_id: int, topic: str) -> bytes:
    return _record(
        0x04, struct.pack("<HH", channel_id, schema_id) + _string(topic) + _string("cdr") + struct.pack("<I", 0)
    )


def _message(channel_id: int, t_ns: int, data: bytes) -> bytes:
    return _record(0x05, struct.pack("<HIQQ", channel_id, 1, t_ns, t_ns) + data)


def _chunk(records: bytes, compression: str, compressed: bytes, claimed_size: int) -> bytes:
    return _record(
        0x06,
        struct.pack("<QQQI", 0, 0, claimed_size, 0)
        + _string(compression)
        + struct.pack("<Q", len(compressed))
        + compressed,
    )


def _finish(records: bytes) -> bytes:
    """Magic, header, records, data end, a footer without a summary, magic."""
    magic = b"\x89MCAP0\r\n"
    body = magic + _header() + records + _record(0x0F, struct.pack("<I", 0))
    return body + _record(0x02, struct.pack("<QQI", 0, 0, 0)) + magic


def _imu_text() -> str:
    from roll_monitor.io.bag_writer import message_definition

    return message_definition(IMU)


def _imu_le(t_s: int) -> bytes:
    """A plain little-endian Imu (frame_id 'imu'), identity orientation."""
    head = b"\x00\x01\x00\x00" + struct.pack("<iII", t_s, 0, 4) + b"imu\x00"
    values = [0.0] * 37
    values[3] = 1.0
    return head + struct.pack("<37d", *values)


def _zeros_zstd(size: int, content_size: bool) -> bytes:
    """One zstd frame of `size` zero bytes, compressed as a stream (never held in memory)."""
    compressor = zstandard.ZstdCompressor(level=3, write_content_size=content_size)
    out = compressor.compressobj(size=size if content_size else -1)
    block = bytes(64 << 20)
    parts = [out.compress(block) for _ in range(size // len(block))]
    return b"".join(parts) + out.flush()


def _zeros_lz4(size: int) -> bytes:
    block = bytes(64 << 20)
    with lz4.frame.LZ4FrameCompressor() as compressor:
        parts = [compressor.begin()] + [compressor.compress(block) for _ in range(size // len(block))]
        parts.append(compressor.flush())
    return b"".join(parts)


def _imu_prelude(text: str) -> bytes:
    return _schema(1, IMU, text) + _channel(1, 1, "/imu/data")


def write_zstd_claims_1tib(folder: Path, imu_text: str):
    """A zstd chunk declaring 2^40 bytes uncompressed, its frame without a content size."""
    records = _imu_prelude(imu_text) + b"".join(_message(1, t * 10**9, _imu_le(t)) for t in range(1, 60))
    frame = zstandard.ZstdCompressor(write_content_size=False).compress(records * 8)
    (folder / "zstd_claims_1tib.mcap").write_bytes(_finish(_chunk(records, "zstd", frame, 1 << 40)))


def write_zstd_bombs(folder: Path, imu_text: str):
    """4 GiB of zeros in one zstd frame: the chunk declares 4 GiB, only 1 MiB, or exactly the
    reader's cap (the most a chunk may make it decompress)."""
    frame = _zeros_zstd(4 * GIB, content_size=True)
    prelude = _imu_prelude(imu_text)
    (folder / "zstd_bomb_4gib.mcap").write_bytes(_finish(prelude + _chunk(b"", "zstd", frame, 4 * GIB)))
    (folder / "zstd_bomb_claims_1mib.mcap").write_bytes(_finish(prelude + _chunk(b"", "zstd", frame, 1 << 20)))
    (folder / "zstd_bomb_claims_the_cap.mcap").write_bytes(
        _finish(prelude + _chunk(b"", "zstd", frame, MAX_CHUNK_BYTES))
    )


def write_lz4_bomb(folder: Path, imu_text: str):
    """4 GiB of zeros in one LZ4 frame, the chunk declaring 1 KiB."""
    frame = _zeros_lz4(4 * GIB)
    (folder / "lz4_bomb_claims_1kib.mcap").write_bytes(
        _finish(_imu_prelude(imu_text) + _chunk(b"", "lz4", frame, 1024))
    )


def write_small_lz4_bomb(folder: Path, imu_text: str):
    """The same in small: 256 MiB of zeros, the chunk declaring 1 KiB (1 MB file)."""
    frame = _zeros_lz4(256 << 20)
    (folder / "lz4_bomb_small.mcap").write_bytes(_finish(_imu_prelude(imu_text) + _chunk(b"", "lz4", frame, 1024)))


def write_big_endian_sequence(folder: Path, imu_text: str, payload_mb: int = 20):
    """A big-endian Imu whose schema makes orientation_covariance a sequence, declared 2^32-1
    elements long, in a message of `payload_mb` MB: the fast path refuses big-endian, so the
    general decoder meets it."""
    text = imu_text.replace("float64[9] orientation_covariance", "float64[] orientation_covariance", 1)
    head = b"\x00\x00\x00\x00" + struct.pack(">iII", 1_700_000_000, 0, 4) + b"imu\x00"
    body = head + struct.pack(">4d", 0.0, 0.0, 0.0, 1.0) + struct.pack(">I", 2**32 - 1)
    data = body + bytes(payload_mb * 1_000_000 - len(body))
    name = "big_endian_sequence.mcap" if payload_mb >= 20 else "big_endian_sequence_small.mcap"
    (folder / name).write_bytes(
        _finish(_schema(1, IMU, text) + _channel(1, 1, "/imu/data") + _message(1, 1_700_000_000 * 10**9, data))
    )


def write_many_channels(folder: Path, imu_text: str, channels: int = 60_000):
    """60,000 channels on /imu/data of a wrong type (std_msgs/String), one message each; and
    60,000 of the right type with big-endian messages (the general decoder's path)."""
    wrong = [_schema(1, "std_msgs/msg/String", "string data\n")]
    for i in range(1, channels + 1):
        wrong.append(_channel(i, 1, "/imu/data") + _message(i, i * 10**7, b"\x00\x01\x00\x00\x02\x00\x00\x00a\x00"))
    (folder / "wrong_type_60000_channels.mcap").write_bytes(_finish(b"".join(wrong)))
    big_endian = [_schema(1, IMU, imu_text)]
    for i in range(1, channels + 1):
        le = _imu_le(1_700_000_000 + i)
        values = struct.unpack_from("<37d", le, 20)
        be = b"\x00\x00\x00\x00" + struct.pack(">iII", 1_700_000_000 + i, 0, 4) + b"imu\x00"
        big_endian.append(
            _channel(i, 1, "/imu/data") + _message(i, (1_700_000_000 + i) * 10**9, be + struct.pack(">37d", *values))
        )
    (folder / "fallback_60000_channels.mcap").write_bytes(_finish(b"".join(big_endian)))


def write_params(folder: Path):
    section = "roll_monitor:\n  ros__parameters:\n"
    laughs = ["a0: &a0 {x: 1, y: 2}"]
    for i in range(1, 25):
        laughs.append(f"a{i}: &a{i} {{" + ", ".join(f"k{j}: *a{i - 1}" for j in range(9)) + "}")
    (folder / "billion_laughs.params.yaml").write_text("\n".join(laughs) + f"\n{section}    ship: *a24\n")
    (folder / "recursive_anchor.params.yaml").write_text("roll_monitor: &loop\n  ros__parameters:\n    ship: *loop\n")
    (folder / "non_utf8.params.yaml").write_bytes(
        f"{section}    ship:\n      beam_m: 32.0 # ".encode() + b"\xff\xfe Breite\n"
    )
    (folder / "big_integer.params.yaml").write_text(f"{section}    ship:\n      beam_m: {'9' * 4401}\n")


CASES = (
    Case(
        "zstd_claims_1tib",
        ("{dir}/zstd_claims_1tib.mcap",),
        EXIT_NOTHING_USABLE,
        True,
        "zstd chunk claiming 2^40 bytes, frame without content size",
    ),
    Case(
        "zstd_bomb_4gib",
        ("{dir}/zstd_bomb_4gib.mcap",),
        EXIT_NOTHING_USABLE,
        False,
        "zstd bomb, 4 GiB of zeros, the chunk claiming 4 GiB",
    ),
    Case(
        "zstd_bomb_claims_1mib",
        ("{dir}/zstd_bomb_claims_1mib.mcap",),
        EXIT_NOTHING_USABLE,
        False,
        "zstd bomb, 4 GiB of zeros, the chunk claiming 1 MiB",
    ),
    Case(
        "zstd_bomb_claims_the_cap",
        ("{dir}/zstd_bomb_claims_the_cap.mcap",),
        EXIT_NOTHING_USABLE,
        False,
        "zstd bomb, 4 GiB of zeros, the chunk claiming the reader's cap",
    ),
    Case(
        "lz4_bomb_claims_1kib",
        ("{dir}/lz4_bomb_claims_1kib.mcap",),
        EXIT_NOTHING_USABLE,
        False,
        "lz4 bomb, 4 GiB of zeros, the chunk claiming 1 KiB",
    ),
    Case(
        "lz4_bomb_small",
        ("{dir}/lz4_bomb_small.mcap",),
        EXIT_NOTHING_USABLE,
        True,
        "lz4 bomb, 256 MiB of zeros, the chunk claiming 1 KiB",
    ),
    Case(
        "big_endian_sequence",
        ("{dir}/big_endian_sequence.mcap",),
        EXIT_NOTHING_USABLE,
        False,
        "big-endian Imu with a 2^32-1 element sequence, 20 MB",
    ),
    Case(
        "big_endian_sequence_small",
        ("{dir}/big_endian_sequence_small.mcap",),
        EXIT_NOTHING_USABLE,
        True,
        "big-endian Imu with a 2^32-1 element sequence, 1 MB",
    ),
    Case(
        "wrong_type_60000_channels",
        ("{dir}/wrong_type_60000_channels.mcap",),
        EXIT_NOTHING_USABLE,
        False,
        "60,000 channels of a wrong type on /imu/data",
    ),
    Case(
        "fallback_60000_channels",
        ("{dir}/fallback_60000_channels.mcap",),
        0,
        False,
        "60,000 big-endian Imu channels on /imu/data (general decoder)",
    ),
    Case(
        "billion_laughs",
        (str(GOOD_BAG), "--params", "{dir}/billion_laughs.params.yaml"),
        EXIT_BAD_ARGUMENTS,
        True,
        "params YAML with nested dict aliases (billion laughs)",
    ),
    Case(
        "recursive_anchor",
        (str(GOOD_BAG), "--params", "{dir}/recursive_anchor.params.yaml"),
        EXIT_BAD_ARGUMENTS,
        True,
        "params YAML with a recursive anchor",
    ),
    Case(
        "non_utf8",
        (str(GOOD_BAG), "--params", "{dir}/non_utf8.params.yaml"),
        EXIT_BAD_ARGUMENTS,
        True,
        "params YAML that is not UTF-8",
    ),
    Case(
        "big_integer",
        (str(GOOD_BAG), "--params", "{dir}/big_integer.params.yaml"),
        EXIT_BAD_ARGUMENTS,
        True,
        "params YAML with a 4,401-digit integer",
    ),
    Case(
        "params_is_mcap",
        (str(GOOD_BAG), "--params", str(GOOD_BAG)),
        EXIT_BAD_ARGUMENTS,
        True,
        "--params pointing at a .mcap",
    ),
)


def generate(folder, small: bool = False) -> list[Case]:
    """Write the corpus (only the small cases if `small`) into `folder`; return its cases."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    imu_text = _imu_text()
    write_zstd_claims_1tib(folder, imu_text)
    write_small_lz4_bomb(folder, imu_text)
    write_big_endian_sequence(folder, imu_text, payload_mb=1)
    write_params(folder)
    if not small:
        write_zstd_bombs(folder, imu_text)
        write_lz4_bomb(folder, imu_text)
        write_big_endian_sequence(folder, imu_text)
        write_many_channels(folder, imu_text)
    return [case for case in CASES if case.small or not small]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", type=Path, help="folder to write the corpus into")
    parser.add_argument("--small", action="store_true", help="only the small cases (the CI set)")
    args = parser.parse_args(argv)
    for case in generate(args.out, args.small):
        print(f"{case.name:28s} exit {case.exit_code}  {case.what}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
