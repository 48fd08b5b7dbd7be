"""GM with its real uncertainty: σGM/GM = √((2σT0/T0)² + (2σC/C)²) (GM = (2CB/T0)², IMO A.749(18)).

Numbers from outside the code: the closed form and a Monte Carlo of it, the f = 2C values that
IMO A.749(18) Annex 3 tabulates for coasters, the KVLCC2 model test (data/kvlcc2: true GM
5.73 m full scale, 5.73/68 m at model scale) and a cruise ship's measured period (B 36 m,
GM 1.58 m, T0 23 s; Ikeda et al. 2006).
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from roll_monitor.cli import main
from roll_monitor.core import config as params
from roll_monitor.core.config import ShipConfig
from roll_monitor.core.estimation.stability import (
    RollingCoefficient,
    coefficient_from_gm,
    gm_from_period,
    imo_rolling_coefficient,
)
from roll_monitor.io.replay import replay, to_json
from roll_monitor.report.report import headline
from roll_monitor.ros.diagnostics import stability_part

BAGS = Path(__file__).resolve().parents[1] / "bags"
KVLCC2_SCALE = 68.0
KVLCC2_GM_MODEL = 5.73 / KVLCC2_SCALE  # data/kvlcc2/README.md
A749_COASTER_F = {"empty or ballast": 0.88, "liquids 20 % of the load": 0.78, "liquids 5 % of the load": 0.73}


def analyze(tmp_path, bag, params_file=None):
    out = tmp_path / f"{bag}.json"
    args = ["analyze", str(BAGS / f"{bag}.mcap"), "--json", str(out), "--quiet"]
    with pytest.raises(SystemExit) as stop:
        main(args + ["--params", str(params_file or BAGS / f"{bag}.params.yaml")])
    assert stop.value.code == 0
    return json.loads(out.read_text())


def closed_form(gm, t0, t0_std, c_relative_std):
    return gm * math.sqrt((2 * t0_std / t0) ** 2 + (2 * c_relative_std) ** 2)


def test_sigma_gm_is_the_closed_form_and_agrees_with_a_monte_carlo():
    """B 20 m, C 0.40 ± 5 %, T0 10.0 ± 0.1 s: GM = (2·0.4·20/10)² = 2.56 m, σGM = 2.56 √(0.02² + 0.10²)."""
    coefficient = RollingCoefficient(
        ShipConfig(beam_m=20.0, rolling_coefficient=0.40, rolling_coefficient_relative_std=0.05)
    )
    s = coefficient.stability(10.0, 0.1)
    assert s.gm_m == pytest.approx(2.56)
    assert s.gm_std_m == pytest.approx(2.56 * math.hypot(0.02, 0.10), rel=1e-12)
    rng = np.random.default_rng(14)
    t0 = rng.normal(10.0, 0.1, 400_000)
    c = rng.normal(0.40, 0.05 * 0.40, 400_000)
    sampled = (2 * c * 20.0 / t0) ** 2
    assert s.gm_std_m == pytest.approx(sampled.std(), rel=0.03)  # first order holds at these σ


def test_the_defaults_follow_the_published_scatter_of_c():
    """A given C: A.749's f for the same coasters spans 0.73..0.88 with the loading, ±9 % about the
    mid value. The formula: −31 % on KVLCC2 and −8.5 % on a cruise ship; its default is not below
    the RMS of those, so neither is an outlier beyond 1.5 σ."""
    spread = (max(A749_COASTER_F.values()) - min(A749_COASTER_F.values())) / (
        max(A749_COASTER_F.values()) + min(A749_COASTER_F.values())
    )
    assert params.SPECS["ship.rolling_coefficient_relative_std"].default == pytest.approx(spread, abs=0.005)
    kvlcc2 = imo_rolling_coefficient(58.0, 20.8, 320.0) / coefficient_from_gm(20.99, 5.73, 58.0) - 1
    cruise = imo_rolling_coefficient(36.0, 8.4, 242.24) / coefficient_from_gm(23.0, 1.58, 36.0) - 1
    assert kvlcc2 == pytest.approx(-0.31, abs=0.01) and cruise == pytest.approx(-0.085, abs=0.005)
    formula_std = params.SPECS["ship.formula_coefficient_relative_std"].default
    assert formula_std >= math.sqrt((kvlcc2**2 + cruise**2) / 2)
    assert abs(kvlcc2) <= 1.5 * formula_std and abs(cruise) <= formula_std


def test_kvlcc2_gm_carries_the_uncertainty_of_c(tmp_path):
    """Before: GM = 0.084188 ± 0.000013 m, which put the true 5.73/68 m six σ away. With the given
    C's 9 % the true GM lies well within 1 σ, and σGM is the closed form of the JSON's own σT0."""
    result = analyze(tmp_path, "kvlcc2_decay_21337")
    assert result["rolling_coefficient_source"] == "given" and result["gm_basis"] == "measured"
    assert result["rolling_coefficient_relative_std"] == 0.09
    expected = closed_form(result["gm_m"], result["natural_period_s"], result["natural_period_std_s"], 0.09)
    assert result["gm_std_m"] == pytest.approx(expected, rel=1e-4)
    assert abs(result["gm_m"] - KVLCC2_GM_MODEL) < result["gm_std_m"]
    assert result["gm_std_m"] / result["gm_m"] == pytest.approx(0.18, abs=0.001)  # 2 σC/C dominates


def test_the_formula_c_no_longer_excludes_the_true_kvlcc2_gm():
    """Full scale, T0 = 20.99 s: the formula's C (0.30) gives GM 2.7 m against the true 5.73 m.
    With the old assumed 10 % the true GM was 5 σ off (a confident wrong answer); with the
    default it is within 3 σ."""
    ship = ShipConfig(beam_m=58.0, draught_m=20.8, length_m=320.0)
    s = RollingCoefficient(ship).stability(20.99, 0.01)
    assert s.rolling_coefficient_source == "formula"
    assert s.gm_m == pytest.approx(gm_from_period(20.99, 58.0, 0.2995), rel=0.002)
    assert (5.73 - s.gm_m) / s.gm_std_m < 3.0
    old = RollingCoefficient(
        ShipConfig(beam_m=58.0, draught_m=20.8, length_m=320.0, formula_coefficient_relative_std=0.10)
    ).stability(20.99, 0.01)
    assert (5.73 - old.gm_m) / old.gm_std_m > 5.0


def test_a_calibrated_c_makes_gm_a_calibrated_reference(tmp_path):
    """large_ship_decay: C from ship.gm_reference_m 2.0 m at the first T0; then GM = GM_ref (T0_cal/T0)²
    with σ from both periods, 2 √((σT0/T0)² + (σT0_cal/T0_cal)²), and it says so."""
    result = analyze(tmp_path, "large_ship_decay")
    assert result["rolling_coefficient_source"] == "calibrated"
    assert result["gm_basis"] == "calibrated_reference" and result["gm_reference_m"] == 2.0
    t0, t0_cal = result["natural_period_s"], result["gm_reference_period_s"]
    assert result["gm_m"] == pytest.approx(2.0 * (t0_cal / t0) ** 2, rel=1e-5)
    relative_cal = result["rolling_coefficient_relative_std"]  # σT0_cal / T0_cal
    assert 0 < relative_cal < 0.01
    expected = 2 * result["gm_m"] * math.hypot(result["natural_period_std_s"] / t0, relative_cal)
    assert result["gm_std_m"] == pytest.approx(expected, rel=1e-3)
    assert "calibrated reference" in headline("large_ship_decay", result)


def test_a_calibrated_reference_shows_a_loss_of_gm_against_the_calibration():
    """Calibrated at T0_cal = 15.0 ± 0.03 s on GM_ref 1.5 m; later T0 = 16.5 ± 0.05 s: GM = 1.5 (15/16.5)²
    = 1.240 m, σ from both periods (the reference's own error is not in it)."""
    coefficient = RollingCoefficient(ShipConfig(beam_m=30.0, gm_reference_m=1.5, draught_m=10.0, length_m=180.0))
    assert coefficient.calibrate(15.0, 0.03)
    s = coefficient.stability(16.5, 0.05)
    assert s.gm_m == pytest.approx(1.5 * (15.0 / 16.5) ** 2)
    assert s.gm_std_m == pytest.approx(s.gm_m * 2 * math.hypot(0.05 / 16.5, 0.03 / 15.0))
    assert (s.gm_basis, s.reference_gm_m, s.reference_period_s) == ("calibrated_reference", 1.5, 15.0)


def test_the_live_status_gives_the_same_gm_and_sigma_as_analyze():
    """harbour_decay (formula C): /diagnostics' stability carries GM ± σ, the same numbers as the JSON."""
    parameters = params.load_yaml(BAGS / "harbour_decay.params.yaml")
    outcome = replay([BAGS / "harbour_decay.mcap"], parameters)
    result = to_json(outcome)
    part = stability_part(outcome.snapshot)
    assert part.values["gm_std_m"] == pytest.approx(result["gm_std_m"], abs=1e-6)
    assert part.values["gm_basis"] == "measured" and part.values["rolling_coefficient_relative_std"] == 0.25
    assert f"GM {result['gm_m']:.2f} ± {result['gm_std_m']:.2f} m" in part.message
    # GM of 1.27 m from the formula's C: ± 2·25 % of it
    assert result["gm_std_m"] / result["gm_m"] == pytest.approx(
        math.hypot(2 * result["natural_period_std_s"] / result["natural_period_s"], 0.50), rel=1e-4
    )


def test_no_beam_warns_on_the_stability_status():
    """ship.beam_m 0: no GM possible, and the stability status says so at WARN from the start."""
    from roll_monitor.core.monitor import RollMonitor

    part = stability_part(RollMonitor().snapshot())
    assert part.level == 1 and "ship.beam_m is 0" in part.message
    assert part.values["gm_basis"] == "none" and "ship.beam_m" in part.values["no_gm_reason"]


def test_analyze_without_params_uses_the_file_beside_the_bag_or_says_gm_needs_the_particulars(tmp_path, capsys):
    """No --params: <bag>.params.yaml beside the bag is used, and stderr says so; without one,
    stderr says GM needs the ship's particulars and the JSON says why there is no GM."""
    bag = tmp_path / "coaster.mcap"
    bag.write_bytes((BAGS / "harbour_decay.mcap").read_bytes())
    out = tmp_path / "out.json"
    for beside in (False, True):
        if beside:
            (tmp_path / "coaster.params.yaml").write_text((BAGS / "harbour_decay.params.yaml").read_text())
        with pytest.raises(SystemExit) as stop:
            main(["analyze", str(bag), "--json", str(out), "--quiet"])
        assert stop.value.code == 0
        err, result = capsys.readouterr().err, json.loads(out.read_text())
        if beside:
            assert f"using {tmp_path / 'coaster.params.yaml'} beside the bag" in err, err
            truth = params.load_yaml(BAGS / "harbour_decay.params.yaml")
            coefficient = imo_rolling_coefficient(truth["ship.beam_m"], truth["ship.draught_m"], truth["ship.length_m"])
            assert result["gm_m"] == pytest.approx(
                gm_from_period(result["natural_period_s"], truth["ship.beam_m"], coefficient), rel=1e-5
            )
        else:
            assert "GM needs the ship's particulars" in err, err
            assert result["gm_m"] is None and "ship.beam_m is 0" in result["no_gm_reason"]
            assert result["natural_period_s"] == pytest.approx(8.0, rel=0.01)  # T0 needs no particulars
