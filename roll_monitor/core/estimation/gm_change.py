"""GM change at sea: a sequential test on successive seaway-window T0 estimates, and GM from T0.

Estimates T_i with standard deviations σ_i are compared with a reference period T_ref (the
inverse-variance mean of the first `reference_windows` accepted estimates, σ_ref). After each
new estimate the generalised likelihood ratio for a shift of the mean that began at window j
(Gaussian errors, known σ; Basseville & Nikiforov, *Detection of Abrupt Changes*, 1993, §2.4;
the one-sided cumulative sum of Page 1954 is its fixed-shift form) reduces to::

    v_i = σ_i² + (ε T_ref)²,   W_j = Σ_{i ≥ j} 1/v_i,   T̄_j = Σ_{i ≥ j} T_i / v_i / W_j,
    z_j = (T̄_j − T_ref) / √(1/W_j + σ_ref²)

with ε a model floor (the estimator's bias from sea to sea). The reference's error is common to
every later window, so it enters once, not once per window: however many windows follow, a
reference that is itself off does not grow into a flag. σ_ref is scaled up by the Birge ratio
√(χ²/(n − 1)) when the reference windows scatter more than their σ say (Birge 1932, Phys. Rev.
40). A change is declared when max_j |z_j| ≥ `threshold_z` with the shift T̄_j − T_ref at least
`min_relative_change` of T_ref (a 10 % GM drop is a 5.4 % rise of T0: T ∝ 1/√GM).

The systematic part of a window's σ (the gain model's and the spectral resolution's error, and the
sea-to-sea floor ε) is a bias set by the sea as the ship meets it, not by the ship's GM. While the
sea stays the same it is common to the reference and the new window and cancels in T_i − T_ref;
only the statistical part (the segment jackknife) is then independent from window to window.
So when the sea signatures of windows j… (the heave and pitch mean encounter periods, within
`same_sea_period_tolerance` in ln or within `same_sea_sigmas` of their combined delete-one-segment
jackknife σ, since in a real sea two windows' mean periods scatter by a few per cent; and the
pitch/heave amplitude ratio, within `same_sea_ratio_tolerance` in ln) all match every reference
window's, v_i = σr_i² + (ε_same T_ref)² and σ_ref is the
reference's statistical σ, with σr the statistical σ of a window and ε_same = `same_sea_floor`;
otherwise the full σ and ε above. After a change is declared, the reference restarts from the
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


def gm_from_period(
    t0_s: float, t0_std_s: float, rolling_coefficient: float, beam_m: float, rolling_coefficient_std: float = 0.0
) -> tuple[float, float]:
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
    same_sea_floor: float = 0.005  # ε_same: what is left of the bias between windows in one sea
    same_sea_period_tolerance: float = 0.05  # mean encounter periods within this (in ln): the same sea
    same_sea_sigmas: float = 3.0  # or within this many of their combined jackknife σ
    same_sea_ratio_tolerance: float = 0.15  # ln(σ pitch / σ heave) within this: the same heading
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
        random_std = getattr(estimate, "natural_period_random_std_s", None)
        window = _Window(
            t0,
            std,
            std if random_std is None else min(max(random_std, 1e-4 * t0), std),
            getattr(estimate, "sea_signature", None) if random_std is not None else None,
        )
        if len(self._reference) < self.reference_windows:
            self._reference.append(window)
            return None
        self._after = (self._after + [window])[-self.max_history :]
        ref, ref_std = _weighted_mean([(w.period, w.std) for w in self._reference], consistent=True)
        _, ref_random_std = _weighted_mean([(w.period, w.random_std) for w in self._reference], consistent=True)
        best_z, best_j = 0.0, None
        for j in range(len(self._after)):
            tail = self._after[j:]
            same = all(self._in_reference_sea(w) for w in tail)
            weights = [
                1
                / (
                    (w.random_std**2 + (self.same_sea_floor * ref) ** 2)
                    if same
                    else (w.std**2 + (self.model_floor * ref) ** 2)
                )
                for w in tail
            ]
            mean = sum(w.period * wi for w, wi in zip(tail, weights, strict=True)) / sum(weights)
            z = (mean - ref) / math.sqrt(1 / sum(weights) + (ref_random_std if same else ref_std) ** 2)
            if abs(z) > abs(best_z) and abs(mean - ref) >= self.min_relative_change * ref:
                best_z, best_j = z, j
        if best_j is None or abs(best_z) < self.threshold_z:
            if len(self._after) > self.max_history // 2 and abs(best_z) < 2.0:
                # no sign of change: fold the oldest post-reference window into the reference
                self._reference.append(self._after.pop(0))
            return None
        after, after_std = _weighted_mean([(w.period, w.std) for w in self._after[best_j:]])
        change = GmChange(estimate.window_end_s, ref, ref_std, after, after_std, best_z)
        self._reference = self._after[best_j:]
        self._after = []
        return change

    def _in_reference_sea(self, window) -> bool:
        return all(self._same_sea(window.signature, r.signature) for r in self._reference)

    def _same_sea(self, a, b) -> bool:
        """Two windows met the same sea: every mean encounter period both carry agrees within
        `same_sea_period_tolerance` or within `same_sea_sigmas` of their combined jackknife σ, and
        the pitch/heave ratio within `same_sea_ratio_tolerance`."""
        if a is None or b is None:
            return False
        shared = [k for k in range(2) if math.isfinite(a[k]) and math.isfinite(b[k])]
        for k in shared:
            scatter = math.hypot(_period_sigma(a, k), _period_sigma(b, k))
            if abs(math.log(a[k] / b[k])) > max(self.same_sea_period_tolerance, self.same_sea_sigmas * scatter):
                return False
        ratio_differs = math.isfinite(a[2]) and math.isfinite(b[2]) and abs(a[2] - b[2]) > self.same_sea_ratio_tolerance
        return bool(shared) and not ratio_differs


def _period_sigma(signature, k) -> float:
    """σ(ln T1) of the signature's k-th mean period (0 where it carries none)."""
    return signature[k + 3] if len(signature) > k + 3 and math.isfinite(signature[k + 3]) else 0.0


@dataclass(frozen=True)
class _Window:
    period: float
    std: float
    random_std: float
    signature: tuple | None


def _weighted_mean(pairs, consistent=False):
    """Inverse-variance mean and its σ; with `consistent`, σ is scaled up by the Birge ratio
    √(χ² / (n − 1)) when the values scatter more than their σ say (Birge 1932, Phys. Rev. 40)."""
    w = [1 / s**2 for _, s in pairs]
    total = sum(w)
    mean = sum(v * wi for (v, _), wi in zip(pairs, w, strict=True)) / total
    std = math.sqrt(1 / total)
    if consistent and len(pairs) > 1:
        chi2 = sum((v - mean) ** 2 * wi for (v, _), wi in zip(pairs, w, strict=True))
        std *= max(1.0, math.sqrt(chi2 / (len(pairs) - 1)))
    return mean, std
