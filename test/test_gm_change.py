"""The GM-change test at sea (`GmChangeDetector`) and the sea signature it uses, on placed window
estimates and on simulated voyages: GM = (2CB/T0)², a 10 % GM drop is a 5.4 % rise of T0."""

import math

import numpy as np
import pytest

from roll_monitor.core.estimation import seaway_fit
from roll_monitor.core.estimation.gm_change import GmChangeDetector, gm_from_period
from roll_monitor.core.estimation.seaway import SeawayEstimate, SeawayEstimator
from roll_monitor.sim.seaway import Leg, Sensors, Ship, WaveSystem, scale_to_roll, simulate_voyage
from roll_monitor.sim.simulate import jonswap

DEG = math.pi / 180


def _estimate(t0, std, k, window_s=1800.0):
    return SeawayEstimate(t0, std, None, None, "frf_heave", k * window_s, (k + 1) * window_s, 0.03, 0.9, None)


def test_gm_from_period_is_the_a749_formula_with_propagated_sigma():
    gm, std = gm_from_period(14.0, 0.14, 0.39, 20.0, rolling_coefficient_std=0.0039)
    assert gm == pytest.approx((2 * 0.39 * 20.0 / 14.0) ** 2)
    assert std / gm == pytest.approx(math.hypot(0.02, 0.02))


def test_change_test_is_quiet_on_a_steady_ship_and_flags_a_5_percent_t0_step_within_two_windows():
    rng = np.random.default_rng(4)
    detector = GmChangeDetector()
    t0 = 12.0
    flags = [detector.update(_estimate(t0 * (1 + 0.012 * rng.standard_normal()), 0.012 * t0, k)) for k in range(200)]
    assert not any(flags)
    detector = GmChangeDetector()
    for k in range(4):
        assert detector.update(_estimate(t0 * (1 + 0.01 * rng.standard_normal()), 0.012 * t0, k)) is None
    after = t0 / math.sqrt(0.9)
    results = [detector.update(_estimate(after, 0.012 * t0, k)) for k in (4, 5)]
    change = next(r for r in results if r is not None)
    assert change.period_before_s == pytest.approx(t0, rel=0.02)
    assert change.period_after_s == pytest.approx(after, rel=0.02)


def _in_sea(t0, std, random_std, signature, k, window_s=1800.0):
    return SeawayEstimate(
        t0, std, None, None, "frf_heave", k * window_s, (k + 1) * window_s, 0.03, 0.9, None, random_std, signature
    )


def test_in_one_sea_the_change_test_uses_the_statistical_sigma_and_stays_quiet_on_its_scatter():
    """Total σ 2 % (mostly gain-model bias), statistical σ 0.5 %: in one sea a 5.4 % step is flagged in
    the first window after it; scatter at the statistical σ, in one sea or in changing seas (each window
    biased by 1 % sd, well within its total σ), gives no flag over 200 windows."""
    rng = np.random.default_rng(5)
    t0, sea = 12.0, (8.0, 9.0, -3.0)
    detector = GmChangeDetector()
    flags = [
        detector.update(_in_sea(t0 * (1 + 0.005 * rng.standard_normal()), 0.02 * t0, 0.005 * t0, sea, k))
        for k in range(200)
    ]
    assert not any(flags)
    detector = GmChangeDetector()
    flags = []
    for k in range(200):
        other = (sea[0] * (1 + 0.3 * k % 1.0), sea[1], sea[2] + 0.5 * (k % 3))
        bias = 0.01 * rng.standard_normal()
        flags.append(
            detector.update(_in_sea(t0 * (1 + bias + 0.005 * rng.standard_normal()), 0.02 * t0, 0.005 * t0, other, k))
        )
    assert not any(flags)
    detector = GmChangeDetector()
    for k in range(3):
        assert detector.update(_in_sea(t0 * (1 + 0.005 * rng.standard_normal()), 0.02 * t0, 0.005 * t0, sea, k)) is None
    change = detector.update(_in_sea(t0 / math.sqrt(0.9), 0.02 * t0, 0.005 * t0, sea, 3))
    assert change is not None and change.period_after_s == pytest.approx(t0 / math.sqrt(0.9), rel=0.01)


def test_the_jackknife_sigma_of_a_mean_period_is_its_scatter_from_window_to_window():
    """Sixty independent 30-min windows of one Gaussian sea (JONSWAP, Tp 9 s, γ 3.3, at 4 Hz, Welch
    segments of 300 s): the delete-one-segment jackknife σ of ln T1 in a window is what ln T1
    scatters by between the windows (1.3 % here, and an rms σ of 1.6 %)."""
    rng = np.random.default_rng(3)
    n, fs = 7200, 4.0
    omega = 2 * np.pi * np.fft.rfftfreq(n, 1 / fs)
    amplitude = np.sqrt(jonswap(np.maximum(omega, 1e-3), 1.0, 9.0, 3.3)) * (omega > 0)
    log_periods, sigmas = [], []
    for _ in range(60):
        x = np.fft.irfft(np.fft.rfft(rng.standard_normal(n)) * amplitude, n)
        period, std_ln = seaway_fit.mean_period(seaway_fit.segment_ffts(fs, 1200, x, {"heave": x}), "heave", (0.1, 3.0))
        log_periods.append(math.log(period))
        sigmas.append(std_ln)
    scatter, rms_sigma = np.std(log_periods, ddof=1), math.sqrt(np.mean(np.square(sigmas)))
    assert 0.005 < scatter < 0.05
    assert rms_sigma == pytest.approx(scatter, rel=0.3)


def test_windows_whose_mean_periods_differ_within_their_jackknife_sigma_are_one_sea():
    """Two windows of one steady sea from the bench's GM-change voyage (an 18 s ship, JONSWAP at
    23.5 s from 120°, single-summation simulator): heave mean periods 13.77 and 12.78 s, 7 % apart
    but 1.5 σ of their jackknife σ (4.4 % and 2.1 %), are one sea. With a jackknife σ of 0.5 %
    each, or none (a signature of three values), 7 % is another sea."""
    detector = GmChangeDetector()
    before, after = (13.77, 16.02, -3.03, 0.044, 0.024), (12.78, 15.63, -2.99, 0.021, 0.020)
    assert detector._same_sea(before, after)
    assert not detector._same_sea((*before[:3], 0.005, 0.005), (*after[:3], 0.005, 0.005))
    assert not detector._same_sea(before[:3], after[:3])
    assert not detector._same_sea(before, (*after[:2], before[2] + 0.3, *after[3:]))  # another heading


def test_a_reference_that_is_itself_off_does_not_grow_into_a_flag():
    """Both reference windows read 2.5-3 % short (each within 2.2 σ, σ 1.4 %), then 40 windows at the true
    T0: the reference's error is common to all of them and enters the statistic once, so it cannot grow
    with the number of windows (the per-window form flagged this at the fifth window)."""
    t0 = 16.0
    detector = GmChangeDetector()
    values = [0.97 * t0, 0.975 * t0] + [t0] * 40
    flags = [detector.update(_estimate(v, 0.014 * t0, k)) for k, v in enumerate(values)]
    assert not any(flags)
    disagreeing = GmChangeDetector()  # −3 % and +1 %: the Birge ratio widens the reference σ
    values = [0.97 * t0, 1.01 * t0] + [t0] * 40
    assert not any(disagreeing.update(_estimate(v, 0.014 * t0, k)) for k, v in enumerate(values))


def test_change_detector_on_a_two_leg_voyage_flags_a_10_percent_gm_drop():
    """Two legs of an hour, T0 10 → 10/√0.9 s (GM −10 %), 30 min windows: flagged within two windows."""
    ship = Ship(beam_m=16.0, length_m=90.0, zeta=0.03, b2_per_rad=0.1)
    waves = (WaveSystem(1.0, 11.0, 3.3, 110.0, 2.0),)
    legs = [scale_to_roll(Leg(3600.0, t0, waves, 5.0), ship, 2.0 * DEG) for t0 in (10.0, 10.0 / math.sqrt(0.9))]
    rec = simulate_voyage(legs, ship, Sensors(), seed=21)
    detector = GmChangeDetector()
    flags = []
    per_window = int(1800 * 5)
    for w in range(4):
        part = slice(w * per_window, (w + 1) * per_window)
        est = SeawayEstimator()
        est.add(
            rec.t_s[part],
            rec.roll_rad[part],
            rec.pitch_rad[part],
            rec.heave_accel_m_s2[part],
        )
        flags.append(detector.update(est.estimate()))
    assert flags[:2] == [None, None]
    change = next(f for f in flags[2:] if f is not None)
    assert change.period_after_s / change.period_before_s == pytest.approx(1 / math.sqrt(0.9), abs=0.025)
