"""The seaway T0 estimator and the seaway simulator, against the simulator's truth and closed forms
(JONSWAP/PM moments, stochastic linearisation); the GM-change test is in test_gm_change.py."""

import math

import numpy as np
import pytest
from scipy.integrate import trapezoid
from scipy.signal import butter, coherence, lfilter

from roll_monitor.core.estimation import seaway_fit
from roll_monitor.core.estimation import seaway_rules
from roll_monitor.core.estimation.seaway import (
    SeawayConfig,
    SeawayEstimator,
    fold_omega,
    segment_length,
)
from roll_monitor.core.risk.encounter import KNOT
from roll_monitor.sim.seaway import (
    Leg,
    Sensors,
    Ship,
    WaveSystem,
    linear_roll_std,
    scale_to_roll,
    simulate_seaway,
    simulate_voyage,
)
from roll_monitor.sim.simulate import jonswap

DEG = math.pi / 180


def run(rec, **config):
    est = SeawayEstimator(SeawayConfig(**config))
    est.add(rec.t_s, rec.roll_rad, rec.pitch_rad, rec.heave_accel_m_s2)
    return est.estimate()


def seaway(
    t0, ratio, mu, gamma=3.3, spreading=0.0, heave=True, roll_deg=2.0, minutes=30, speed_kn=0.0, seed=1, ship=None
):
    ship = ship or Ship(beam_m=1.6 * t0, length_m=9 * t0, zeta=0.03, b2_per_rad=0.1)
    leg = scale_to_roll(
        Leg(minutes * 60.0, t0, (WaveSystem(1.0, ratio * t0, gamma, mu, spreading),), speed_kn), ship, roll_deg * DEG
    )
    return simulate_voyage([leg], ship, Sensors(heave=heave), seed=seed)


# ------------------------------------------------------------ estimator


def test_heave_seaway_gives_t0_within_2_percent_and_truth_within_2_sigma():
    """Bow-quarter JONSWAP sea, Tp/T0 0.9, heave in the IMU: the roll/heave frequency response."""
    rec = seaway(12.0, 0.9, 120.0, seed=3)
    est = run(rec)
    truth = rec.legs[0]
    assert est.no_estimate_reason is None, est.no_estimate_reason
    assert est.method == "frf_heave"
    assert abs(est.natural_period_s / truth["natural_period_s"] - 1) < 0.02
    assert abs(est.natural_period_s - truth["natural_period_s"]) < 2 * est.natural_period_std_s
    assert est.damping is None or abs(est.damping - truth["damping_equivalent"]) < 3 * est.damping_std


def test_without_heave_in_long_waves_tp_over_t0_above_one():
    """No heave in the IMU (roll and pitch only): JONSWAP at Tp/T0 1.5 off the bow; the ship rolls in the
    waves' high-frequency tail, and the roll/pitch spectral ratio gives T0."""
    rec = seaway(10.0, 1.5, 150.0, heave=False, seed=5)
    est = run(rec)
    t0 = rec.legs[0]["natural_period_s"]
    assert est.method == "ratio_pitch", est.no_estimate_reason
    assert abs(est.natural_period_s / t0 - 1) < 0.02
    assert abs(est.natural_period_s - t0) < 2 * est.natural_period_std_s


def test_swell_and_wind_sea_from_two_directions_is_never_a_confident_wrong_t0():
    """Swell at 1.6 T0 off the bow (μ 150°) and a wind sea at 0.8 T0 from 60° further round: the
    roll/heave gain jumps between the two systems, and the heave and pitch responses both find a
    resonance 13 % short of T0 while the spectral ratios find T0. Methods that pass their checks and
    disagree: no estimate, with the reason, rather than either number with a 1 % σ."""
    ship = Ship(beam_m=18.0, length_m=110.0, draught_m=7.0, zeta=0.044, b2_per_rad=0.2)
    waves = (WaveSystem(1.0, 17.93, 5.0, 150.0, 2.0), WaveSystem(0.8, 8.97, 1.0, 210.0, 2.0))
    leg = scale_to_roll(Leg(2400.0, 11.0, waves, 0.0), ship, 1.0 * DEG)
    rec = simulate_voyage([leg], ship, Sensors(rate_hz=5.0, heave=True, accel_bias_m_s2=0.06), seed=1026)
    est = run(rec, window_s=2400.0, min_duration_s=2340.0)
    t0 = rec.legs[0]["natural_period_s"]
    if est.natural_period_s is None:
        assert "the methods disagree" in est.no_estimate_reason
    else:
        assert abs(est.natural_period_s - t0) < 2 * est.natural_period_std_s


def test_waves_met_shorter_than_the_periods_searched_give_no_t0_at_the_edge_of_the_search():
    """Head-quartering seas at 15 kn, Tp 4.3 s for a ship of 8 s: the waves meet her at 2.8 s,
    below the 4 s the estimator searches, and a noisy 10 Hz IMU leaves the band above 4 s to the
    waves' tail. The heave response finds a "resonance" at 4.4 s, at the edge of the search, and
    the pitch response one at 5.4 s with ζ 0.003, narrower than the Welch window shows any
    resonance (its least ζ here is 0.010). On the double-summation simulator of before the heave
    response put one at 4.2 s (σ 0.7 %), confirmed by the pitch response."""
    ship = Ship(beam_m=12.0, length_m=60.0, draught_m=7.0, zeta=0.053, b2_per_rad=0.29)
    leg = scale_to_roll(Leg(1200.0, 8.0, (WaveSystem(1.0, 4.31, 1.0, 120.0, 6.0),), 15.0), ship, 3.3 * DEG)
    sensors = Sensors(
        rate_hz=10.0,
        roll_noise_rad=0.2 * DEG,
        gyro_noise_rad_s=0.1 * DEG,
        accel_noise_m_s2=0.1,
        accel_bias_m_s2=-0.21,
        heave=True,
    )
    rec = simulate_voyage([leg], ship, sensors, seed=1030)
    est = SeawayEstimator(SeawayConfig(window_s=1200.0, min_duration_s=1140.0))
    est.add(rec.t_s, rec.roll_rad, rec.pitch_rad, rec.heave_accel_m_s2)
    est.set_encounter(15.0 * KNOT, [math.radians(120.0)])
    result = est.estimate()
    assert result.natural_period_s is None
    reason = result.no_estimate_reason
    assert "T0 ≈ 4.4 s lies at the edge of the periods searched (4.0–35.0 s)" in reason
    assert "T0 ≈ 5.4 s but the fitted resonance (ζ 0.003) is narrower than the Welch window shows any" in reason


def test_a_noisy_accelerometer_at_tp_over_t0_055_never_gives_a_confident_t0():
    """Swell at 0.55 T0 and a wind sea at half its period, a ship of 14.5 s at rest, a 10 Hz IMU with
    0.1 m/s² of accelerometer noise: the waves carry nothing at the resonance. Noise in the heave
    channel shapes H1 = H Gss/(Gss + Gnn) into a peak where heave stands above its noise, and a
    one-sided fit found 10.25 ± 0.12 s there. Either no T0, or the truth within 2σ."""
    ship = Ship(beam_m=24.0, length_m=160.0, draught_m=7.0, zeta=0.037, b2_per_rad=0.08)
    waves = (WaveSystem(3.66, 7.91, 5.0, 120.0, 2.0), WaveSystem(2.93, 3.95, 1.0, 150.0, 2.0))
    sensors = Sensors(
        rate_hz=10.0, roll_noise_rad=0.2 * DEG, gyro_noise_rad_s=0.1 * DEG, accel_noise_m_s2=0.1, accel_bias_m_s2=0.04
    )
    rec = simulate_voyage([Leg(2400.0, 14.5, waves, 0.0)], ship, sensors, seed=1032)
    est = SeawayEstimator(SeawayConfig(window_s=2400.0, min_duration_s=2340.0))
    est.add(rec.t_s, rec.roll_rad, rec.pitch_rad, rec.heave_accel_m_s2)
    est.set_encounter(0.0)
    result = est.estimate()
    t0 = rec.legs[0]["natural_period_s"]
    if result.natural_period_s is None:
        assert result.no_estimate_reason
    else:
        assert abs(result.natural_period_s - t0) < 2 * result.natural_period_std_s


@pytest.mark.parametrize("minutes", [18, 20, 25, 30, 40, 60])
def test_welch_segments_are_never_shorter_than_min_segment_s_nor_more_than_segments(minutes):
    """The bin width 2π/T_seg places the resonance: segments stay at least min_segment_s long (10
    periods of a 30 s ship), and there are never more than `segments` of them over the window."""
    cfg = SeawayConfig()
    n = int(minutes * 60 * cfg.analysis_rate_hz)
    length = segment_length(n, cfg)
    count = (n - length) // (length // 2) + 1  # half-overlapping segments that fit
    assert length / cfg.analysis_rate_hz >= cfg.min_segment_s
    assert count <= cfg.segments
    assert count == cfg.segments or length / cfg.analysis_rate_hz < 1.25 * cfg.min_segment_s


def _resonant(omega0, zeta, fs_hz, x):
    """x through 1/(s² + 2ζω0 s + ω0²), bilinear transform prewarped at ω0 (the resonance stays at ω0)."""
    c = omega0 / math.tan(omega0 / (2 * fs_hz))
    b, a = _bilinear(omega0, zeta, c)
    return lfilter(b, a, x)


def _bilinear(omega0, zeta, c):
    """s = c (1 − z⁻¹)/(1 + z⁻¹) in 1/(s² + 2ζω0 s + ω0²)."""
    a0 = c * c + 2 * zeta * omega0 * c + omega0**2
    a1 = 2 * omega0**2 - 2 * c * c
    a2 = c * c - 2 * zeta * omega0 * c + omega0**2
    return np.array([1.0, 2.0, 1.0]) / a0, np.array([1.0, a1 / a0, a2 / a0])


def test_spectral_ratio_recovers_a_known_resonance_where_coherence_is_low():
    """Roll = H(proxy + an independent sea of the same spectrum): γ² is 0.5 at best, the cross-spectrum
    is noisy, the auto-spectral ratio is 2|H|² exactly. ω0 and ζ come back, the truth within 2σ."""
    fs, omega0, zeta = 4.0, 2 * math.pi / 11.0, 0.05
    rng = np.random.default_rng(21)
    n = int(1800 * fs)
    sea = lfilter(*butter(2, 0.4 / (fs / 2)), rng.standard_normal((2, n)), axis=1)  # waves up to 0.4 Hz
    roll = _resonant(omega0, zeta, fs, sea[0] + sea[1])
    seg = seaway_fit.segment_ffts(fs, 2 * n // 10, roll, {"heave": sea[0]})
    fit, slope = seaway_fit.ratio_fit(seg, "heave", (2 * math.pi / 35, 2 * math.pi / 4))
    assert abs(fit.omega0 / omega0 - 1) < 0.01
    assert abs(math.log(fit.omega0 / omega0)) < 2 * fit.std_ln_omega0
    assert abs(fit.zeta - zeta) < 3 * fit.std_zeta + 0.01  # + the Welch window's smearing of the peak
    assert min(fit.bins_below, fit.bins_above) >= 3
    assert abs(slope) < 1.0  # the ratio is 2|H|²: no smooth factor to find


def test_spectral_ratio_refuses_a_proxy_that_is_only_noise_below_the_resonance():
    """The proxy carries waves only at periods shorter than T0 (the trap: Tp/T0 0.55): there is
    nothing to divide by on the resonance's long-period side, so no ratio is trusted there."""
    fs, omega0 = 4.0, 2 * math.pi / 14.0
    rng = np.random.default_rng(22)
    n = int(1800 * fs)
    sea = lfilter(*butter(4, [1.6 * omega0 / (math.pi * fs), 0.5], "bandpass"), rng.standard_normal(n))
    proxy = sea + 1e-3 * np.std(sea) * rng.standard_normal(n)
    roll = _resonant(omega0, 0.04, fs, sea) + 1e-3 * rng.standard_normal(n)
    seg = seaway_fit.segment_ffts(fs, 2 * n // 10, roll, {"pitch": proxy})
    result = seaway_fit.ratio_fit(seg, "pitch", (2 * math.pi / 35, 2 * math.pi / 4))
    assert result is None or result[0].bins_below < 3 or abs(result[0].omega0 / omega0 - 1) < 0.02


@pytest.mark.parametrize(("below", "above", "side"), [(0, 6, "longer"), (6, 0, "shorter")])
def test_a_one_sided_resonance_names_the_side_the_waves_leave_empty(below, above, side):
    """Bins below ω0 are the periods longer than T0: a fit with none there (waves shorter than the
    ship, Tp/T0 0.55) lacks the long periods, and the reason must say so."""
    fit = seaway_fit.Fit(2 * math.pi / 20.0, 0.05, 0.01, 0.01, (0.2, 0.5), below, above, 0.8, 1.0)
    assert f"periods {side} than it" in seaway_rules._frf_problem(fit, "heave")
    assert f"periods {side} than it" in seaway_rules._ratio_problem(fit, 0.0, "heave")


def test_roll_alone_says_it_cannot_tell_the_resonance_from_the_waves():
    rec = seaway(10.0, 0.7, 90.0, heave=False, seed=6)
    rec.pitch_rad[:] = np.nan
    est = run(rec)
    assert est.natural_period_s is None
    assert "roll alone" in est.no_estimate_reason


@pytest.mark.parametrize("seed", [7, 8])
def test_the_trap_single_peaked_sea_at_055_t0_without_heave_never_gives_the_wave_period(seed):
    """JONSWAP γ 3.3, Tp/T0 0.55, no heave: T0 within 2 % or a no-estimate with its reason, never ≈ Tp."""
    rec = seaway(14.0, 0.55, 120.0, heave=False, seed=seed)
    est = run(rec)
    t0 = rec.legs[0]["natural_period_s"]
    if est.natural_period_s is None:
        assert est.no_estimate_reason
    else:
        assert abs(est.natural_period_s / t0 - 1) < 0.02


def test_encounter_fold_is_the_maximum_of_the_encounter_frequency():
    """ωe = ω − ω² V cos μ / g peaks at g / (4 V cos μ); directions are taken 30° closer to following."""
    g = 9.80665
    omega = np.linspace(0.05, 3.0, 20000)
    mu = math.radians(75.0)
    peak = np.max(omega - omega**2 * 6.0 * math.cos(mu - math.radians(30)) / g)
    assert fold_omega(6.0, [mu]) == pytest.approx(peak, rel=1e-4)
    assert fold_omega(6.0, [math.pi, math.radians(130.0)]) == math.inf  # head and bow seas never fold
    assert fold_omega(0.0, [0.0]) == math.inf
    assert fold_omega(6.0, [0.0]) == pytest.approx(g / 24.0)  # following: the lowest fold at that speed


def test_known_encounter_never_reports_the_fold_of_a_quartering_sea_at_speed():
    """Swell from 45° at 10 kn folds at Te ≈ 12 s: a ship of 8 s cannot be told from the fold."""
    rec = seaway(8.0, 1.2, 45.0, speed_kn=10.0, seed=4)
    est = SeawayEstimator()
    est.add(rec.t_s, rec.roll_rad, rec.pitch_rad, rec.heave_accel_m_s2)
    est.set_encounter(10.0 * KNOT, [math.radians(45.0)])
    result = est.estimate()
    if result.natural_period_s is None:
        assert result.no_estimate_reason
    else:
        assert abs(result.natural_period_s / 8.0 - 1) < 0.02


def test_too_little_history_and_too_little_roll_are_said_in_words():
    rec = seaway(10.0, 1.0, 90.0, minutes=10)
    assert "min of roll" in run(rec).no_estimate_reason
    calm = seaway(10.0, 1.0, 90.0, roll_deg=0.05, minutes=20)
    assert "too little roll" in run(calm, min_duration_s=900.0).no_estimate_reason


def test_ring_buffer_is_bounded_and_batching_does_not_change_the_answer():
    rec = seaway(10.0, 1.2, 120.0, minutes=25, seed=2)
    config = SeawayConfig(window_s=1200.0, min_duration_s=1100.0)
    whole = SeawayEstimator(config)
    whole.add(rec.t_s, rec.roll_rad, rec.pitch_rad, rec.heave_accel_m_s2)
    pieces = SeawayEstimator(config)
    for part in np.array_split(np.arange(rec.t_s.size), 97):
        pieces.add(
            rec.t_s[part],
            rec.roll_rad[part],
            rec.pitch_rad[part],
            rec.heave_accel_m_s2[part],
        )
    pieces.add(
        rec.t_s[:10], rec.roll_rad[:10], rec.pitch_rad[:10], rec.heave_accel_m_s2[:10]
    )  # stale samples: dropped and counted
    assert pieces.dropped_out_of_order == 10
    assert whole._values.shape[0] == int(config.window_s * config.analysis_rate_hz)
    a, b = whole.estimate(), pieces.estimate()
    assert a == b
    assert a.window_end_s - a.window_start_s == pytest.approx(config.window_s, abs=1.0)


def test_update_estimates_once_per_update_period_of_sample_time():
    config = SeawayConfig(window_s=600.0, update_period_s=60.0, min_duration_s=300.0)
    est = SeawayEstimator(config)
    t = np.arange(0.0, 400.0, 0.1)
    roll = 0.05 * np.sin(2 * np.pi * t / 10.0)
    results = [est.update(t[i : i + 10], roll[i : i + 10], np.nan, np.nan) for i in range(0, t.size, 10)]
    produced = [r for r in results if r is not None]
    assert len(produced) == 7  # at t = 0, 60, …, 360 s of sample time, never from a clock
    assert "min of roll" in produced[0].no_estimate_reason
    assert "roll alone" in produced[-1].no_estimate_reason


# ------------------------------------------------------------ simulator


@pytest.mark.parametrize("gamma", [1.0, 3.3])
def test_spectrum_zeroth_moment_gives_hs(gamma):
    """Hs = 4 √m0: exact for Pierson–Moskowitz (γ 1), within 1 % for JONSWAP γ 3.3 (DNV-RP-C205's A_γ)."""
    omega = np.linspace(0.05, 8.0, 200_000)
    m0 = trapezoid(jonswap(omega, 3.0, 10.0, gamma), omega)
    assert 4 * math.sqrt(m0) == pytest.approx(3.0, rel=1e-4 if gamma == 1.0 else 0.01)
    assert omega[np.argmax(jonswap(omega, 3.0, 10.0, gamma))] == pytest.approx(2 * math.pi / 10.0, rel=1e-3)


def test_heave_in_long_waves_follows_the_surface():
    """Small ship, long waves, at rest: σ(z'') = √(∫ ω⁴ S(ω) dω) (heave RAO → 1)."""
    ship = Ship(beam_m=6.0, length_m=20.0)
    rec = simulate_seaway(
        1800.0,
        8.0,
        [WaveSystem(2.0, 16.0, 1.0, 90.0)],
        ship,
        Sensors(accel_noise_m_s2=0.0, accel_bias_m_s2=0.0),
        seed=2,
    )
    omega = np.linspace(0.5, 4.0, 20_000) * 2 * math.pi / 16.0
    expected = math.sqrt(trapezoid(omega**4 * jonswap(omega, 2.0, 16.0, 1.0), omega))
    assert np.std(rec.heave_accel_m_s2) == pytest.approx(expected, rel=0.06)


def test_short_crested_seas_lower_the_roll_heave_coherence():
    coh = {}
    for s in (0.0, 2.0):
        rec = simulate_seaway(1800.0, 10.0, [WaveSystem(2.0, 11.0, 3.3, 90.0, s)], seed=3)
        f, c = coherence(rec.roll_rad, rec.heave_accel_m_s2, fs=5.0, nperseg=1024)
        band = (f > 0.7 / 11.0) & (f < 1.5 / 11.0)
        coh[s] = float(np.mean(c[band]))
    assert coh[0.0] > 0.9
    assert coh[2.0] < coh[0.0] - 0.15


def test_roll_level_matches_the_stochastic_linearisation():
    """σφ of the RK4 roll with quadratic damping vs linear theory at D_eq = ζ + b2 √(8/π) σv / (2ω0)."""
    ship = Ship(zeta=0.02, b2_per_rad=0.3)
    leg = scale_to_roll(Leg(2400.0, 12.0, (WaveSystem(1.0, 12.0, 1.0, 90.0),)), ship, 3.0 * DEG)
    rec = simulate_voyage([leg], ship, Sensors(), seed=4)
    truth = rec.legs[0]
    assert truth["damping_equivalent"] > ship.zeta
    assert truth["roll_std_rad"] == pytest.approx(linear_roll_std(leg, ship, truth["damping_equivalent"]), rel=0.15)


def test_a_voyage_written_as_a_bag_keeps_roll_heave_and_each_legs_truth(tmp_path):
    """The MCAP IMU gives back the roll (from the quaternion) and the heave as |specific force| − g."""
    import yaml

    from roll_monitor.io.mcap_reader import read_imu_arrays
    from roll_monitor.sim.seaway_bag import write_voyage
    from roll_monitor.sim.simulate import G

    ship = Ship(beam_m=16.0, length_m=90.0)
    legs = [Leg(300.0, t0, (WaveSystem(2.0, 10.0, 3.3, 90.0),)) for t0 in (10.0, 11.0)]
    rec = simulate_voyage(legs, ship, Sensors(), seed=5)
    paths = write_voyage(rec, ship, tmp_path / "voyage.mcap")
    imu = read_imu_arrays(paths[0])
    x, y, z, w = imu["orientation"].T
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    assert np.max(np.abs(roll - rec.roll_rad)) < 1e-9
    heave = np.linalg.norm(imu["linear_acceleration"], axis=1) - G
    assert np.max(np.abs(heave - rec.heave_accel_m_s2)) < 1e-9
    truth = yaml.safe_load(paths[1].read_text())
    assert [leg["natural_period_s"] for leg in truth["legs"]] == [10.0, 11.0]
    assert truth["legs"][1]["gm_m"] == pytest.approx((2 * 0.39 * 16.0 / 11.0) ** 2)
    assert truth["legs"][0]["damping_equivalent"] > ship.zeta
