"""Synthetic ship roll: a 1-DOF nonlinear roll model in waves, and an IMU that watches it.

Roll equation, per unit virtual inertia (Taylan 2010, Roll Motion of Ships: `a φ'' + b φ' + c φ = M(t)`
divided by `a`, with quadratic damping, a cubic GZ term and GM varying in waves)::

    φ'' + 2ζω0 φ' + b2 φ'|φ'| + ω0² (φ + c3 φ³) g(t) = m(t)

- ω0 = 2π/T0 and T0 = 2 C B / √GM (IMO A.749(18), 2008 IS Code Part B); C is the ship's
  rolling coefficient, or the A.749 estimate C = 0.373 + 0.023 B/d − 0.043 L/100 when 0.
- ζ is the linear damping ratio D1; b2 (1/rad) the quadratic damping per unit inertia.
  Equivalent linearisation (equal energy loss per cycle of φ = φa cos ωt, ∫|sin|³ = 4/3 per
  half cycle): b2 φ'|φ'| ≈ (8/3π) ω φa b2 φ', so with ω ≈ ω0 the damping line is
  ``D(φa) = ζ + (4/(3π)) b2 φa`` (φa in rad), i.e. D1 = ζ, D2 = 4 b2 / (3π) per rad.
- c3 (1/rad²): GZ = GM (φ + c3 φ³). The wall-sided formula gives c3 ≈ BM/(2 GM) − 1/6.
  The period then depends on amplitude: T(φa) ≈ T0 / (1 + (3/8) c3 φa²) (Duffing backbone).
- g(t) = 1 + h cos(ωe t + ε) in regular waves (GM varying by the fraction h as crests and
  troughs pass), 1 + h η(t)/(Hs/2) in irregular waves (η the elevation amidships).
  Damped Mathieu stability (first-order multiple scales, Nayfeh & Mook, *Nonlinear Oscillations*,
  1979, ch. 5, the damped Mathieu equation; docs/method.md): near ωe = 2ω0 the roll grows at the rate
  ``ω0 (√((h/4)² − s²) − ζ)`` with s = ωe/(2ω0) − 1, so growth needs ``h > 4 √(ζ² + s²)``,
  at exact tuning ``h > 4ζ`` (4 D(φa) once quadratic damping acts).
- m(t) = ω0² r sin μ α(t): beam-sea exciting moment Δ g GM α (Taylan 2010, slide "exciting
  moment in beam seas") with α the wave slope k a sin(ωe t + ε), r an effective wave-slope
  coefficient (1 in Taylan 2010) and sin μ the beam component; a sum over JONSWAP
  components in irregular seas.
- Waves, deep water: ω² = g k, λ = g T²/2π. Encounter: ωe = ω − ω² V cos μ / g with μ = 0°
  following, 90° beam, 180° head (the ITTC convention); waves from β (° true) and
  heading ψ give μ = (β + 180° − ψ) mod 360°.
- Pitch: a forced response at the encounter frequency, θ = Σ G k a |cos μ| λ²/(λ² + L²)
  · sin(ωe t + ε) (wave slope seen along the ship, low-passed for waves shorter than L).

The IMU follows REP-103/145: FLU body frame, orientation = yaw-pitch-roll (ZYX) from ENU,
roll positive starboard down, ENU yaw = 90° − compass heading; gyro = body rates
(p, q, r) from the Euler rates; accelerometer = specific force of gravity in the body frame,
g (−sin θ, cos θ sin φ, cos θ cos φ).

Integration: fixed-step classical RK4 on a grid that divides the sample interval (at least
200 steps per shortest period), forcing precomputed on the half-step grid, so a seed gives
the same bytes on every run.

A scenario is a nested dict (a YAML file in `roll_monitor/scenarios/`); every key, its
default and its meaning are in `KEYS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roll_monitor.core import config as rm_params
from roll_monitor.core.estimation.stability import imo_rolling_coefficient
from roll_monitor.core.risk.encounter import KNOT
from roll_monitor.sim.recording import Recording as Recording
from roll_monitor.sim.recording import params_document as params_document
from roll_monitor.sim.recording import write_recording as write_recording
from roll_monitor.sim.scenario import KEYS as KEYS
from roll_monitor.sim.scenario import SCENARIO_DIR as SCENARIO_DIR
from roll_monitor.sim.scenario import WAVE_KINDS as WAVE_KINDS
from roll_monitor.sim.scenario import ScenarioError as ScenarioError
from roll_monitor.sim.scenario import _nest
from roll_monitor.sim.scenario import apply_overrides as apply_overrides
from roll_monitor.sim.scenario import bundled as bundled
from roll_monitor.sim.scenario import load_scenario as load_scenario
from roll_monitor.sim.scenario import resolve as resolve

G = 9.80665  # standard gravity, m/s²


# ---------------------------------------------------------------- physics


def encounter_frequency(omega: np.ndarray | float, speed_mps: float, mu_rad: float):
    """Deep-water encounter frequency ωe = ω − ω² V cos μ / g (μ = 0 following)."""
    return omega - omega**2 * speed_mps * math.cos(mu_rad) / G


def jonswap(omega: np.ndarray, hs: float, tp: float, gamma: float) -> np.ndarray:
    """JONSWAP spectrum S(ω), m²s/rad (DNV-RP-C205 §3.5.5).

    S = A_γ (5/16) Hs² ωp⁴ ω⁻⁵ exp(−(5/4)(ω/ωp)⁻⁴) γ^exp(−(ω−ωp)²/(2σ²ωp²)),
    A_γ = 1 − 0.287 ln γ, σ = 0.07 (ω ≤ ωp) or 0.09.
    """
    wp = 2 * math.pi / tp
    sigma = np.where(omega <= wp, 0.07, 0.09)
    peak = gamma ** np.exp(-((omega - wp) ** 2) / (2 * sigma**2 * wp**2))
    pm = 5 / 16 * hs**2 * wp**4 * omega**-5.0 * np.exp(-1.25 * (omega / wp) ** -4.0)
    return (1 - 0.287 * math.log(gamma)) * pm * peak


@dataclass(frozen=True)
class _Waves:
    omega: np.ndarray  # wave frequencies, rad/s
    amp: np.ndarray  # elevation amplitudes, m
    omega_e: np.ndarray  # encounter frequencies, rad/s (signed)
    phase: np.ndarray  # rad


def _wave_components(flat: dict, rng) -> _Waves | None:
    kind = flat["waves.kind"]
    if kind == "none" or flat["waves.height_m"] == 0:
        return None
    speed = flat["voyage.speed_kn"] * KNOT
    mu = math.radians(flat["waves.mu_deg"])
    if kind == "regular":
        omega = np.array([2 * math.pi / flat["waves.period_s"]])
        amp = np.array([flat["waves.height_m"] / 2])
        phase = np.array([math.radians(flat["waves.parametric_phase_deg"])])
    else:
        n = flat["waves.components"]
        wp = 2 * math.pi / flat["waves.period_s"]
        edges = np.linspace(0.5 * wp, 4.0 * wp, n + 1)
        omega = edges[:-1] + rng.random(n) * np.diff(edges)  # random in equal bins: no repeat period
        amp = np.sqrt(
            2 * jonswap(omega, flat["waves.height_m"], flat["waves.period_s"], flat["waves.gamma"]) * np.diff(edges)
        )
        amp *= flat["waves.height_m"] / (4 * math.sqrt(np.sum(amp**2) / 2))  # Hs = 4 √m0 exactly
        phase = rng.random(n) * 2 * math.pi
    return _Waves(omega, amp, encounter_frequency(omega, speed, mu), phase)


def _forcing(flat: dict, waves: _Waves | None, tau: np.ndarray, omega0: float):
    """Roll moment m(τ) and GM factor g(τ) at the times τ (s from start)."""
    m = np.zeros_like(tau)
    gm = np.ones_like(tau)
    if waves is None:
        return m, gm
    roll_amp = (
        omega0**2
        * flat["waves.slope_coefficient"]
        * math.sin(math.radians(flat["waves.mu_deg"]))
        * waves.omega**2
        / G
        * waves.amp
    )
    h = flat["waves.parametric_h"]
    for part in _chunks(tau.size):
        arg = np.outer(tau[part], waves.omega_e) + waves.phase
        m[part] = np.sin(arg) @ roll_amp
        if h and flat["waves.kind"] == "regular":
            gm[part] = 1 + h * np.cos(arg[:, 0])
        elif h:
            gm[part] = 1 + h * (np.cos(arg) @ waves.amp) / (flat["waves.height_m"] / 2)
    return m, gm


def _pitch(flat: dict, waves: _Waves | None, t: np.ndarray):
    """Pitch θ = Σ G k a |cos μ| λ²/(λ² + L²) sin(ωe t + ε) and its rate at the times t."""
    pitch, rate = np.zeros_like(t), np.zeros_like(t)
    if waves is None:
        return pitch, rate
    k = waves.omega**2 / G
    wavelength = 2 * math.pi / k
    amp = (
        flat["waves.pitch_gain"]
        * k
        * waves.amp
        * abs(math.cos(math.radians(flat["waves.mu_deg"])))
        * wavelength**2
        / (wavelength**2 + flat["ship.length_m"] ** 2)
    )
    for part in _chunks(t.size):
        arg = np.outer(t[part], waves.omega_e) + waves.phase
        pitch[part] = np.sin(arg) @ amp
        rate[part] = np.cos(arg) @ (amp * waves.omega_e)
    return pitch, rate


def _chunks(n: int, size: int = 4096):
    return (slice(start, start + size) for start in range(0, n, size))


def integrate_roll(omega0, zeta, b2, c3, phi0, rate0, step, m_half, gm_half, every):
    """RK4 for φ'' = m − 2ζω0 φ' − b2 φ'|φ'| − ω0²(φ + c3 φ³) g, forcing given on the half-step grid.

    Returns (φ, φ') at every `every`-th step, starting with the initial state.
    """
    two_zw = 2 * zeta * omega0
    w2 = omega0 * omega0
    m_half = m_half.tolist()
    gm_half = gm_half.tolist()
    steps = (len(m_half) - 1) // 2
    phis, rates = [phi0], [rate0]
    phi, p = phi0, rate0
    half = step / 2

    def acc(x, v, j):
        return m_half[j] - two_zw * v - b2 * v * abs(v) - w2 * (x + c3 * x * x * x) * gm_half[j]

    for n in range(steps):
        j = 2 * n
        k1x, k1v = p, acc(phi, p, j)
        k2x = p + half * k1v
        k2v = acc(phi + half * k1x, k2x, j + 1)
        k3x = p + half * k2v
        k3v = acc(phi + half * k2x, k3x, j + 1)
        k4x = p + step * k3v
        k4v = acc(phi + step * k3x, k4x, j + 2)
        phi += step / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        p += step / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if (n + 1) % every == 0:
            phis.append(phi)
            rates.append(p)
    return np.array(phis), np.array(rates)


def _ship(flat: dict) -> dict:
    beam, draught, length = flat["ship.beam_m"], flat["ship.draught_m"], flat["ship.length_m"]
    c_formula = imo_rolling_coefficient(beam, draught, length)
    c = flat["ship.rolling_coefficient"] or c_formula
    if c <= 0:
        raise ScenarioError(f"ship.rolling_coefficient: the A.749 formula gives C = {c:.3f} <= 0 for these B, d, L")
    if flat["ship.natural_period_s"] > 0:
        t0 = flat["ship.natural_period_s"]
        gm = (2 * c * beam / t0) ** 2
    else:
        gm = flat["ship.gm_m"]
        t0 = 2 * c * beam / math.sqrt(gm)
    return {"T0": t0, "gm": gm, "C": c, "C_formula": c_formula}


# ---------------------------------------------------------------- sensors


def quaternion_xyzw(roll, pitch, yaw) -> np.ndarray:
    """ZYX (yaw, pitch, roll) Euler angles to quaternions (x, y, z, w), REP-103."""
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.column_stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )


def body_rates(roll, pitch, roll_rate, pitch_rate, yaw_rate) -> np.ndarray:
    """Body rates (p, q, r) from ZYX Euler rates: p = φ' − ψ' sin θ, q = θ' cos φ + ψ' cos θ sin φ,
    r = −θ' sin φ + ψ' cos θ cos φ."""
    return np.column_stack(
        [
            roll_rate - yaw_rate * np.sin(pitch),
            pitch_rate * np.cos(roll) + yaw_rate * np.cos(pitch) * np.sin(roll),
            -pitch_rate * np.sin(roll) + yaw_rate * np.cos(pitch) * np.cos(roll),
        ]
    )


def gravity_body(roll, pitch) -> np.ndarray:
    """Accelerometer at rest: specific force g (−sin θ, cos θ sin φ, cos θ cos φ), FLU."""
    return G * np.column_stack([-np.sin(pitch), np.cos(pitch) * np.sin(roll), np.cos(pitch) * np.cos(roll)])


def _first_time_above(t, roll, limit_deg):
    above = np.flatnonzero(np.abs(roll) > math.radians(limit_deg))
    return round(float(t[above[0]]), 6) if above.size else None


def simulate(scenario: dict, seed: int | None = None) -> Recording:
    """Simulate `scenario` (a dict as from load_scenario); `seed` overrides scenario["seed"]."""
    flat = resolve(scenario)
    seed = flat["seed"] if seed is None else int(seed)
    flat["seed"] = seed
    rng_waves, rng_sensor, rng_inputs = (np.random.default_rng([seed, k]) for k in range(3))
    ship = _ship(flat)
    omega0 = 2 * math.pi / ship["T0"]
    zeta, b2, c3 = flat["ship.zeta"], flat["ship.b2_per_rad"], flat["ship.c3_per_rad2"]
    waves = _wave_components(flat, rng_waves)

    rate = flat["sensors.rate_hz"]
    dt = 1.0 / rate
    n_samples = int(math.floor(flat["duration_s"] * rate + 1e-9)) + 1
    shortest = ship["T0"]
    if waves is not None:
        fastest = float(np.max(np.abs(waves.omega_e)))
        if fastest > 0:
            shortest = min(shortest, 2 * math.pi / fastest)
    every = max(1, math.ceil(dt / (shortest / 200)))
    step = dt / every
    tau = np.arange(2 * every * (n_samples - 1) + 1) * (step / 2)
    m_half, gm_half = _forcing(flat, waves, tau, omega0)
    phi0 = math.radians(flat["initial.roll_deg"])
    rate0 = math.radians(flat["initial.roll_rate_deg_s"])
    roll, roll_rate = integrate_roll(omega0, zeta, b2, c3, phi0, rate0, step, m_half, gm_half, every)
    t = np.arange(n_samples) * dt
    capsized = np.flatnonzero(~(np.abs(roll) < math.pi / 2))
    if capsized.size:
        raise ScenarioError(
            f"roll passes 90 deg at t = {t[capsized[0]]:.1f} s (the ship capsizes): "
            "lower the waves or waves.parametric_h, or raise the damping"
        )
    pitch, pitch_rate = _pitch(flat, waves, t)
    heading = flat["voyage.heading_deg"] % 360.0
    yaw = np.full(n_samples, math.radians((90.0 - heading + 180.0) % 360.0 - 180.0))

    # IMU: the ship rolls about the list; noise on the angles; bias and noise on the gyro.
    list_rad = math.radians(flat["sensors.list_deg"])
    attitude_roll = roll + list_rad
    noise = math.radians(flat["sensors.roll_noise_deg"])
    meas_roll = attitude_roll + noise * rng_sensor.standard_normal(n_samples)
    meas_pitch = pitch + noise * rng_sensor.standard_normal(n_samples)
    gyro = body_rates(attitude_roll, pitch, roll_rate, pitch_rate, np.zeros(n_samples))
    gyro[:, 0] += math.radians(flat["sensors.gyro_bias_deg_s"])
    gyro += math.radians(flat["sensors.gyro_noise_deg_s"]) * rng_sensor.standard_normal((n_samples, 3))
    accel = gravity_body(attitude_roll, pitch)
    has_orientation = flat["sensors.orientation"]
    quat = quaternion_xyzw(meas_roll, meas_pitch, yaw) if has_orientation else np.zeros((n_samples, 4))
    stamps = flat["start_time_s"] + t
    jitter = flat["sensors.jitter_s"]
    if jitter > 0:
        stamps = stamps + np.clip(jitter * rng_sensor.standard_normal(n_samples), -0.45 * dt, 0.45 * dt)
    n_drop = int(round(flat["sensors.dropped_fraction"] * n_samples))
    keep = np.ones(n_samples, bool)
    keep[rng_sensor.choice(n_samples, size=n_drop, replace=False)] = False

    # Inputs at 1 Hz.
    t_in = np.arange(int(math.floor(flat["duration_s"])) + 1, dtype=float)
    stamps_in = flat["start_time_s"] + t_in
    speed_mps = flat["voyage.speed_kn"] * KNOT
    speed = np.abs(speed_mps + flat["sensors.speed_noise_kn"] * KNOT * rng_inputs.standard_normal(t_in.size))
    headings = (heading + flat["sensors.heading_noise_deg"] * rng_inputs.standard_normal(t_in.size)) % 360.0
    mu_deg = flat["waves.mu_deg"] % 360.0
    from_deg = (mu_deg + heading - 180.0) % 360.0
    empty = np.zeros(0)
    wave_on = flat["sensors.waves"] and waves is not None

    truth = _truth(flat, ship, waves, t, roll, from_deg, int(keep.sum()))
    ros = {
        "ship.beam_m": flat["ship.beam_m"],
        "ship.length_m": flat["ship.length_m"],
        "ship.draught_m": flat["ship.draught_m"],
        "ship.rolling_coefficient": round(ship["C"], 6) if flat["params.rolling_coefficient"] else 0.0,
        "ship.gm_reference_m": round(ship["gm"], 6) if flat["params.gm_reference"] else 0.0,
        "ship.max_speed_kn": flat["ship.max_speed_kn"],
    }
    if flat["params.waves"] and waves is not None:
        ros["waves.period_s"] = flat["waves.period_s"]
        ros["waves.from_deg"] = from_deg
    try:
        rm_params.validate(ros)
    except rm_params.ParameterError as error:
        raise ScenarioError(f"the ship's ROS parameters are out of range: {error}") from None

    return Recording(
        t=t,
        roll=roll,
        pitch=pitch,
        yaw=yaw,
        imu_t_s=stamps[keep],
        imu_orientation_xyzw=quat[keep],
        imu_angular_velocity=gyro[keep],
        imu_linear_acceleration=accel[keep],
        imu_has_orientation=has_orientation,
        speed_t_s=stamps_in if flat["sensors.speed"] else empty,
        speed_mps=speed if flat["sensors.speed"] else empty,
        heading_t_s=stamps_in if flat["sensors.heading"] else empty,
        heading_deg=headings if flat["sensors.heading"] else empty,
        wave_t_s=stamps_in if wave_on else empty,
        wave_period_s=np.full(t_in.size, flat["waves.period_s"]) if wave_on else empty,
        wave_from_deg=np.full(t_in.size, from_deg) if wave_on else empty,
        truth=truth,
        params=ros,
        scenario=_nest(flat),
    )


def _truth(flat, ship, waves, t, roll, from_deg, imu_samples) -> dict:
    zeta, b2 = flat["ship.zeta"], flat["ship.b2_per_rad"]
    t0 = ship["T0"]
    d2 = 4 * b2 / (3 * math.pi)
    has_waves = waves is not None
    te = wave_length = detuning = None
    if has_waves:
        omega = 2 * math.pi / flat["waves.period_s"]
        we = encounter_frequency(omega, flat["voyage.speed_kn"] * KNOT, math.radians(flat["waves.mu_deg"]))
        te = 2 * math.pi / abs(we) if we != 0 else None
        wave_length = G * flat["waves.period_s"] ** 2 / (2 * math.pi)
        detuning = abs(we) * t0 / (4 * math.pi) - 1  # s = ωe/(2ω0) − 1

    def r(x, digits=6):
        return None if x is None else round(float(x), digits)

    return {
        "scenario": flat["name"],
        "description": flat["description"],
        "seed": flat["seed"],
        "duration_s": flat["duration_s"],
        "start_time_s": flat["start_time_s"],
        "sample_rate_hz": flat["sensors.rate_hz"],
        "imu_samples": imu_samples,
        "natural_period_s": r(t0),
        "damped_period_s": r(t0 / math.sqrt(1 - zeta**2)),
        "zeta": zeta,
        "b2_per_rad": b2,
        "c3_per_rad2": flat["ship.c3_per_rad2"],
        "damping_D1": zeta,
        "damping_D2_per_rad": r(d2, 8),
        "damping_D2_per_deg": r(d2 * math.pi / 180, 8),
        "damping_line": "D(phi_a) = zeta + 4*b2/(3*pi)*phi_a (phi_a in rad; equivalent linearisation of b2*phi'|phi'|)",
        "damping_at_5_deg": r(zeta + d2 * math.radians(5.0), 8),
        "gm_m": r(ship["gm"]),
        "rolling_coefficient": r(ship["C"]),
        "rolling_coefficient_a749": r(ship["C_formula"]),
        "beam_m": flat["ship.beam_m"],
        "length_m": flat["ship.length_m"],
        "draught_m": flat["ship.draught_m"],
        "speed_kn": flat["voyage.speed_kn"],
        "heading_deg": flat["voyage.heading_deg"] % 360.0,
        "wave_kind": flat["waves.kind"],
        "wave_period_s": flat["waves.period_s"] if has_waves else None,
        "wave_height_m": flat["waves.height_m"] if has_waves else None,
        "wave_length_m": r(wave_length, 3),
        "wave_from_deg": r(from_deg) if has_waves else None,
        "mu_deg": flat["waves.mu_deg"] if has_waves else None,
        "encounter_period_s": r(te),
        "tuning_T0_over_Te": r(t0 / te) if te else None,
        "parametric_h": flat["waves.parametric_h"] if has_waves else 0.0,
        "parametric_detuning": r(detuning),
        "parametric_threshold_h": r(4 * math.sqrt(zeta**2 + detuning**2)) if has_waves else None,
        "parametric_threshold": "h > 4*sqrt(zeta^2 + s^2), s = omega_e/(2*omega_0) - 1 (damped Mathieu, first order)",
        "initial_roll_deg": flat["initial.roll_deg"],
        "list_deg": flat["sensors.list_deg"],
        "roll_noise_deg": flat["sensors.roll_noise_deg"],
        "gyro_bias_deg_s": flat["sensors.gyro_bias_deg_s"],
        "dropped_fraction": flat["sensors.dropped_fraction"],
        "jitter_s": flat["sensors.jitter_s"],
        "max_abs_roll_deg": r(np.degrees(np.max(np.abs(roll))), 4),
        "first_exceeds_5_deg_time_s": _first_time_above(t, roll, 5.0),
        "first_exceeds_10_deg_time_s": _first_time_above(t, roll, 10.0),
    }
