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
   (`seaway_fit.spectrum_fit`), accepted only where the sea is seen to be smooth and falling
   through the resonance (the roll peak sits in the waves' high-frequency tail, Tp ≥ T0).

When the speed and the waves' directions are known (`set_encounter`), a resonance near the
frequency where the encounter folds (following and quartering seas at speed) is refused, and where
the encounter cannot fold the heave response needs no second method to confirm it.

An estimate is withheld, with its reason in plain words, whenever the data cannot tell the
resonance from the waves: no coherent excitation on both sides of the fitted resonance, the
roll peak at the proxy's peak, σ too large, too little or too small roll. T0 = 2π/ω0 with
σ(T0) = T0 σ(ln ω0). D is the equivalent linear damping ratio at the observed roll level
(stochastic linearisation: D_eq = ζ + b2 √(8/π) σv / (2ω0) for quadratic damping b2 φ'|φ'|,
Roberts & Spanos 1990).

The estimator never reads a clock: time is the samples' stamps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from roll_monitor.core.estimation import seaway_fit

CHANNELS = ("roll", "roll_rate", "pitch", "heave")


@dataclass(frozen=True)
class SeawayConfig:
    """Parameters of the seaway estimator (SI)."""

    window_s: float = 1800.0  # analysed history: 30 min is 60 periods of a ship of T0 = 30 s
    update_period_s: float = 60.0  # `update()` estimates when this much new data has come
    min_duration_s: float = 1080.0  # no estimate on less history than this (18 min)
    analysis_rate_hz: float = 4.0  # bin rate of the ring buffer (Nyquist 2 Hz)
    period_range_s: tuple = (4.0, 35.0)  # T0 searched within this range
    segments: int = 9  # Welch segments (50 % overlap) over the window
    min_coherence: float = 0.3  # a resonance needs bins with at least this γ² on both sides of it
    max_relative_std: float = 0.04  # withhold T0 when σ(T0)/T0 is larger
    max_damping_relative_std: float = 0.5  # report D only when σ(D)/D is at most this
    min_roll_std_rad: float = math.radians(0.15)  # less roll than this: nothing to analyse
    max_gap_fraction: float = 0.1  # more missing bins than this in the window: no estimate
    gain_degree: int = 1  # degree of the slowly varying complex gain of the frequency response


@dataclass(frozen=True)
class SeawayEstimate:
    """One window's result; natural_period_s is None with no_estimate_reason saying why."""

    natural_period_s: float | None
    natural_period_std_s: float | None
    damping: float | None  # equivalent linear damping ratio D at the observed roll level
    damping_std: float | None
    method: str  # one of METHOD_ORDER, or "none"
    window_start_s: float | None
    window_end_s: float | None
    roll_std_rad: float | None
    coherence: float | None  # mean γ² over the fitted band (frequency-response methods)
    no_estimate_reason: str | None
    # the statistical part of σ(T0) alone (delete-one-segment jackknife), without the scaled fit
    # covariance, the resolution floor and the gain-model term: biases that stay put while the sea does
    natural_period_random_std_s: float | None = None
    # what the sea looks like to the ship, independent of its roll: (mean encounter period of the
    # heave acceleration s, of pitch s, ln(σ pitch / σ heave)); NaN where a channel is absent
    sea_signature: tuple | None = None


class SeawayEstimator:
    """Sliding-window seaway T0/D estimator; memory bounded by window_s × analysis_rate_hz."""

    def __init__(self, config: SeawayConfig = SeawayConfig()):
        self.config = config
        self._capacity = int(math.ceil(config.window_s * config.analysis_rate_hz))
        self._bins = np.full(self._capacity, -1, dtype=np.int64)  # bin index of each slot, -1 empty
        self._values = np.full((self._capacity, len(CHANNELS)), np.nan)
        self._open_bin: int | None = None  # bin being accumulated
        self._open_sum = np.zeros(len(CHANNELS))
        self._open_count = np.zeros(len(CHANNELS))
        self._last_estimate_bin: int | None = None
        self._encounter: tuple[float, tuple[float, ...]] | None = None  # (speed m/s, wave directions μ rad)
        self.dropped_out_of_order = 0

    def set_encounter(self, speed_m_s=None, wave_directions_rad=()) -> None:
        """Optional: the speed through the water and the directions μ the wave systems travel relative
        to the heading (ITTC: 0 following, π head), from the log and the wave input, when known.

        With them the estimator knows where the encounter frequency folds (following and quartering
        seas at speed): it refuses a resonance near the fold and, where nothing folds near it,
        accepts the heave response without a second method. With the speed alone (no directions),
        it knows only where no fold can be (below g / 4V): there the heave response stands alone,
        elsewhere the usual rules hold. speed None (the default, and set_encounter()) means unknown."""
        directions = tuple(
            float(mu) for mu in np.atleast_1d(np.asarray(wave_directions_rad, dtype=float)) if np.isfinite(mu)
        )
        known = speed_m_s is not None and math.isfinite(speed_m_s)
        self._encounter = (abs(float(speed_m_s)), directions) if known else None

    # ---------------------------------------------------------------- input

    def add(self, t_s, roll_rad, roll_rate_rad_s, pitch_rad, heave_accel_m_s2) -> None:
        """Append samples (arrays or scalars; NaN where a channel is absent), stamps increasing."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        data = np.column_stack(
            [
                np.broadcast_to(np.asarray(v, dtype=float), t.shape)
                for v in (roll_rad, roll_rate_rad_s, pitch_rad, heave_accel_m_s2)
            ]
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
        starts = np.flatnonzero(np.r_[True, np.diff(bins) != 0])
        finite = np.isfinite(data)
        sums = np.add.reduceat(np.where(finite, data, 0.0), starts, axis=0)
        counts = np.add.reduceat(finite.astype(float), starts, axis=0)
        groups = bins[starts]
        first = 0
        if self._open_bin is not None and groups[0] == self._open_bin:  # the open bin goes on
            self._open_sum += sums[0]
            self._open_count += counts[0]
            first = 1
        if first == groups.size:
            return
        if self._open_bin is not None:
            self._flush()
        # every group but the last is a closed bin; only those within one window of the last matter
        closed = slice(first, groups.size - 1)
        keep = groups[closed] >= groups[-1] - self._capacity
        closed_bins = groups[closed][keep]
        slots = closed_bins % self._capacity
        self._bins[slots] = closed_bins
        with np.errstate(invalid="ignore", divide="ignore"):
            self._values[slots] = np.where(counts[closed][keep] > 0, sums[closed][keep] / counts[closed][keep], np.nan)
        self._open_bin = int(groups[-1])
        self._open_sum[:] = sums[-1]
        self._open_count[:] = counts[-1]

    def _flush(self):
        open_bin = self._open_bin
        assert open_bin is not None  # called only with a bin open
        slot = open_bin % self._capacity
        self._bins[slot] = open_bin
        with np.errstate(invalid="ignore", divide="ignore"):
            self._values[slot] = np.where(self._open_count > 0, self._open_sum / self._open_count, np.nan)
        self._open_bin = None

    def due(self) -> bool:
        """True when update_period_s of new data has come since the last estimate."""
        if self._open_bin is None:
            return False
        if self._last_estimate_bin is None:
            return True
        return (self._open_bin - self._last_estimate_bin) >= self.config.update_period_s * self.config.analysis_rate_hz

    def update(self, t_s, roll_rad, roll_rate_rad_s, pitch_rad, heave_accel_m_s2) -> SeawayEstimate | None:
        """add(), then estimate() if due(); None when not due."""
        self.add(t_s, roll_rad, roll_rate_rad_s, pitch_rad, heave_accel_m_s2)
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
            return _none("no samples in the window", None, None)
        start, end = float(t[0]), float(t[-1])
        span = end - start
        if span < cfg.min_duration_s:
            return _none(
                f"only {span / 60:.0f} min of roll in the window; a seaway estimate needs "
                f"{cfg.min_duration_s / 60:.0f} min",
                start,
                end,
            )
        roll = values[:, 0]
        if np.mean(~np.isfinite(roll)) > cfg.max_gap_fraction:
            return _none(f"{100 * np.mean(~np.isfinite(roll)):.0f} % of the window has no roll angle", start, end)
        channels = {
            name: _fill(values[:, i])
            for i, name in enumerate(CHANNELS)
            if np.mean(~np.isfinite(values[:, i])) <= cfg.max_gap_fraction
        }
        roll = channels["roll"]
        roll_std = float(np.std(roll))
        if roll_std < cfg.min_roll_std_rad:
            return _none(
                f"roll σ {math.degrees(roll_std):.2f}° is below {math.degrees(cfg.min_roll_std_rad):.2f}°: "
                "too little roll to see the resonance",
                start,
                end,
                roll_std,
            )
        proxies = {
            name: channels[name] for name in ("heave", "pitch") if name in channels and np.std(channels[name]) > 0
        }
        nperseg = 2 * int(roll.size // (cfg.segments + 1))
        seg = seaway_fit.segment_ffts(cfg.analysis_rate_hz, nperseg, roll, proxies)
        omega_range = (2 * math.pi / cfg.period_range_s[1], 2 * math.pi / cfg.period_range_s[0])
        fold, directions_known = None, False
        if self._encounter is not None:
            speed, directions = self._encounter
            fold, directions_known = fold_omega(speed, directions or (0.0,)), bool(directions)
        result = _decide(seg, proxies, omega_range, cfg, start, end, roll_std, fold, directions_known)
        return replace(result, sea_signature=_signature(seg, proxies, omega_range))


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
    periods = tuple(
        seaway_fit.mean_period(seg, name, omega_range) if name in proxies else None for name in ("heave", "pitch")
    )
    ratio = (
        math.log(np.std(proxies["pitch"]) / np.std(proxies["heave"]))
        if "heave" in proxies and "pitch" in proxies
        else None
    )
    return tuple(math.nan if v is None else float(v) for v in (*periods, ratio))


def _none(reason, start, end, roll_std=None, method="none", coherence=None) -> SeawayEstimate:
    return SeawayEstimate(None, None, None, None, method, start, end, roll_std, coherence, reason)


FOLD_SPREAD = math.radians(30.0)  # short-crested waves travel up to this much closer to the heading
FOLD_BAND = 0.8  # with a fold at ωf, the fits use frequencies below FOLD_BAND ωf only
FOLD_LIMIT = 0.7  # and a resonance above FOLD_LIMIT ωf cannot be told from the fold
PEAK_TOLERANCE = 0.1  # a resonance within this fraction of a proxy's spectral peak may be that peak
AGREEMENT_FLOOR = 0.01  # two methods agree within 2 σ combined plus this fraction of T0
MIN_SUPPORT_BINS = 3  # a spectral ratio needs this many usable Welch bins on each side of ω0 (within ±30 %)
MAX_RATIO_SLOPE = 5.0  # a spectral ratio's smooth factor may vary at most as ω^±5 (pitch: waves ≥ the ship)
STANDS_ALONE = ("frf_heave", "ratio_heave", "ratio_pitch")  # below any fold, these need no second method
METHOD_ORDER = ("frf_heave", "ratio_heave", "ratio_pitch", "frf_pitch", "roll_spectrum")  # most trusted first


@dataclass(frozen=True)
class _Candidate:
    method: str
    fit: seaway_fit.Fit

    @property
    def period_s(self):
        return 2 * math.pi / self.fit.omega0

    @property
    def relative_std(self):
        return self.fit.std_ln_omega0


def _decide(seg, proxies, omega_range, cfg, start, end, roll_std, fold=None, directions_known=False) -> SeawayEstimate:
    """Run every method; the first in METHOD_ORDER that passes every check is kept if another method
    that passes every check agrees with it, or, when the lowest possible fold (fold, rad/s; None:
    unknown) is well above it, a proxy method (STANDS_ALONE) alone. T0 is the inverse-variance mean
    of the agreeing methods, σ the smallest of theirs scaled by the Birge ratio.
    With the waves' directions known, the fold is where it is: fits stay below it and a resonance
    near it is refused."""
    reasons, fitted, trusted = [], [], []
    fold_refusal = fold if directions_known else None
    if fold_refusal is not None and math.isfinite(fold_refusal):
        omega_range = (omega_range[0], min(omega_range[1], FOLD_BAND * fold_refusal))
    peaks = {name: seaway_fit.peak_omega(seg, name, omega_range) for name in proxies}
    for name in ("heave", "pitch"):
        if name not in proxies:
            continue
        fit = seaway_fit.frf_fit(seg, name, omega_range, cfg.min_coherence, degree=cfg.gain_degree)
        if fit is None:
            reasons.append(f"roll and {name} are not coherent over a band that holds a resonance")
            continue
        problem = _uncertain(fit, name, cfg)
        if problem is None:
            fitted.append(_Candidate(f"frf_{name}", fit))
            problem = _frf_problem(fit, name) or _near_fold(fit, fold_refusal)
            if name == "pitch" and problem is None:
                problem = _at_peak(fit, peaks.get("pitch"), "pitch")
            if problem is None:
                trusted.append(fitted[-1])
        reasons.append(problem) if problem else None
    for name in ("heave", "pitch"):
        if name not in proxies:
            continue
        ratio = seaway_fit.ratio_fit(seg, name, omega_range)
        if ratio is None:
            reasons.append(f"the roll and {name} spectra stand above their noise in too few bins")
            continue
        fit, slope = ratio
        problem = _uncertain(fit, f"roll/{name} spectra", cfg)
        if problem is None:
            fitted.append(_Candidate(f"ratio_{name}", fit))
            problem = _ratio_problem(fit, slope, name) or _near_fold(fit, fold_refusal)
            if problem is None:
                trusted.append(fitted[-1])
        reasons.append(problem) if problem else None
    result = seaway_fit.spectrum_fit(seg, omega_range)
    if result is None:
        reasons.append("the roll spectrum has too few bins around its peak")
    else:
        fit, _ = result
        problem = _uncertain(fit, "roll spectrum", cfg)
        if problem is None:
            fitted.append(_Candidate("roll_spectrum", fit))
            problem = _near_fold(fit, fold_refusal)
            for name, peak in peaks.items():
                problem = problem or _at_peak(fit, peak, name)
            if problem is None:
                trusted.append(fitted[-1])
        reasons.append(problem) if problem else None
    trusted.sort(key=lambda c: METHOD_ORDER.index(c.method))
    if not proxies:
        return _none(
            "roll alone (no heave, no pitch signal) cannot tell the ship's resonance from the waves' peak",
            start,
            end,
            roll_std,
        )
    if not trusted:
        return _none("; ".join(reasons) or "no method applies", start, end, roll_std)
    best = trusted[0]
    confirming = [c for c in trusted if c is not best and _agree(best, c)]
    # no fold can be near the resonance: a proxy method stands alone
    alone = best.method in STANDS_ALONE and fold is not None and best.fit.omega0 <= FOLD_LIMIT * fold
    if not confirming and not alone:
        others = ", ".join(f"{c.method} {c.period_s:.1f} s" for c in fitted if c is not best) or "none"
        return _none(
            f"{best.method} gives T0 ≈ {best.period_s:.1f} s but no independent method confirms it (others: {others})",
            start,
            end,
            roll_std,
            best.method,
            best.fit.coherence,
        )
    group = [best] + confirming
    weights = [1 / (c.period_s * c.relative_std) ** 2 for c in group]
    t0 = sum(w * c.period_s for w, c in zip(weights, group, strict=True)) / sum(weights)
    # one window's data behind every method: σ is not shrunk by √n, but scaled up by the Birge ratio
    # when the methods scatter more than their σ say (Birge 1932, Phys. Rev. 40)
    chi2 = sum(w * (c.period_s - t0) ** 2 for w, c in zip(weights, group, strict=True))
    birge = max(1.0, math.sqrt(chi2 / (len(group) - 1))) if len(group) > 1 else 1.0
    std = birge * min(c.period_s * c.relative_std for c in group)
    # which methods confirm changes from window to window in one sea, and with them the mean: their
    # spread is scatter the GM-change test must take as random
    spread = max(abs(c.period_s - t0) for c in group)
    random_std = min(max(birge * min(c.period_s * c.fit.std_ln_omega0_random for c in group), spread), std)
    fit = best.fit
    damping = damping_std = None
    if fit.std_zeta <= cfg.max_damping_relative_std * fit.zeta and best.method != "roll_spectrum":
        damping, damping_std = fit.zeta, fit.std_zeta
    return SeawayEstimate(
        t0, std, damping, damping_std, best.method, start, end, roll_std, fit.coherence, None, random_std
    )


def _agree(a: _Candidate, b: _Candidate) -> bool:
    tolerance = 2 * math.hypot(a.period_s * a.relative_std, b.period_s * b.relative_std) + AGREEMENT_FLOOR * a.period_s
    return abs(a.period_s - b.period_s) <= tolerance


def _uncertain(fit, label, cfg) -> str | None:
    if fit.std_ln_omega0 > cfg.max_relative_std:
        return (
            f"{label}: T0 ≈ {2 * math.pi / fit.omega0:.1f} s but σ {100 * fit.std_ln_omega0:.1f} % is above "
            f"{100 * cfg.max_relative_std:.0f} %"
        )
    return None


def _near_fold(fit, fold) -> str | None:
    if fold is not None and fit.omega0 > FOLD_LIMIT * fold:
        return (
            f"T0 ≈ {2 * math.pi / fit.omega0:.1f} s is too close to where the encounter frequency folds "
            f"({2 * math.pi / fold:.1f} s, waves from astern at speed): the fold, not the ship's resonance"
        )
    return None


def _at_peak(fit, peak_omega, label) -> str | None:
    if peak_omega is not None and abs(fit.omega0 / peak_omega - 1) < PEAK_TOLERANCE:
        return (
            f"the roll peak ({2 * math.pi / fit.omega0:.1f} s) coincides with the {label} peak "
            f"({2 * math.pi / peak_omega:.1f} s): the waves' period, not the ship's"
        )
    return None


def _ratio_problem(fit, slope, label) -> str | None:
    """Why a spectral-ratio fit cannot be trusted, or None: the proxy must stand above its noise on
    both sides of the resonance, and its response to the waves must stay smooth across it."""
    t0 = 2 * math.pi / fit.omega0
    if min(fit.bins_below, fit.bins_above) < MIN_SUPPORT_BINS:
        side = "longer" if fit.bins_below < MIN_SUPPORT_BINS else "shorter"  # below ω0: longer periods
        return (
            f"roll/{label} spectra: the fitted resonance ({t0:.1f} s) has too little {label} above its noise at "
            f"periods {side} than it"
        )
    if abs(slope) > MAX_RATIO_SLOPE:
        return (
            f"roll/{label} spectra: T0 ≈ {t0:.1f} s but the {label} does not follow the waves smoothly across "
            f"it (log-log slope {slope:+.1f}: waves shorter than the ship?)"
        )
    return None


def _frf_problem(fit, label) -> str | None:
    """Why a frequency-response fit cannot be trusted, or None."""
    t0 = 2 * math.pi / fit.omega0
    if fit.bins_below < 1 or fit.bins_above < 1:
        side = "longer" if fit.bins_below < 1 else "shorter"  # below ω0: longer periods
        return (
            f"the fitted resonance ({t0:.1f} s) lies at the edge of the band where roll follows the {label}: "
            f"the waves carry too little energy at periods {side} than it"
        )
    return None
