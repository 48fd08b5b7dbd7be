"""Bounded Levenberg–Marquardt least squares for the seaway fits: a few parameters, many problems.

Minimises ½‖r_b(θ_b)‖² over the box lower ≤ θ_b ≤ upper for a batch of problems b at once (the
starting points of one fit, or its jackknife replicates). Each iteration solves the damped normal
equations with Marquardt's scaling (Marquardt 1963, *J. SIAM* 11, 431–441; Moré 1978, *Lecture
Notes in Mathematics* 630)::

    (JᵀJ + λ diag(JᵀJ)) δ = −Jᵀr

and projects θ + δ onto the box. A step is kept when the cost falls, and λ follows the gain ratio
ρ = (actual reduction) / (reduction predicted by the linear model): λ ← λ max(1/3, 1 − (2ρ − 1)³)
after a kept step, λ ← λν, ν ← 2ν after a rejected one (Madsen, Nielsen & Tingleff 2004, *Methods
for non-linear least squares problems*, IMM DTU, §3.2). A problem stops when a kept step lowers
its cost by less than FTOL of it, or its step is smaller than XTOL (‖θ‖ + XTOL), as scipy's
`least_squares` does with its defaults. The model returns the residuals and the Jacobian of every
problem in one call, so that work they share (a QR factorisation in the frequency-response fit)
is done once, in stacked numpy operations.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

FTOL = 1e-8
XTOL = 1e-8
MAX_ITERATIONS = 200
MAX_DAMPING = 1e16  # λ beyond this: no step lowers the cost any more

# model(θ of shape (B, p)) = (r of shape (B, m), ∂r/∂θ of shape (B, m, p))
Model = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Solution:
    """Per problem (first axis): the solution θ (`x`), the residuals and the Jacobian there, ½‖r‖²."""

    x: np.ndarray
    fun: np.ndarray
    jac: np.ndarray
    cost: np.ndarray

    def row(self, b: int) -> Solution:
        """Problem b's solution alone (arrays without the batch axis)."""
        return Solution(self.x[b], self.fun[b], self.jac[b], self.cost[b])


def solve(model: Model, theta0, lower, upper, max_iterations: int = MAX_ITERATIONS) -> Solution:
    """For each row θ0_b of theta0 (B × p, clipped into the box), the θ_b in [lower, upper] that
    minimises ½‖r_b(θ_b)‖²."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    theta = np.clip(np.atleast_2d(np.asarray(theta0, float)), lower, upper)
    r, jac = model(theta)
    cost = 0.5 * np.einsum("bm,bm->b", r, r)
    damping = np.full(theta.shape[0], 1e-3)
    growth = np.full(theta.shape[0], 2.0)
    active = np.ones(theta.shape[0], bool)
    for _ in range(max_iterations):
        normal = np.einsum("bmi,bmj->bij", jac, jac)
        gradient = np.einsum("bmi,bm->bi", jac, r)
        scale = np.maximum(np.einsum("bii->bi", normal), 1e-300)
        damped = normal + (damping[:, None] * scale)[:, :, None] * np.eye(theta.shape[1])
        step = np.linalg.solve(damped, -gradient[:, :, None])[:, :, 0]
        trial = np.clip(theta + step, lower, upper)
        step = trial - theta
        active &= np.linalg.norm(step, axis=1) > XTOL * (np.linalg.norm(theta, axis=1) + XTOL)
        if not np.any(active):
            break
        predicted = -np.einsum("bi,bi->b", gradient, step) - 0.5 * np.einsum("bi,bij,bj->b", step, normal, step)
        r_trial, jac_trial = model(trial)
        cost_trial = 0.5 * np.einsum("bm,bm->b", r_trial, r_trial)
        with np.errstate(invalid="ignore"):
            kept = active & (cost_trial < cost)  # False where the trial cost is not finite
        reduction = np.where(kept, cost - cost_trial, 0.0)
        rho = np.where(kept & (predicted > 0), reduction / np.where(predicted > 0, predicted, 1.0), 0.0)
        theta = np.where(kept[:, None], trial, theta)
        r = np.where(kept[:, None], r_trial, r)
        jac = np.where(kept[:, None, None], jac_trial, jac)
        cost = np.where(kept, cost_trial, cost)
        rejected = active & ~kept
        damping = np.where(kept, damping * np.maximum(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3), damping)
        damping = np.where(rejected, damping * growth, damping)
        growth = np.where(rejected, 2.0 * growth, 2.0)
        active &= ~(kept & (reduction <= FTOL * (cost + reduction))) & (damping <= MAX_DAMPING)
        if not np.any(active):
            break
    return Solution(theta, r, jac, cost)
