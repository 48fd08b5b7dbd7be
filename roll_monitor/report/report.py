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
from itertools import pairwise
from dataclasses import dataclass, field

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from roll_monitor.core.alerts import AlertKind  # noqa: E402
from roll_monitor.core.config import ImuConfig, ResonanceConfig  # noqa: E402
from roll_monitor.core.estimation.mounting import Mounting, mounting_from_deg  # noqa: E402
from roll_monitor.core.estimation.attitude import gravity_roll_pitch, quaternion_to_rpy, quaternions_to_rpy  # noqa: E402
from roll_monitor.core.results import ERROR, LEVEL_NAMES, OK, WARN  # noqa: E402

LEVEL_COLOURS = {OK: "#2ca02c", WARN: "#ff9f1c", ERROR: "#d62728"}
SOURCE_COLOURS = {"decay": "#1f77b4", "random_decrement": "#9467bd", "prior": "#7f7f7f", "none": "#bbbbbb"}
SOURCE_LABELS = {
    "decay": "decay",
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


def _envelope(t, y):
    """At most MAX_PLOT_POINTS points: min and max per bucket, so peaks survive decimation."""
    if t.size <= MAX_PLOT_POINTS:
        return t, y
    buckets = MAX_PLOT_POINTS // 2
    edges = np.linspace(0, t.size, buckets + 1).astype(int)
    tt, yy = [], []
    for a, b in pairwise(edges):
        segment = y[a:b]
        if not np.isfinite(segment).any():
            continue
        lo, hi = a + int(np.nanargmin(segment)), a + int(np.nanargmax(segment))
        for i in sorted((lo, hi)):
            tt.append(t[i])
            yy.append(y[i])
    return np.array(tt), np.array(yy)


def _time_scale(duration_s: float):
    if duration_s > 6 * 3600:
        return 3600.0, "h"
    if duration_s > 1200:
        return 60.0, "min"
    return 1.0, "s"


def _shown(events):
    """Events drawn and listed: all but the OK notes on inputs (e.g. "C calibrated")."""
    return [e for e in events if not (e.kind is AlertKind.INPUT and e.level == OK)]


def _event_lines(ax, events, scale):
    for event in _shown(events):
        ax.axvline(
            event.time_s / scale,
            color=LEVEL_COLOURS.get(event.level, "k"),
            lw=1.4 if event.level else 0.9,
            ls="-" if event.level else ":",
            alpha=0.75,
            zorder=1,
        )


def _by_source(ax, t, value, std, sources, scale):
    """Value ± σ, one colour per period source; segments break where the source changes."""
    sources = np.array(sources)
    labelled = False
    for source in dict.fromkeys(sources):
        mask = (sources == source) & np.isfinite(value)
        if not mask.any():
            continue
        colour = SOURCE_COLOURS.get(source, "k")
        y = np.where(mask, value, np.nan)
        ax.plot(
            t / scale,
            y,
            color=colour,
            lw=1.8,
            ls="--" if source == "prior" else "-",
            marker="." if mask.sum() < 60 else None,
            ms=4,
            label=SOURCE_LABELS.get(source, source),
        )
        s = np.where(np.isfinite(std), std, 0.0)
        band = mask & (s > 0)
        ax.fill_between(
            t / scale,
            value - s,
            value + s,
            where=band,
            color=colour,
            alpha=0.25,
            lw=0,
            label="±σ" if band.any() and not labelled else None,
        )
        labelled |= bool(band.any())


def _roll_panel(ax, data, scale):
    t, y = _envelope(data.roll_t_s, data.roll_deg)
    ax.plot(t / scale, y, color="#1f4e9c", lw=0.7, label="roll φ")
    ax.plot(data.extreme_t_s / scale, data.level_deg, color="k", lw=1.3, ls="--", label="mean level (list)")
    ax.plot(
        data.crossing_t_s / scale,
        data.crossing_deg,
        "o",
        mfc="white",
        mec="k",
        ms=4,
        mew=0.9,
        label="level crossings",
        zorder=4,
    )
    ax.plot(data.extreme_t_s / scale, data.extreme_deg, "o", color="#e377c2", ms=3.5, label="extremes", zorder=4)
    ax.set_ylabel("roll φ (deg)")
    ax.legend(loc="upper left", fontsize=8, ncol=4, framealpha=0.9)


def _decrement_panel(ax, data):
    damping = data.damping
    if data.damping_d.size:
        ax.plot(
            data.damping_phi_deg,
            data.damping_d,
            "o",
            color="#1f77b4",
            ms=5,
            alpha=0.8,
            label="pairs of successive extremes",
        )
    if damping is not None:
        span = np.concatenate([data.damping_phi_deg, [math.degrees(damping.at_amplitude_rad)]])
        lo, hi = max(0.0, span.min() * 0.8), span.max() * 1.1
        phi = np.linspace(lo, hi, 50)
        ax.plot(
            phi,
            damping.D1 + damping.D2_per_rad * np.radians(phi),
            color="#d62728",
            lw=2,
            label=f"fit D = {damping.D1:.4f} + {damping.D2_per_rad:.4f}·φ[rad]",
        )
        at = math.degrees(damping.at_amplitude_rad)
        ax.errorbar(
            [at],
            [damping.D],
            yerr=[damping.D_std],
            fmt="*",
            color="k",
            ms=14,
            capsize=4,
            label=f"D = {damping.D:.4f} ± {damping.D_std:.4f} at {at:.1f}°",
            zorder=5,
        )
        ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))
    else:
        ax.text(
            0.5,
            0.5,
            "no damping estimate\n(no free decay, no random decrement)",
            ha="center",
            va="center",
            transform=ax.transAxes,
            fontsize=10,
            color="#555555",
        )
        ax.set_xticks([])
        ax.set_yticks([])
    if damping is not None and not data.damping_d.size:
        ax.text(
            0.5,
            0.08,
            "estimate from random decrement: no per-cycle pairs",
            ha="center",
            transform=ax.transAxes,
            fontsize=8,
            color="#555555",
        )
    ax.set_xlabel("mean amplitude φm (deg)")
    ax.set_ylabel("damping D (–)")
    ax.set_title("(b) decrement fit D(φm)", fontsize=10, loc="left")
    ax.grid(alpha=0.3)
    if damping is not None or data.damping_d.size:
        ax.legend(fontsize=8, loc="best")


def _tuning_panel(ax, data, scale):
    band_colours = {"synchronous": "#ff7f0e", "parametric principal": "#7b3294", "parametric 2nd zone": "#7b3294"}
    handles = []
    for name, (centre, warn, alarm) in data.bands.items():
        colour = band_colours[name]
        hatch = "//" if name == "parametric 2nd zone" else None
        fill = hatch is None
        ax.axhspan(centre - warn, centre + warn, color=colour, alpha=0.12 if fill else 0.0, fill=fill, lw=0)
        ax.axhspan(
            centre - alarm, centre + alarm, color=colour, alpha=0.28 if fill else 0.6, fill=fill, hatch=hatch, lw=0
        )
        handles.append(
            Patch(
                facecolor=colour if fill else "none",
                edgecolor=colour,
                alpha=0.4,
                hatch=hatch,
                label=f"{name}: WARN ±{warn:.3g}, ERROR ±{alarm:.3g}",
            )
        )
    finite = np.isfinite(data.tuning)
    ax.plot(data.t_s / scale, data.tuning, color="k", lw=1.6, marker="." if finite.sum() < 60 else None, label="Te/T0")
    handles.insert(0, Line2D([], [], color="k", lw=1.6, label="Te/T0"))
    top = 1.6
    if finite.any():
        top = float(np.clip(np.nanmax(data.tuning) * 1.3, 1.6, 3.0))
    ax.set_ylim(0.0, top)
    kinds = {}
    for event in _shown(data.events):
        ax.plot(
            event.time_s / scale,
            0.92 * top,
            KIND_MARKERS.get(event.kind, "o"),
            color=LEVEL_COLOURS.get(event.level, "k"),
            ms=10 if event.kind is AlertKind.PARAMETRIC_ONSET else 7,
            mec="k",
            mew=0.5,
            zorder=6,
            clip_on=False,
        )
        kinds.setdefault(event.kind, KIND_MARKERS.get(event.kind, "o"))
    handles += [Line2D([], [], ls="", marker=m, color="#999999", mec="k", label=f"event {k}") for k, m in kinds.items()]
    handles += [
        Line2D([], [], color=c, lw=1.4, ls="-" if level else ":", label=f"{LEVEL_NAMES[level]} (event colour)")
        for level, c in LEVEL_COLOURS.items()
        if any(e.level == level for e in _shown(data.events))
    ]
    if not finite.any():
        ax.text(
            0.5,
            0.72,
            "no encounter period (no waves input, no pitch signal): tuning unknown",
            ha="center",
            transform=ax.transAxes,
            fontsize=9,
            color="#333333",
            bbox=dict(fc="white", ec="none", alpha=0.8),
        )
    ax.set_ylabel("tuning Te/T0 (–)")
    return handles


def _event_table(ax, data, scale, unit):
    ax.axis("off")
    shown = _shown(data.events)
    lines = [f"{'time ' + unit:>10}  {'level':5}  {'kind':17} {'roll amp.':>9}"]
    for e in shown[:MAX_LISTED_EVENTS]:
        amp = "–" if e.roll_amplitude_deg is None else f"{e.roll_amplitude_deg:.1f}°"
        lines.append(f"{e.time_s / scale:10.1f}  {LEVEL_NAMES.get(e.level, e.level):5}  {e.kind:17} {amp:>9}")
    if len(shown) > MAX_LISTED_EVENTS:
        lines.append(f"… {len(shown) - MAX_LISTED_EVENTS} more in the JSON")
    if not shown:
        lines.append("no warnings raised")
    ax.set_title("events (time from bag start, roll amplitude then)", fontsize=10, loc="left")
    ax.text(0.0, 1.0, "\n".join(lines), va="top", ha="left", family="monospace", fontsize=8.5, transform=ax.transAxes)


def draw(data: ReportData, path) -> None:
    """Write the report figure to `path` (PNG, 16 x 11 in at 100 dpi)."""
    duration = max(float(data.roll_t_s[-1]) if data.roll_t_s.size else 0.0, 1e-9)
    scale, unit = _time_scale(duration)
    fig = plt.figure(figsize=(16, 11), dpi=100)
    outer = fig.add_gridspec(
        1, 2, width_ratios=(2.5, 1.0), left=0.055, right=0.985, top=0.925, bottom=0.06, wspace=0.16
    )
    left = outer[0].subgridspec(4, 1, height_ratios=(1.25, 1, 1, 1.1), hspace=0.28)
    right = outer[1].subgridspec(3, 1, height_ratios=(1.35, 0.85, 0.8), hspace=0.3)
    ax_roll = fig.add_subplot(left[0])
    ax_t0 = fig.add_subplot(left[1], sharex=ax_roll)
    ax_gm = fig.add_subplot(left[2], sharex=ax_roll)
    ax_tune = fig.add_subplot(left[3], sharex=ax_roll)
    ax_fit = fig.add_subplot(right[0])
    ax_legend = fig.add_subplot(right[1])
    ax_table = fig.add_subplot(right[2])

    _roll_panel(ax_roll, data, scale)
    ax_roll.set_title("(a) roll, level crossings and extremes", fontsize=10, loc="left")
    _by_source(ax_t0, data.t_s, data.natural_period_s, data.natural_period_std_s, data.period_source, scale)
    ax_t0.set_ylabel("natural period T0 (s)")
    ax_t0.set_title(
        "(c) natural roll period T0 ± σ after each half cycle, coloured by period source", fontsize=10, loc="left"
    )
    if ax_t0.get_legend_handles_labels()[0]:
        ax_t0.legend(fontsize=8, loc="upper left", ncol=4, framealpha=0.9)
    else:
        ax_t0.text(
            0.5,
            0.5,
            "no natural period yet (no complete decay, no C and GM_ref for a prior)",
            ha="center",
            va="center",
            transform=ax_t0.transAxes,
            fontsize=9,
            color="#555555",
        )
    _by_source(ax_gm, data.t_s, data.gm_m, data.gm_std_m, data.period_source, scale)
    if not np.isfinite(data.gm_m).any():
        ax_gm.text(
            0.5,
            0.5,
            "no measured GM (T0 not measured yet, or no beam / C)",
            ha="center",
            va="center",
            transform=ax_gm.transAxes,
            fontsize=9,
            color="#555555",
        )
    ax_gm.set_ylabel("GM (m)")
    ax_gm.set_title(f"    GM ± σ = (2 C B / T0)²,  {data.coefficient_label}", fontsize=10, loc="left")
    handles = _tuning_panel(ax_tune, data, scale)
    ax_tune.set_title("(d) tuning Te/T0 against the risk bands of resonance.*; events", fontsize=10, loc="left")
    ax_tune.set_xlabel(f"time from bag start ({unit})")
    for ax in (ax_roll, ax_t0, ax_gm, ax_tune):
        _event_lines(ax, data.events, scale)
        ax.grid(alpha=0.3)
        ax.set_xlim(-0.01 * duration / scale, duration / scale)
    for ax in (ax_roll, ax_t0, ax_gm):
        ax.tick_params(labelbottom=False)
    _decrement_panel(ax_fit, data)
    ax_legend.axis("off")
    ax_legend.legend(
        handles=handles,
        fontsize=8,
        loc="upper left",
        title="(d) bands (half-widths on Te/T0) and events",
        title_fontsize=9,
        alignment="left",
        frameon=False,
        borderaxespad=0.0,
        labelspacing=0.35,
    )
    _event_table(ax_table, data, scale, unit)
    fig.suptitle(data.headline, fontsize=12.5, fontweight="bold", x=0.5, y=0.975)
    fig.savefig(path)
    plt.close(fig)
