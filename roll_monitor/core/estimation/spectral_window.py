"""What the Welch estimate's spectral window does to a fitted resonance, and the damping corrected for it.

A direct spectral estimate from a tapered segment is, in expectation, the true spectrum convolved
with the taper's spectral window |W(f)|², and averaging segments (Welch) leaves that expectation
as it is (Percival & Walden 1993, *Spectral Analysis for Physical Applications*, §6.3). For the
Hann taper, in units u of the bin width 2π/T_seg (Harris 1978, Proc. IEEE 66, 51–83)::

    W(u) = ½ sinc(u) + ¼ sinc(u − 1) + ¼ sinc(u + 1),   sinc(u) = sin(πu)/(πu)

A resonance of half-power width 2ζω0 close to the bin width is widened by it, so a fit to the
Welch spectrum finds ζ too large, the more so for long periods in short segments (a 19 s ship
with ζ = 0.02 in 300 s segments: 0.030–0.035). The fit's ζ is therefore corrected by the parametric bootstrap
bias correction (Efron & Tibshirani 1993, *An Introduction to the Bootstrap*, §10.6): ζ* is the
damping whose windowed model, fitted as the data were, gives the ζ that the data gave. The
window is symmetric and moves ω0 far less, so the fits' ω0 stays as fitted.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

OVERSAMPLE = 8  # points of the window per bin
HALF_WIDTH_BINS = 4  # the window is summed over ±this many bins (beyond, |W|² < 10⁻⁵ of its peak)
ITERATIONS = 4  # fixed-point steps of the correction


def hann_window_offsets() -> tuple[np.ndarray, np.ndarray]:
    """(offsets u in bins, weights |W(u)|² summing to 1) of the Hann spectral window."""
    u = np.arange(-HALF_WIDTH_BINS * OVERSAMPLE, HALF_WIDTH_BINS * OVERSAMPLE + 1) / OVERSAMPLE
    w = 0.5 * np.sinc(u) + 0.25 * np.sinc(u - 1) + 0.25 * np.sinc(u + 1)
    weights = w**2
    return u, weights / weights.sum()


def windowed(model: Callable[[np.ndarray], np.ndarray], omega: np.ndarray, bin_width: float) -> np.ndarray:
    """The expected Welch estimate at the bins `omega` of a spectrum (or a frequency response) given
    by model(ω) (any shape of ω, real or complex): the model summed over the Hann spectral window."""
    u, weights = hann_window_offsets()
    fine = omega[:, None] + u[None, :] * bin_width
    return model(fine) @ weights


def corrected_damping(zeta_fit: float, zeta_bounds, apparent: Callable[[float], float]) -> tuple[float, float]:
    """(ζ*, dζ*/dζ_fit): the damping whose windowed model the fit reads as zeta_fit, where apparent(ζ)
    is the ζ that the fit finds in the windowed model of damping ζ. ζ* is found by the fixed point
    ζ ← ζ · zeta_fit / apparent(ζ). The derivative scales σ(ζ); it is infinite (no damping can be
    told) when even the least damping the fits allow reads as zeta_fit or more: the resonance is no
    wider than the window."""
    lower, upper = zeta_bounds
    if apparent(lower) >= zeta_fit:
        return lower, math.inf
    zeta = zeta_fit
    for _ in range(ITERATIONS):
        zeta = min(max(zeta * zeta_fit / apparent(zeta), lower), upper)
    step = 0.02 * zeta
    slope = (apparent(zeta + step) - apparent(zeta - step)) / (2 * step)
    return zeta, (1.0 / slope if slope > 0 else math.inf)
