"""The stability and roll-limit checks, evaluated with the risk bands; each gives a `Check`
(kind, level, message, inputs) that the engine's alert latch turns into an Alert on a change.

- low_gm: GM from the rolling period below ship.gm_minimum_m (2008 IS Code Part A 2.2.4: 0.15 m).
- gm_loss: the natural period risen more than GM_LOSS_RISE over the first measured one; with
  T0 ∝ 1/√GM (IMO A.749 rolling-period formula) a 10 % rise is a GM about 20 % down.
- gm_change: the GM-change test on the seaway window estimates (estimation.gm_change) found a
  change of T0; WARN for one window length from the change, with T0 and GM before and after.
- roll_limit: the latest roll amplitude at or above limits.roll_warn_deg / roll_alarm_deg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from roll_monitor.core.alerts import AlertKind
from roll_monitor.core.config import LimitsConfig, ResonanceConfig
from roll_monitor.core.estimation.gm_change import GmChange, gm_from_period
from roll_monitor.core.risk.encounter import encounter_periods_disagree
from roll_monitor.core.results import ERROR, OK, WARN

GM_LOSS_RISE = 0.10  # T0 rising by 10 % over its reference: GM down by about 20 %


@dataclass(frozen=True)
class Check:
    kind: AlertKind
    level: int
    message: str
    inputs: dict = field(default_factory=dict)


def low_gm(gm_m: float | None, gm_minimum_m: float, natural_period_s: float | None) -> Check | None:
    if gm_m is None:
        return None
    low = gm_m < gm_minimum_m
    return Check(
        AlertKind.LOW_GM,
        WARN if low else OK,
        f"GM {gm_m:.2f} m {'below' if low else 'back above'} the minimum {gm_minimum_m:.2f} m",
        {"gm_m": gm_m, "natural_period_s": natural_period_s},
    )


def gm_loss(natural_period_s: float | None, reference_period_s: float | None, source: str) -> Check | None:
    """Against the first measured T0 (none while T0 is only the prior)."""
    if not reference_period_s or natural_period_s is None or source == "prior":
        return None
    rise = natural_period_s / reference_period_s - 1.0
    lost = rise > GM_LOSS_RISE
    return Check(
        AlertKind.GM_LOSS,
        WARN if lost else OK,
        f"natural period {natural_period_s:.2f} s is {100 * rise:+.0f} % on {reference_period_s:.2f} s: "
        + ("GM lost (shifted cargo, water on deck, icing?)" if lost else "back to normal"),
        {"natural_period_s": natural_period_s, "reference_period_s": reference_period_s},
    )


def roll_limit(amplitude_rad: float | None, limits: LimitsConfig) -> Check | None:
    if amplitude_rad is None:
        return None
    amplitude = math.degrees(amplitude_rad)
    level = ERROR if amplitude >= limits.roll_alarm_deg else WARN if amplitude >= limits.roll_warn_deg else OK
    return Check(AlertKind.ROLL_LIMIT, level, f"roll amplitude {amplitude:.1f} deg", {"roll_amplitude_deg": amplitude})


def gm_change(change: GmChange, coefficient, beam_m: float) -> tuple[float, Check]:
    """(time, the WARN check) of a GM change: T0 before → after with σ, and GM = (2CB/T0)² with σ
    from σT0 and σC when C is known (`coefficient`: estimation.stability.RollingCoefficient)."""
    words = (
        f"T0 {change.period_before_s:.2f} ± {change.period_before_std_s:.2f} s → "
        f"{change.period_after_s:.2f} ± {change.period_after_std_s:.2f} s"
    )
    inputs = {
        "natural_period_before_s": change.period_before_s,
        "natural_period_before_std_s": change.period_before_std_s,
        "natural_period_after_s": change.period_after_s,
        "natural_period_after_std_s": change.period_after_std_s,
        "z": change.z,
    }
    if coefficient.value is not None and beam_m > 0:
        c_std = coefficient.value * (coefficient.relative_std or 0.0)
        (gm0, gm0_std), (gm1, gm1_std) = (
            gm_from_period(t, s, coefficient.value, beam_m, c_std)
            for t, s in (
                (change.period_before_s, change.period_before_std_s),
                (change.period_after_s, change.period_after_std_s),
            )
        )
        words += f", GM {gm0:.2f} ± {gm0_std:.2f} m → {gm1:.2f} ± {gm1_std:.2f} m"
        inputs.update(gm_before_m=gm0, gm_before_std_m=gm0_std, gm_after_m=gm1, gm_after_std_m=gm1_std)
    lower = change.period_after_s > change.period_before_s
    words += ": GM " + ("lower (shifted cargo, water on deck, free surface, icing?)" if lower else "higher")
    return change.time_s, Check(AlertKind.GM_CHANGE, WARN, words, inputs)


def gm_change_level(found: tuple[float, Check] | None, t: float, hold_s: float) -> Check | None:
    """The latest GM change's check while younger than `hold_s`, then OK."""
    if found is None:
        return None
    time_s, check = found
    if t - time_s < hold_s:
        return check
    return Check(AlertKind.GM_CHANGE, OK, "no GM change within the last window", {})


def mounting_check(misalignment_rad: float, disagrees: bool, imu) -> Check:
    """mounting_check from the start-up gravity check (estimation.mounting.GravityCheck): WARN when
    the mean specific force lies further than imu.gravity_tolerance_deg from the body's up axis
    (`imu`: config.ImuConfig)."""
    angle_deg = math.degrees(misalignment_rad)
    mounting = (
        f"imu.mount_roll_deg {imu.mount_roll_deg:g}, imu.mount_pitch_deg {imu.mount_pitch_deg:g}, "
        f"imu.mount_yaw_deg {imu.mount_yaw_deg:g}"
    )
    if disagrees:
        level, message = (
            WARN,
            f"IMU mounting disagrees with gravity: mean specific force {angle_deg:.0f} deg from the body's up axis "
            f"({mounting}; tolerance {imu.gravity_tolerance_deg:g} deg): roll and pitch are not the ship's. "
            "Set imu.mount_* (REP-103) or check the IMU reports +g up at rest (REP-145)",
        )
    else:
        level, message = OK, f"IMU mounting agrees with gravity within {angle_deg:.1f} deg ({mounting})"
    return Check(AlertKind.MOUNTING_CHECK, level, message, {"gravity_misalignment_deg": round(angle_deg, 3)})


def encounter_check(te_waves_s: float, te_pitch_s: float, resonance: ResonanceConfig) -> Check:
    """encounter_check: Te from the wave input against Te from pitch (WARN when they disagree by
    more than resonance.encounter_tolerance: the wave input is probably wrong)."""
    disagree = encounter_periods_disagree(te_waves_s, te_pitch_s, resonance.encounter_tolerance)
    return Check(
        AlertKind.ENCOUNTER_CHECK,
        WARN if disagree else OK,
        f"encounter period from waves {te_waves_s:.1f} s and from pitch {te_pitch_s:.1f} s "
        + ("disagree: check the wave input" if disagree else "agree again"),
        {"encounter_period_waves_s": te_waves_s, "encounter_period_pitch_s": te_pitch_s},
    )
