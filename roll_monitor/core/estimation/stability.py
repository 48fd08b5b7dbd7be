"""Metacentric height from the natural roll period: the rolling-period test.

IMO A.749(18) / 2008 IS Code Part B 2.7 (after Weiss 1953: GM = (f B / T0)², f = 2C):

    T0 = 2 C B / √GM   →   GM = (2 C B / T0)²
    C  = 0.373 + 0.023 (B/d) − 0.043 (L/100)          (B beam, d mean draught, L waterline length, m)

Since GM ∝ T0⁻² C², relative errors add as σGM/GM = √((2 σT0/T0)² + (2 σC/C)²) (independent
errors, first order). σC/C is a parameter: ship.rolling_coefficient_relative_std for a given C,
ship.formula_coefficient_relative_std for the formula's (their defaults and sources: docs/method.md,
"Uncertainty of GM"). C calibrated once from a loading-computer GM, C = T0_cal √GM_ref / (2 B),
makes GM = GM_ref (T0_cal / T0)²: a calibrated reference, not a measurement; its σ is that of the
change against the calibration, from both periods, σGM/GM = 2 √((σT0/T0)² + (σT0_cal/T0_cal)²)
(the reference's own error is not in it).
"""

from __future__ import annotations

import math
from dataclasses import replace

from roll_monitor.core.config import ShipConfig
from roll_monitor.core.results import Stability


def imo_rolling_coefficient(beam_m: float, draught_m: float, length_m: float) -> float:
    """C = 0.373 + 0.023 (B/d) − 0.043 (L/100), IMO A.749(18)."""
    return 0.373 + 0.023 * beam_m / draught_m - 0.043 * length_m / 100.0


def gm_from_period(natural_period_s: float, beam_m: float, coefficient: float) -> float:
    """GM = (2 C B / T0)²."""
    return (2.0 * coefficient * beam_m / natural_period_s) ** 2


def period_from_gm(gm_m: float, beam_m: float, coefficient: float) -> float:
    """T0 = 2 C B / √GM."""
    return 2.0 * coefficient * beam_m / math.sqrt(gm_m)


def coefficient_from_gm(natural_period_s: float, gm_m: float, beam_m: float) -> float:
    """C = T0 √GM / (2 B): the calibration from a known GM."""
    return natural_period_s * math.sqrt(gm_m) / (2.0 * beam_m)


class RollingCoefficient:
    """Which C to use: given > calibrated once from ship.gm_reference_m > the A.749 formula,
    with its relative 1σ uncertainty."""

    def __init__(self, ship: ShipConfig):
        self.beam = ship.beam_m
        self.gm_reference = ship.gm_reference_m
        given = ship.rolling_coefficient
        self.value: float | None = None  # C
        self.relative_std: float | None = None  # σC/C, known with every C
        self.source = "none"  # "given", "calibrated", "formula" or "none"
        self.calibration_period_s: float | None = None
        if given > 0:
            self.value, self.source = given, "given"
            self.relative_std = ship.rolling_coefficient_relative_std
        elif self.beam > 0 and ship.draught_m > 0 and ship.length_m > 0:
            self.value = imo_rolling_coefficient(self.beam, ship.draught_m, ship.length_m)
            self.relative_std, self.source = ship.formula_coefficient_relative_std, "formula"
            if self.value <= 0:
                self.value, self.relative_std, self.source = None, None, "none"

    def calibrate(self, natural_period_s: float, natural_period_std_s: float) -> bool:
        """Calibrate C from the reference GM with the first measured T0 (unless C was given)."""
        if self.source in ("given", "calibrated") or self.gm_reference <= 0 or self.beam <= 0:
            return False
        self.value = coefficient_from_gm(natural_period_s, self.gm_reference, self.beam)
        self.relative_std = natural_period_std_s / natural_period_s
        self.source = "calibrated"
        self.calibration_period_s = natural_period_s
        return True

    def prior_period(self) -> float | None:
        """T0 = 2 C B / √GM_ref before any measurement (None without a reference GM or C)."""
        if self.gm_reference <= 0 or self.value is None or self.beam <= 0:
            return None
        return period_from_gm(self.gm_reference, self.beam, self.value)

    def _no_gm_reason(self) -> tuple[str, bool]:
        """Why no GM with no measured T0 or particulars: (reason, particulars_missing)."""
        if self.beam <= 0:
            return "ship.beam_m is 0 (unknown): no GM possible without the beam", True
        if self.value is None and self.gm_reference <= 0:
            return (
                "no rolling coefficient C: give ship.rolling_coefficient, or ship.draught_m and "
                "ship.length_m (A.749 formula), or ship.gm_reference_m"
            ), True
        if self.prior_period() is not None:
            return "T0 not measured yet (the prior T0 from ship.gm_reference_m gives no GM)", False
        return "T0 not measured yet", False

    def stability(self, natural_period_s: float | None, natural_period_std_s: float | None) -> Stability:
        calibrated = self.source == "calibrated"
        coefficient = Stability(
            None,
            None,
            rolling_coefficient=self.value,
            rolling_coefficient_source=self.source,
            rolling_coefficient_relative_std=self.relative_std,
            reference_gm_m=self.gm_reference if calibrated else None,
            reference_period_s=self.calibration_period_s if calibrated else None,
        )
        if natural_period_s is None or self.value is None or self.beam <= 0:
            reason, missing = self._no_gm_reason()
            return replace(coefficient, no_gm_reason=reason, particulars_missing=missing)
        gm = gm_from_period(natural_period_s, self.beam, self.value)
        basis = "calibrated_reference" if calibrated else "measured"
        if natural_period_std_s is None or self.relative_std is None:  # σT0 or σC unknown: so is σGM
            return replace(coefficient, gm_m=gm, gm_basis=basis)
        gm_std = gm * math.hypot(2 * natural_period_std_s / natural_period_s, 2 * self.relative_std)
        return replace(coefficient, gm_m=gm, gm_std_m=gm_std, gm_basis=basis)


def prior_natural_period(ship: ShipConfig) -> float | None:
    """Prior T0 = 2 C B / √GM_ref before any measurement, with the C that `RollingCoefficient`
    chooses (given, else the A.749 formula); None without GM_ref, B or a usable C."""
    return RollingCoefficient(ship).prior_period()
