"""The machinery of the seaway stress test's cases (bench/seaway_stress.py): a Case (a seaway of
bench/seaway_bench.py at another grid seed, and what a variant does to it), the VARIANTS registry
and the helpers the variants draw with. The variants themselves are in seaway_stress_variants.py.

A variant is a case maker (name, k) -> Case, registered in VARIANTS with its family and a line
of text. Every draw is seeded by the variant's name and k, so a case is the same on every run.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from roll_monitor.sim import seaway as simsea
from roll_monitor.sim.seaway import Leg, SeawayRecording, Sensors, Ship

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import seaway_bench as bench  # noqa: E402

G = 9.80665
D = math.radians
GRID_CASES = 60  # seaways of the bench grid (draw_case's i)
MAX_CASES = 64  # per grid seed, 64 grid indices are drawn (with repeats): case k takes the k-th


# ----------------------------------------------------------------- cases


@dataclass
class Case:
    """A seaway to simulate, and what a variant does to it."""

    leg: Leg
    ship: Ship
    sensors: Sensors
    label: str
    params: dict  # what the case was drawn from (grid_i, grid_seed) and the variant's draws
    post: Callable[[SeawayRecording], SeawayRecording] | None = None  # sensor errors on the recording
    config: dict = field(default_factory=dict)  # SeawayConfig changes


class Variant(NamedTuple):
    family: str
    text: str
    make: Callable[[str, int], Case]


VARIANTS: dict[str, Variant] = {}


def variant(name: str, family: str, text: str):
    """Register the decorated case maker (name, k) -> Case as a variant."""

    def register(make):
        VARIANTS[name] = Variant(family, text, make)
        return make

    return register


def seed_for(name: str, k: int) -> int:
    """The grid seed of a variant's case k: four grid seeds per variant, none the bench's own."""
    return 3000 + 17 * (k % 4) + sum(map(ord, name)) % 97


def rng_for(name: str, k: int):
    """The generator of a variant's own draws for case k."""
    return np.random.default_rng([sum(map(ord, name)), k, 5])


def bench_case(name: str, k: int) -> Case:
    """The bench seaway a variant's case k starts from, unchanged."""
    seed = seed_for(name, k)
    i = int(np.random.default_rng([seed, 999]).choice(GRID_CASES, size=MAX_CASES, replace=True)[k])
    leg, ship, sensors, label, _ratio, _heave = bench.draw_case(i, seed)
    return Case(leg, ship, sensors, label, {"grid_i": i, "grid_seed": seed})


def with_post(case: Case, post, **params) -> Case:
    """The case with sensor errors `post` applied to its recording; `params` are recorded with it."""
    return replace(case, post=post, params=case.params | params)


def d2(x: np.ndarray, dt: float) -> np.ndarray:
    """Second derivative of a uniformly sampled signal."""
    return np.gradient(np.gradient(x, dt), dt)


def ou(rng, n: int, dt: float, sigma: float, tau: float) -> np.ndarray:
    """An Ornstein–Uhlenbeck process (stationary σ, correlation time τ) sampled every dt."""
    a = math.exp(-dt / tau)
    e = rng.standard_normal(n) * sigma * math.sqrt(1 - a * a)
    x = np.empty(n)
    x[0] = sigma * rng.standard_normal()
    for j in range(1, n):
        x[j] = a * x[j - 1] + e[j]
    return x


def wave_slope(leg: Leg, ship: Ship, rate_hz: float, seed: int, n: int) -> np.ndarray:
    """The wave slope across the ship, Σ sin μ k a sin(ωe t + ε) (the simulator's roll moment over
    ω0² r, from the same waves as simulate_voyage(seed=seed)), low-passed by λ²/(λ² + B²) like the
    sway of a hull wider than the shorter waves."""
    rng = np.random.default_rng([seed, 11])
    omega, amp, omega_e, (ph_roll, w_roll, *_rest) = simsea._leg_waves(leg, rng)
    k = omega**2 / G
    lam = 2 * math.pi / k
    slope = k * amp * w_roll * lam**2 / (lam**2 + ship.beam_m**2)
    return simsea._sums(1.0 / rate_hz, n + 1, omega_e, ph_roll, slope)[1:]
