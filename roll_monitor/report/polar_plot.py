"""Polar risk diagram as masters read MSC.1/Circ.1228 and routing tools: heading around (compass,
north up, clockwise), speed radial, cells coloured by the worst resonance / surf-riding level."""

from __future__ import annotations

import math

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from roll_monitor.core.risk.advisory import Advice, Settings, State, assess_cell  # noqa: E402
from roll_monitor.core.risk.encounter import KNOT  # noqa: E402
from roll_monitor.core.results import ERROR, OK, WARN  # noqa: E402

COLOURS = ["#d9f0d3", "#fee08b", "#f46d43", "#7b3294"]  # OK, WARN, ERROR, surf-riding


def risk_grid(state: State, settings: Settings, headings_deg: np.ndarray, speeds_kn: np.ndarray) -> np.ndarray:
    """Codes 0 OK, 1 WARN, 2 ERROR (resonance), 3 surf-riding zone; shape (speeds, headings)."""
    grid = np.zeros((speeds_kn.size, headings_deg.size), dtype=int)
    for i, v in enumerate(speeds_kn):
        for j, h in enumerate(headings_deg):
            _, risk, surf = assess_cell(state, float(h), float(v), settings, 0.0)
            grid[i, j] = 3 if surf else risk.level
    return grid


def plot(path: str, state: State, advice: Advice, settings: Settings) -> None:
    """Write the polar diagram to `path` (PNG)."""
    v_max = max(settings.ship.max_speed_kn, state.speed_m_s / KNOT, 1.0)
    step_h = 2.0
    headings = np.arange(0.0, 360.0, step_h) + step_h / 2
    speeds = np.linspace(0.0, v_max, 41)[1:] - v_max / 80
    grid = risk_grid(state, settings, headings, speeds)
    theta_edges = np.radians(np.arange(0.0, 360.0 + step_h, step_h))
    r_edges = np.linspace(0.0, v_max, 41)

    fig = plt.figure(figsize=(8.5, 9.0), dpi=110)
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    ax.pcolormesh(theta_edges, r_edges, grid, cmap=ListedColormap(COLOURS), vmin=-0.5, vmax=3.5, shading="flat")
    ax.set_rlim(0.0, v_max)
    ax.set_rlabel_position(112.5)
    ax.set_xticks(np.radians(np.arange(0, 360, 30)))
    ax.set_xticklabels([f"{d:03d}°" for d in range(0, 360, 30)], fontsize=11)
    ax.tick_params(axis="y", labelsize=9)
    ax.grid(color="#555555", alpha=0.35)
    ax.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda x, _: f"{x:g} kn"))

    # Waves: an arrow from the rim at the direction they come from, towards the centre.
    beta = math.radians(state.waves_from_deg)
    ax.annotate(
        "",
        xy=(beta, 0.55 * v_max),
        xytext=(beta, 1.0 * v_max),
        arrowprops=dict(arrowstyle="-|>", color="#1f4e9c", lw=3, mutation_scale=25),
    )
    ax.text(
        beta,
        0.47 * v_max,
        "waves",
        color="#1f4e9c",
        fontsize=11,
        fontweight="bold",
        ha="center",
        va="center",
        bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.8),
    )

    def mark(option, marker, colour, label, size):
        if option is not None:
            ax.plot(
                math.radians(option.heading_deg),
                option.speed_kn,
                marker,
                color=colour,
                ms=size,
                mec="black",
                mew=1.5,
                label=f"{label}: {option.heading_deg:03.0f}° {option.speed_kn:.1f} kn",
                linestyle="none",
            )

    mark(advice.current, "o", "white", "now", 13)
    if advice.recommendation is not None and advice.recommendation is not advice.current:
        mark(advice.recommendation, "*", "#00a651", "advised", 20)
    mark(advice.proposal, "D", "#cccccc", "proposed", 11)

    level_names = {OK: "OK", WARN: "WARN", ERROR: "ERROR"}
    source = " (prior)" if state.natural_period_source == "prior" else ""
    ax.set_title(
        f"Resonance risk by heading and speed\nT0 {state.natural_period_s:.1f} s{source}, "
        f"waves {state.wave_period_s:.1f} s from {state.waves_from_deg:03.0f}° (blue arrow), "
        f"now {level_names[advice.current.level]}",
        fontsize=13,
        pad=22,
    )
    legend_patches = [
        Patch(color=COLOURS[0], label="no resonance band"),
        Patch(color=COLOURS[1], label="WARN: near a band"),
        Patch(color=COLOURS[2], label="ERROR: synchronous / parametric band"),
        Patch(color=COLOURS[3], label="surf-riding / broaching (Circ.1228)"),
    ]
    handles, _ = ax.get_legend_handles_labels()
    fig.legend(handles=legend_patches + handles, loc="lower center", ncol=2, fontsize=10, frameon=False)
    fig.subplots_adjust(bottom=0.15, top=0.87)
    fig.savefig(path)
    plt.close(fig)
