"""Rolling-period GM (IMO A.749(18)) on particulars from the reference documents and the KVLCC2 data."""

import math

import pytest

from roll_monitor.core.monitor import RollMonitor
from roll_monitor.core.estimation.stability import (
    RollingCoefficient,
    coefficient_from_gm,
    gm_from_period,
    imo_rolling_coefficient,
    period_from_gm,
)
from roll_monitor.core.config import ShipConfig


def test_kvlcc2_formula_coefficient_is_far_off():
    """Data README: the A.749 formula gives C ≈ 0.30 (T0 ≈ 14.5 s) where the true C is about 0.43."""
    c = imo_rolling_coefficient(58.0, 20.8, 320.0)
    assert c == pytest.approx(0.373 + 0.023 * 58 / 20.8 - 0.043 * 3.2)
    assert c == pytest.approx(0.30, abs=0.005)
    assert period_from_gm(5.73, 58.0, c) == pytest.approx(14.5, abs=0.1)
    assert coefficient_from_gm(20.9, 5.73, 58.0) == pytest.approx(0.43, abs=0.005)


def test_cruise_ship_of_seed_002():
    """B 36 m, GM 1.58 m, T0 23 s (Fincantieri cruise ship): C = T0√GM/2B and back."""
    c = coefficient_from_gm(23.0, 1.58, 36.0)
    assert c == pytest.approx(23.0 * math.sqrt(1.58) / 72.0)
    assert c == pytest.approx(0.4016, abs=1e-3)
    assert gm_from_period(23.0, 36.0, c) == pytest.approx(1.58)
    # the formula (B 36 m, d 8.4 m, L 242.24 m) predicts 21.0 s: 9 % short of the measured 23 s
    formula = imo_rolling_coefficient(36.0, 8.4, 242.24)
    assert period_from_gm(1.58, 36.0, formula) == pytest.approx(21.04, abs=0.05)


def test_weiss_factor_for_coasters():
    """Taylan (2010), IMO A.749(18) Annex 3: Weiss GM = (f B / T0)² with f = 2C of 0.73–0.88 is (2CB/T0)²."""
    for f in (0.73, 0.78, 0.88):
        assert gm_from_period(8.0, 12.0, f / 2) == pytest.approx((f * 12.0 / 8.0) ** 2)


def test_gm_uncertainty_propagation():
    """σGM/GM = √((2σT0/T0)² + (2σC/C)²): a given C carries ship.rolling_coefficient_relative_std,
    the formula's C ship.formula_coefficient_relative_std (see test_gm_uncertainty.py)."""
    given = RollingCoefficient(ShipConfig(beam_m=30.0, rolling_coefficient=0.4, rolling_coefficient_relative_std=0.0))
    s = given.stability(12.0, 0.12)
    assert s.gm_std_m / s.gm_m == pytest.approx(0.02)  # an exact C: only the period's 2 σT0/T0
    assert s.rolling_coefficient_source == "given" and s.gm_basis == "measured"
    formula = RollingCoefficient(
        ShipConfig(beam_m=30.0, draught_m=10.0, length_m=180.0, formula_coefficient_relative_std=0.10)
    )
    s = formula.stability(12.0, 0.12)
    assert s.rolling_coefficient_source == "formula"
    assert s.gm_std_m / s.gm_m == pytest.approx(math.hypot(0.02, 0.20))


def test_calibration_from_reference_gm():
    """C = T0√GM_ref/(2B) once; a later longer period then shows the GM loss."""
    c = RollingCoefficient(ShipConfig(beam_m=30.0, gm_reference_m=1.5, draught_m=10.0, length_m=180.0))
    assert c.calibrate(15.0, 0.03)
    assert c.source == "calibrated"
    assert c.stability(15.0, 0.03).gm_m == pytest.approx(1.5)
    assert not c.calibrate(16.0, 0.03)  # once only
    assert c.stability(16.5, 0.03).gm_m == pytest.approx(1.5 * (15.0 / 16.5) ** 2)
    assert c.stability(16.5, 0.03).gm_basis == "calibrated_reference"


def test_no_beam_no_gm():
    snap = RollMonitor().snapshot()
    assert snap.stability.gm_m is None and snap.stability.gm_std_m is None
    assert snap.stability.particulars_missing and "ship.beam_m is 0" in snap.stability.no_gm_reason
    assert snap.stability.gm_basis == "none"
