"""Fleet report: each ship's GM and T0 voyage by voyage against its reference, and its warnings.

Data preparation (`prepare`, from the voyages table, tested) is kept apart from drawing (`draw`,
matplotlib Agg). One row of panels per ship, against each voyage's start time (UTC):

(a) GM ± σ of each voyage, GM = (2 C B / T0)² (IMO A.749(18)), and the loading computer's GM
    (ship.gm_reference_m) of the same voyage;
(b) T0 ± σ of each voyage, coloured by its source, and the reference T0 = 2 C B / √GM_ref that
    the loading computer's GM implies with the given or A.749 formula C;
(c) the voyages that raised a synchronous or parametric roll warning (WARN or ERROR), and those
    that failed or had no usable data, by name.

Both (a) and (b) mark the voyages with a synchronous (square) or parametric (diamond) warning at
the top of the panel. With a C calibrated from each voyage's own GM_ref, (a) shows GM tied to
that voyage's reference; a given ship.rolling_coefficient makes the voyages comparable.
Eight ships to a page: FILE.png for one page, FILE-1.png, FILE-2.png, ... for more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

SHIPS_PER_PAGE = 8
MAX_LISTED = 8
SOURCE_COLOURS = {"decay": "#1f77b4", "random_decrement": "#9467bd", "prior": "#7f7f7f", "none": "#bbbbbb"}
SOURCE_LABELS = {
    "decay": "decay",
    "random_decrement": "random decrement",
    "prior": "prior (T0 from GM_ref, not measured)",
    "none": "none",
}
REFERENCE_COLOUR = "#444444"
SYNCHRONOUS_COLOUR, PARAMETRIC_COLOUR, FAILED_COLOUR = "#ff9f1c", "#d62728", "#7f7f7f"


@dataclass
class ShipSeries:
    """One ship's voyages that have a start time, in time order (NaN where there is no value)."""

    ship: str
    start: list = field(default_factory=list)  # datetime (UTC)
    voyage: list = field(default_factory=list)
    gm_m: list = field(default_factory=list)
    gm_std_m: list = field(default_factory=list)
    gm_reference_m: list = field(default_factory=list)
    natural_period_s: list = field(default_factory=list)
    natural_period_std_s: list = field(default_factory=list)
    reference_period_s: list = field(default_factory=list)
    period_source: list = field(default_factory=list)
    synchronous: list = field(default_factory=list)  # bool per voyage
    parametric: list = field(default_factory=list)
    warned: list = field(default_factory=list)  # "voyage: synchronous, parametric" lines
    not_plotted: list = field(default_factory=list)  # "voyage: failed" or "voyage: no data" (no start time)


def _number(value) -> float:
    return math.nan if value is None else float(value)


def prepare(voyages_table) -> list[ShipSeries]:
    """Per ship (sorted by name), the series the report draws, from the voyages table."""
    columns = [
        "ship",
        "voyage",
        "status",
        "start_utc",
        "gm_m",
        "gm_std_m",
        "gm_reference_m",
        "natural_period_s",
        "natural_period_std_s",
        "reference_period_s",
        "period_source",
        "synchronous_warning",
        "parametric_warning",
    ]
    rows = voyages_table.select(columns).to_pylist() if voyages_table is not None else []
    ships: dict[str, ShipSeries] = {}
    for row in sorted(rows, key=lambda r: (r["ship"], r["start_utc"] is None, r["start_utc"] or 0, r["voyage"])):
        series = ships.setdefault(row["ship"], ShipSeries(row["ship"]))
        if row["status"] == "failed" or row["start_utc"] is None:
            series.not_plotted.append(f"{row['voyage']}: {'failed' if row['status'] == 'failed' else 'no data'}")
            continue
        series.start.append(row["start_utc"])
        series.voyage.append(row["voyage"])
        for name in (
            "gm_m",
            "gm_std_m",
            "gm_reference_m",
            "natural_period_s",
            "natural_period_std_s",
            "reference_period_s",
        ):
            getattr(series, name).append(_number(row[name]))
        series.period_source.append(row["period_source"] or "none")
        series.synchronous.append(bool(row["synchronous_warning"]))
        series.parametric.append(bool(row["parametric_warning"]))
        kinds = [
            kind
            for kind, flag in (("synchronous", row["synchronous_warning"]), ("parametric", row["parametric_warning"]))
            if flag
        ]
        if kinds:
            series.warned.append(f"{row['voyage']}: {', '.join(kinds)}")
    return [ships[name] for name in sorted(ships)]


def page_paths(path: Path, pages: int) -> list[Path]:
    path = Path(path)
    suffix = path.suffix or ".png"
    if pages <= 1:
        return [path.with_suffix(suffix)]
    return [path.with_name(f"{path.stem}-{i + 1}{suffix}") for i in range(pages)]


def _marks(axis, series: ShipSeries):
    """Squares (synchronous) and diamonds (parametric) along the top of a panel."""
    top = axis.get_xaxis_transform()
    for flags, marker, colour in (
        (series.synchronous, "s", SYNCHRONOUS_COLOUR),
        (series.parametric, "D", PARAMETRIC_COLOUR),
    ):
        times = [t for t, flag in zip(series.start, flags, strict=True) if flag]
        if times:
            axis.plot(times, [0.95] * len(times), marker, color=colour, transform=top, ms=6, clip_on=False)


def _estimates(axis, series: ShipSeries, values, errors, reference, label_reference):
    import numpy as np

    for source in dict.fromkeys(series.period_source):
        pick = [i for i, s in enumerate(series.period_source) if s == source]
        axis.errorbar(
            [series.start[i] for i in pick],
            [values[i] for i in pick],
            yerr=np.nan_to_num([errors[i] for i in pick]),
            fmt="o",
            ms=4,
            capsize=2,
            color=SOURCE_COLOURS.get(source, "#000000"),
            label=SOURCE_LABELS.get(source, source),
        )
    if any(math.isfinite(v) for v in reference):
        axis.plot(series.start, reference, "x--", color=REFERENCE_COLOUR, lw=0.8, label=label_reference)
    _marks(axis, series)
    axis.grid(alpha=0.3)
    axis.ticklabel_format(axis="y", useOffset=False)
    spread = [
        v + sign * (e if math.isfinite(e) else 0.0) for v, e in zip(values, errors, strict=True) for sign in (-1, 1)
    ]
    shown = [v for v in (*spread, *reference) if math.isfinite(v)]
    if shown:  # at least ±10 % around the values: equal values must not fill the panel with noise
        low, high = min(shown), max(shown)
        centre, half = (low + high) / 2, max((high - low) / 2 * 1.3, 0.1 * abs((low + high) / 2), 1e-3)
        axis.set_ylim(centre - half, centre + half)


def _listing(axis, series: ShipSeries):
    axis.axis("off")
    lines = [(text, PARAMETRIC_COLOUR if "parametric" in text else SYNCHRONOUS_COLOUR) for text in series.warned]
    lines += [(text, FAILED_COLOUR) for text in series.not_plotted]
    shown = lines[:MAX_LISTED]
    if len(lines) > MAX_LISTED:
        shown.append((f"… {len(lines) - MAX_LISTED} more in the voyages table", "#000000"))
    axis.text(
        0.0,
        1.0,
        "warnings" if shown else "no synchronous or parametric warning",
        va="top",
        fontsize=8,
        weight="bold",
        transform=axis.transAxes,
    )
    for i, (text, colour) in enumerate(shown):
        axis.text(0.0, 0.86 - 0.1 * i, text, va="top", fontsize=7, color=colour, transform=axis.transAxes)


def draw(ships: list[ShipSeries], path) -> list[Path]:
    """Write the report pages; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pages = [ships[i : i + SHIPS_PER_PAGE] for i in range(0, len(ships), SHIPS_PER_PAGE)] or [[]]
    paths = page_paths(path, len(pages))
    paths[0].parent.mkdir(parents=True, exist_ok=True)
    for page, target in zip(pages, paths, strict=True):
        rows = max(1, len(page))
        figure, axes = plt.subplots(
            rows, 3, figsize=(15, 2.6 * rows + 0.8), squeeze=False, gridspec_kw={"width_ratios": [5, 5, 2.4]}
        )
        figure.suptitle("roll-monitor fleet: GM and T0 per voyage against the loading computer's GM", fontsize=11)
        if not page:
            axes[0][0].text(0.5, 0.5, "no voyages in the table", ha="center", transform=axes[0][0].transAxes)
        for series, (gm_axis, t0_axis, text_axis) in zip(page, axes, strict=False):
            _estimates(gm_axis, series, series.gm_m, series.gm_std_m, series.gm_reference_m, "GM loading computer")
            gm_axis.set_ylabel(f"{series.ship}\nGM (m)")
            _estimates(
                t0_axis,
                series,
                series.natural_period_s,
                series.natural_period_std_s,
                series.reference_period_s,
                "T0 from GM_ref",
            )
            t0_axis.set_ylabel("T0 (s)")
            _listing(text_axis, series)
            for axis in (gm_axis, t0_axis):
                axis.tick_params(labelsize=7)
                axis.tick_params(axis="x", labelrotation=20)
                if not series.start:
                    axis.text(0.5, 0.5, "no voyage analysed", ha="center", transform=axis.transAxes, fontsize=8)
        handles, labels = [], []
        for axis in axes[:, :2].flat:
            for handle, label in zip(*axis.get_legend_handles_labels(), strict=True):
                if label not in labels:
                    handles.append(handle)
                    labels.append(label)
        from matplotlib.lines import Line2D

        handles += [
            Line2D([], [], marker="s", ls="", color=SYNCHRONOUS_COLOUR),
            Line2D([], [], marker="D", ls="", color=PARAMETRIC_COLOUR),
        ]
        labels += ["synchronous roll warning", "parametric roll warning"]
        figure.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
        axes[-1][0].set_xlabel("voyage start (UTC)")
        axes[-1][1].set_xlabel("voyage start (UTC)")
        figure.tight_layout(rect=(0, 0.04, 1, 0.97))
        figure.savefig(target, dpi=90)
        plt.close(figure)
    return paths


def write(voyages_table, path) -> list[Path]:
    """prepare + draw."""
    return draw(prepare(voyages_table), path)
