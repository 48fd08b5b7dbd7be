"""Bad arguments exit 2 with a message naming the problem, before any long work or ROS start.

The CLI contract: 0 ok, 1 nothing usable read, 2 bad arguments or parameters (one line on
stderr, never a traceback).
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from roll_monitor.core import config as params
from roll_monitor.ros.node_config import NODE_SPECS, TopicsConfig
from roll_monitor.cli import main
from roll_monitor.cli import analyze
from roll_monitor.cli import demo
from roll_monitor.cli import play

BAGS = Path(__file__).resolve().parents[1] / "bags"
BAG, PARAMS = BAGS / "harbour_decay.mcap", BAGS / "harbour_decay.params.yaml"
ADVISE = ["advise", "--natural-period", "20", "--speed-kn", "10", "--heading-deg", "0"]


def exit_code(*argv) -> int:
    with pytest.raises(SystemExit) as exit_info:
        main([*map(str, argv)])
    return exit_info.value.code


def error_line(capsys) -> str:
    """The one message line on stderr (argparse puts its usage line before it)."""
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err.strip().splitlines()[-1]


@pytest.mark.parametrize("option, path", [("--json", "/proc/x.json"), ("--report", "/proc/r.png")])
def test_analyze_unwritable_output_exits_2_before_the_replay(capsys, option, path):
    assert exit_code("analyze", BAG, "--params", PARAMS, option, path) == 2
    captured = capsys.readouterr()
    assert captured.out == ""  # no summary: the bag was not replayed
    assert captured.err.count("\n") == 1 and path in captured.err and "not written" in captured.err


def test_analyze_never_creates_a_folder_at_the_root(capsys):
    """`--json /nonexistent/x.json` once made /nonexistent as root; a missing folder below an
    existing one that is not the root is still made (`--json out/x.json` in a fresh clone)."""
    top = Path(f"/roll_monitor_test_{os.getpid()}")
    assert exit_code("analyze", BAG, "--params", PARAMS, "--json", top / "x.json") == 2
    assert "not created at the root" in error_line(capsys) and not top.exists()


def test_analyze_makes_a_missing_folder_below_an_existing_one(tmp_path):
    assert analyze._unwritable(str(tmp_path / "out" / "x.json")) is None and (tmp_path / "out").is_dir()


def test_analyze_into_a_closed_pipe_exits_141_without_a_traceback():
    """`roll-monitor analyze BAG | head`: the reader is gone before the summary is written."""
    child = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "from roll_monitor.cli import main; main()",
            "analyze",
            str(BAG),
            "--params",
            str(PARAMS),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    child.stdout.close()
    err = child.stderr.read().decode()
    assert child.wait() == 141 and "Traceback" not in err and "BrokenPipe" not in err, err


def test_analyze_json_write_failure_after_the_replay_exits_2(capsys, monkeypatch):
    """A folder that goes away during the replay: OSError at write time is a message, not a traceback."""
    monkeypatch.setattr(analyze, "_unwritable", lambda path: None)
    assert exit_code("analyze", BAG, "--params", PARAMS, "--json", "/proc/x.json", "--quiet") == 2
    assert "JSON not written: /proc/x.json" in error_line(capsys)


def test_analyze_progress_counts_by_chunk():
    """replay feeds the progress bar through progress_records (no per-record fallback)."""
    parameters, node_settings = params.load_file(PARAMS, NODE_SPECS)
    topics = {key.split(".", 1)[1]: node_settings[key] for key in TopicsConfig.specs()}
    progress = analyze._Progress("harbour_decay", quiet=True)
    outcome, engine, recorder = analyze._replay([BAG], parameters, topics, progress, want_report=False)
    assert (engine, recorder) == (None, None)
    assert progress._done >= outcome.snapshot.health.samples > 3000  # IMU plus /speed and /heading


def test_advise_wave_period_without_direction_exits_2(capsys, tmp_path):
    assert exit_code(*ADVISE, "--wave-period", "10") == 2
    assert "--wave-from-deg is needed with --wave-period" in error_line(capsys)
    waves = tmp_path / "waves.yaml"  # a wave state in the params file carries its direction
    waves.write_text("/**:\n  ros__parameters:\n    waves:\n      period_s: 9.0\n      from_deg: 200.0\n")
    assert exit_code(*ADVISE, "--params", waves) == 0
    assert "waves 9.0 s from 200°" in capsys.readouterr().out


@pytest.mark.parametrize(
    "option, value",
    [
        ("--natural-period", "1e300"),
        ("--natural-period", "1e-300"),
        ("--wave-period", "1e300"),
        ("--wave-period", "1e-300"),
        ("--speed-kn", "1e300"),
        ("--propose-speed-kn", "61"),
        ("--propose-heading-deg", "inf"),
        ("--damping", "1e300"),
    ],
)
def test_advise_out_of_range_number_exits_2(capsys, option, value):
    assert exit_code(*ADVISE, "--wave-period", "10", "--wave-from-deg", "0", option, value) == 2
    assert option in error_line(capsys)


def test_simulate_negative_seed_exits_2(capsys, tmp_path):
    assert exit_code("simulate", "harbour_decay", "--out", tmp_path / "x.mcap", "--seed", "-1") == 2
    assert "--seed: must be an integer >= 0" in error_line(capsys)
    assert not (tmp_path / "x.mcap").exists()


@pytest.mark.parametrize("content, words", [(None, "no such bag"), ("not a bag", "not an MCAP file")])
def test_play_missing_or_not_mcap_file_exits_2(capsys, tmp_path, content, words):
    path = tmp_path / "x.mcap"
    if content is not None:
        path.write_text(content)
    assert play.main([str(path)]) == 2  # before rclpy is started
    line = error_line(capsys)
    assert str(path) in line and words in line


def test_play_infinite_start_offset_exits_2(capsys):
    assert exit_code("play", BAG, "--start-offset", "inf") == 2
    assert "--start-offset: must be a finite number >= 0" in error_line(capsys)


def test_demo_domain_id_out_of_range_exits_2(capsys):
    assert exit_code("demo", "--domain-id", "500", "--no-report") == 2
    assert "--domain-id: must be 0 to 232" in error_line(capsys)


def test_demo_private_domain_is_never_the_ambient_one(monkeypatch):
    for pid in range(100):
        monkeypatch.setattr(demo.os, "getpid", lambda pid=pid: pid)
        monkeypatch.setenv("ROS_DOMAIN_ID", str(1 + pid))  # the id the pid alone would give
        assert 1 <= demo.private_domain() <= 100 and demo.private_domain() != 1 + pid
