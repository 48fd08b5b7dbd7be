"""Encounter period: Taylan's (2010) worked examples, Circ.1228 angle conversion, inverse roots."""

import math

import pytest

from roll_monitor.core.risk.encounter import (
    KNOT,
    circ1228_alpha_deg,
    encounter,
    encounter_periods_disagree,
    mu_from_circ1228,
    mu_from_compass,
    wave_periods_from_encounter,
    wavelength,
)


def test_seed_example_20kn_mu60_tw12():
    # Taylan (2010) lecture notes: heading 120 deg, waves from north, 20 kn, Tw 12 s -> 0.52 - 0.14 = 0.38 rad/s
    mu = mu_from_compass(heading_deg=120.0, waves_from_deg=0.0)
    assert math.degrees(mu) == pytest.approx(60.0)
    result = encounter(12.0, 20.0 * KNOT, mu)
    assert result.omega_e_rad_s == pytest.approx(0.38, abs=0.005)
    assert not result.overtaking


@pytest.mark.parametrize("mu_deg, expected", [(180.0, 6.692), (0.0, 19.772), (90.0, 10.000)])
def test_tw10_15kn_worked_periods(mu_deg, expected):
    # Issue 3 worked examples (computed with g = 9.81 m/s^2).
    assert encounter(10.0, 15.0 * KNOT, math.radians(mu_deg), g=9.81).period_s == pytest.approx(expected, abs=5e-4)
    # Standard gravity moves them by < 0.01 s.
    assert encounter(10.0, 15.0 * KNOT, math.radians(mu_deg)).period_s == pytest.approx(expected, abs=0.01)


def test_deep_water_wavelength():
    assert wavelength(10.0, g=9.81) == pytest.approx(156.13, abs=0.01)  # g T^2 / 2 pi


def test_compass_and_circ1228_conventions():
    # Waves from ahead: head seas, mu 180, Circ.1228 alpha 0.
    assert math.degrees(mu_from_compass(45.0, 45.0)) == pytest.approx(180.0)
    assert circ1228_alpha_deg(mu_from_compass(45.0, 45.0)) == pytest.approx(0.0)
    # Waves from astern: following, mu 0, alpha 180.
    assert math.degrees(mu_from_compass(45.0, 225.0)) == pytest.approx(0.0)
    assert circ1228_alpha_deg(0.0) == pytest.approx(180.0)
    # Sea from starboard (Circ.1228: alpha = 90 deg).
    assert circ1228_alpha_deg(mu_from_compass(0.0, 90.0)) == pytest.approx(90.0)
    for alpha in (0.0, 30.0, 135.0, 225.0, 300.0):
        assert circ1228_alpha_deg(mu_from_circ1228(alpha)) == pytest.approx(alpha)


def test_following_seas_overtaking_and_riding_waves():
    tw = 8.0
    c = 9.81 * tw / (2 * math.pi)  # phase speed 12.49 m/s
    riding = encounter(tw, c, 0.0, g=9.81)
    assert riding.period_s == math.inf and riding.omega_e_rad_s == 0.0 and riding.overtaking
    faster = encounter(tw, 1.5 * c, 0.0, g=9.81)
    assert faster.overtaking and faster.omega_e_rad_s < 0 and math.isfinite(faster.period_s)
    slower = encounter(tw, 0.5 * c, 0.0, g=9.81)
    assert not slower.overtaking and slower.period_s == pytest.approx(2 * tw)  # omega - omega/2


def _substitute(tw, v, mu, g=9.81):
    return encounter(tw, v, mu, g=g).period_s


@pytest.mark.parametrize(
    "te, kn, mu_deg, count",
    [
        (6.692, 15.0, 180.0, 1),  # head seas: one root
        (10.0, 15.0, 90.0, 1),  # beam: Te = Tw
        (30.0, 15.0, 20.0, 3),  # following: two slower-than-ship roots plus one overtaken
        (8.0, 20.0, 0.0, 1),  # following, 1 - 4 a we < 0: only the overtaken-wave root
    ],
)
def test_inverse_roots_substitute_back(te, kn, mu_deg, count):
    v, mu = kn * KNOT, math.radians(mu_deg)
    roots = wave_periods_from_encounter(te, v, mu, g=9.81)
    assert len(roots) == count
    for tw in roots:
        assert _substitute(tw, v, mu) == pytest.approx(te, rel=1e-9)


def test_inverse_recovers_worked_example():
    roots = wave_periods_from_encounter(19.772344578526205, 15.0 * KNOT, 0.0, g=9.81)
    assert any(tw == pytest.approx(10.0, rel=1e-9) for tw in roots)


def test_cross_check_pitch_versus_waves():
    assert not encounter_periods_disagree(10.0, 10.9, 0.15)
    assert encounter_periods_disagree(10.0, 12.5, 0.15)
    assert encounter_periods_disagree(math.inf, 30.0, 0.15)


def test_bad_periods():
    with pytest.raises(ValueError):
        encounter(0.0, 5.0, 0.0)
    assert wave_periods_from_encounter(float("inf"), 5.0, 0.0) == []
