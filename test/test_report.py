"""`roll-monitor analyze --report` and the report's data preparation (roll_monitor.report.report)."""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
import pytest

import matplotlib.image

from roll_monitor.core import config as params
from roll_monitor.core.config import ResonanceConfig
from roll_monitor.report import report
from roll_monitor.core.risk import resonance
from roll_monitor.io.mcap_reader import read_imu_arrays
from roll_monitor.cli import main
from roll_monitor.core.monitor import RollMonitor
from roll_monitor.io.replay import replay, to_json
from roll_monitor.core.results import WARN

ROOT = Path(__file__).resolve().parents[1]
BAGS = ROOT / "bags"
KVLCC2_CSV = ROOT / "data" / "kvlcc2" / "model_test_21337.csv"


def analyze(*argv) -> int:
    with pytest.raises(SystemExit) as exit_info:
        main(["analyze", *map(str, argv)])
    return exit_info.value.code


def assert_report_png(path: Path):
    """A real figure: tens of kB, 1600 x 1100 px (16 x 11 in at 100 dpi), not a blank canvas."""
    assert path.stat().st_size > 50_000
    image = matplotlib.image.imread(path)
    assert image.shape[:2] == (1100, 1600)
    assert image[..., :3].std() > 0.05


@functools.cache
def prepared(stem: str):
    """(ReportData, outcome, engine, parameters) of one bag, as analyze --report builds them."""
    parameters = params.load_yaml(str(BAGS / f"{stem}.params.yaml"))
    engine, recorder = RollMonitor(parameters, keep_history=True), report.Recorder()
    outcome = replay([BAGS / f"{stem}.mcap"], parameters, engine=engine, on_record=recorder)
    imu = read_imu_arrays(BAGS / f"{stem}.mcap")
    data = report.prepare(stem, outcome, to_json(outcome), engine.history, recorder.damping_points, imu, parameters)
    return data, outcome, engine, recorder, parameters


@pytest.mark.parametrize("stem", ("kvlcc2_decay_21337", "head_sea_parametric"))
def test_analyze_report_writes_png(tmp_path, capsys, stem):
    """A decay and a parametric bag; stderr stays silent (no progress bar when it is not a terminal)."""
    out = tmp_path / "report.png"
    assert analyze(BAGS / f"{stem}.mcap", "--params", BAGS / f"{stem}.params.yaml", "--report", out) == 0
    assert_report_png(out)
    captured = capsys.readouterr()
    assert captured.err == ""
    assert f"report                  {out}" in captured.out


def test_several_bags_one_png_each(tmp_path):
    out = tmp_path / "voyage.png"
    bags = [BAGS / "harbour_decay.mcap", BAGS / "kvlcc2_decay_21337.mcap"]
    assert analyze(*bags, "--report", out, "--quiet") == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["voyage-harbour_decay.png", "voyage-kvlcc2_decay_21337.png"]
    assert_report_png(tmp_path / "voyage-harbour_decay.png")


def test_unwritable_report_is_a_bad_argument(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert analyze(BAGS / "harbour_decay.mcap", "--report", blocker / "r.png", "--quiet") == 2
    assert "report not written" in capsys.readouterr().err


def test_roll_trace_is_the_measured_roll():
    """The plotted roll of the KVLCC2 bag is the test's phi column (data README: roll = phi)."""
    imu = read_imu_arrays(BAGS / "kvlcc2_decay_21337.mcap")
    csv = np.loadtxt(KVLCC2_CSV, delimiter=",", skiprows=1, usecols=(0, 4))
    assert len(imu["t_s"]) == len(csv)
    np.testing.assert_allclose(report.roll_trace(imu), csv[:, 1], atol=1e-6)


def test_crossings_extremes_and_tuning_are_the_engines():
    data, outcome, engine, _, _ = prepared("head_sea_parametric")
    start = outcome.start_s
    cycles = [point.half_cycle for point in engine.history]
    assert len(cycles) > 40
    edges = sorted({hc.t_start for hc in cycles} | {hc.t_end for hc in cycles})
    np.testing.assert_allclose(data.crossing_t_s, np.array(edges) - start)
    np.testing.assert_allclose(data.extreme_t_s, [hc.t_extreme - start for hc in cycles])
    np.testing.assert_allclose(data.extreme_deg, [math.degrees(hc.extreme + hc.level) for hc in cycles])
    expected = [p.encounter_period_s / p.natural_period_s for p in engine.history]
    np.testing.assert_allclose(data.tuning, expected)
    # truth: Te 11.187 s over T0 22.46 s (head_sea_parametric.truth.yaml) = 0.498
    assert np.nanmedian(data.tuning) == pytest.approx(11.186974 / 22.46, rel=0.01)


def test_decay_points_are_the_estimates():
    """The (φm, D) pairs drawn in panel (b) are those the reported D1 + D2·φ was fitted to."""
    data, outcome, _, _, _ = prepared("kvlcc2_decay_21337")
    damping = outcome.snapshot.damping
    assert data.damping_d.size >= damping.points >= 10
    d2, d1 = np.polyfit(np.radians(data.damping_phi_deg), data.damping_d, 1)
    assert d1 == pytest.approx(damping.D1, abs=3 * damping.D_std)
    assert d1 + d2 * damping.at_amplitude_rad == pytest.approx(damping.D, rel=0.05)


def test_bands_are_the_engines_bands():
    """Each WARN band edge drawn in panel (d) is where resonance.assess changes level (no damping
    given, so no Mathieu widening; wave direction unknown, so parametric roll applies)."""
    values = ResonanceConfig()
    bands = report.risk_bands(values)
    assert bands["parametric principal"][:2] == (0.5, pytest.approx(0.5 * values.parametric_warn_band))
    t0 = 20.0

    def level(kind, ratio):
        return getattr(resonance.assess(t0, t0 * ratio, values), kind)

    for name, (centre, warn, alarm) in bands.items():
        kind = "synchronous_level" if name == "synchronous" else "parametric_level"
        for side in (-1.0, 1.0):
            assert level(kind, centre + side * 0.999 * warn) == WARN, name
            assert level(kind, centre + side * 1.001 * warn) == 0, name
            assert level(kind, centre + side * 0.999 * alarm) == 2, name


def test_event_amplitudes_are_the_roll_then():
    """roll_limit WARN is raised at a half-cycle amplitude >= limits.roll_warn_deg; onset while roll is small."""
    data, _, _, _, parameters = prepared("head_sea_parametric")
    by_kind = {}
    for event in data.events:
        by_kind.setdefault((event.kind, event.level), event)
    assert by_kind[("roll_limit", WARN)].roll_amplitude_deg >= parameters["limits.roll_warn_deg"]
    onset = next(e for e in data.events if e.kind == "parametric_onset" and e.level > 0)
    assert onset.roll_amplitude_deg < 5.0  # truth: roll first exceeds 5° at 186.4 s
    assert onset.time_s < 186.4
    assert data.events[0].roll_amplitude_deg is None  # raised at the start, before any half cycle
