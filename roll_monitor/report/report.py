"""One-page PNG report of a replayed voyage, for the bridge notice board and the ROS engineer.

Data preparation (`prepare`, pure numpy, tested) is kept apart from drawing (`draw`, matplotlib
Agg). Panels, all against time from the bag start except (b):

(a) roll φ(t) in degrees, the engine's level crossings and refined extremes, and the mean level
    (static list) it tracked;
(b) the decrement points (φm, D) of the decay estimate's window and the fitted line
    D(φm) = D1 + D2·φm (Tan Seng Gie & Minkenberg 1977; docs/method.md), with D at the reported amplitude;
(c) T0 ± σ and GM ± σ after each roll half cycle, coloured by the period's source
    (decay, random decrement, prior = 2 C B / √GM_ref); GM = (2 C B / T0)² (IMO A.749(18));
(d) the tuning Te/T0 against the risk bands of `resonance.*`: synchronous |Te/T0 − 1| ≤ w,
    parametric principal zone |2 Te/T0 − 1| ≤ w, i.e. Te/T0 ∈ ½(1 ± w), second zone
    |Te/T0 − 1| ≤ w (MSC.1/Circ.1228 §4.2.3), and every event raised, coloured by level.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np  # noqa: E402

from roll_monitor.core.alerts import AlertKind  # noqa: E402
from roll_monitor.core.config import ImuConfig, ResonanceConfig  # noqa: E402
from roll_monitor.core.estimation.mounting import Mounting, mounting_from_deg  # noqa: E402
from roll_monitor.core.estimation.attitude import gravity_roll_pitch, quaternion_to_rpy, quaternions_to_rpy  # noqa: E402
from roll_monitor.core.results import ERROR, OK, WARN  # noqa: E402

LEVEL_COLOURS = {OK: "#2ca02c", WARN: "#ff9f1c", ERROR: "#d62728"}
SOURCE_COLOURS = {
    "decay": "#1f77b4",
    "seaway": "#17becf",
    "random_decrement": "#9467bd",
    "prior": "#7f7f7f",
    "none": "#bbbbbb",
}
SOURCE_LABELS = {
    "decay": "decay",
    "seaway": "seaway",
    "random_decrement": "random decrement",
    "prior": "prior from C, GM_ref",
    "none": "none",
}
KIND_MARKERS = {
    AlertKind.SYNCHRONOUS_RISK: "s",
    AlertKind.PARAMETRIC_RISK: "D",
    AlertKind.PARAMETRIC_ONSET: "*",
    AlertKind.ROLL_LIMIT: "^",
    AlertKind.LOW_GM: "v",
    AlertKind.GM_LOSS: "v",
    AlertKind.GM_CHANGE: "v",
    AlertKind.ENCOUNTER_CHECK: "x",
    AlertKind.MOUNTING_CHECK: "x",
    AlertKind.INPUT: "x",
}
MAX_PLOT_POINTS = 40000  # longer roll traces are drawn as a min/max envelope per bucket
MAX_LISTED_EVENTS = 14


@dataclass(frozen=True)
class ReportEvent:
    time_s: float  # from the bag start
    kind: AlertKind
    level: int
    message: str
    roll_amplitude_deg: float | None  # amplitude of the last half cycle completed by then


@dataclass
class ReportData:
    """Everything the figure shows, in plotting units (s from the bag start, deg)."""

    headline: str
    roll_t_s: np.ndarray
    roll_deg: np.ndarray
    crossing_t_s: np.ndarray
    crossing_deg: np.ndarray  # the mean level at each crossing
    extreme_t_s: np.ndarray
    extreme_deg: np.ndarray  # roll at the extreme (level + excursion)
    level_deg: np.ndarray  # the mean level at each extreme
    damping_phi_deg: np.ndarray
    damping_d: np.ndarray
    damping: object | None  # snapshot.Damping of the final estimate
    t_s: np.ndarray  # end of each roll half cycle
    natural_period_s: np.ndarray  # NaN where there was none
    natural_period_std_s: np.ndarray
    period_source: list[str]
    gm_m: np.ndarray
    gm_std_m: np.ndarray
    tuning: np.ndarray  # Te/T0, NaN where either is missing
    bands: dict  # name -> (centre, warn half-width, alarm half-width) on Te/T0
    coefficient_label: str
    events: list[ReportEvent] = field(default_factory=list)


class Recorder:
    """`replay(on_record=...)` hook: keeps the (φm, D) pairs behind the latest damping estimate.
    They are taken when the estimate changes (a new HistoryPoint with a new Damping), because the
    engine's decay window moves on afterwards. Needs an engine with keep_history=True."""

    def __init__(self):
        self.damping_points = ([], [])
        self._seen = 0
        self._damping = None

    def __call__(self, engine, record):
        if len(engine.history) != self._seen:
            self._seen = len(engine.history)
            damping = engine.history[-1].damping
            if damping is not self._damping:
                self._damping = damping
                self.damping_points = engine.damping_points()


def roll_trace(imu: dict, mounting: Mounting | None = None) -> np.ndarray:
    """Roll (rad) of each IMU row of `bag.read_imu_arrays`, in the body frame (`mounting`, as the
    engine applies imu.mount_*; None: sensor aligned with the body): from the quaternion where
    there is one (the engine's ZYX convention), else from gravity, φ = atan2(f_y, f_z); NaN for
    rejected rows."""
    if mounting is None:
        mounting = Mounting()
    orientation = mounting.orientation_to_body(imu["orientation"])
    angles, status = quaternions_to_rpy(orientation)
    roll = angles[:, 0].copy()
    for i in np.flatnonzero(status != 0):  # non-unit or bad quaternions: the engine's own checks
        _, rpy = quaternion_to_rpy(*orientation[i])
        roll[i] = rpy[0] if rpy is not None else math.nan
    no_q = ~imu["has_orientation"]
    if no_q.any():
        acc = mounting.vectors_to_body(imu["linear_acceleration"][no_q])
        roll[no_q] = [gravity_roll_pitch(*a)[0] for a in acc]
    return roll


def amplitude_at(history, time_s: float) -> float | None:
    """Roll amplitude (deg) of the last half cycle that ended at or before `time_s` (absolute)."""
    ends = [point.half_cycle.t_end for point in history]
    i = int(np.searchsorted(ends, time_s, side="right")) - 1
    return None if i < 0 else math.degrees(history[i].half_cycle.amplitude)


def report_events(outcome, history) -> list[ReportEvent]:
    """The replay's events, times from the bag start, each with the roll amplitude at that moment."""
    start = outcome.start_s or 0.0
    return [
        ReportEvent(e.time_s - start, e.kind, e.level, e.message, amplitude_at(history, e.time_s))
        for e in outcome.events
    ]


def risk_bands(config: ResonanceConfig, principal_alarm: float | None = None) -> dict:
    """Band centres and half-widths on Te/T0 from the resonance config. The principal zone
    |2 Te/T0 − 1| ≤ w is Te/T0 ∈ 0.5 (1 ± w): half-width w/2 on Te/T0. `principal_alarm` is the
    engine's (possibly Mathieu-widened) alarm half-width on |2 Te/T0 − 1|."""
    alarm = max(config.parametric_alarm_band, principal_alarm or 0.0)
    return {
        "synchronous": (1.0, config.synchronous_warn_band, config.synchronous_alarm_band),
        "parametric principal": (0.5, 0.5 * config.parametric_warn_band, 0.5 * alarm),
        "parametric 2nd zone": (1.0, config.second_zone_warn_band, config.second_zone_alarm_band),
    }


def _opt(values):
    return np.array([math.nan if v is None else float(v) for v in values], float)


def _fmt(value, digits, unit=""):
    return "n/a" if value is None else f"{value:.{digits}f}{unit}"


def _pm(value, std, unit) -> str:
    """`value ± std unit` with std to two significant digits and value to the same decimals."""
    if value is None:
        return "n/a"
    if not std:
        return f"{value:.4g} {unit}"
    decimals = max(0, 1 - int(math.floor(math.log10(abs(std)))))
    return f"{value:.{decimals}f} ± {std:.{decimals}f} {unit}"


def headline(name: str, result: dict) -> str:
    """Title line: T0 ± σ, D at its amplitude, GM ± σ and where C came from (analyze JSON fields)."""
    damping = result["damping"]
    d = "n/a" if damping is None else f"{damping['D']:.4f} at {damping['at_amplitude_deg']:.1f}°"
    return (
        f"{name}    T0 = {_pm(result['natural_period_s'], result['natural_period_std_s'], 's')} "
        f"({SOURCE_LABELS.get(result['period_source'], result['period_source'])})    D = {d}    "
        f"GM = {_pm(result['gm_m'], result['gm_std_m'], 'm')} ({_basis_word(result.get('gm_basis'))})    "
        f"C = {_fmt(result['rolling_coefficient'], 3)}{_relative(result.get('rolling_coefficient_relative_std'))} "
        f"({result['rolling_coefficient_source']})"
    )


def _basis_word(basis: str | None) -> str:
    return {"measured": "measured", "calibrated_reference": "calibrated reference"}.get(basis, "no GM")


def _relative(relative_std: float | None) -> str:
    return "" if relative_std is None else f" ± {100 * relative_std:.1f} %"


def _mounting(parameters: dict) -> Mounting:
    imu = ImuConfig.from_flat(parameters)
    return mounting_from_deg(imu.mount_roll_deg, imu.mount_pitch_deg, imu.mount_yaw_deg)


def gm_basis_label(basis: str | None, reference_gm_m: float | None, reference_period_s: float | None) -> str:
    """What the GM is: measured (from T0 and C), or the calibrated reference carried forward."""
    if basis == "calibrated_reference":
        return (
            f"calibrated reference, not a measurement: GM_ref {_fmt(reference_gm_m, 2)} m "
            f"× (T0_cal {_fmt(reference_period_s, 2)} s / T0)²"
        )
    return "measured" if basis == "measured" else "no GM"


def prepare(name: str, outcome, result: dict, history, damping_points, imu: dict, parameters: dict) -> ReportData:
    """Collect the figure's data. `outcome` is a replay.Replay, `result` its analyze JSON, `history`
    the engine's HistoryPoints, `damping_points` (φm rad, D) of the final decay estimate's window,
    `imu` the `read_imu_arrays` of the voyage (concatenated)."""
    start = outcome.start_s or 0.0
    cycles = [point.half_cycle for point in history]
    crossings = {}
    for hc in cycles:
        crossings.setdefault(hc.t_start, hc.level)
        crossings[hc.t_end] = hc.level
    times = np.array(sorted(crossings))
    t0 = _opt(point.natural_period_s for point in history)
    te = _opt(point.encounter_period_s for point in history)
    risk = outcome.snapshot.risk
    phi, d = damping_points
    stability = outcome.snapshot.stability
    return ReportData(
        headline=headline(name, result),
        roll_t_s=imu["t_s"] - start,
        roll_deg=np.degrees(roll_trace(imu, _mounting(parameters))),
        crossing_t_s=times - start,
        crossing_deg=np.degrees([crossings[t] for t in times]),
        extreme_t_s=np.array([hc.t_extreme for hc in cycles]) - start,
        extreme_deg=np.degrees([hc.extreme + hc.level for hc in cycles]),
        level_deg=np.degrees([hc.level for hc in cycles]),
        damping_phi_deg=np.degrees(np.asarray(phi, float)),
        damping_d=np.asarray(d, float),
        damping=outcome.snapshot.damping,
        t_s=np.array([hc.t_end for hc in cycles]) - start,
        natural_period_s=t0,
        natural_period_std_s=_opt(point.natural_period_std_s for point in history),
        period_source=[point.period_source for point in history],
        gm_m=_opt(point.gm_m for point in history),
        gm_std_m=_opt(point.gm_std_m for point in history),
        tuning=te / t0,
        bands=risk_bands(
            ResonanceConfig.from_flat(parameters), risk.principal_alarm_half_width if risk is not None else None
        ),
        coefficient_label=(
            f"C = {_fmt(stability.rolling_coefficient, 3)}"
            f"{_relative(stability.rolling_coefficient_relative_std)} "
            f"({stability.rolling_coefficient_source}); GM "
            + gm_basis_label(stability.gm_basis, stability.reference_gm_m, stability.reference_period_s)
        ),
        events=report_events(outcome, history),
    )


# --- drawing -------------------------------------------------------------------------------
