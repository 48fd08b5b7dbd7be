"""Natural roll period T0 and equivalent damping from roll in a seaway, over a sliding window.

Fed with time-stamped IMU-derived samples in batches, the estimator keeps a bounded ring
buffer of bin means on a uniform grid (`SeawayConfig.analysis_rate_hz`; block averaging is the
anti-alias filter) covering the last `window_s`, and on `estimate()` analyses it:

1. With an excitation proxy (the heave acceleration, i.e. the vertical specific force minus g,
   and/or pitch), the frequency response of roll against it (cross-spectral H1, Bendat &
   Piersol) is fitted by a second-order system with a slowly varying gain
   (`seaway_fit.frf_fit`): ω0 and ζ are the resonance's. The proxy carries the waves' own
   spectrum, so the ship's resonance is separated from the waves' peak physically.
2. The ratio of the roll spectrum to a proxy's spectrum (`seaway_fit.ratio_fit`): roll and proxy
   answer the same waves, so the waves' spectrum cancels and |H|² times a smooth factor is left,
   whatever the coherence (short-crested seas, pitch as the only proxy).
3. On roll alone, the roll spectrum is fitted by a resonance times a power-law sea
   (`seaway_fit.spectrum_fit`). Like the pitch response, it never gives T0 itself, alone or with
   the pitch response: it confirms a heave response or a spectral ratio, and where its sea factor
   rises steeply through the resonance (the waves' low-frequency flank) it may confirm, not
   overrule.

When the speed and the waves' directions are known (`set_encounter`), a resonance near the
frequency where the encounter folds (following and quartering seas at speed) is refused, and where
the encounter cannot fold the heave response needs no second method to confirm it.

Which method's T0 is reported, and when none is, is `seaway_rules.decide`'s. An estimate is
withheld, with its reason in plain words, whenever the data cannot tell the resonance from the
waves: no coherent excitation on both sides of the fitted resonance, the roll peak at the
proxy's peak, σ too large, two methods that disagree, too little or too small roll. T0 = 2π/ω0
with σ(T0) = T0 σ(ln ω0). D is the equivalent linear damping ratio at the observed roll level
(stochastic linearisation: D_eq = ζ + b2 √(8/π) σv / (2ω0) for quadratic damping b2 φ'|φ'|,
Roberts & Spanos 1990).

The estimator never reads a clock: time is the samples' stamps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from roll_monitor.core.estimation import seaway_fit
from roll_monitor.core.estimation.seaway_rules import SeawayEstimate, decide, no_estimate

# the gyro's roll rate is in the roll already, through the attitude filter, and a rate is iω times
# the roll in every Welch bin: the same resonance, so the fits take the roll alone
CHANNELS = ("roll", "pitch", "heave")
MIN_SEGMENTS = 3  # fewer whole Welch segments than this: no estimate
FOLD_SPREAD = math.radians(30.0)  # short-crested waves travel up to this much closer to the heading


@dataclass(frozen=True)
class SeawayConfig:
    """Parameters of the seaway estimator (SI)."""

    window_s: float = 1800.0  # analysed history: 30 min is 60 periods of a ship of T0 = 30 s
    update_period_s: float = 60.0  # `update()` estimates when this much new data has come
    min_duration_s: float = 1080.0  # no estimate on less history than this (18 min)
    analysis_rate_hz: float = 4.0  # bin rate of the ring buffer (Nyquist 2 Hz)
    period_range_s: tuple = (4.0, 35.0)  # T0 searched within this range
    segments: int = 9  # Welch segments (50 % overlap) over the window, at most
    min_segment_s: float = 300.0  # and fewer when they would be shorter: 10 periods of a ship of T0 = 30 s
    long_gap_s: float = 1.0  # Welch segments holding a gap longer than this are left out (a quarter of 4 s)
    min_coherence: float = 0.3  # a resonance needs bins with at least this γ² on both sides of it
    max_relative_std: float = 0.04  # withhold T0 when σ(T0)/T0 is larger
    max_damping_relative_std: float = 0.5  # report D only when σ(D)/D is at most this
    min_roll_std_rad: float = math.radians(0.15)  # less roll than this: nothing to analyse
    max_gap_fraction: float = 0.1  # more missing bins than this in the window: no estimate
    gain_degree: int = 1  # degree of the slowly varying complex gain of the frequency response


class SeawayEstimator:
    """Sliding-window seaway T0/D estimator; memory bounded by window_s × analysis_rate_hz."""

    def __init__(self, config: SeawayConfig = SeawayConfig()):
        self.config = config
        self._capacity = int(math.ceil(config.window_s * config.analysis_rate_hz))
        self._bins = np.full(self._capacity, -1, dtype=np.int64)  # bin index of each slot, -1 empty
        self._values = np.full((self._capacity, len(CHANNELS)), np.nan)
        self._open_bin: int | None = None  # latest bin, still open
        self._open_rows = np.empty((0, len(CHANNELS)))  # its samples so far
        self._last_estimate_bin: int | None = None
        self._encounter: tuple[float, tuple[float, ...]] | None = None  # (speed m/s, wave directions μ rad)
        self.dropped_out_of_order = 0

    def set_encounter(self, speed_m_s=None, wave_directions_rad=()) -> None:
        """Optional: the speed through the water and the directions μ the wave systems travel relative
        to the heading (ITTC: 0 following, π head), from the log and the wave input, when known.

        With the speed the estimator knows where no fold can be (below g / 4V, waves from astern):
        there the heave response may stand alone without a second method. With the directions too
        it knows where the encounter frequency folds (following and quartering seas at speed) and
        refuses a resonance near the fold; the directions never loosen a rule. speed None (the
        default, and set_encounter()) means unknown."""
        directions = tuple(
            float(mu) for mu in np.atleast_1d(np.asarray(wave_directions_rad, dtype=float)) if np.isfinite(mu)
        )
        known = speed_m_s is not None and math.isfinite(speed_m_s)
        self._encounter = (abs(float(speed_m_s)), directions) if known else None

    # ---------------------------------------------------------------- input

    def add(self, t_s, roll_rad, pitch_rad, heave_accel_m_s2) -> None:
        """Append samples (arrays or scalars; NaN where a channel is absent), stamps increasing.

        The samples of the latest bin are kept as they came until a later bin closes it, so that
        each bin's mean is one sum over all its samples: the same numbers however the samples
        were cut into calls."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        data = np.column_stack(
            [np.broadcast_to(np.asarray(v, dtype=float), t.shape) for v in (roll_rad, pitch_rad, heave_accel_m_s2)]
        )
        finite_t = np.isfinite(t)
        t, data = t[finite_t], data[finite_t]
        if t.size == 0:
            return
        bins = np.floor(t * self.config.analysis_rate_hz).astype(np.int64)
        floor = self._open_bin if self._open_bin is not None else bins[0]
        order = np.maximum.accumulate(bins)
        ok = (bins >= floor) & (bins >= order)
        self.dropped_out_of_order += int(np.count_nonzero(~ok))
        bins, data = bins[ok], data[ok]
        if bins.size == 0:
            return
        if self._open_bin is not None:
            bins = np.concatenate([np.full(len(self._open_rows), self._open_bin), bins])
            data = np.concatenate([self._open_rows, data])
        starts = np.flatnonzero(np.r_[True, np.diff(bins) != 0])
        groups = bins[starts]
        self._open_bin = int(groups[-1])
        self._open_rows = data[starts[-1] :]
        if groups.size == 1:
            return
        # every group but the last is a closed bin; only those within one window of the last matter
        closed = data[: starts[-1]]
        finite = np.isfinite(closed)
        sums = np.add.reduceat(np.where(finite, closed, 0.0), starts[:-1], axis=0)
        counts = np.add.reduceat(finite.astype(float), starts[:-1], axis=0)
        keep = groups[:-1] >= groups[-1] - self._capacity
        closed_bins = groups[:-1][keep]
        slots = closed_bins % self._capacity
        self._bins[slots] = closed_bins
        with np.errstate(invalid="ignore", divide="ignore"):
            self._values[slots] = np.where(counts[keep] > 0, sums[keep] / counts[keep], np.nan)

    def due(self) -> bool:
        """True when update_period_s of new data has come since the last estimate."""
        if self._open_bin is None:
            return False
        if self._last_estimate_bin is None:
            return True
        return (self._open_bin - self._last_estimate_bin) >= self.config.update_period_s * self.config.analysis_rate_hz

    def first_due(self, t_s) -> int | None:
        """The index i of the first stamp in t_s after whose add() (with the samples before it) an
        estimate would be due, None if none: due() depends only on the latest bin, which add()
        advances to the largest bin seen."""
        t = np.asarray(t_s, dtype=float)
        with np.errstate(invalid="ignore"):
            bins = np.where(np.isfinite(t), np.floor(t * self.config.analysis_rate_hz), -np.inf)
        latest = np.maximum.accumulate(bins)
        if self._open_bin is not None:
            latest = np.maximum(latest, self._open_bin)
        if self._last_estimate_bin is None:
            due = np.isfinite(latest)
        else:
            due = latest - self._last_estimate_bin >= self.config.update_period_s * self.config.analysis_rate_hz
        return int(np.argmax(due)) if due.size and due.any() else None

    def update(self, t_s, roll_rad, pitch_rad, heave_accel_m_s2) -> SeawayEstimate | None:
        """add(), then estimate() if due(); None when not due."""
        self.add(t_s, roll_rad, pitch_rad, heave_accel_m_s2)
        return self.estimate() if self.due() else None

    # ---------------------------------------------------------------- analysis

    def _window(self):
        """(t, values) of the closed bins of the last window_s, on a uniform grid (NaN where missing)."""
        if self._open_bin is None:
            return None, None
        last = self._open_bin - 1
        first = last - self._capacity + 1
        idx = np.arange(first, last + 1)
        slots = idx % self._capacity
        present = self._bins[slots] == idx
        if not np.any(present):
            return None, None
        start = int(np.argmax(present))
        idx, slots, present = idx[start:], slots[start:], present[start:]
        values = np.where(present[:, None], self._values[slots], np.nan)
        return (idx + 0.5) / self.config.analysis_rate_hz, values

    def estimate(self) -> SeawayEstimate:
        """Analyse the current window (see the module docstring)."""
        cfg = self.config
        self._last_estimate_bin = self._open_bin
        t, values = self._window()
        if t is None:
            return no_estimate("no samples in the window", None, None)
        start, end = float(t[0]), float(t[-1])
        span = end - start
        if span < cfg.min_duration_s:
            return no_estimate(
                f"only {span / 60:.0f} min of roll in the window; a seaway estimate needs "
                f"{cfg.min_duration_s / 60:.0f} min",
                start,
                end,
            )
        roll = values[:, 0]
        if np.mean(~np.isfinite(roll)) > cfg.max_gap_fraction:
            return no_estimate(_missing_roll(roll, cfg.analysis_rate_hz), start, end)
        used = [i for i in range(len(CHANNELS)) if np.mean(~np.isfinite(values[:, i])) <= cfg.max_gap_fraction]
        channels = {CHANNELS[i]: _fill(values[:, i]) for i in used}
        roll = channels["roll"]
        roll_std = float(np.std(roll))
        if roll_std < cfg.min_roll_std_rad:
            return no_estimate(
                f"roll σ {math.degrees(roll_std):.2f}° is below {math.degrees(cfg.min_roll_std_rad):.2f}°: "
                "too little roll to see the resonance",
                start,
                end,
                roll_std,
            )
        proxies = {
            name: channels[name] for name in ("heave", "pitch") if name in channels and np.std(channels[name]) > 0
        }
        nperseg = segment_length(roll.size, cfg)
        seg, proxies, left_out = _segments(values, used, roll, proxies, nperseg, cfg)
        if seg.roll.shape[0] < MIN_SEGMENTS:
            whole = seaway_fit.segment_starts(roll.size, nperseg).size
            return no_estimate(
                f"gaps longer than {cfg.long_gap_s:g} s in {whole - seg.roll.shape[0]} of the window's {whole} "
                f"Welch segments: {seg.roll.shape[0]} whole segments are too few",
                start,
                end,
                roll_std,
            )
        omega_range = (2 * math.pi / cfg.period_range_s[1], 2 * math.pi / cfg.period_range_s[0])
        known_fold = lowest_fold = None
        if self._encounter is not None:
            speed, directions = self._encounter
            lowest_fold = fold_omega(speed, (0.0,))  # waves from astern: the lowest fold at this speed
            known_fold = fold_omega(speed, directions) if directions else None
        result = decide(seg, proxies, omega_range, cfg, start, end, roll_std, known_fold, lowest_fold)
        if left_out and result.no_estimate_reason is not None:
            result = replace(result, no_estimate_reason=left_out + result.no_estimate_reason)
        return replace(result, sea_signature=_signature(seg, proxies, omega_range))


def _segments(values, used, roll, proxies, nperseg, cfg):
    """(Welch segments, proxies, note): the segments without those that hold a gap longer than
    `long_gap_s` in any channel used (interpolated across a long gap, heave or pitch gain the same
    slow ramp as roll would). Where the proxies' own gaps, where roll has none, would leave fewer
    than MIN_SEGMENTS, those proxies are left out of the window instead (the note says which),
    and roll keeps its segments."""
    longest = cfg.long_gap_s * cfg.analysis_rate_hz
    gaps = {CHANNELS[i]: _long_gaps(~np.isfinite(values[:, i]), longest) for i in used}
    long_gaps = _long_gaps((~np.isfinite(values[:, used])).any(axis=1), longest)
    seg = seaway_fit.segment_ffts(cfg.analysis_rate_hz, nperseg, roll, proxies, long_gaps)
    if seg.roll.shape[0] >= MIN_SEGMENTS or not (long_gaps & ~gaps["roll"]).any():
        return seg, proxies, ""
    gapped = [name for name in proxies if (gaps[name] & ~gaps["roll"]).any()]
    kept = {name: x for name, x in proxies.items() if name not in gapped}
    note = f"{' and '.join(gapped)} left out (gaps longer than {cfg.long_gap_s:g} s where roll has none); "
    seg = seaway_fit.segment_ffts(cfg.analysis_rate_hz, nperseg, roll, kept, gaps["roll"])
    return seg, kept, note if gapped else ""


def segment_length(n_samples: int, cfg: SeawayConfig) -> int:
    """Welch segment length in samples: `segments` half-overlapping segments over the window, fewer
    where that would make them shorter than `min_segment_s`. The bin width 2π/T_seg sets how finely
    a resonance is placed: 300 s puts 10 periods of a 30 s ship in a segment, a bin of 10 % of ω0."""
    longest = int(2 * n_samples / (cfg.min_segment_s * cfg.analysis_rate_hz)) - 1
    return 2 * int(n_samples // (max(3, min(cfg.segments, longest)) + 1))


def _missing_roll(roll: np.ndarray, rate_hz: float) -> str:
    """Why the window has too little roll: gaps, or an IMU slower than the bins (every other bin
    empty, say), which `seaway.analysis_rate_hz` at or below the IMU's rate cures."""
    missing = ~np.isfinite(roll)
    reason = f"{100 * np.mean(missing):.0f} % of the window has no roll angle"
    firsts, ends = _runs(missing)
    runs = ends - firsts
    if runs.size and np.median(runs) <= 2 and np.mean(missing) < 0.9:
        return (
            f"{reason}: the IMU is slower than the {rate_hz:g} Hz analysis bins (set seaway.analysis_rate_hz "
            "at or below its rate)"
        )
    return reason


def _long_gaps(missing: np.ndarray, longest_bins: float) -> np.ndarray:
    """The bins of the runs of missing bins longer than longest_bins: interpolated across, such a
    run loses the waves shorter than about twice its length and adds a slow ramp in their place
    (a heave response read a gap of 80 s as energy at long periods: 12.9 s for a ship of 14.5 s)."""
    out = np.zeros(missing.size, bool)
    for first, end in zip(*_runs(missing), strict=True):
        if end - first > longest_bins:
            out[first:end] = True
    return out


def _runs(flags: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first index, end index) of each run of True in a boolean array."""
    edges = np.flatnonzero(np.diff(np.r_[0, flags.astype(np.int8), 0]))
    return edges[::2], edges[1::2]


def _fill(x: np.ndarray) -> np.ndarray:
    """Linear interpolation over missing bins (the caller has bounded how many)."""
    bad = ~np.isfinite(x)
    if not np.any(bad):
        return x
    good = np.flatnonzero(~bad)
    out = x.copy()
    out[bad] = np.interp(np.flatnonzero(bad), good, x[good])
    return out


def fold_omega(speed_m_s: float, wave_directions_rad) -> float:
    """Lowest encounter frequency at which a wave system folds, rad/s (inf: none folds).

    ωe = ω − ω² V cos μ / g has its maximum ωf = g / (4 V cos μ) at ω = g / (2 V cos μ) when
    cos μ > 0 (St. Denis & Pierson 1953, Trans. SNAME 61, the encounter spectrum S(ωe) = S(ω) / |dωe/dω|
    with dωe/dω = 1 − 2ωV cos μ / g = 0 there): around ωf two wave frequencies meet the ship at
    one encounter frequency, the heave and roll spectra pile up (dω/dωe → ∞) and nothing of that
    system reaches above it. cos μ is taken FOLD_SPREAD closer to following, for spreading."""
    folds = [
        9.80665 / (4 * speed_m_s * math.cos(max(abs(math.remainder(mu, 2 * math.pi)) - FOLD_SPREAD, 0.0)))
        for mu in wave_directions_rad
        if speed_m_s > 0 and abs(math.remainder(mu, 2 * math.pi)) - FOLD_SPREAD < math.pi / 2
    ]
    return min(folds, default=math.inf)


def _signature(seg, proxies, omega_range) -> tuple:
    """The sea as the ship meets it, for the GM-change test: (T1 of heave, T1 of pitch,
    ln(σ pitch / σ heave), σ(ln T1) of heave, σ(ln T1) of pitch), NaN where a proxy is absent."""
    periods = [
        seaway_fit.mean_period(seg, name, omega_range) if name in proxies else None for name in ("heave", "pitch")
    ]
    ratio = (
        math.log(np.std(proxies["pitch"]) / np.std(proxies["heave"]))
        if "heave" in proxies and "pitch" in proxies
        else None
    )
    values = [p[0] if p else None for p in periods] + [ratio] + [p[1] if p else None for p in periods]
    return tuple(math.nan if v is None else float(v) for v in values)
