"""Hostile inputs (bench/make_hostile.py, the small cases): every one ends in its documented exit
code with one line per problem on stderr and no traceback, in bounded memory; and the bounds
themselves (chunk sizes, sequence lengths, problem lines, params YAML) each checked on their own."""

import os
import struct
import sys
import zlib

import lz4.frame
import pytest
import zstandard

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "bench"))
import hostile_bench  # noqa: E402
import make_hostile  # noqa: E402

from roll_monitor.core import config as params  # noqa: E402
from roll_monitor.core import params_file  # noqa: E402
from roll_monitor.io import cdr, decompress, mcap_reader  # noqa: E402
from roll_monitor.io.bag_writer import message_definition  # noqa: E402

SMALL = [case for case in make_hostile.CASES if case.small]


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("hostile")
    make_hostile.generate(folder, small=True)
    return folder


@pytest.mark.parametrize("case", SMALL, ids=[case.name for case in SMALL])
def test_hostile_file_ends_in_its_exit_code_and_one_line_per_problem(corpus, case):
    result = hostile_bench.run_case(case, corpus)
    lines = result["stderr"].splitlines()
    assert result["exit"] == case.exit_code, result["stderr"]
    assert not result["traceback"], result["stderr"]
    assert lines and all(line.startswith("roll-monitor analyze: ") for line in lines), lines
    if case.exit_code == make_hostile.EXIT_BAD_ARGUMENTS:
        assert len(lines) == 1
    assert result["peak_rss_mb"] < hostile_bench.MAX_RSS_MB


def _records(n: int) -> bytes:
    return bytes(range(256)) * (n // 256)


def test_chunk_declaring_more_than_the_cap_is_refused_before_decompressing():
    frame = zstandard.ZstdCompressor(write_content_size=False).compress(_records(4096))
    with pytest.raises(decompress.ChunkError, match="above the 128 MiB cap"):
        decompress.chunk_records("zstd", frame, 1 << 40, 0)


@pytest.mark.parametrize("codec", ["zstd", "lz4"])
def test_frame_expanding_past_the_declared_size_is_refused(codec):
    data = bytes(64 << 20)  # 64 MiB of zeros, the chunk declaring 1 KiB
    frame = zstandard.ZstdCompressor().compress(data) if codec == "zstd" else lz4.frame.compress(data)
    with pytest.raises(decompress.ChunkError, match="expands past its declared 1,024 bytes"):
        decompress.chunk_records(codec, frame, 1024, 0)


@pytest.mark.parametrize("codec", ["zstd", "lz4", ""])
def test_honest_chunks_decompress_to_their_records_and_crc(codec):
    records = _records(300_000)
    frame = {"zstd": zstandard.ZstdCompressor(write_content_size=False).compress, "lz4": lz4.frame.compress, "": bytes}[
        codec
    ](records)
    assert decompress.chunk_records(codec, frame, len(records), zlib.crc32(records)) == records
    with pytest.raises(decompress.ChunkError, match="CRC mismatch"):
        decompress.chunk_records(codec, frame, len(records), zlib.crc32(records) ^ 1)
    with pytest.raises(decompress.ChunkError, match="expected"):
        decompress.chunk_records(codec, frame, len(records) + 1, 0)


@pytest.fixture(scope="module")
def sequence_decoder():
    """The general decoder of an Imu schema whose orientation_covariance is a sequence."""
    text = message_definition("sensor_msgs/msg/Imu").replace(
        "float64[9] orientation_covariance", "float64[] orientation_covariance", 1
    )
    return cdr.fallback_decoder("sensor_msgs/msg/Imu", text)


def _big_endian_imu(covariance_length: int, covariance: list) -> bytes:
    """A big-endian Imu of that schema: header, orientation, the sequence, the rest zero."""
    data = b"\x00\x00\x00\x00" + struct.pack(">iII", 1_700_000_000, 5, 4) + b"imu\x00"
    data += struct.pack(">4d", 0.0, 0.0, 0.0, 1.0) + struct.pack(">I", covariance_length) + bytes(4)
    return data + struct.pack(f">{len(covariance)}d", *covariance) + bytes(8 * (3 + 9 + 3 + 9))


def test_general_decoder_reads_an_honest_sequence(sequence_decoder):
    message = sequence_decoder(_big_endian_imu(2, [-1.0, 0.5]))
    assert list(message.orientation_covariance) == [-1.0, 0.5]
    assert (message.header.stamp.sec, message.orientation.w) == (1_700_000_000, 1.0)


@pytest.mark.parametrize("declared", [3 + 24, 2**32 - 1])
def test_general_decoder_refuses_a_sequence_longer_than_its_bytes(sequence_decoder, declared):
    """27 float64 need 216 bytes after the length; the message holds 200 (2 + 24 words)."""
    with pytest.raises(cdr.LengthError, match=f"orientation_covariance declares {declared:,} elements"):
        sequence_decoder(_big_endian_imu(declared, [0.0, 0.0]))


def test_general_decoder_refuses_a_message_above_the_size_cap(sequence_decoder):
    with pytest.raises(cdr.LengthError, match="above the 65,536 byte cap"):
        sequence_decoder(_big_endian_imu(2, [0.0, 0.0]) + bytes(cdr.MAX_MESSAGE_BYTES))


def test_problem_lines_are_capped_then_counted(corpus, tmp_path):
    """A file of 60 lost-channel messages: the first MAX_PROBLEM_LINES lines, then one count."""
    records = b"".join(make_hostile._message(i, i, b"\x00\x01\x00\x00") for i in range(1, 61))
    path = tmp_path / "lost.mcap"
    path.write_bytes(make_hostile._finish(records))
    problems = []
    assert list(mcap_reader.read_bag(path, problems=problems)) == []
    cap = mcap_reader.MAX_PROBLEM_LINES
    assert len(problems) == cap + 1
    assert problems[-1] == f"{60 - cap:,} more problems in this file, not shown"


@pytest.mark.parametrize(
    "text, reason",
    [
        ("a: &x {b: 1}\nroll_monitor: {ros__parameters: {ship: *x}}\n", "anchor &x"),
        ("roll_monitor:\n  ros__parameters:\n    ship: *nowhere\n", "alias *nowhere"),
        ("roll_monitor: [\n  ros__parameters\n", "not valid YAML"),
        ("roll_monitor:\n  ros__parameters:\n" + "    " + "[" * 40 + "]" * 40 + "\n", "nested more than 32"),
        (
            "roll_monitor:\n  ros__parameters:\n    ship:\n      beam_m: 1" + "0" * 500 + "\n",
            "roll_monitor.ros__parameters.ship.beam_m: a number of 501 characters",
        ),
    ],
)
def test_params_file_refusals_are_one_line(tmp_path, text, reason):
    path = tmp_path / "p.yaml"
    path.write_text(text)
    with pytest.raises(params.ParameterError) as error:
        params.load_yaml(path)
    assert reason in str(error.value) and "\n" not in str(error.value)


def test_params_file_size_cap(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("roll_monitor:\n  ros__parameters: {}\n" + "#" * params_file.MAX_BYTES + "\n")
    with pytest.raises(params.ParameterError, match="larger than 1 MiB"):
        params.load_yaml(path)


def test_honest_params_file_still_loads():
    loaded = params.load_yaml("bags/harbour_decay.params.yaml")
    assert (loaded["ship.beam_m"], loaded["ship.length_m"], loaded["ship.max_speed_kn"]) == (11.0, 60.0, 12.0)


def test_general_decoder_refuses_a_string_longer_than_its_bytes(sequence_decoder):
    data = bytearray(_big_endian_imu(2, [0.0, 0.0]))
    data[12:16] = struct.pack(">I", 2**32 - 1)  # header.frame_id's length
    with pytest.raises(cdr.LengthError, match="frame_id declares 4,294,967,295 elements"):
        sequence_decoder(bytes(data))
