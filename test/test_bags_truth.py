"""Every bag in bags/ replayed through the engine against its ground truth.

Truth comes from outside the engine: the simulator's `.truth.yaml` (the parameters it integrated
and the times its roll crossed 5° and 10°) and, for the real KVLCC2 test, the data README
(T0 2.54 s, D about 0.0050 at 5°, GM 5.73/68 m). Tolerances are the foundation's: T0 0.5 %,
D 10 % of the truth line D1 + D2·φ at the reported amplitude (KVLCC2: 20 % of 0.0050 at 5°),
GM 2 % when C is given, calibrated or equal to the simulator's C; random decrement 5 %.

`python test/test_bags_truth.py` prints the table bag / truth / found / events.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import pytest
import yaml

from roll_monitor.core import config as params
from roll_monitor.io.mcap_reader import read_imu_arrays
from roll_monitor.core.monitor import RollMonitor
from roll_monitor.io.replay import LEVEL_NAMES, replay, to_json
from roll_monitor.report.report import report_events, roll_trace
from roll_monitor.core.results import WARN

BAGS = Path(__file__).resolve().parents[1] / "bags"
ALL_BAGS = sorted(p.stem for p in BAGS.glob("*.mcap"))
DECAY_BAGS = ("harbour_decay", "large_ship_decay")
KVLCC2 = "kvlcc2_decay_21337"
KVLCC2_TRUTH = {"natural_period_s": 2.54, "damping_at_5_deg": 0.0050, "gm_m": 5.73 / 68}  # data README


@functools.cache
def run(stem: str):
    """(analyze JSON, replay outcome, engine history, truth dict) of one bag, replayed once per session."""
    parameters = params.load_yaml(str(BAGS / f"{stem}.params.yaml"))
    engine = RollMonitor(parameters, keep_history=True)
    outcome = replay([BAGS / f"{stem}.mcap"], parameters, engine=engine)
    truth_file = BAGS / f"{stem}.truth.yaml"
    truth = yaml.safe_load(truth_file.read_text()) if truth_file.exists() else None
    return to_json(outcome), outcome, engine.history, truth


def truth_line(truth, amplitude_deg):
    """D(φ) = D1 + D2·φ, φ in rad (the simulator's equivalent linearisation)."""
    return truth["damping_D1"] + truth["damping_D2_per_rad"] * math.radians(amplitude_deg)


def events(result, kind, min_level="WARN"):
    order = ["OK", "WARN", "ERROR"]
    return [e for e in result["events"] if e["kind"] == kind and order.index(e["level"]) >= order.index(min_level)]


def test_every_bag_has_its_truth_case():
    """No bag in bags/ escapes this module (a new bag needs its expectations here)."""
    covered = {
        *DECAY_BAGS,
        KVLCC2,
        "irregular_seaway",
        "beam_sea_synchronous",
        "head_sea_parametric",
        "quartering_sea_parametric",
    }
    assert set(ALL_BAGS) == covered
    for stem in ALL_BAGS:
        assert stem == KVLCC2 or (BAGS / f"{stem}.truth.yaml").exists()


@pytest.mark.parametrize("stem", DECAY_BAGS)
def test_simulated_decay_t0_d_gm(stem):
    result, _, _, truth = run(stem)
    assert result["period_source"] == "decay"
    assert result["natural_period_s"] == pytest.approx(truth["natural_period_s"], rel=0.005)
    damping = result["damping"]
    assert damping["D"] == pytest.approx(truth_line(truth, damping["at_amplitude_deg"]), rel=0.10)
    # GM: C given or calibrated from GM_ref, or the A.749 formula when the simulator used that very C
    same_c = result["rolling_coefficient"] == pytest.approx(truth["rolling_coefficient"], rel=1e-4)
    assert result["rolling_coefficient_source"] in ("given", "calibrated") or same_c
    assert result["gm_m"] == pytest.approx(truth["gm_m"], rel=0.02)
    assert [e for e in result["events"] if e["level"] != "OK"] == []


def test_kvlcc2_decay_t0_d_gm():
    result, _, _, _ = run(KVLCC2)
    assert result["period_source"] == "decay"
    assert result["natural_period_s"] == pytest.approx(KVLCC2_TRUTH["natural_period_s"], rel=0.005)
    assert result["damping"]["at_amplitude_deg"] == pytest.approx(5.0)
    assert result["damping"]["D"] == pytest.approx(KVLCC2_TRUTH["damping_at_5_deg"], rel=0.20)
    assert result["rolling_coefficient_source"] == "given"
    assert result["gm_m"] == pytest.approx(KVLCC2_TRUTH["gm_m"], rel=0.02)


def test_irregular_seaway_says_why_there_is_no_t0():
    """10 min of forced roll, no decay: less than the 18 min the seaway estimator needs, so no T0
    and the reason in words (the random decrement is off by default: it can lock onto the waves)."""
    result, _, _, _ = run("irregular_seaway")
    assert result["natural_period_s"] is None and result["period_source"] == "none"
    assert "min" in result["no_estimate_reason"] and "seaway" in result["no_estimate_reason"]


def test_irregular_seaway_random_decrement_t0_when_opted_in():
    """With estimation.random_decrement on: T0 from the random-decrement signature, within 5 %."""
    parameters = params.load_yaml(str(BAGS / "irregular_seaway.params.yaml"))
    parameters["estimation.random_decrement"] = True
    result = to_json(replay([BAGS / "irregular_seaway.mcap"], parameters))
    truth = yaml.safe_load((BAGS / "irregular_seaway.truth.yaml").read_text())
    assert result["period_source"] == "random_decrement"
    assert result["natural_period_s"] == pytest.approx(truth["natural_period_s"], rel=0.05)


def test_irregular_seaway_raises_no_resonance():
    """Truth T0/Te = 0.71 (Te/T0 = 1.42): outside every band; no onset in non-resonant seas."""
    result, _, _, truth = run("irregular_seaway")
    assert abs(1.0 / truth["tuning_T0_over_Te"] - 1.0) > params.defaults()["resonance.synchronous_warn_band"]
    assert events(result, "parametric_onset", "OK") == []
    assert events(result, "synchronous_risk") == [] and events(result, "parametric_risk") == []


def test_beam_sea_synchronous_risk_before_large_roll():
    result, outcome, _, truth = run("beam_sea_synchronous")
    warned = events(result, "synchronous_risk")
    assert warned, result["events"]
    assert warned[0]["time_s"] + outcome.start_s - truth["start_time_s"] < truth["first_exceeds_10_deg_time_s"]
    assert events(result, "parametric_onset", "OK") == []


@pytest.mark.parametrize("stem", ("head_sea_parametric", "quartering_sea_parametric"))
def test_parametric_risk_and_onset_before_roll_exceeds_10_deg(stem):
    result, outcome, history, truth = run(stem)
    assert events(result, "parametric_risk"), result["events"]
    onsets = [e for e in report_events(outcome, history) if e.kind == "parametric_onset" and e.level >= WARN]
    assert onsets, result["events"]
    onset_s = onsets[0].time_s + outcome.start_s  # absolute stamp
    assert onset_s - truth["start_time_s"] < truth["first_exceeds_10_deg_time_s"]
    # roll still small at onset: the engine's last half cycle and the raw trace up to then
    assert onsets[0].roll_amplitude_deg < 10.0
    imu = read_imu_arrays(BAGS / f"{stem}.mcap")
    before = imu["t_s"] <= onset_s
    assert max(abs(math.degrees(r)) for r in roll_trace(imu)[before]) < 10.0


def table() -> str:
    """Markdown table: bag, truth, what analyze found, events with the roll amplitude then."""
    rows = [
        "| bag | truth | analyze found | events (t from start, level kind, roll amplitude) |",
        "| --- | --- | --- | --- |",
    ]
    for stem in ALL_BAGS:
        result, outcome, history, truth = run(stem)
        if truth is None:
            t = KVLCC2_TRUTH
            truth_text = f"T0 {t['natural_period_s']} s, D 0.0050 at 5°, GM {t['gm_m']:.4f} m (data README)"
        else:
            at = result["damping"]["at_amplitude_deg"] if result["damping"] else 5.0
            truth_text = (
                f"T0 {truth['natural_period_s']:.3f} s, D {truth_line(truth, at):.4f} at {at:.1f}°, "
                f"GM {truth['gm_m']:.4g} m"
                + (f", Te {truth['encounter_period_s']:.2f} s" if truth["encounter_period_s"] else "")
                + (
                    f", >10° at {truth['first_exceeds_10_deg_time_s']} s"
                    if truth["first_exceeds_10_deg_time_s"]
                    else ""
                )
            )
        damping = result["damping"]
        found = (
            f"T0 {result['natural_period_s']:.3f} s ({result['period_source']}), "
            + ("D n/a" if damping is None else f"D {damping['D']:.4f} at {damping['at_amplitude_deg']:.1f}°")
            + (
                ", GM n/a"
                if result["gm_m"] is None
                else f", GM {result['gm_m']:.4g} m (C {result['rolling_coefficient_source']})"
            )
            + (
                ""
                if result["encounter_period_s"] is None
                else f", Te {result['encounter_period_s']:.2f} s ({result['encounter_source']})"
            )
        )
        listed = [
            f"{e.time_s:.1f} s {LEVEL_NAMES[e.level]} {e.kind} "
            + ("(–)" if e.roll_amplitude_deg is None else f"({e.roll_amplitude_deg:.1f}°)")
            for e in report_events(outcome, history)
            if not (e.kind == "input" and e.level == 0)
        ]
        rows.append(f"| {stem} | {truth_text} | {found} | {'; '.join(listed) or 'none'} |")
    return "\n".join(rows)


if __name__ == "__main__":
    print(table())
