"""Decrement analysis of successive half cycles: damped period Td, damping D(φm), T0.

Period: the level crossings of one uninterrupted sequence lie at
    t_k = t_0 + k·Td/2 + (−1)^k·δ
(δ: the small timing offset of up- versus down-crossings when the mean level is slightly
off), so a least-squares fit of t_k on [1, k, (−1)^k] gives Td/2 from every crossing, both
half periods used, with its standard error from the residuals. Crossings whose residual
exceeds `outlier_sigma` robust sigmas are rejected and the fit repeated.

Damping: successive opposite extremes, half a cycle apart (docs/method.md),
    Λ½ = ln(|φn| / |φn+1|),   D = Λ½ / √(π² + Λ½²),   φm = (|φn| + |φn+1|)/2,
then D(φm) = D1 + D2·φm by least squares over the cycles (Tan & Minkenberg 1977: damping
grows linearly with amplitude), reported at a stated amplitude with its standard error.

T0 = Td·√(1 − D²) (the crossings measure the damped period).
"""

from __future__ import annotations

import math
from itertools import pairwise
from dataclasses import dataclass

import numpy as np

from roll_monitor.core.estimation.cycles import HalfCycle, level_from_extremes
from roll_monitor.core.results import Damping

MIN_AMPLITUDE_SPAN = 0.2  # fit D2 only when the amplitudes span ≥ 20 % of their mean


@dataclass(frozen=True)
class DecayResult:
    damped_period_s: float
    damped_period_std_s: float
    natural_period_s: float
    natural_period_std_s: float
    damping: Damping | None
    cycles_used: float  # full cycles spanned by the accepted crossings


def robust_sigma(values) -> float:
    """1.4826 × median absolute deviation: the standard deviation for normal data."""
    values = values.tolist() if isinstance(values, np.ndarray) else list(values)
    centre = _median(values)
    return 1.4826 * _median([abs(v - centre) for v in values])


def _median(values: list[float]) -> float:
    """np.median of a short list of finite floats, the same float: the middle value, or the two
    middle values' (a + b) / 2 (np.mean of two), without numpy's per-call cost."""
    ordered = sorted(values)
    n = len(ordered)
    half = n // 2
    return ordered[half] if n % 2 else (ordered[half - 1] + ordered[half]) / 2


def _crossings(half_cycles: list[HalfCycle]):
    """Crossing times, their index k within each uninterrupted run, the run number, and the
    crossing direction (+1 up, -1 down: the sign of the extreme that follows)."""
    times: list[float] = []
    index: list[int] = []
    run: list[int] = []
    direction: list[float] = []
    previous = None
    for hc in half_cycles:
        up = 1.0 if hc.extreme > 0 else -1.0
        if previous is None or hc.sequence != previous.sequence or hc.t_start != previous.t_end:
            times.append(hc.t_start)
            index.append(0)
            run.append(run[-1] + 1 if run else 0)
            direction.append(up)
        times.append(hc.t_end)
        index.append(index[-1] + 1)
        run.append(run[-1])
        direction.append(-up)
        previous = hc
    return times, index, run, direction


def fit_half_period(half_cycles: list[HalfCycle], outlier_sigma: float = 3.0, with_std: bool = True):
    """(Td/2, its standard error, crossings used), or None with too few crossings.

    Least squares t_k = k Td/2 + δ·s_k + c_run: s_k = ±1 by crossing direction absorbs a
    constant offset between up- and down-crossings (a level error), and each uninterrupted run
    has its own intercept, so a gap neither bridges nor biases the period. Without `with_std`
    the standard error is None (not computed: a caller that needs only Td/2)."""
    times, index, run, direction = _crossings(half_cycles)
    t = np.array(times)
    # design matrix [k, s, one indicator column per run] (runs numbered 0, 1, ... in order)
    A = np.zeros((len(times), 2 + run[-1] + 1))
    A[:, 0] = index
    A[:, 1] = direction
    A[np.arange(len(times)), np.add(run, 2)] = 1.0
    keep = [True] * len(times)
    kept = len(times)
    for _ in range(6):
        # the columns not all zero over the kept rows: k (unless only k = 0 is kept), s, the runs kept
        kept_rows = [i for i, k in enumerate(keep) if k]
        nonzero = [any(index[i] for i in kept_rows), bool(kept_rows)] + [False] * (run[-1] + 1)
        for i in kept_rows:
            nonzero[2 + run[i]] = True
        rows, columns = np.array(keep), np.array(nonzero)
        used = A[rows][:, columns]  # indexed as before this was written out: same layout, same BLAS sums
        if kept < used.shape[1] + 2:
            return None
        coef, *_ = np.linalg.lstsq(used, t[rows], rcond=None)
        residual = (t - A[:, columns] @ coef).tolist()
        scale = max(robust_sigma([r for r, k in zip(residual, keep, strict=True) if k]), 1e-4 * abs(coef[0]))
        limit = outlier_sigma * scale  # floor: 0.01 % of Td/2
        new_keep = [k and abs(r) <= limit for r, k in zip(residual, keep, strict=True)]
        if new_keep == keep:
            break
        keep, kept = new_keep, sum(new_keep)
    else:
        return None  # no stable set of crossings
    dof = kept - used.shape[1]
    if dof < 1 or coef[0] <= 0:
        return None
    if not with_std:
        return float(coef[0]), None, kept
    rows = np.array(keep)
    rss = float(np.sum((t[rows] - used @ coef) ** 2))
    cov = np.linalg.pinv(used.T @ used) * rss / dof
    return float(coef[0]), float(math.sqrt(max(cov[0, 0], 0.0))), kept


def half_cycle_damping(a1: float, a2: float) -> float:
    """D from two successive opposite amplitudes (exact for linear damping)."""
    lam = math.log(a1 / a2)
    return lam / math.sqrt(math.pi**2 + lam**2)


def decay_points(half_cycles: list[HalfCycle]) -> tuple[list[float], list[float]]:
    """(φm, D) per pair of successive opposite extremes, amplitudes about the local level."""
    phi_m, d = [], []
    for n in range(1, len(half_cycles) - 2):
        run = half_cycles[n - 1 : n + 3]
        if any(b.sequence != a.sequence or b.t_start != a.t_end for a, b in pairwise(run)):
            continue
        raw = [hc.extreme + hc.level for hc in run]
        level = level_from_extremes(raw)  # local equilibrium, free of the online level's lag
        assert level is not None  # four extremes always give one
        a, b = abs(raw[1] - level), abs(raw[2] - level)
        if a <= 0 or b <= 0:
            continue
        phi_m.append(0.5 * (a + b))
        d.append(half_cycle_damping(a, b))
    return phi_m, d


def fit_damping(
    half_cycles: list[HalfCycle],
    reference_amplitude_rad: float,
    outlier_sigma: float = 3.0,
    amplitude_dependent: bool = True,
) -> Damping | None:
    """Fit D(φm) = D1 + D2·φm (or D1 alone) over successive opposite extremes; None with < 3 pairs."""
    points_phi_m, points_d = decay_points(half_cycles)
    if len(points_d) < 3:
        return None
    phi_m, d = np.asarray(points_phi_m), np.asarray(points_d)
    keep = np.ones(len(d), bool)
    while True:
        slope = (
            amplitude_dependent and keep.sum() >= 4 and np.ptp(phi_m[keep]) >= MIN_AMPLITUDE_SPAN * np.mean(phi_m[keep])
        )
        A = np.column_stack([np.ones(len(d)), phi_m]) if slope else np.ones((len(d), 1))
        coef, *_ = np.linalg.lstsq(A[keep], d[keep], rcond=None)
        residual = d - A @ coef
        scale = max(robust_sigma(residual[keep]), 0.01 * abs(float(np.median(d))), 1e-9)
        new_keep = keep & (np.abs(residual) <= outlier_sigma * scale)
        if new_keep.sum() < 3 or np.array_equal(new_keep, keep):
            break
        keep = new_keep
    A = A[keep]
    dof = keep.sum() - A.shape[1]
    rss = float(np.sum((d[keep] - A @ coef) ** 2))
    cov = np.linalg.pinv(A.T @ A) * (rss / dof if dof > 0 else 0.0)
    # report at the reference amplitude if measured there, else at the nearest measured one
    at = float(np.clip(reference_amplitude_rad, phi_m[keep].min(), phi_m[keep].max()))
    x = np.array([1.0, at]) if slope else np.array([1.0])
    D_at = float(x @ coef)
    D_std = float(math.sqrt(max(x @ cov @ x, 0.0)))
    d1, d2 = (float(coef[0]), float(coef[1])) if slope else (float(coef[0]), 0.0)
    return Damping(D=D_at, D_std=D_std, D1=d1, D2_per_rad=d2, at_amplitude_rad=at, points=int(keep.sum()))


def analyse(
    half_cycles: list[HalfCycle],
    reference_amplitude_rad: float,
    outlier_sigma: float = 3.0,
    amplitude_dependent: bool = True,
) -> DecayResult | None:
    """Td, T0 and D(φm) from a run of half cycles; None when there are too few."""
    fitted = fit_half_period(half_cycles, outlier_sigma)
    if fitted is None:
        return None
    half, half_std, crossings = fitted
    damping = fit_damping(half_cycles, reference_amplitude_rad, outlier_sigma, amplitude_dependent)
    td, td_std = 2 * half, 2 * half_std
    D = min(max(damping.D, 0.0), 0.99) if damping else 0.0
    factor = math.sqrt(1.0 - D * D)
    return DecayResult(
        damped_period_s=td,
        damped_period_std_s=td_std,
        natural_period_s=td * factor,
        natural_period_std_s=td_std * factor,
        damping=damping,
        cycles_used=(crossings - 1) / 2,
    )
