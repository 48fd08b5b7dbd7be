"""GM change at sea: a sequential test on successive seaway-window T0 estimates, and GM from T0.

Estimates T_i with standard deviations σ_i are compared with a reference period T_ref (the
inverse-variance mean of the first `reference_windows` accepted estimates, σ_ref). After each
new estimate the generalised likelihood ratio for a shift of the mean that began at window j
(Gaussian errors, known σ; Basseville & Nikiforov, *Detection of Abrupt Changes*, 1993, §2.4;
the one-sided cumulative sum of Page 1954 is its fixed-shift form) is::

    S_j = Σ_{i ≥ j} (T_i − T_ref) / σ_i'²,   W_j = Σ_{i ≥ j} 1 / σ_i'²,   z_j = S_j / √W_j,
    σ_i'² = σ_i² + σ_ref² + (ε T_ref)²

with ε a model floor (the estimator's bias from sea to sea), and a change is declared when
max_j |z_j| ≥ `threshold_z` with the shift S_j / W_j at least `min_relative_change` of T_ref
(a 10 % GM drop is a 5.4 % rise of T0: T ∝ 1/√GM). Then the reference restarts from the
post-change estimates. Only estimates whose windows do not overlap the previous accepted one
are used, so the terms are independent. This is the scheme Santiago Caamaño et al. (2019,
Ocean Engineering 189) use for stability changes: natural-frequency estimates fed to a
statistical change detector rather than GM tracked absolutely.

GM from the rolling period (IMO A.749(18) / 2008 IS Code Part B): GM = (2 C B / T0)², so
σ(GM)/GM = √((2 σ(T0)/T0)² + (2 σ(C)/C)²).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class GmChange:
    """A detected change of the natural roll period (and hence GM)."""

    time_s: float  # end of the window that triggered it
    period_before_s: float
    period_before_std_s: float
    period_after_s: float
    period_after_std_s: float
    z: float  # the test statistic at detection


def gm_from_period(t0_s: float, t0_std_s: float, rolling_coefficient: float, beam_m: float,
                   rolling_coefficient_std: float = 0.0) -> tuple[float, float]:
    """(GM, σ(GM)) from GM = (2CB/T0)² with first-order error propagation."""
    gm = (2 * rolling_coefficient * beam_m / t0_s) ** 2
    rel = math.hypot(2 * t0_std_s / t0_s, 2 * rolling_coefficient_std / rolling_coefficient)
    return gm, gm * rel


@dataclass
class GmChangeDetector:
    """Sequential GLR test on window T0 estimates (objects with natural_period_s, natural_period_std_s,
    window_start_s, window_end_s, as `SeawayEstimate`)."""

    reference_windows: int = 2
    threshold_z: float = 3.0
    min_relative_change: float = 0.025
    model_floor: float = 0.01  # ε: relative bias of one window's T0 from sea to sea
    max_history: int = 8  # change onsets searched over the last this many windows
    _reference: list = field(default_factory=list)
    _after: list = field(default_factory=list)
    _last_end: float | None = None

    def update(self, estimate) -> GmChange | None:
        """Feed one window's estimate (no-estimates and overlapping windows are skipped)."""
        t0, std = estimate.natural_period_s, estimate.natural_period_std_s
        if t0 is None or std is None:
            return None
        if self._last_end is not None and estimate.window_start_s < self._last_end:
            return None
        self._last_end = estimate.window_end_s
        if len(self._reference) < self.reference_windows:
            self._reference.append((t0, std))
            return None
        self._after = (self._after + [(t0, std)])[-self.max_history:]
        ref, ref_std = _weighted_mean(self._reference)
        best_z, best_j = 0.0, None
        for j in range(len(self._after)):
            s = w = 0.0
            for value, sigma in self._after[j:]:
                var = sigma ** 2 + ref_std ** 2 + (self.model_floor * ref) ** 2
                s += (value - ref) / var
                w += 1 / var
            z = s / math.sqrt(w)
            if abs(z) > abs(best_z) and abs(s / w) >= self.min_relative_change * ref:
                best_z, best_j = z, j
        if best_j is None or abs(best_z) < self.threshold_z:
            if len(self._after) > self.max_history // 2 and abs(best_z) < 2.0:
                # no sign of change: fold the oldest post-reference window into the reference
                self._reference.append(self._after.pop(0))
            return None
        after, after_std = _weighted_mean(self._after[best_j:])
        change = GmChange(estimate.window_end_s, ref, ref_std, after, after_std, best_z)
        self._reference = self._after[best_j:]
        self._after = []
        return change


def _weighted_mean(pairs):
    w = [1 / s ** 2 for _, s in pairs]
    total = sum(w)
    return sum(v * wi for (v, _), wi in zip(pairs, w)) / total, math.sqrt(1 / total)
