"""The engine against closed-form decays, an ODE with quadratic damping, and irregular seas."""

import math

import numpy as np
import pytest

from rollsim import jonswap_moment, linear_decay, roll_ode
from roll_monitor.core.monitor import RollMonitor

EPOCH = 1_700_000_000.0


def feed(engine, t, roll, pitch=None):
    pitch = np.zeros_like(roll) if pitch is None else pitch
    for ti, r, p in zip(t, roll, pitch, strict=True):
        engine.add_attitude(EPOCH + float(ti), float(r), float(p), 0.0)
    return engine.snapshot()


@pytest.mark.parametrize(
    "natural_period_s, damping, rate_hz", [(2.54, 0.02, 100.0), (1.0, 0.05, 200.0), (25.0, 0.03, 10.0)]
)
def test_linear_decay_closed_form(natural_period_s, damping, rate_hz):
    """Model scale to the largest ships: T0 within 0.2 %, D within 3 %."""
    t = np.arange(0.0, 14 * natural_period_s, 1.0 / rate_hz)
    snap = feed(RollMonitor(), t, linear_decay(t, natural_period_s, damping, math.radians(10)))
    assert snap.period_source == "decay"
    assert snap.cycles_used >= 5
    assert snap.natural_period_s == pytest.approx(natural_period_s, rel=0.002)
    assert snap.damping.D == pytest.approx(damping, rel=0.03)
    assert snap.damped_period_s == pytest.approx(natural_period_s / math.sqrt(1 - damping**2), rel=0.002)


def test_linear_decay_with_sensor_faults():
    """0.05° noise, 2° list, 10 % dropped samples, jittered stamps: T0 within 0.5 %, D within 10 %."""
    rng = np.random.default_rng(7)
    natural_period_s, damping = 8.0, 0.03
    t = np.arange(0.0, 16 * natural_period_s, 0.05)
    t = t[rng.random(len(t)) > 0.10]
    stamps = t + rng.uniform(-0.002, 0.002, len(t))  # stamp jitter: the angle is sampled at t
    roll = linear_decay(t, natural_period_s, damping, math.radians(8)) + math.radians(2)
    roll += rng.normal(0.0, math.radians(0.05), len(t))
    snap = feed(RollMonitor(), stamps, roll)
    assert snap.natural_period_s == pytest.approx(natural_period_s, rel=0.005)
    assert snap.damping.D == pytest.approx(damping, rel=0.10)
    assert math.degrees(snap.mean_roll_rad) == pytest.approx(2.0, abs=0.05)
    assert snap.natural_period_std_s < 0.005 * natural_period_s


def test_quadratic_damping_matches_equivalent_linearisation():
    """φ'' + 2ζω0φ' + b2 φ'|φ'| + ω0²φ = 0: D(φa) ≈ ζ + (4/3π)·b2·φa (B_eq = B1 + (8/3π)ωφa B2)."""
    natural_period_s, zeta, b2 = 10.0, 0.01, 0.6
    t = np.arange(0.0, 25 * natural_period_s, 0.05)
    roll = roll_ode(t, natural_period_s, zeta, b2=b2, phi0=math.radians(15))
    engine = RollMonitor({"estimation.window_cycles": 40})
    snap = feed(engine, t, roll)
    d = snap.damping
    for amplitude_deg in (4.0, 8.0, 12.0):
        phi = math.radians(amplitude_deg)
        assert d.D1 + d.D2_per_rad * phi == pytest.approx(zeta + 4 / (3 * math.pi) * b2 * phi, rel=0.10)
    assert d.D2_per_rad == pytest.approx(4 / (3 * math.pi) * b2, rel=0.10)
    assert snap.natural_period_s == pytest.approx(natural_period_s, rel=0.005)


@pytest.mark.parametrize("peak_period_s", [20.0, 14.0, 25.0])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_irregular_beam_seas_random_decrement(peak_period_s, seed):
    """Forced roll in irregular seas with Tp well away from T0: T0 within 5 % (random decrement, opted in)."""
    natural_period_s, zeta = 10.0, 0.04
    t = np.arange(0.0, 2500.0, 0.25)
    roll = roll_ode(
        t, natural_period_s, zeta, moment=jonswap_moment(peak_period_s, 2500.0, seed=seed, scale=0.01, components=150)
    )
    snap = feed(RollMonitor({"estimation.random_decrement": True}), t, roll)
    assert snap.period_source in ("random_decrement", "decay")
    assert snap.natural_period_s == pytest.approx(natural_period_s, rel=0.05)


def test_gap_restarts_sequence_and_estimate_survives():
    natural_period_s, damping = 5.0, 0.03
    t = np.arange(0.0, 12 * natural_period_s, 0.02)
    roll = linear_decay(t, natural_period_s, damping, math.radians(10))
    keep = (t < 20.0) | (t > 31.3)  # an 11 s hole, not a whole number of periods
    engine = RollMonitor()
    snap = feed(engine, t[keep], roll[keep])
    assert snap.health.gaps == 1
    assert any(e.kind == "input" and "gap" in e.message for e in engine.pop_events())
    assert snap.natural_period_s == pytest.approx(natural_period_s, rel=0.003)


def test_steady_forced_roll_is_not_taken_for_a_decay():
    """Constant-amplitude roll at the wave period says nothing about T0: no decay estimate."""
    t = np.arange(0.0, 400.0, 0.1)
    roll = math.radians(5) * np.sin(2 * math.pi * t / 12.0)
    snap = feed(RollMonitor({"estimation.random_decrement": False}), t, roll)
    assert snap.natural_period_s is None
    assert snap.period_source == "none"


def test_prior_period_from_reference_gm():
    """Before any measurement T0 = 2CB/√GM_ref is used and marked as a prior."""
    engine = RollMonitor({"ship.beam_m": 32.0, "ship.rolling_coefficient": 0.4, "ship.gm_reference_m": 1.6})
    snap = engine.snapshot()
    assert snap.period_source == "prior"
    assert snap.natural_period_s == pytest.approx(2 * 0.4 * 32.0 / math.sqrt(1.6))
