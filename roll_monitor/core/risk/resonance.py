"""Resonance risk bands (synchronous, parametric) and their latched levels.

Bands (MSC.1/Circ.1228 §4.2.3; Taylan 2010, Roll Motion of Ships; docs/method.md):

- Synchronous roll, any heading: tuning Te/T0 near 1 (Circ.1228 §4.2.3.1, "TE nearly equal
  to TR"). Magnification 1/sqrt((1 - L^2)^2 + 4 D^2 L^2), L = T0/Te.
- Parametric roll, head / bow / quartering / following seas: principal zone 2 Te/T0 near 1
  (Te ~ T0/2) and second zone Te/T0 near 1 (Circ.1228 §4.2.3.2, "TE close to TR or to one
  half of TR"; IMO MSC.1/Circ.1228, 2007, Revised guidance to the master for avoiding dangerous
  situations in adverse weather and sea conditions).
  Most dangerous when the wave length is comparable to the ship length (λ ~ L).
- Danger band from the damped Mathieu equation phi'' + 2 D w0 phi' + w0^2 (1 + h cos we t) phi = 0
  (first-order averaging at we ~ 2 w0): growth only if h > 4 D, and then in
  |2 Te/T0 - 1| < sqrt((h/4)^2 - D^2); h = `resonance.gm_variation_fraction`. This band,
  computed from the measured D, widens the principal zone's alarm band when it is wider.

Circ.1228 gives no numerical band widths: the defaults below are this project's choices,
each justified in its description. A level is raised when |ratio - 1| <= half-width, and
lowered only once |ratio - 1| > half-width * (1 + `resonance.hysteresis`) has held for
`resonance.hold_periods` natural periods (roll_monitor.core.alerts.LevelLatch, on sample stamps).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from roll_monitor.core.config import ResonanceConfig
from roll_monitor.core.risk.encounter import circ1228_alpha_deg
from roll_monitor.core.alerts import Alert, AlertKind, AlertLatches
from roll_monitor.core.results import ERROR, LEVEL_NAMES, OK, WARN


def mathieu_half_width(damping: float | None, h: float) -> float | None:
    """Half-width of the damped-Mathieu principal instability band on |2 Te/T0 - 1|:
    sqrt((h/4)^2 - D^2) when h > 4 D, 0 when the damping suppresses growth, None without D."""
    if damping is None:
        return None
    excess = (h / 4.0) ** 2 - damping**2
    return math.sqrt(excess) if excess > 0.0 else 0.0


def magnification(natural_period_s: float, encounter_period_s: float, damping: float | None) -> float:
    """Synchronous roll magnification 1/sqrt((1 - L^2)^2 + 4 D^2 L^2), L = T0/Te (D unknown: 0)."""
    tuning = natural_period_s / encounter_period_s
    d = damping or 0.0
    denominator = math.hypot(1.0 - tuning**2, 2.0 * d * tuning)
    return math.inf if denominator == 0.0 else 1.0 / denominator


@dataclass(frozen=True)
class RiskAssessment:
    """Risk at one instant, without memory. Levels: `*_level` raised with the bands as given,
    `*_hold_level` with the bands widened by the hysteresis (what keeps a raised level up)."""

    natural_period_s: float | None
    natural_period_source: str  # "decay", "random_decrement", "prior", "none"
    encounter_period_s: float | None
    encounter_source: str  # "waves", "pitch", "none"
    damping: float | None
    mu_rad: float | None
    wavelength_ratio: float | None  # lambda / L
    tuning: float | None  # Te / T0
    synchronous_distance: float | None  # |Te/T0 - 1|
    principal_distance: float | None  # |2 Te/T0 - 1|
    parametric_applies: bool  # heading in the parametric sector (or unknown)
    principal_alarm_half_width: float  # max(parametric_alarm_band, Mathieu band)
    mathieu_half_width: float | None
    magnification: float | None
    synchronous_level: int
    parametric_level: int
    synchronous_hold_level: int
    parametric_hold_level: int
    notes: tuple[str, ...]

    @property
    def level(self) -> int:
        return max(self.synchronous_level, self.parametric_level)


def _band_level(distance: float | None, warn: float, alarm: float, widen: float, margin: float) -> int:
    if distance is None:
        return OK
    if distance <= alarm * widen + margin:
        return ERROR
    if distance <= warn * widen + margin:
        return WARN
    return OK


def assess(
    natural_period_s: float | None,
    encounter_period_s: float | None,
    config: ResonanceConfig,
    *,
    ship_length_m: float = 0.0,
    damping: float | None = None,
    mu_rad: float | None = None,
    wavelength_m: float | None = None,
    natural_period_source: str = "decay",
    encounter_source: str = "waves",
    margin: float = 0.0,
) -> RiskAssessment:
    """Synchronous and parametric levels for T0 and Te (s) with the bands of `config`.

    mu_rad (ITTC convention) decides whether parametric roll applies (None: unknown, assumed to
    apply). wavelength_m with ship_length_m (0 = unknown) caps the parametric level at WARN outside
    the λ/L range. `margin` is added to every half-width (the advisory's safety margin).
    """
    notes = []
    usable = (
        natural_period_s is not None
        and encounter_period_s is not None
        and math.isfinite(natural_period_s)
        and natural_period_s > 0.0
        and encounter_period_s > 0.0
        and not math.isnan(encounter_period_s)
    )
    if damping is not None and not math.isfinite(damping):
        damping = None
    h = config.gm_variation_fraction
    mathieu = mathieu_half_width(damping, h)
    principal_alarm = max(config.parametric_alarm_band, mathieu or 0.0)
    if mathieu == 0.0 and damping is not None:  # 0 only with a damping
        notes.append(f"h = {h:g} <= 4 D = {4 * damping:.3f}: no parametric growth in regular waves")
    sector = config.parametric_sector_rad
    applies = mu_rad is None or abs(math.cos(mu_rad)) >= math.cos(sector) - 1e-12
    if mu_rad is None:
        notes.append("wave direction unknown: parametric roll assumed possible")
    length = ship_length_m
    ratio_l = wavelength_m / length if wavelength_m is not None and length > 0.0 else None
    off_length = ratio_l is not None and not (config.wavelength_ratio_min <= ratio_l <= config.wavelength_ratio_max)
    if not usable:
        if natural_period_s is None:
            notes.append("no natural period")
        if encounter_period_s is None:
            notes.append("no encounter period")
        return RiskAssessment(
            natural_period_s,
            natural_period_source,
            encounter_period_s,
            encounter_source,
            damping,
            mu_rad,
            ratio_l,
            None,
            None,
            None,
            applies,
            principal_alarm,
            mathieu,
            None,
            OK,
            OK,
            OK,
            OK,
            tuple(notes),
        )
    assert natural_period_s is not None and encounter_period_s is not None  # `usable` says so
    tuning = encounter_period_s / natural_period_s  # inf when Te is infinite
    sync_distance = abs(tuning - 1.0)
    principal_distance = abs(2.0 * tuning - 1.0)
    widened = 1.0 + config.hysteresis
    levels = []
    for widen in (1.0, widened):
        sync = _band_level(sync_distance, config.synchronous_warn_band, config.synchronous_alarm_band, widen, margin)
        para = OK
        if applies:
            para = max(
                _band_level(principal_distance, config.parametric_warn_band, principal_alarm, widen, margin),
                _band_level(sync_distance, config.second_zone_warn_band, config.second_zone_alarm_band, widen, margin),
            )
            if off_length:
                para = min(para, WARN)
        levels.append((sync, para))
    if off_length and levels[0][1]:
        notes.append(f"wave length {ratio_l:.2f} L: parametric level capped at WARN")
    if natural_period_source == "prior":
        notes.append("T0 is a prior from ship.gm_reference_m, not measured")
    mag = None if math.isinf(tuning) else magnification(natural_period_s, encounter_period_s, damping)
    return RiskAssessment(
        natural_period_s,
        natural_period_source,
        encounter_period_s,
        encounter_source,
        damping,
        mu_rad,
        ratio_l,
        tuning,
        sync_distance,
        principal_distance,
        applies,
        principal_alarm,
        mathieu,
        mag,
        levels[0][0],
        levels[0][1],
        levels[1][0],
        levels[1][1],
        tuple(notes),
    )


class RiskTracker:
    """Latched synchronous_risk and parametric_risk levels (`AlertLatches`); an Alert on every change.

    Clear hold = resonance.hold_periods * T0 (the assessment's T0), so the same setting
    serves a towing-tank model and a full-scale ship. `latches` are the engine's, shared with
    its other alert kinds (a tracker of its own when not given).
    """

    def __init__(self, config: ResonanceConfig, latches: AlertLatches | None = None):
        self.hold_periods = config.hold_periods
        self.latches = latches if latches is not None else AlertLatches()
        self._hold_s = 0.0

    def update(self, time_s: float, risk: RiskAssessment) -> list[Alert]:
        if risk.natural_period_s is not None and math.isfinite(risk.natural_period_s):
            self._hold_s = self.hold_periods * risk.natural_period_s
        alerts = []
        for kind, level, hold in (
            (AlertKind.SYNCHRONOUS_RISK, risk.synchronous_level, risk.synchronous_hold_level),
            (AlertKind.PARAMETRIC_RISK, risk.parametric_level, risk.parametric_hold_level),
        ):
            alert = self.latches.update(
                kind, time_s, level, functools.partial(_describe, kind, risk), hold, self._hold_s
            )
            if alert is not None:
                alerts.append(alert)
        return alerts

    @property
    def levels(self) -> dict[AlertKind, int]:
        return {kind: self.latches.level(kind) for kind in (AlertKind.SYNCHRONOUS_RISK, AlertKind.PARAMETRIC_RISK)}


def risk_inputs(risk: RiskAssessment) -> dict:
    """The inputs behind a risk level, JSON-ready (None for unknowns, inf written as None)."""

    def finite(x):
        return x if x is not None and math.isfinite(x) else None

    return {
        "natural_period_s": risk.natural_period_s,
        "natural_period_source": risk.natural_period_source,
        "encounter_period_s": finite(risk.encounter_period_s),
        "encounter_source": risk.encounter_source,
        "tuning_te_over_t0": finite(risk.tuning),
        "damping": risk.damping,
        "mu_deg": None if risk.mu_rad is None else math.degrees(risk.mu_rad) % 360.0,
        "circ1228_alpha_deg": None if risk.mu_rad is None else circ1228_alpha_deg(risk.mu_rad),
        "wavelength_over_length": risk.wavelength_ratio,
        "principal_alarm_half_width": risk.principal_alarm_half_width,
        "mathieu_half_width": risk.mathieu_half_width,
    }


def _describe(kind: AlertKind, risk: RiskAssessment, level: int) -> tuple[str, dict]:
    return _message(kind, level, risk), risk_inputs(risk)


def _message(kind: AlertKind, level: int, risk: RiskAssessment) -> str:
    name = "synchronous" if kind is AlertKind.SYNCHRONOUS_RISK else "parametric"
    if level == OK:
        return f"{name} roll risk cleared"
    t0 = f"T0 {risk.natural_period_s:.1f} s" + (" (prior)" if risk.natural_period_source == "prior" else "")
    te = f"Te {risk.encounter_period_s:.1f} s ({risk.encounter_source})"
    if kind is AlertKind.SYNCHRONOUS_RISK:
        detail = f"Te/T0 = {risk.tuning:.2f}"
    else:
        detail = f"Te/T0 = {risk.tuning:.2f} (principal zone at 0.5, second zone at 1.0)"
    return f"{name} roll {LEVEL_NAMES[level]}: {te}, {t0}, {detail}" + "".join(f"; {n}" for n in risk.notes)
