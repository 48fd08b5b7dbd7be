"""The Hann spectral window and the damping corrected for it: the window's bandwidths against
Harris (1978), the correction against a widening known in closed form, and the seaway damping of
a linear ship against the simulator's ζ."""

import math

import numpy as np
import pytest

from roll_monitor.core.estimation import spectral_window
from roll_monitor.core.estimation.seaway import SeawayConfig, SeawayEstimator
from roll_monitor.sim.seaway import Leg, Sensors, Ship, WaveSystem, scale_to_roll, simulate_voyage


def test_the_hann_spectral_window_has_the_bandwidths_harris_tabulates():
    """Harris 1978 (Proc. IEEE 66, table 1), Hann: noise-equivalent bandwidth 1.50 bins, 3 dB
    bandwidth 1.44 bins. The window's weights sum to 1, so a flat spectrum stays as it is."""
    u, weights = spectral_window.hann_window_offsets()
    step = u[1] - u[0]
    assert weights.sum() == pytest.approx(1.0)
    assert weights.sum() * step / weights.max() == pytest.approx(1.50, abs=0.01)
    fine = np.linspace(-2, 2, 4001)
    power = (0.5 * np.sinc(fine) + 0.25 * np.sinc(fine - 1) + 0.25 * np.sinc(fine + 1)) ** 2
    half_power = fine[power >= 0.5 * power.max()]
    assert half_power.max() - half_power.min() == pytest.approx(1.44, abs=0.01)
    flat = spectral_window.windowed(lambda w: np.ones_like(w), np.array([0.3, 0.5]), 0.02)
    assert flat == pytest.approx([1.0, 1.0])


def test_the_correction_inverts_a_widening_known_in_closed_form():
    """If the fit read ζ_app = √(ζ² + 0.01²), the damping behind ζ_app = 0.02 is √(0.02² − 0.01²)
    and σ scales by dζ/dζ_app = ζ_app/ζ; a fitted ζ no wider than the window tells nothing."""

    def apparent(zeta):
        return math.hypot(zeta, 0.01)

    zeta, slope = spectral_window.corrected_damping(0.02, (0.003, 0.5), apparent)
    assert zeta == pytest.approx(math.sqrt(0.02**2 - 0.01**2), rel=1e-3)
    assert slope == pytest.approx(0.02 / zeta, rel=1e-2)
    assert spectral_window.corrected_damping(0.0101, (0.003, 0.5), apparent)[1] == math.inf


@pytest.mark.parametrize("seed", [1, 2])
def test_seaway_damping_of_a_linear_ship_is_its_zeta(seed):
    """ζ = 0.02, no quadratic damping, T0 14.5 s in a beam sea at Tp = T0, at rest, 20 min: the
    resonance (2ζω0 = 0.017 rad/s) is narrower than the Hann window of the 300 s segments
    (1.5 × 0.021 rad/s). As fitted, D came out at 0.027 to 0.028; corrected for the window it
    lies within 10 % of the simulator's ζ, and within its 2σ."""
    ship = Ship(beam_m=32.0, length_m=230.0, zeta=0.02, b2_per_rad=0.0)
    leg = scale_to_roll(Leg(1200.0, 14.5, (WaveSystem(1.0, 14.5, 1.0, 90.0, 0.0),), 0.0), ship, math.radians(2.0))
    rec = simulate_voyage([leg], ship, Sensors(), seed=seed)
    est = SeawayEstimator(SeawayConfig(window_s=1201.0, min_duration_s=1140.0))
    est.add(rec.t_s, rec.roll_rad, rec.pitch_rad, rec.heave_accel_m_s2)
    est.set_encounter(0.0)
    result = est.estimate()
    assert rec.legs[0]["damping_equivalent"] == pytest.approx(0.02)
    assert result.damping == pytest.approx(0.02, rel=0.10), result
    assert abs(result.damping - 0.02) <= 2 * result.damping_std
