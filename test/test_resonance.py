"""Risk bands at and around their edges, the Mathieu danger band, the prior T0, the latch."""

import math

import numpy as np
import pytest

from dataclasses import replace

from roll_monitor.core.config import ResonanceConfig, ShipConfig
from roll_monitor.core.estimation.stability import prior_natural_period
from roll_monitor.core.alerts import LevelLatch
from roll_monitor.core.risk.resonance import RiskTracker, assess, magnification, mathieu_half_width
from roll_monitor.core.results import ERROR, OK, WARN

V = ResonanceConfig()
HEAD, BEAM = math.pi, math.pi / 2
T0 = 20.0
EPS = 1e-6


@pytest.mark.parametrize(
    "tuning, level",
    [
        (1.0, ERROR),
        (1.10 - EPS, ERROR),
        (1.10 + EPS, WARN),
        (0.90 + EPS, ERROR),
        (0.90 - EPS, WARN),
        (1.25 - EPS, WARN),
        (1.25 + EPS, OK),
        (0.75 + EPS, WARN),
        (0.75 - EPS, OK),
        (3.0, OK),
    ],
)
def test_synchronous_band_edges_any_heading(tuning, level):
    risk = assess(T0, tuning * T0, V, mu_rad=BEAM)
    assert risk.synchronous_level == level
    assert risk.parametric_level == OK  # beam seas: no parametric roll


@pytest.mark.parametrize(
    "ratio, level",
    [  # ratio = 2 Te / T0
        (1.0, ERROR),
        (1.10 - EPS, ERROR),
        (1.10 + EPS, WARN),
        (0.90 - EPS, WARN),
        (1.20 - EPS, WARN),
        (1.20 + EPS, OK),
        (0.80 - EPS, OK),
    ],
)
def test_parametric_principal_band_edges_head_seas(ratio, level):
    risk = assess(T0, ratio * T0 / 2, V, mu_rad=HEAD)  # no D: default alarm band
    assert risk.parametric_level == level
    assert risk.synchronous_level == OK


@pytest.mark.parametrize(
    "tuning, level", [(1.05 - EPS, ERROR), (1.05 + EPS, WARN), (1.10 - EPS, WARN), (1.10 + EPS, OK), (0.90 - EPS, OK)]
)
def test_parametric_second_zone_edges_following_seas(tuning, level):
    assert assess(T0, tuning * T0, V, mu_rad=0.0).parametric_level == level


@pytest.mark.parametrize(
    "alpha_off_bow_deg, applies", [(0.0, True), (45.0, True), (60.0, True), (61.0, False), (90.0, False), (135.0, True)]
)
def test_parametric_heading_sector(alpha_off_bow_deg, applies):
    mu = math.radians(180.0 - alpha_off_bow_deg)
    risk = assess(T0, T0 / 2, V, mu_rad=mu)
    assert risk.parametric_applies is applies
    assert risk.parametric_level == (ERROR if applies else OK)


def test_mathieu_danger_band_from_damping():
    # Damped Mathieu (first-order averaging): |2Te/T0 - 1| < sqrt((h/4)^2 - D^2), growth only if h > 4D.
    assert mathieu_half_width(0.03, 0.6) == pytest.approx(math.sqrt(0.15**2 - 0.03**2))  # 0.1470
    assert mathieu_half_width(0.08, 0.3) == 0.0  # h = 0.3 < 4 D = 0.32
    assert mathieu_half_width(None, 0.3) is None
    values = replace(V, gm_variation_fraction=0.6)
    width = math.sqrt(0.15**2 - 0.02**2)  # 0.1487 > default alarm band 0.10
    assert assess(T0, (1 + width - EPS) * T0 / 2, values, damping=0.02, mu_rad=HEAD).parametric_level == ERROR
    assert assess(T0, (1 + width + EPS) * T0 / 2, values, damping=0.02, mu_rad=HEAD).parametric_level == WARN
    heavy = assess(T0, T0 / 2, V, damping=0.1, mu_rad=HEAD)
    assert heavy.parametric_level == ERROR and any("no parametric growth" in n for n in heavy.notes)


def test_wavelength_cap_and_magnification():
    assert assess(T0, T0 / 2, V, ship_length_m=200.0, mu_rad=HEAD, wavelength_m=200.0).parametric_level == ERROR
    assert assess(T0, T0 / 2, V, ship_length_m=200.0, mu_rad=HEAD, wavelength_m=60.0).parametric_level == WARN
    assert magnification(10.0, 10.0, 0.05) == pytest.approx(10.0)  # peak 1/(2D)
    assert magnification(10.0, 20.0, 0.0) == pytest.approx(1 / 0.75)


def test_unknown_or_infinite_encounter_period_is_ok():
    assert assess(None, 10.0, V).level == OK
    assert assess(T0, None, V).level == OK
    riding = assess(T0, math.inf, V, mu_rad=0.0)
    assert riding.level == OK and riding.tuning == math.inf


def test_prior_natural_period():
    # KVLCC2 model (1:68): B 0.858 m, d 0.3088 m, L 4.7 m; with a given C = 0.43 and GM 0.0221 m.
    ship = ShipConfig(beam_m=0.858, gm_reference_m=0.0221, rolling_coefficient=0.43)
    assert prior_natural_period(ship) == pytest.approx(2 * 0.43 * 0.858 / math.sqrt(0.0221))
    # IMO formula when C = 0: C = 0.373 + 0.023 B/d - 0.043 L/100
    ship = ShipConfig(beam_m=20.0, draught_m=8.0, length_m=150.0, gm_reference_m=1.0)
    c = 0.373 + 0.023 * 2.5 - 0.043 * 1.5
    assert prior_natural_period(ship) == pytest.approx(2 * c * 20.0)  # 14.62 s
    assert prior_natural_period(ShipConfig()) is None  # no GM_ref


def test_prior_is_marked_in_the_message():
    tracker = RiskTracker(V)
    events = tracker.update(0.0, assess(T0, T0, V, mu_rad=BEAM, natural_period_source="prior"))
    assert events[0].kind == "synchronous_risk" and "(prior)" in events[0].message


def _drift_transitions(te_series, times, mu):
    tracker = RiskTracker(V)
    events = []
    for t, te in zip(times, te_series, strict=True):
        events += tracker.update(t, assess(T0, te, V, mu_rad=mu))
    return events


def test_no_flapping_on_slow_drift_across_an_edge_with_noise():
    rng = np.random.default_rng(1)
    times = np.arange(0.0, 3600.0, 1.0)
    # Te/T0 drifts from 1.20 to 1.40 across the 1.25 WARN edge (exit at 1.30), with 1 % noise.
    te = T0 * (np.linspace(1.20, 1.40, times.size) + 0.01 * rng.standard_normal(times.size))
    events = _drift_transitions(te, times, BEAM)
    assert [e.level for e in events] == [WARN, OK]  # one raise, one clear: no flapping


def test_no_flapping_sitting_on_the_edge():
    rng = np.random.default_rng(2)
    times = np.arange(0.0, 3600.0, 1.0)
    te = T0 * (1.10 + 0.005 * rng.standard_normal(times.size))  # right on the ERROR edge
    events = _drift_transitions(te, times, BEAM)
    assert [e.level for e in events] in ([ERROR], [WARN, ERROR])  # raised once, then held


def test_latch_hold_time_uses_sample_stamps():
    latch = LevelLatch(clear_hold_s=10.0)
    assert latch.update(0.0, ERROR) == ERROR
    assert latch.update(5.0, OK) is None
    assert latch.update(9.9, OK) is None
    assert latch.update(4.0, OK) is None and latch.rejected_times == 1  # backwards: ignored
    assert latch.update(15.0, OK) == OK  # 10 s after the first OK
    assert latch.update(16.0, WARN, ERROR) == WARN  # raises at once
    assert latch.update(17.0, OK, WARN) is None  # still inside the exit band: stays
    assert latch.update(float("nan"), OK) is None
