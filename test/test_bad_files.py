"""`roll-monitor analyze` on damaged and unusable bags, through the CLI.

Each damage says what is wrong in one line on stderr, whatever is readable is still
analysed, and the exit code follows one rule: 0 estimates written, 1 nothing usable,
2 bad arguments (missing file, bad parameters, unknown option).
"""

import json
from pathlib import Path

import pytest
from mcap.reader import make_reader

from roll_monitor.io import bag_writer, mcap_reader, records
from roll_monitor.cli import main

REPO = Path(__file__).resolve().parent.parent
SOURCE = REPO / "bags/harbour_decay.mcap"
PARAMS = REPO / "bags/harbour_decay.params.yaml"
PREFIX = "roll-monitor analyze: "


def analyze(capsys, *arguments):
    """(exit code, stderr lines, parsed JSON or None) of one analyze run."""
    with pytest.raises(SystemExit) as stop:
        main(["analyze", *map(str, arguments), "--quiet"])
    err = capsys.readouterr().err
    # without --params, analyze names the params it uses first (tested in test_gm_uncertainty.py)
    return stop.value.code, [line for line in err.splitlines() if line and ": no --params" not in line]


def analyze_json(capsys, tmp_path, *arguments):
    out = tmp_path / "out.json"
    code, lines = analyze(capsys, *arguments, "--json", out)
    return code, lines, json.loads(out.read_text()) if out.exists() else None


def one_line(lines, *words):
    """Exactly one stderr line mentions all the words, and every line is ours."""
    assert all(line.startswith(PREFIX) for line in lines), lines
    hits = [line for line in lines if all(w in line for w in words)]
    assert len(hits) == 1, (words, lines)
    return hits[0]


@pytest.fixture(scope="module")
def chunked(tmp_path_factory):
    """harbour_decay re-written in 32 KiB chunks (so one chunk is a small part of the file)."""
    path = tmp_path_factory.mktemp("bad") / "chunked.mcap"
    with bag_writer.BagWriter(path, chunk_size=32 * 1024) as writer:
        for record in mcap_reader.read_bag(SOURCE):
            if isinstance(record, records.ImuRecord):
                writer.write_imu(
                    record.t_s, record.orientation_xyzw, record.angular_velocity, record.linear_acceleration
                )
            elif isinstance(record, records.SpeedRecord):
                writer.write_speed(record.t_s, record.speed_mps)
            elif isinstance(record, records.HeadingRecord):
                writer.write_heading(record.t_s, record.heading_deg)
    return path


def test_intact_bag_is_ok(capsys, tmp_path, chunked):
    code, lines, result = analyze_json(capsys, tmp_path, chunked, "--params", PARAMS)
    assert (code, lines) == (0, [])
    assert result["natural_period_s"] == pytest.approx(8.013, rel=0.01)  # harbour_decay truth: T0 8.013 s
    assert result["problems"] == []


def test_truncated_bag_analyses_what_precedes_the_cut(capsys, tmp_path, chunked):
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(chunked.read_bytes()[: int(chunked.stat().st_size * 0.7)])
    code, lines, result = analyze_json(capsys, tmp_path, cut, "--params", PARAMS)
    assert code == 0
    one_line(lines, "cut.mcap", "truncated")
    assert len(lines) == 1
    assert 0.6 < result["imu_messages"] / 3000 < 0.75  # harbour_decay: 3000 IMU samples
    assert result["natural_period_s"] == pytest.approx(8.013, rel=0.01)


def test_corrupt_chunk_is_skipped_and_the_rest_analysed(capsys, tmp_path, chunked):
    with open(chunked, "rb") as file:
        chunk = make_reader(file).get_summary().chunk_indexes[3]
    data = bytearray(chunked.read_bytes())
    middle = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[middle : middle + 64] = bytes(64)
    broken = tmp_path / "corrupt.mcap"
    broken.write_bytes(data)
    code, lines, result = analyze_json(capsys, tmp_path, broken, "--params", PARAMS)
    assert code == 0
    one_line(lines, "corrupt.mcap", "corrupt chunk")
    assert 2000 < result["imu_messages"] < 3000
    assert result["natural_period_s"] == pytest.approx(8.013, rel=0.01)


def test_wrong_schema_on_the_imu_topic(capsys, tmp_path):
    path = tmp_path / "wrong.mcap"
    with bag_writer.BagWriter(path, topics={"heading": "/imu/data"}) as writer:
        for i in range(100):
            writer.write_heading(1.7e9 + i, 42.0)
    code, lines = analyze(capsys, path)
    assert code == 1
    one_line(lines, "/imu/data", "std_msgs/msg/Float64", "expected sensor_msgs/msg/Imu")
    one_line(lines, "no usable IMU samples")


def test_empty_bag(capsys, tmp_path):
    path = tmp_path / "empty.mcap"
    bag_writer.BagWriter(path).close()
    code, lines = analyze(capsys, path)
    assert code == 1
    assert lines == [
        f"{PREFIX}empty.mcap: no usable IMU samples on /imu/data (the bag has no sensor_msgs/msg/Imu topic)"
    ]


def test_bag_without_imu_topic(capsys, tmp_path):
    path = tmp_path / "noimu.mcap"
    with bag_writer.BagWriter(path) as writer:
        for i in range(100):
            writer.write_speed(1.7e9 + i, 5.0)
            writer.write_heading(1.7e9 + i, 90.0)
    code, lines, result = analyze_json(capsys, tmp_path, path)
    assert code == 1
    assert lines == [
        f"{PREFIX}noimu.mcap: no usable IMU samples on /imu/data (the bag has no sensor_msgs/msg/Imu topic)"
    ]
    assert result["natural_period_s"] is None and result["imu_messages"] == 0


def test_imu_on_another_topic_is_found_with_the_option(capsys, tmp_path):
    path = tmp_path / "other.mcap"
    with bag_writer.BagWriter(path, topics={"imu": "/ship/imu"}) as writer:
        for i in range(2000):
            writer.write_imu(1.7e9 + i / 20, (0.0, 0.0, 0.0, 1.0))
    assert analyze(capsys, path)[0] == 1
    assert analyze(capsys, path, "--imu-topic", "/ship/imu") == (0, [])


@pytest.mark.parametrize(
    "content, word",
    [(b"", "not an MCAP file"), (b"\x89MCAP0\r\n", "truncated"), (b"time,roll\n0,1\n" * 20, "not an MCAP file")],
)
def test_not_an_mcap_file_is_nothing_usable(capsys, tmp_path, content, word):
    path = tmp_path / "junk.mcap"
    path.write_bytes(content)
    code, lines = analyze(capsys, path)
    assert code == 1
    one_line(lines, "junk.mcap", word)


def test_one_good_bag_among_bad_ones_is_ok(capsys, tmp_path, chunked):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not a bag")
    code, lines = analyze(capsys, junk, chunked, "--params", PARAMS)
    assert code == 0
    one_line(lines, "junk.mcap")


@pytest.mark.parametrize(
    "arguments, words",
    [
        (["{tmp}/absent.mcap"], ["absent.mcap", "no such bag"]),
        (["{tmp}"], ["no .mcap or .db3 files"]),
        (["{good}", "--params", "{tmp}/absent.yaml"], ["absent.yaml"]),
        (["{good}", "--params", "{tmp}/bad.yaml"], ["ship.beam_m"]),
    ],
)
def test_bad_arguments_exit_2(capsys, tmp_path, chunked, arguments, words):
    (tmp_path / "bad.yaml").write_text("roll_monitor:\n  ros__parameters:\n    ship:\n      beam_m: -3.0\n")
    filled = [a.format(tmp=tmp_path, good=chunked) for a in arguments]
    code, lines = analyze(capsys, *filled)
    assert code == 2
    assert len(lines) == 1
    one_line(lines, *words)


def test_huge_integer_in_params_file_exits_2(capsys, tmp_path, chunked):
    """A 400-digit integer in the params YAML: a reason and exit 2, not a traceback."""
    huge = tmp_path / "huge.yaml"
    huge.write_text("roll_monitor:\n  ros__parameters:\n    ship:\n      beam_m: 1" + "0" * 400 + "\n")
    code, lines = analyze(capsys, chunked, "--params", huge)
    assert code == 2
    one_line(lines, "ship.beam_m")


def test_unknown_option_exits_2(capsys, chunked):
    with pytest.raises(SystemExit) as stop:
        main(["analyze", str(chunked), "--no-such-option"])
    assert stop.value.code == 2
