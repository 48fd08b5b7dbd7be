"""A glitching IMU clock must not blind the monitor (issue 12, section 1): offline replays.

The voyage is the simulator's harbour_decay (T0 8.0 s, D 0.03, 150 s at 20 Hz). Mid-voyage, at
60 s, the IMU stamps a burst of samples wrong, as a driver restarting before its clock syncs
(1970), a 32-bit time roll-over (2038), a GPS week or leap-second fault (+1 day) or a time zone
slip (-1 h) would; the samples' values stay right. The bag keeps the recorder's order (the
order of arrival), as `ros2 bag record` does. Truth is the clean voyage's replay and the
simulator's parameters: the tolerances are the decay tolerances of test_bags_truth (T0 0.5 %,
D 10 %, GM 2 %). The rule under test is core/timebase.py's vote (docs/timebase.md).
"""
from __future__ import annotations

import functools
import json

import numpy as np
import pytest

from roll_monitor.cli import main
from roll_monitor.core.timebase import TimeBaseConfig
from roll_monitor.io.bag import BagWriter
from roll_monitor.io.replay import replay, to_json
from roll_monitor.sim.simulate import load_scenario, params_document, simulate
import yaml

BURST_AT_S = 60.0
EPOCH_1970_S = 3.2
YEAR_2038_S = 2_147_483_000.0
DAY_S, HOUR_S = 86400.0, 3600.0
CONFIRM = TimeBaseConfig()


@functools.lru_cache(maxsize=None)
def voyage():
    return simulate(load_scenario("harbour_decay"))


def write_bag(path, imu_stamps):
    """The recording in arrival order (true time), each IMU sample with `imu_stamps[i]`."""
    rec = voyage()
    order = [(t, 0, "imu", i) for i, t in enumerate(rec.imu_t_s.tolist())]
    order += [(t, 1, "speed", i) for i, t in enumerate(rec.speed_t_s.tolist())]
    order += [(t, 2, "heading", i) for i, t in enumerate(rec.heading_t_s.tolist())]
    order.sort()
    with BagWriter(path) as writer:
        for _, _, kind, i in order:
            if kind == "imu":
                writer.write_imu(float(imu_stamps[i]), tuple(rec.imu_orientation_xyzw[i]),
                                 tuple(rec.imu_angular_velocity[i]), tuple(rec.imu_linear_acceleration[i]))
            elif kind == "speed":
                writer.write_speed(float(rec.speed_t_s[i]), float(rec.speed_mps[i]))
            else:
                writer.write_heading(float(rec.heading_t_s[i]), float(rec.heading_deg[i]))
    params = path.with_suffix(".params.yaml")
    params.write_text(yaml.safe_dump(params_document(rec.params)))
    return path, params


def burst_stamps(value_s, duration_s, at_s=BURST_AT_S, for_good=False):
    """The voyage's stamps with `duration_s` of samples from `at_s` on stamped from `value_s`
    (a clock step when `for_good`: every later stamp moves too). Returns (stamps, burst mask)."""
    rec = voyage()
    t = rec.imu_t_s.copy()
    start = rec.imu_t_s[0]
    burst = (t >= start + at_s) & ((t < start + at_s + duration_s) | for_good)
    t[burst] = value_s + (t[burst] - t[burst][0])
    return t, burst


def analyze(tmp_path, name, stamps):
    bag, params = write_bag(tmp_path / f"{name}.mcap", stamps)
    parameters = yaml.safe_load(params.read_text())["/**"]["ros__parameters"]
    flat = {f"ship.{k}": v for k, v in parameters["ship"].items()}
    outcome = replay([bag], flat)
    return to_json(outcome), outcome, bag, params


@functools.lru_cache(maxsize=None)
def clean_result(tmp_dir):
    from pathlib import Path
    return analyze(Path(tmp_dir), "clean", voyage().imu_t_s)[0]


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    return clean_result(str(tmp_path_factory.mktemp("clean")))


def assert_same_estimates(result, clean):
    assert result["natural_period_s"] == pytest.approx(clean["natural_period_s"], rel=0.005)
    assert result["natural_period_s"] == pytest.approx(voyage().truth["natural_period_s"], rel=0.005)
    assert result["damping"]["D"] == pytest.approx(clean["damping"]["D"], rel=0.10)
    assert result["gm_m"] == pytest.approx(clean["gm_m"], rel=0.02)
    assert result["duration_s"] == pytest.approx(clean["duration_s"], abs=0.1)
    assert all(0.0 <= e["time_s"] <= result["duration_s"] for e in result["events"]), result["events"]


RATE = 20.0
BURSTS = {"1970": lambda: EPOCH_1970_S, "2038": lambda: YEAR_2038_S,
          "+1 day": lambda: voyage().imu_t_s[0] + BURST_AT_S + DAY_S,
          "-1 h": lambda: voyage().imu_t_s[0] + BURST_AT_S - HOUR_S}


@pytest.mark.parametrize("where", BURSTS)
@pytest.mark.parametrize("duration_s", [1.0, 5.0])
def test_a_burst_of_wrong_stamps_costs_at_most_a_few_seconds(tmp_path, clean, where, duration_s):
    """1 s (shorter than confirm_s: never followed, only its own samples lost) and 5 s (followed,
    then left: confirm_s lost at each change, the samples on the burst's timeline used)."""
    stamps, burst = burst_stamps(BURSTS[where](), duration_s)
    result, outcome, _, _ = analyze(tmp_path, "burst", stamps)
    assert_same_estimates(result, clean)
    lost = result["imu_messages"] - result["samples_used"]
    if duration_s < CONFIRM.confirm_s:
        assert lost == burst.sum() and result["clock_steps"] == 0
    else:
        assert result["clock_steps"] == 2  # onto the burst's timeline and back
        assert lost <= 2 * (CONFIRM.confirm_s * RATE + 1)  # about 3 s
    assert result["rejected_fraction"] == pytest.approx(lost / result["imu_messages"], abs=1e-6)
    assert "behind" in result["rejected_reason"] or "ahead" in result["rejected_reason"]
    # The level while the stamps are wrong: an input WARN at the burst's start, on the voyage's time.
    warned = [e for e in result["events"] if e["kind"] == "input" and e["level"] == "WARN"
              and "timeline" in e["message"]]
    assert warned and abs(warned[0]["time_s"] - BURST_AT_S) <= 1.0, result["events"]
    print(f"{where:>6} {duration_s:.0f} s: lost {lost} samples ({lost / RATE:.2f} s), "
          f"T0 {result['natural_period_s']:.4f} (clean {clean['natural_period_s']:.4f}), "
          f"D {result['damping']['D']:.4f} (clean {clean['damping']['D']:.4f}), GM {result['gm_m']:.4f} "
          f"(clean {clean['gm_m']:.4f}), duration {result['duration_s']} s, steps {result['clock_steps']}")


def run_analyze(capsys, bag, params, out):
    with pytest.raises(SystemExit) as stop:
        main(["analyze", str(bag), "--params", str(params), "--json", str(out), "--quiet"])
    err = capsys.readouterr().err
    return stop.value.code, err, json.loads(out.read_text())


def test_sixty_epoch_stamped_samples_mid_voyage_are_named_and_the_rest_used(tmp_path, clean, capsys):
    """Before: every later sample rejected as a time jump, T0 from the first minute, exit 0, silent."""
    stamps, burst = burst_stamps(EPOCH_1970_S, 60 / RATE)
    assert burst.sum() == 60
    _, _, bag, params = analyze(tmp_path, "epoch60", stamps)
    code, err, result = run_analyze(capsys, bag, params, tmp_path / "out.json")
    assert code == 0
    assert_same_estimates(result, clean)
    assert result["samples_used"] == result["imu_messages"] - 60
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "warning" in lines[0] and "60 samples rejected: stamps 1.7e9 s behind the timeline" \
        in lines[0], err
    assert result["rejected_fraction"] == pytest.approx(60 / result["imu_messages"], abs=1e-6)
    assert result["rejected_fraction"] > 0.01


def test_stamps_that_go_backwards_for_good_are_followed(tmp_path, clean, capsys):
    """A clock step of -1 h at 60 s that stays (before: 5,880 of 6,000 rejected, exit 0, silent)."""
    stamps, _ = burst_stamps(voyage().imu_t_s[0] + BURST_AT_S - HOUR_S, 0.0, for_good=True)
    _, _, bag, params = analyze(tmp_path, "step", stamps)
    code, err, result = run_analyze(capsys, bag, params, tmp_path / "out.json")
    assert code == 0
    assert_same_estimates(result, clean)
    assert result["clock_steps"] == 1
    lost = result["imu_messages"] - result["samples_used"]
    assert lost <= CONFIRM.confirm_s * RATE + 1
    step = [e for e in result["events"] if "clock_step_s" in e["inputs"]]
    assert len(step) == 1 and step[0]["inputs"]["clock_step_s"] == pytest.approx(-HOUR_S, abs=1.0)
    assert step[0]["time_s"] == pytest.approx(BURST_AT_S + CONFIRM.confirm_s, abs=0.2)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "IMU clock stepped 1 time" in lines[0], err


def test_a_clean_voyage_warns_of_nothing(tmp_path, clean, capsys):
    _, _, bag, params = analyze(tmp_path, "clean2", voyage().imu_t_s)
    code, err, result = run_analyze(capsys, bag, params, tmp_path / "out.json")
    assert (code, err, result["rejected_fraction"], result["rejected_reason"], result["clock_steps"]) == \
        (0, "", 0.0, None, 0)
