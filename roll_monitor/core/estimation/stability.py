"""Metacentric height from the natural roll period: the rolling-period test.

IMO A.749(18) / 2008 IS Code Part B 2.7 (Weiss 1953 in the seeds' form GM = (f B / T0)², f = 2C):

    T0 = 2 C B / √GM   →   GM = (2 C B / T0)²
    C  = 0.373 + 0.023 (B/d) − 0.043 (L/100)          (B beam, d mean draught, L waterline length, m)

Since GM ∝ T0⁻² C², relative errors add as σGM/GM = √((2 σT0/T0)² + (2 σC/C)²).
C from the formula is a statistical estimate; C calibrated once from a loading-computer GM,
C = T0 √GM_ref / (2 B), carries only the period's error at calibration.
"""
from __future__ import annotations

import math

from roll_monitor.core.config import ShipConfig
from roll_monitor.core.results import Stability

# The A.749 formula's scatter is not published with it; 10 % (1σ) is our stated assumption.
# Some hulls are far off (KVLCC2: formula 0.30, true 0.43): calibrate or give C where possible.
FORMULA_C_RELATIVE_STD = 0.10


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
    """Which C to use: given > calibrated once from ship.gm_reference_m > the A.749 formula."""

    def __init__(self, ship: ShipConfig):
        self.beam = ship.beam_m
        self.gm_reference = ship.gm_reference_m
        given = ship.rolling_coefficient
        self.value, self.relative_std, self.source = None, None, "none"
        if given > 0:
            self.value, self.relative_std, self.source = given, 0.0, "given"
        elif self.beam > 0 and ship.draught_m > 0 and ship.length_m > 0:
            self.value = imo_rolling_coefficient(self.beam, ship.draught_m, ship.length_m)
            self.relative_std, self.source = FORMULA_C_RELATIVE_STD, "formula"
            if self.value <= 0:
                self.value, self.source = None, "none"

    def calibrate(self, natural_period_s: float, natural_period_std_s: float) -> bool:
        """Calibrate C from the reference GM with the first measured T0 (unless C was given)."""
        if self.source in ("given", "calibrated") or self.gm_reference <= 0 or self.beam <= 0:
            return False
        self.value = coefficient_from_gm(natural_period_s, self.gm_reference, self.beam)
        self.relative_std = natural_period_std_s / natural_period_s
        self.source = "calibrated"
        return True

    def prior_period(self) -> float | None:
        """T0 = 2 C B / √GM_ref before any measurement (None without a reference GM or C)."""
        if self.gm_reference <= 0 or self.value is None or self.beam <= 0:
            return None
        return period_from_gm(self.gm_reference, self.beam, self.value)

    def stability(self, natural_period_s: float | None, natural_period_std_s: float | None) -> Stability:
        if natural_period_s is None or self.value is None or self.beam <= 0:
            return Stability(None, None, self.value, self.source)
        gm = gm_from_period(natural_period_s, self.beam, self.value)
        if natural_period_std_s is None:  # σT0 unknown: so is σGM
            return Stability(gm, None, self.value, self.source)
        gm_std = gm * math.hypot(2 * natural_period_std_s / natural_period_s, 2 * self.relative_std)
        return Stability(gm, gm_std, self.value, self.source)


def prior_natural_period(ship: ShipConfig) -> float | None:
    """Prior T0 = 2 C B / √GM_ref before any measurement, with the C that `RollingCoefficient`
    chooses (given, else the A.749 formula); None without GM_ref, B or a usable C."""
    return RollingCoefficient(ship).prior_period()
