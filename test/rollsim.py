"""Small roll generators for the engine tests: closed forms and a 1-DOF ODE, independent of the engine."""

import math

import numpy as np
from scipy.integrate import solve_ivp


def linear_decay(t, natural_period_s, damping, amplitude_rad):
    """φ(t) = φa e^(−Dω0 t)(cos ωd t + D/√(1−D²) sin ωd t): released from φa at rest."""
    w0 = 2 * math.pi / natural_period_s
    wd = w0 * math.sqrt(1 - damping**2)
    return (
        amplitude_rad
        * np.exp(-damping * w0 * t)
        * (np.cos(wd * t) + damping / math.sqrt(1 - damping**2) * np.sin(wd * t))
    )


def roll_ode(t_eval, natural_period_s, zeta, b2=0.0, phi0=0.0, moment=None):
    """φ'' + 2ζω0 φ' + b2 φ'|φ'| + ω0² φ = m(t), integrated tightly (rtol 1e-10)."""
    w0 = 2 * math.pi / natural_period_s

    def rhs(t, y):
        phi, rate = y
        m = moment(t) if moment is not None else 0.0
        return [rate, m - 2 * zeta * w0 * rate - b2 * rate * abs(rate) - w0**2 * phi]

    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), [phi0, 0.0], t_eval=t_eval, rtol=1e-10, atol=1e-12, method="DOP853")
    return sol.y[0]


def jonswap_moment(peak_period_s, duration_s, seed, gamma=3.3, components=400, scale=1.0):
    """A random roll moment with a JONSWAP-shaped spectrum (random phases), as m(t) per unit inertia."""
    rng = np.random.default_rng(seed)
    wp = 2 * math.pi / peak_period_s
    w = np.linspace(0.3 * wp, 4.0 * wp, components)
    dw = w[1] - w[0]
    w = w + rng.uniform(-dw / 2, dw / 2, components)
    sigma = np.where(w <= wp, 0.07, 0.09)
    s = w**-5 * np.exp(-1.25 * (wp / w) ** 4) * gamma ** np.exp(-((w - wp) ** 2) / (2 * sigma**2 * wp**2))
    amp = np.sqrt(2 * s * dw) * w**2  # moment ∝ wave slope
    amp *= scale / np.sqrt(np.sum(amp**2) / 2)
    phase = rng.uniform(0, 2 * math.pi, components)
    return lambda t: float(np.sum(amp * np.cos(w * t + phase)))
