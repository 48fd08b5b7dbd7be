"""Engine state across clock resets, parameter changes and missing inputs (review findings).

Each test states the physical or operational fact it checks: a reset clock must not freeze a
risk level or make fresh inputs stale; changing an unrelated threshold must not recalibrate
the rolling coefficient (that would hide a GM loss); an IMU without orientation gives no
heading; a wave period without a direction gives no encounter angle; a speed and a heading
that change together are judged together.
"""

import math

import numpy as np
import pytest

from rollsim import linear_decay
from roll_monitor.core.alerts import AlertKind
from roll_monitor.core import config as params
from roll_monitor.io import replay
from roll_monitor.core.timebase import TimeBaseConfig
from roll_monitor.core.monitor import RollMonitor
from roll_monitor.core.results import ERROR, OK

G = 9.80665
SHIP = {"ship.beam_m": 32.0, "ship.rolling_coefficient": 0.4, "ship.gm_reference_m": 1.0}  # prior T0 25.6 s


def calm_roll(engine, t0_s, seconds, rate_hz=10.0):
    for t in np.arange(t0_s, t0_s + seconds, 1.0 / rate_hz):
        engine.add_attitude(float(t), math.radians(0.2) * math.sin(2 * math.pi * t / 25.6), 0.0, 0.0)


def waves(engine, t_s, period_s):
    """Stopped ship (Te = Tw) with the waves from dead ahead."""
    engine.set_speed(t_s, 0.0)
    engine.set_heading(t_s, 0.0)
    engine.set_wave_direction(t_s, 0.0)
    engine.set_wave_period(t_s, period_s)


def test_a_clock_reset_neither_freezes_the_risk_level_nor_makes_new_inputs_stale():
    engine = RollMonitor(SHIP)
    calm_roll(engine, 1000.0, 5.0)
    waves(engine, 1005.0, 12.8)  # Te = T0/2: principal parametric zone
    engine.advance()  # the input change is checked (snapshot itself changes nothing)
    assert engine.snapshot().alert_levels[AlertKind.PARAMETRIC_RISK] == ERROR
    confirm = TimeBaseConfig()  # the time base follows the restart after confirm_samples spanning confirm_s
    calm_roll(engine, 10.0, max(confirm.confirm_samples / 10.0, confirm.confirm_s) + 0.5)  # the clock restarts at 10 s
    for t in np.arange(20.0, 400.0, 1.0):  # 6 s waves: Te/T0 = 0.23, no risk; hold 3 T0 = 77 s
        calm_roll(engine, float(t), 1.0)
        waves(engine, float(t) + 0.95, 6.0)
    snap = engine.snapshot()
    assert snap.encounter_period_s == pytest.approx(6.0) and snap.encounter_source == "waves"
    assert snap.alert_levels[AlertKind.PARAMETRIC_RISK] == OK


def decay(engine, start_s, natural_period_s, cycles=14, rate_hz=20.0):
    t = np.arange(0.0, cycles * natural_period_s, 1.0 / rate_hz)
    for ti, r in zip(t, linear_decay(t, natural_period_s, 0.03, math.radians(8)), strict=True):
        engine.add_attitude(start_s + float(ti), float(r), 0.0, 0.0)
    return start_s + float(t[-1])


def test_a_threshold_change_does_not_recalibrate_c_and_hide_a_gm_loss():
    engine = RollMonitor({"ship.beam_m": 20.0, "ship.gm_reference_m": 1.0})  # C calibrated from the first T0
    end = decay(engine, 1000.0, 10.0)
    first = engine.snapshot().stability
    assert first.rolling_coefficient_source == "calibrated" and first.gm_m == pytest.approx(1.0, rel=0.01)
    decay(engine, end + 60.0, 12.0)  # T0 up 20 %: GM (10/12)^2 = 0.69 m
    lost = engine.snapshot().stability
    assert lost.gm_m == pytest.approx((10.0 / 12.0) ** 2, rel=0.02)
    engine.set_parameters({"limits.roll_warn_deg": 14.0})
    after = engine.snapshot().stability
    assert after.rolling_coefficient == pytest.approx(first.rolling_coefficient)
    assert after.gm_m == pytest.approx(lost.gm_m)


def test_gyro_and_gravity_alone_give_no_heading_so_no_wave_encounter():
    engine = RollMonitor({**SHIP, "waves.period_s": 10.0, "waves.from_deg": 0.0})
    for t in np.arange(1000.0, 1060.0, 0.1):
        roll = math.radians(2.0) * math.sin(2 * math.pi * t / 25.6)
        engine.add_imu(float(t), None, (0.0, 0.0, 0.0), (0.0, G * math.sin(roll), G * math.cos(roll)))
        engine.set_speed(float(t), 5.0)
    snap = engine.snapshot()
    assert snap.encounter_source != "waves" and snap.encounter_period_s is None


def test_a_wave_period_without_direction_gives_no_encounter_angle():
    engine = RollMonitor(SHIP)  # waves.period_s = 0: waves.from_deg is not used
    calm_roll(engine, 1000.0, 5.0)
    engine.set_speed(1005.0, 5.0)
    engine.set_heading(1005.0, 0.0)
    engine.set_wave_period(1005.0, 10.0)
    assert engine.snapshot().encounter_source != "waves"
    engine.set_wave_direction(1006.0, 0.0)
    assert engine.snapshot().encounter_source == "waves"


def test_onset_and_coupling_settings_apply_at_run_time():
    engine = RollMonitor()
    engine.set_parameters(
        {
            "resonance.onset_window_half_cycles": 10,
            "resonance.onset_min_growth_per_cycle": 2.0,
            "resonance.coupling_window_periods": 20.0,
        }
    )
    assert (engine._onset.window, engine._onset.min_growth, engine._coupling.periods) == (10, 2.0, 20.0)


def test_min_cycles_above_the_window_is_refused_with_the_reason():
    with pytest.raises(params.ParameterError, match="estimation.window_cycles: 8 is below estimation.min_cycles"):
        params.validate({"estimation.min_cycles": 10, "estimation.window_cycles": 8})


def test_an_infinite_encounter_period_is_written_as_null():
    assert replay._rounded(math.inf) is None and replay._rounded(float("nan")) is None
    assert replay._json_inputs({"encounter_period_s": math.inf, "n": 3}) == {"encounter_period_s": None, "n": 3}


def test_the_wave_period_is_back_solved_from_pitch_once_the_wave_direction_is_known():
    """Tw = 10 s at 15 kn in head seas: Te = 6.692 s (the issue's worked value). Pitch at that
    Te, speed, heading and the wave direction give back Tw = 10 s, with no wave period input."""
    from roll_monitor.core.risk.encounter import KNOT

    te = 6.692
    engine = RollMonitor(SHIP)
    for t in np.arange(1000.0, 1200.0, 0.05):
        t = float(t)
        engine.add_attitude(
            t,
            math.radians(0.5) * math.sin(2 * math.pi * t / 25.6),
            math.radians(2.0) * math.sin(2 * math.pi * t / te),
            0.0,
        )
        if round(t * 20) % 20 == 0:
            engine.set_speed(t, 15 * KNOT)
            engine.set_heading(t, 0.0)
    assert engine.snapshot().wave_periods_from_pitch_s == ()  # the direction is not known yet
    engine.set_wave_direction(1200.0, 0.0)  # from dead ahead
    snap = engine.snapshot()
    assert snap.encounter_source == "pitch" and snap.encounter_period_s == pytest.approx(te, rel=0.01)
    assert snap.wave_periods_from_pitch_s == pytest.approx((10.0,), rel=0.01)


def test_the_period_fit_keeps_the_crossing_offset_right_across_a_gap():
    """Up- and down-crossings offset by a level error (±0.3 s here) are fitted exactly, also
    when the run after a gap starts on a down-crossing: Td/2 = 5 s with zero standard error."""
    from roll_monitor.core.estimation.cycles import HalfCycle
    from roll_monitor.core.estimation.decay import fit_half_period

    half, delta = 5.0, 0.3

    def crossing(k, first_up):
        up = (k % 2 == 0) == first_up
        return k * half + (delta if up else -delta), up

    cycles = []
    for sequence, (start, first_up, count) in enumerate(((0.0, True, 9), (203.0 * half, False, 9))):
        for k in range(count):
            (t0, up), (t1, _) = crossing(k, first_up), crossing(k + 1, first_up)
            cycles.append(
                HalfCycle(start + t0, start + t1, start + 0.5 * (t0 + t1), 0.1 if up else -0.1, 0.0, sequence)
            )
    td_half, std, used = fit_half_period(cycles)
    assert td_half == pytest.approx(half, abs=1e-9) and std < 1e-9 and used == 20


def test_a_new_speed_and_heading_are_judged_together_not_one_at_a_time():
    """Waves of 9 s from the north, ship stopped heading south (Te = 9 s, Te/T0 = 0.35: no risk).
    She makes way at V and turns to head seas at the same moment. Following seas at V would
    stretch Te to T0/2 = 12.8 s (omega_e = omega - omega^2 V/g, mu = 0), but head seas shorten
    it to 5.6 s: the speed is taken with the new heading, so no parametric risk is raised."""
    from roll_monitor.core.risk import encounter

    omega, omega_e = 2 * math.pi / 9.0, 2 * math.pi / 12.8
    speed = (omega - omega_e) * G / omega**2  # following-sea speed that gives Te = 12.8 s
    assert encounter.encounter(9.0, speed, 0.0).period_s == pytest.approx(12.8)
    engine = RollMonitor(SHIP)
    calm_roll(engine, 1000.0, 5.0)
    engine.set_speed(1005.0, 0.0)
    engine.set_heading(1005.0, math.pi)
    engine.set_wave_direction(1005.0, 0.0)
    engine.set_wave_period(1005.0, 9.0)
    calm_roll(engine, 1005.0, 1.0)
    engine.pop_events()
    engine.set_speed(1006.05, speed)
    engine.set_heading(1006.05, 0.0)
    calm_roll(engine, 1006.1, 1.0)
    assert engine.snapshot().encounter_period_s == pytest.approx(2 * math.pi / (omega + omega**2 * speed / G))
    assert [e for e in engine.pop_events() if e.kind == "parametric_risk"] == []


def test_snapshot_changes_nothing_and_the_advice_is_computed_once_per_state():
    """Taking a snapshot raises no alert and changes no level (the clock input is `advance`);
    the advisory grid runs again only when its state (T0, speed, heading, waves) changes."""
    engine = RollMonitor(SHIP)
    calm_roll(engine, 1000.0, 5.0)
    waves(engine, 1005.0, 12.8)  # Te = T0/2: principal parametric zone, not yet checked
    first, second = engine.snapshot(), engine.snapshot()
    assert first.alert_levels[AlertKind.PARAMETRIC_RISK] == OK  # latched levels wait for the check
    assert first.risk.parametric_level == ERROR  # the instantaneous assessment already sees it
    assert first.advisory is second.advisory and first.advisory.current.parametric_level == ERROR
    engine.advance()
    raised = engine.pop_events()
    assert [(a.kind, a.level) for a in raised] == [(AlertKind.PARAMETRIC_RISK, ERROR)]
    assert engine.snapshot().alert_levels[AlertKind.PARAMETRIC_RISK] == ERROR and engine.pop_events() == []
    waves(engine, 1006.0, 6.0)
    assert engine.snapshot().advisory is not first.advisory  # a new wave period: advised afresh
