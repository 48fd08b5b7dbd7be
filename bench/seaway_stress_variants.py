"""The variants of the seaway stress test, registered in seaway_stress_cases.VARIANTS in the
order the tables show them: sensor errors applied to the simulated recording (`Case.post`:
mounting misalignment, slow IMUs, AHRS drift, a gyro-only IMU, lever arms, quantisation,
dropouts, time-stamp jitter and latency), estimator settings (`Case.config`), or a sea or ship
outside the bench grid.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import asdict, replace

import numpy as np

from roll_monitor.core.estimation.attitude import GyroRollFilter
from roll_monitor.sim.seaway import Leg, WaveSystem, scale_to_roll

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from seaway_stress_cases import (  # noqa: E402
    D,
    G,
    VARIANTS,
    bench_case,
    d2,
    ou,
    rng_for,
    variant,
    wave_slope,
    with_post,
)

__all__ = ["VARIANTS"]


# ----------------------------------------------------------------- 0. control


@variant("control", "0 control", "the bench's own draw_case at other grid seeds, unchanged")
def v_control(name, k):
    """No error: how the estimator does on the grid seeds the variants start from."""
    return bench_case(name, k)


# ----------------------------------------------------------------- 1. mounting misalignment


def misaligned(name, k, yaw_range_deg, tilt_range_deg):
    """An IMU mounted turned by a yaw ψ about the vertical and tilted by small roll/pitch offsets:
    its roll reads φ cos ψ + θ sin ψ, its pitch θ cos ψ − φ sin ψ. The heave, the vertical
    specific force from the IMU's own attitude, is unaffected."""
    case = bench_case(name, k)
    r = rng_for(name, k)
    yaw = D(r.uniform(*yaw_range_deg)) * r.choice([-1, 1])
    droll = D(r.uniform(*tilt_range_deg)) * r.choice([-1, 1])
    dpitch = D(r.uniform(*tilt_range_deg)) * r.choice([-1, 1])

    def post(rec):
        c, s = math.cos(yaw), math.sin(yaw)
        roll, pitch = rec.roll_rad.copy(), rec.pitch_rad.copy()
        rec.roll_rad = c * roll + s * pitch + droll
        rec.pitch_rad = c * pitch - s * roll + dpitch
        return rec

    degrees = {"yaw_deg": math.degrees(yaw), "droll_deg": math.degrees(droll), "dpitch_deg": math.degrees(dpitch)}
    return with_post(case, post, **degrees)


@variant("yaw5_10", "1 misalignment", "yaw 5-10°, roll/pitch offsets 1-3°")
def v_yaw(name, k):
    """Misalignment of a careful installation."""
    return misaligned(name, k, (5, 10), (1, 3))


@variant("yaw15_25", "1 misalignment", "yaw 15-25° (gross), roll/pitch offsets 1-3°")
def v_yaw_big(name, k):
    """Gross misalignment: an IMU mounted without regard to the ship's axes."""
    return misaligned(name, k, (15, 25), (1, 3))


# ----------------------------------------------------------------- 2. low rates


def slow_imu(name, k, rate_hz, config=None):
    """An IMU sampling at rate_hz (the simulator samples at it), the estimator given `config`."""
    case = bench_case(name, k)
    config = config or {}
    params = case.params | {"rate_hz": rate_hz} | config
    return replace(case, sensors=replace(case.sensors, rate_hz=rate_hz), config=config, params=params)


@variant("rate2", "2 low rate", "2 Hz IMU, default config (4 Hz bins)")
def v_rate2(name, k):
    """A 2 Hz IMU into the default 4 Hz bins: every other bin empty."""
    return slow_imu(name, k, 2.0)


@variant("rate3.8", "2 low rate", "3.8 Hz IMU (5 % of the 4 Hz bins empty, interpolated)")
def v_rate38(name, k):
    """An IMU a little slower than the bins: a few empty bins, filled by interpolation."""
    return slow_imu(name, k, 3.8)


@variant("rate2_bins2", "2 low rate", "2 Hz IMU with analysis_rate_hz 2")
def v_rate2b(name, k):
    """A 2 Hz IMU with the bins configured to match."""
    return slow_imu(name, k, 2.0, {"analysis_rate_hz": 2.0})


@variant("rate1_bins1", "2 low rate", "1 Hz IMU with analysis_rate_hz 1")
def v_rate1b(name, k):
    """A 1 Hz IMU with the bins configured to match (Nyquist period 2 s)."""
    return slow_imu(name, k, 1.0, {"analysis_rate_hz": 1.0})


# ----------------------------------------------------------------- 3. AHRS drift, gyro bias


def drifting(rec, rng, sigma, tau):
    """Add wandering attitude errors (OU σ, τ) to roll and pitch, and their effect on the heave:
    the vertical from a wrong attitude, (R(φ+δ) f)_z − g ≈ true − g δ²/2 (the lateral force is small)."""
    dt = rec.t_s[1] - rec.t_s[0]
    er, ep = ou(rng, rec.t_s.size, dt, sigma, tau), ou(rng, rec.t_s.size, dt, sigma, tau)
    rec.roll_rad = rec.roll_rad + er
    rec.pitch_rad = rec.pitch_rad + ep
    rec.heave_accel_m_s2 = rec.heave_accel_m_s2 - G * (er**2 + ep**2) / 2
    return rec


def wandering_ahrs(name, k, sigma_deg, tau_s, seed_tag):
    """A bench case whose AHRS roll and pitch errors wander (OU, σ and τ drawn from the ranges)."""
    case = bench_case(name, k)
    r = rng_for(name, k)
    sigma, tau = D(r.uniform(*sigma_deg)), r.uniform(*tau_s)
    seed = case.params["grid_seed"]

    def post(rec):
        return drifting(rec, np.random.default_rng([seed, k, seed_tag]), sigma, tau)

    return with_post(case, post, drift_sigma_deg=math.degrees(sigma), drift_tau_s=tau)


@variant(
    "ahrs_drift",
    "3 bias/drift",
    "AHRS roll & pitch error wandering (OU σ 0.5-2°, τ 1-10 min)",
)
def v_drift(name, k):
    """An AHRS whose roll and pitch wander slowly (below the roll band). A gyro bias would enter the
    roll through the attitude filter: gyro_only has one."""
    return wandering_ahrs(name, k, (0.5, 2.0), (60, 600), 77)


@variant(
    "ahrs_fast",
    "3 bias/drift",
    "AHRS error wandering faster (OU σ 0.3-1°, τ 20-60 s: into the band of big ships)",
)
def v_drift_fast(name, k):
    """An AHRS whose roll and pitch errors wander at periods a big ship rolls at."""
    return wandering_ahrs(name, k, (0.3, 1.0), (20, 60), 78)


@variant(
    "gyro_only",
    "3 bias/drift",
    "IMU without orientation: roll from GyroRollFilter (gyro bias 0.05-0.2°/s, "
    "accel roll disturbed by lever arm h 5-20 m and sway in the waves), pitch from gravity",
)
def v_gyro(name, k):
    """An IMU that gives no orientation: roll from the monitor's GyroRollFilter on a biased, noisy gyro
    and a gravity roll disturbed by the IMU's height h above the roll axis (−h φ''/g) and by sway
    (a fraction of the wave slope across the ship); pitch from gravity alone, disturbed likewise."""
    case = bench_case(name, k)
    r = rng_for(name, k)
    bias = D(r.uniform(0.05, 0.2)) * r.choice([-1, 1])
    h = r.uniform(5, 20)
    sway = r.uniform(0.5, 1.0)
    seed, i = case.params["grid_seed"], case.params["grid_i"]

    def post(rec):
        dt = rec.t_s[1] - rec.t_s[0]
        n = rec.t_s.size
        phi, theta = rec.true_roll_rad, rec.pitch_rad
        alpha = wave_slope(case.leg, case.ship, case.sensors.rate_hz, 1000 + i, n)
        rr = np.random.default_rng([seed, k, 79])
        acc_roll = phi - h * d2(phi, dt) / G - sway * alpha + 0.02 / G * rr.standard_normal(n)
        acc_pitch = theta - h * d2(theta, dt) / G + 0.02 / G * rr.standard_normal(n)
        gyro = np.gradient(phi, dt) + bias + case.sensors.gyro_noise_rad_s * rr.standard_normal(n)
        samples = zip(rec.t_s, gyro, acc_roll, strict=True)
        f = GyroRollFilter()
        roll = np.array([f.update(float(t), float(p), float(a)) for t, p, a in samples])
        rec.roll_rad, rec.pitch_rad, rec.roll_rate_rad_s = roll, acc_pitch, gyro
        return rec

    return with_post(case, post, gyro_bias_deg_s=math.degrees(bias), lever_h_m=h, sway_factor=sway)


# ----------------------------------------------------------------- 4. spectra not in the grid


def reseated(name, k, waves_fn, roll_deg=None, t0_ship=None, case=None):
    """A bench case (or `case`, one changed from it) with its waves replaced by waves_fn(rng, T0, leg)
    -> (waves, description) and rescaled to a roll level (roll_deg(rng), or drawn in 0.5-4°);
    t0_ship (T0, B, L) replaces the ship."""
    case = case or bench_case(name, k)
    r = rng_for(name, k)
    leg, ship = case.leg, case.ship
    t0 = leg.natural_period_s
    if t0_ship is not None:
        t0, beam, length = t0_ship
        ship = replace(ship, beam_m=beam, length_m=length)
    waves, desc = waves_fn(r, t0, leg)
    roll = roll_deg(r) if roll_deg else float(r.uniform(0.5, 4.0))
    new = scale_to_roll(Leg(leg.duration_s, t0, waves, leg.speed_kn), ship, D(roll))
    heave = "heave" if case.sensors.heave else "no heave"
    label = f"T0 {t0:4.1f} {desc} V {leg.speed_kn:2.0f} {leg.duration_s / 60:2.0f} min {heave} roll {roll:.1f}°"
    params = case.params | {
        "roll_target_deg": roll,
        "waves": [asdict(w) | {"hs_m": round(w.hs_m, 3)} for w in new.waves],
        "t0": t0,
        "beam_m": ship.beam_m,
        "length_m": ship.length_m,
        "zeta": ship.zeta,
        "b2": ship.b2_per_rad,
    }
    return replace(case, leg=new, ship=ship, label=label, params=params)


def draw_mu(r) -> float:
    """A mean wave direction, as the bench draws it."""
    return float(r.choice([45.0, 60.0, 90.0, 120.0, 150.0]))


def draw_spreading(r) -> float:
    """A directional spreading exponent s (0: long-crested), as the bench draws it."""
    return float(r.choice([0.0, 0.0, 2.0, 6.0]))


@variant("narrow", "4 spectra", "JONSWAP γ 7-10, Tp/T0 0.6-0.8")
def v_narrow(name, k):
    """A sea narrower than the bench's (γ up to 7) peaked off the resonance."""

    def waves(r, t0, leg):
        ratio, gamma, mu = r.uniform(0.6, 0.8), r.uniform(7, 10), draw_mu(r)
        system = WaveSystem(1.0, ratio * t0, gamma, mu, draw_spreading(r))
        return (system,), f"JONSWAP γ {gamma:.1f} Tp/T0 {ratio:.2f} mu {mu:.0f}"

    return reseated(name, k, waves)


@variant("two_swells", "4 spectra", "two swells (γ 3-6) from directions 60-150° apart, Tp/T0 0.6-1.5 each")
def v_two(name, k):
    """Two crossing swells of different periods and heights."""

    def waves(r, t0, leg):
        r1, r2 = r.uniform(0.6, 1.5), r.uniform(0.6, 1.5)
        mu1 = draw_mu(r)
        mu2 = float(mu1 + r.choice([-1, 1]) * r.uniform(60, 150))
        h2 = r.uniform(0.5, 1.2)
        g1, g2 = r.uniform(3, 6), r.uniform(3, 6)
        systems = (WaveSystem(1.0, r1 * t0, g1, mu1, 4.0), WaveSystem(h2, r2 * t0, g2, mu2, 4.0))
        return systems, f"swells Tp/T0 {r1:.2f}@{mu1:.0f}° + {r2:.2f}@{mu2:.0f}° (Hs ratio {h2:.2f})"

    return reseated(name, k, waves)


@variant(
    "mixed_sea",
    "4 spectra",
    "a wind sea (PM, Tp/T0 0.5-0.9) with one or two swells (γ 2-10, Tp/T0 0.8-2.2) from anywhere",
)
def v_mixed(name, k):
    """Seas of two or three systems in proportions and directions the bench does not draw: a
    short-crested wind sea, a swell that may come from any side, and sometimes a second swell
    longer than the roll period (the shapes of Ochi–Hubble and Torsethaugen spectra, as systems)."""

    def waves(r, t0, leg):
        mu = draw_mu(r)
        wind = WaveSystem(1.0, r.uniform(0.5, 0.9) * t0, 1.0, mu, 2.0)
        systems = [wind]
        for _ in range(int(r.integers(1, 3))):
            ratio = r.uniform(0.8, 2.2)
            systems.append(
                WaveSystem(r.uniform(0.3, 1.5), ratio * t0, r.uniform(2, 10), mu + r.uniform(-180, 180), 6.0)
            )
        desc = " + ".join(f"{w.tp_s / t0:.2f}@{w.mu_deg:.0f}° Hs×{w.hs_m:.1f}" for w in systems)
        return tuple(systems), f"wind + swell(s) Tp/T0 {desc}"

    return reseated(name, k, waves)


def fixed_ratio(ratio):
    """Waves at Tp = ratio T0, Pierson–Moskowitz or JONSWAP γ 3.3."""

    def waves(r, t0, leg):
        gamma, mu = float(r.choice([1.0, 3.3])), draw_mu(r)
        return (WaveSystem(1.0, ratio * t0, gamma, mu, draw_spreading(r)),), f"γ {gamma} Tp/T0 {ratio:.2f} mu {mu:.0f}"

    return waves


@variant("tp0.5", "4 spectra", "Tp/T0 0.5 (PM or JONSWAP 3.3)")
def v_tp05(name, k):
    """Waves much shorter than the roll period (the bench's shortest: Tp/T0 0.55)."""
    return reseated(name, k, fixed_ratio(0.5))


@variant("tp0.5_crested", "4 spectra", "Tp/T0 0.5 short-crested (s 2 or 6), heave in the IMU, at rest")
def v_tp05_crested(name, k):
    """The seas where heave responses stood alone 22-52 % short: waves at half the roll period from
    many directions, so the share of heave coherent with the roll moment changes across waves of
    about the ship's length; at rest no fold can be near, so a proxy method may stand alone."""

    def waves(r, t0, leg):
        gamma, mu, spreading = float(r.choice([1.0, 3.3])), draw_mu(r), float(r.choice([2.0, 6.0]))
        system = WaveSystem(1.0, 0.5 * t0, gamma, mu, spreading)
        return (system,), f"γ {gamma} Tp/T0 0.50 mu {mu:.0f} s {spreading:.0f}"

    case = bench_case(name, k)
    at_rest = replace(case, leg=replace(case.leg, speed_kn=0.0), sensors=replace(case.sensors, heave=True))
    return reseated(name, k, waves, case=at_rest)


@variant("tp1.7", "4 spectra", "Tp/T0 1.7 (PM or JONSWAP 3.3)")
def v_tp17(name, k):
    """Waves longer than the bench's longest (Tp/T0 1.6)."""
    return reseated(name, k, fixed_ratio(1.7))


def bench_waves(r, t0, leg):
    """The bench case's own waves (to be rescaled to another roll level)."""
    ratio = leg.waves[0].tp_s / t0
    systems = tuple(replace(w, hs_m=1.0) for w in leg.waves)
    return systems, f"bench waves Tp/T0 {ratio:.2f} mu {leg.waves[0].mu_deg:.0f}"


@variant("roll0.5", "4 spectra", "roll σ 0.5°")
def v_roll05(name, k):
    """The bench's sea scaled to the least roll it draws, every case (roll near the sensor noise)."""
    return reseated(name, k, bench_waves, roll_deg=lambda r: 0.5)


@variant("roll4", "4 spectra", "roll σ 4°")
def v_roll4(name, k):
    """The bench's sea scaled to the most roll it draws, every case (the damping's nonlinear part large)."""
    return reseated(name, k, bench_waves, roll_deg=lambda r: 4.0)


# ----------------------------------------------------------------- 5. ship extremes


def grid_ratio_waves(r, t0, leg):
    """Waves at one of the bench's Tp/T0 ratios (±3 %), PM or JONSWAP γ 3.3 or 7."""
    ratio = float(r.choice([0.55, 0.7, 0.85, 1.0, 1.2, 1.6])) * r.uniform(0.97, 1.03)
    gamma, mu = float(r.choice([1.0, 3.3, 7.0])), draw_mu(r)
    return (WaveSystem(1.0, ratio * t0, gamma, mu, draw_spreading(r)),), f"γ {gamma} Tp/T0 {ratio:.2f} mu {mu:.0f}"


@variant("t0_5", "5 ship extremes", "T0 5 s (B 8 m, L 40 m: GM 1.6 m)")
def v_t05(name, k):
    """A ship quicker to roll than the bench's quickest (T0 8 s)."""
    return reseated(name, k, grid_ratio_waves, t0_ship=(5.0, 8.0, 40.0))


@variant("t0_30", "5 ship extremes", "T0 30 s (B 45 m, L 330 m: GM 1.4 m)")
def v_t030(name, k):
    """A ship slower to roll than the bench's slowest (T0 26 s), near the top of the period range."""
    return reseated(name, k, grid_ratio_waves, t0_ship=(30.0, 45.0, 330.0))


# ----------------------------------------------------------------- 6. other IMU realities


@variant(
    "lever_arm",
    "6 IMU realities",
    "IMU 3-10 m off the centreline, 10-60 m from midships (within the hull): heave += y φ'' + x θ''",
)
def v_lever(name, k):
    """An IMU away from the centre of motion: its vertical acceleration picks up roll and pitch."""
    case = bench_case(name, k)
    r = rng_for(name, k)
    y = r.uniform(3, min(10, case.ship.beam_m / 2)) * r.choice([-1, 1])
    x = r.uniform(10, min(60, case.ship.length_m / 2)) * r.choice([-1, 1])

    def post(rec):
        dt = rec.t_s[1] - rec.t_s[0]
        pitch = rec.pitch_rad  # the measured pitch: its noise is tiny
        rec.heave_accel_m_s2 = rec.heave_accel_m_s2 + y * d2(rec.true_roll_rad, dt) + x * d2(pitch, dt)
        return rec

    return with_post(case, post, imu_y_m=y, imu_x_m=x)


@variant("quantised", "6 IMU realities", "roll/pitch quantised to 0.1°, heave to 0.05 m/s²")
def v_quant(name, k):
    """A coarse IMU output: noise-free angles rounded to 0.1°, heave to 0.05 m/s²."""
    case = bench_case(name, k)

    def post(rec):
        q = D(0.1)
        rec.roll_rad = np.round(rec.true_roll_rad / q) * q
        rec.pitch_rad = np.round(rec.pitch_rad / q) * q
        rec.heave_accel_m_s2 = np.round(rec.heave_accel_m_s2 / 0.05) * 0.05
        return rec

    return with_post(replace(case, sensors=replace(case.sensors, roll_noise_rad=0.0)), post)


@variant(
    "dropouts",
    "6 IMU realities",
    "3 % samples dropped at random + dropouts of 20-90 s, about 6 % of the window (at least one)",
)
def v_drop(name, k):
    """A lossy link: single samples lost at random, and whole stretches lost (they may overlap)."""
    case = bench_case(name, k)
    r = rng_for(name, k)
    duration = case.leg.duration_s
    gap = r.uniform(20, 90)
    n_gaps = max(1, int(0.06 * duration // gap))
    seed = case.params["grid_seed"]

    def post(rec):
        rr = np.random.default_rng([seed, k, 80])
        keep = rr.random(rec.t_s.size) > 0.03
        for _ in range(n_gaps):
            start = rr.uniform(60, duration - 60 - gap)
            keep &= ~((rec.t_s >= start) & (rec.t_s < start + gap))
        for channel in ("t_s", "roll_rad", "roll_rate_rad_s", "pitch_rad", "heave_accel_m_s2", "true_roll_rad"):
            setattr(rec, channel, getattr(rec, channel)[keep])
        return rec

    return with_post(case, post, gap_s=gap, n_gaps=n_gaps)


@variant("jitter", "6 IMU realities", "10 Hz IMU, stamps with 30 ms σ jitter (arrival times), ~1 % out of order")
def v_jitter(name, k):
    """Stamps taken at arrival on a busy host: 30 ms σ of white jitter at 10 Hz, so that about 1 % of
    neighbouring samples arrive swapped (0.1 s apart, their difference has σ 42 ms)."""
    case = bench_case(name, k)
    seed = case.params["grid_seed"]

    def post(rec):
        rr = np.random.default_rng([seed, k, 81])
        rec.t_s = rec.t_s + 0.03 * rr.standard_normal(rec.t_s.size)
        return rec

    return with_post(replace(case, sensors=replace(case.sensors, rate_hz=10.0)), post, jitter_s=0.03)


@variant(
    "clock_latency",
    "6 IMU realities",
    "stamps = arrival: a latency that steps 0-0.5 s every 1-5 s (a serial buffer)",
)
def v_latency(name, k):
    """Stamps taken at arrival behind a buffer: a latency of 0-0.5 s, held for 1-5 s, then another."""
    case = bench_case(name, k)
    seed, rate_hz = case.params["grid_seed"], case.sensors.rate_hz

    def post(rec):
        rr = np.random.default_rng([seed, k, 82])
        latency = np.zeros(rec.t_s.size)
        j = 0
        while j < latency.size:
            held = int(rr.uniform(1, 5) * rate_hz)
            latency[j : j + held] = rr.uniform(0, 0.5)
            j += held
        rec.t_s = rec.t_s + latency
        return rec

    return with_post(case, post)
