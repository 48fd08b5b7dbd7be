"""The one-page report figure (matplotlib, Agg): the roll trace with its envelope, T0 and GM with
their sources and ±, the decrement and damping panel, Te/T0 on the risk bands, and the event
table, drawn from the `ReportData` that `roll_monitor.report.report.prepare` makes."""

from __future__ import annotations

import math
from itertools import pairwise

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from roll_monitor.core.alerts import AlertKind  # noqa: E402
from roll_monitor.core.results import LEVEL_NAMES, OK  # noqa: E402

from roll_monitor.report.report import (  # noqa: E402
    KIND_MARKERS,
    LEVEL_COLOURS,
    MAX_LISTED_EVENTS,
    MAX_PLOT_POINTS,
    SOURCE_COLOURS,
    SOURCE_LABELS,
    ReportData,
)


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
