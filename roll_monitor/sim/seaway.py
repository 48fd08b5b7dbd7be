"""Seaway voyages for the at-sea T0 estimator: any spectrum, heave in the IMU, short-crested seas, legs.

The roll model is the one of `roll_monitor.sim.simulate` (per unit virtual inertia)::

    φ'' + 2ζω0 φ' + b2 φ'|φ'| + ω0² (φ + c3 φ³) = m(t),   ω0 = 2π/T0,  T0 = 2CB/√GM (IMO A.749)

driven by a sum of wave components i (frequency ωi, amplitude ai, direction μi relative to the
bow: 0 following, 90° beam, 180° head, ITTC) at their encounter frequency
ωe,i = ωi − ωi² V cos μi / g:

- roll moment m = ω0² r Σ sin μi ki ai sin(ωe,i t + εi) (beam-sea wave-slope moment, Taylan 2010,
  *Roll Motion of Ships*, with an effective slope coefficient r), ki = ωi²/g (deep water);
- pitch θ = G Σ cos μi ki ai λi²/(λi² + L²) sin(ωe,i t + εi) (slope along the ship, low-passed for
  waves shorter than the ship);
- heave z = Σ Ri ai cos(ωe,i t + εi) with Ri = λi²/(λi² + Le²), Le = L|cos μi| + B|sin μi|: the ship
  follows the surface in long waves (heave RAO → 1), averages out waves shorter than its
  waterplane. The IMU's vertical specific force minus g is z'' = −Σ Ri ai ωe,i² cos(ωe,i t + εi),
  plus accelerometer bias and white noise.

Sea spectra (per wave system): JONSWAP (DNV-RP-C205 §3.5.5), Pierson–Moskowitz = JONSWAP with
γ = 1; a sea state is any sum of systems (e.g. swell + wind sea). Short-crested seas: each
component's direction is drawn from the cos^(2s)((μ − μ̄)/2) spreading function (Longuet-Higgins
et al. 1963); the roll moment (∝ sin μ) and the heave (∝ 1) then do not share every wave's phase,
which lowers their coherence. Hs = 4 √m0 holds per system exactly (amplitudes rescaled).

A voyage is a list of legs (sea state, heading, speed or T0/GM changing at given times); the roll
state is carried across leg boundaries. Integration is fixed-step RK4 (at least 20 steps per
shortest encounter or natural period); a seed gives the same numbers on every run.

Truth per leg: T0, GM, C, and the equivalent linear damping at the leg's roll level by stochastic
linearisation (Roberts & Spanos, *Random Vibration and Statistical Linearization*, 1990, ch. 5):
for Gaussian roll rate of standard deviation σv, b2 φ'|φ'| ≈ b2 √(8/π) σv φ', so
``D_eq = ζ + b2 √(8/π) σv / (2 ω0)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from roll_monitor.core.estimation.gm_change import gm_from_period
from roll_monitor.core.risk.encounter import KNOT
from roll_monitor.sim.simulate import G, jonswap

STEPS_PER_PERIOD = 20
DIRECTIONS = 8  # waves per frequency component in a short-crested sea, each its own frequency and direction


@dataclass(frozen=True)
class WaveSystem:
    """One wave system: JONSWAP (gamma = 1: Pierson–Moskowitz) from mean encounter angle mu_deg."""

    hs_m: float
    tp_s: float
    gamma: float = 1.0
    mu_deg: float = 90.0
    spreading_s: float = 0.0  # cos^(2s) spreading exponent; 0 = long-crested
    components: int = 300


@dataclass(frozen=True)
class Leg:
    """A stretch of voyage at one sea state, heading (in the systems' mu_deg), speed and T0."""

    duration_s: float
    natural_period_s: float
    waves: tuple[WaveSystem, ...]
    speed_kn: float = 0.0


@dataclass(frozen=True)
class Ship:
    beam_m: float = 20.0
    length_m: float = 120.0
    draught_m: float = 7.0
    rolling_coefficient: float = 0.39  # C in T0 = 2CB/√GM
    zeta: float = 0.03
    b2_per_rad: float = 0.1
    c3_per_rad2: float = 0.0
    slope_coefficient: float = 0.7
    pitch_gain: float = 1.0


@dataclass(frozen=True)
class Sensors:
    rate_hz: float = 5.0
    roll_noise_rad: float = math.radians(0.05)
    gyro_noise_rad_s: float = math.radians(0.02)
    accel_noise_m_s2: float = 0.02
    accel_bias_m_s2: float = 0.05
    heave: bool = True  # False: the vertical acceleration is NaN (no accelerometer channel used)


@dataclass
class SeawayRecording:
    """Samples as the estimator takes them (SI), and the truth of every leg."""

    t_s: np.ndarray
    roll_rad: np.ndarray
    roll_rate_rad_s: np.ndarray
    pitch_rad: np.ndarray
    heave_accel_m_s2: np.ndarray  # vertical specific force minus g, or NaN
    true_roll_rad: np.ndarray
    legs: list[dict] = field(default_factory=list)


def spreading_angles(s: float, n: int, rng) -> np.ndarray:
    """Direction offsets Δμ (rad) drawn from D(Δμ) ∝ cos^(2s)(Δμ/2) on (−π, π) (inverse CDF on a grid)."""
    if s <= 0:
        return np.zeros(n)
    grid = np.linspace(-math.pi, math.pi, 2001)
    cdf = np.cumsum(np.cos(grid / 2) ** (2 * s))
    cdf = (cdf - cdf[0]) / (cdf[-1] - cdf[0])
    return np.interp(rng.random(n), cdf, grid)


def wave_count(system: WaveSystem) -> int:
    """How many waves the system is simulated with: its components, DIRECTIONS times as many when
    short-crested."""
    return system.components * (DIRECTIONS if system.spreading_s > 0 else 1)


def wave_components(system: WaveSystem, rng):
    """Per wave: (ω, a, μ̄, ε_roll, a_roll, ε_heave, a_heave, ε_pitch, a_pitch).

    Random frequencies in equal bins over 0.5–4 ωp, Hs = 4 √m0 exactly. A short-crested system
    has DIRECTIONS times as many waves, each at its own frequency and in its own direction μj,
    drawn from the spreading function (single summation: many directions on one frequency would
    not give an ergodic sea, Jefferys 1987, *Applied Ocean Research* 9). All meet the ship at the
    encounter frequency of the mean direction μ̄ (the Doppler spread across the spreading is
    neglected). Weighted by sin μj (roll moment), 1 (heave) and cos μj (pitch), the waves of one
    Welch bin sum to roll, heave and pitch of different amplitudes and phases: that is what
    lowers the coherence."""
    n = wave_count(system)
    wp = 2 * math.pi / system.tp_s
    edges = np.linspace(0.5 * wp, 4.0 * wp, n + 1)
    omega = edges[:-1] + rng.random(n) * np.diff(edges)
    amp = np.sqrt(2 * jonswap(omega, system.hs_m, system.tp_s, system.gamma) * np.diff(edges))
    amp *= system.hs_m / (4 * math.sqrt(np.sum(amp**2) / 2))
    mean_mu = math.radians(system.mu_deg)
    mu = mean_mu + spreading_angles(system.spreading_s, n, rng)
    phase = np.exp(1j * rng.random(n) * 2 * math.pi)

    def weighted(weights):
        z = weights * phase
        return np.angle(z), np.abs(z)

    return (omega, amp, np.full(n, mean_mu)) + weighted(np.sin(mu)) + weighted(np.ones_like(mu)) + weighted(np.cos(mu))


def _leg_waves(leg: Leg, rng):
    parts = [wave_components(system, rng) for system in leg.waves]
    omega, amp, mu, *rest = (np.concatenate([p[k] for p in parts]) for k in range(9))
    omega_e = omega - omega**2 * leg.speed_kn * KNOT * np.cos(mu) / G
    return omega, amp, omega_e, rest


def _rk4(omega0, zeta, b2, c3, phi, rate, step, m_half, every):
    """RK4 of φ'' = m − 2ζω0φ' − b2φ'|φ'| − ω0²(φ + c3φ³), m on the half-step grid; every `every`-th step."""
    two_zw, w2, half = 2 * zeta * omega0, omega0 * omega0, step / 2
    m = m_half.tolist()
    out_phi, out_rate = [], []
    for n in range((len(m) - 1) // 2):
        j = 2 * n
        k1x, k1v = rate, m[j] - two_zw * rate - b2 * rate * abs(rate) - w2 * (phi + c3 * phi**3)
        x, v = phi + half * k1x, rate + half * k1v
        k2x, k2v = v, m[j + 1] - two_zw * v - b2 * v * abs(v) - w2 * (x + c3 * x**3)
        x, v = phi + half * k2x, rate + half * k2v
        k3x, k3v = v, m[j + 1] - two_zw * v - b2 * v * abs(v) - w2 * (x + c3 * x**3)
        x, v = phi + step * k3x, rate + step * k3v
        k4x, k4v = v, m[j + 2] - two_zw * v - b2 * v * abs(v) - w2 * (x + c3 * x**3)
        phi += step / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        rate += step / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if (n + 1) % every == 0:
            out_phi.append(phi)
            out_rate.append(rate)
    return np.array(out_phi), np.array(out_rate), phi, rate


def _sums(dt, n, omega_e, phase, amp, kind="sin"):
    """Σ amp sin (or cos)(ωe t + ε) on the uniform grid t = j dt, j = 0…n−1.

    exp(i ωe (t_c + j dt)) = exp(i ωe t_c) · exp(i ωe j dt): the chunk matrix is computed once and
    each chunk is one complex matrix–vector product. The chunk matrix holds at most 2²⁰ entries
    (16 MB), whatever the number of waves."""
    chunk = max(16, min(2048, 2**20 // max(omega_e.size, 1)))
    base = np.exp(1j * np.outer(np.arange(min(chunk, n)) * dt, omega_e))
    out = np.empty(n)
    for start in range(0, n, chunk):
        size = min(chunk, n - start)
        z = base[:size] @ (amp * np.exp(1j * (omega_e * start * dt + phase)))
        out[start : start + size] = z.imag if kind == "sin" else z.real
    return out


def simulate_voyage(legs, ship: Ship = Ship(), sensors: Sensors = Sensors(), seed: int = 0) -> SeawayRecording:
    """Simulate the legs one after the other; samples every 1/rate_hz s from t = 0."""
    rng_waves, rng_sensor = np.random.default_rng([seed, 11]), np.random.default_rng([seed, 12])
    dt = 1.0 / sensors.rate_hz
    phi = rate = 0.0
    t_start = 0.0
    chunks: dict[str, list] = {k: [] for k in ("t", "roll", "rate", "pitch", "heave")}
    truth = []
    for leg in legs:
        omega, amp, omega_e, (ph_roll, w_roll, ph_heave, w_heave, ph_pitch, w_pitch) = _leg_waves(leg, rng_waves)
        omega0 = 2 * math.pi / leg.natural_period_s
        shortest = min(leg.natural_period_s, 2 * math.pi / max(float(np.max(np.abs(omega_e))), 1e-9))
        every = max(1, math.ceil(dt / (shortest / STEPS_PER_PERIOD)))
        step = dt / every
        n = int(round(leg.duration_s / dt))
        k = omega**2 / G
        roll_amp = omega0**2 * ship.slope_coefficient * k * amp * w_roll
        m_half = _sums(step / 2, 2 * every * n + 1, omega_e, ph_roll, roll_amp)
        roll, roll_rate, phi, rate = _rk4(
            omega0, ship.zeta, ship.b2_per_rad, ship.c3_per_rad2, phi, rate, step, m_half, every
        )
        t = (np.arange(n) + 1) * dt
        wavelength = 2 * math.pi / k
        pitch_amp = ship.pitch_gain * k * amp * w_pitch * wavelength**2 / (wavelength**2 + ship.length_m**2)
        pitch = _sums(dt, n + 1, omega_e, ph_pitch, pitch_amp)[1:]
        mean_mu = np.concatenate([np.full(wave_count(s), math.radians(s.mu_deg)) for s in leg.waves])
        reach = ship.length_m * np.abs(np.cos(mean_mu)) + ship.beam_m * np.abs(np.sin(mean_mu))
        heave_acc = _sums(
            dt,
            n + 1,
            omega_e,
            ph_heave,
            -amp * w_heave * omega_e**2 * wavelength**2 / (wavelength**2 + reach**2),
            "cos",
        )[1:]
        for key, value in (
            ("t", t_start + t),
            ("roll", roll),
            ("rate", roll_rate),
            ("pitch", pitch),
            ("heave", heave_acc),
        ):
            chunks[key].append(value)
        sigma_v = float(np.std(roll_rate))
        truth.append(
            {
                "start_s": t_start,
                "end_s": t_start + n * dt,
                "natural_period_s": leg.natural_period_s,
                "gm_m": gm_from_period(leg.natural_period_s, 0.0, ship.rolling_coefficient, ship.beam_m)[0],
                "rolling_coefficient": ship.rolling_coefficient,
                "roll_std_rad": float(np.std(roll)),
                "roll_rate_std_rad_s": sigma_v,
                "damping_equivalent": ship.zeta + ship.b2_per_rad * math.sqrt(8 / math.pi) * sigma_v / (2 * omega0),
                "tp_over_t0": [s.tp_s / leg.natural_period_s for s in leg.waves],
            }
        )
        t_start += n * dt
    t = np.concatenate(chunks["t"])
    true_roll = np.concatenate(chunks["roll"])
    n_all = t.size
    heave = (
        np.concatenate(chunks["heave"])
        + sensors.accel_bias_m_s2
        + sensors.accel_noise_m_s2 * rng_sensor.standard_normal(n_all)
    )
    if not sensors.heave:
        heave[:] = np.nan
    return SeawayRecording(
        t_s=t,
        roll_rad=true_roll + sensors.roll_noise_rad * rng_sensor.standard_normal(n_all),
        roll_rate_rad_s=np.concatenate(chunks["rate"]) + sensors.gyro_noise_rad_s * rng_sensor.standard_normal(n_all),
        pitch_rad=np.concatenate(chunks["pitch"]) + sensors.roll_noise_rad * rng_sensor.standard_normal(n_all),
        heave_accel_m_s2=heave,
        true_roll_rad=true_roll,
        legs=truth,
    )


def simulate_seaway(
    duration_s: float,
    natural_period_s: float,
    waves,
    ship: Ship = Ship(),
    sensors: Sensors = Sensors(),
    speed_kn: float = 0.0,
    seed: int = 0,
) -> SeawayRecording:
    """One leg: a steady ship in a steady sea."""
    return simulate_voyage([Leg(duration_s, natural_period_s, tuple(waves), speed_kn)], ship, sensors, seed)


def linear_roll_std(leg: Leg, ship: Ship, damping: float) -> float:
    """Roll σ of the linear system with damping ratio D over the legs's mean spectrum:
    σ² = Σ_i ½ |m_i|² / |ω0² − ωe,i² + 2iDω0ωe,i|² with |m_i| = ω0² r |sin μ| k_i a_i (long-crested)."""
    omega0 = 2 * math.pi / leg.natural_period_s
    total = 0.0
    for system in leg.waves:
        wp = 2 * math.pi / system.tp_s
        omega = np.linspace(0.5 * wp, 4.0 * wp, 2000)
        s = jonswap(omega, system.hs_m, system.tp_s, system.gamma)
        mu = math.radians(system.mu_deg)
        we = np.abs(omega - omega**2 * leg.speed_kn * KNOT * math.cos(mu) / G)
        m = omega0**2 * ship.slope_coefficient * abs(math.sin(mu)) * omega**2 / G
        h2 = 1.0 / np.abs(omega0**2 - we**2 + 2j * damping * omega0 * we) ** 2
        total += float(np.sum(m**2 * h2 * s) * (omega[1] - omega[0]))
    return math.sqrt(total)


def scale_to_roll(leg: Leg, ship: Ship, roll_std_rad: float) -> Leg:
    """The leg with every system's Hs scaled so that the stochastically linearised roll σ is roll_std_rad."""
    omega0 = 2 * math.pi / leg.natural_period_s
    damping = ship.zeta + ship.b2_per_rad * math.sqrt(8 / math.pi) * omega0 * roll_std_rad / (2 * omega0)
    factor = roll_std_rad / linear_roll_std(leg, ship, damping)
    systems = tuple(
        WaveSystem(s.hs_m * factor, s.tp_s, s.gamma, s.mu_deg, s.spreading_s, s.components) for s in leg.waves
    )
    return Leg(leg.duration_s, leg.natural_period_s, systems, leg.speed_kn)
