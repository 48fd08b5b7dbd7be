"""The seaway estimator inside the engine: one code path from the IMU message to T0, GM and a GM
change, offline (analyze) and live (the node over real DDS), against the simulator's truth."""

import json
import math
import os

import pytest
import yaml

from roll_monitor.cli import demo, main
from roll_monitor.core.estimation import seaway_rules
from roll_monitor.sim.seaway import Leg, Sensors, Ship, WaveSystem, scale_to_roll, simulate_voyage
from roll_monitor.sim.seaway_bag import write_voyage

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
DEG = math.pi / 180
DOMAIN = 110 + os.getpid() % 40


def voyage(tmp_path, name, legs, ship, heave=True, seed=3, params=None):
    """Write a simulated voyage as a bag (the IMU's specific force carries the heave) and its params."""
    rec = simulate_voyage(legs, ship, Sensors(heave=heave), seed=seed)
    bag, truth, params_path = write_voyage(rec, ship, tmp_path / f"{name}.mcap")
    if params:
        document = yaml.safe_load(params_path.read_text())
        for section, values in params.items():
            document["/**"]["ros__parameters"].setdefault(section, {}).update(values)
        params_path.write_text(yaml.safe_dump(document))
    return bag, params_path, rec.legs


def analyze(tmp_path, bag, params_path, capsys):
    out = tmp_path / "out.json"
    with pytest.raises(SystemExit) as stop:
        main(["analyze", str(bag), "--params", str(params_path), "--json", str(out), "--quiet"])
    assert stop.value.code == 0, capsys.readouterr().err
    return json.loads(out.read_text())


def leg(minutes, t0, ship, tp_over_t0=0.9, mu_deg=120.0, speed_kn=0.0, spreading=0.0):
    waves = (WaveSystem(1.0, tp_over_t0 * t0, 3.3, mu_deg, spreading),)
    return scale_to_roll(Leg(minutes * 60.0, t0, waves, speed_kn), ship, 2.0 * DEG)


SHIP = Ship(beam_m=19.2, length_m=108.0, zeta=0.03, b2_per_rad=0.1)


def test_analyze_takes_t0_d_and_gm_from_a_seaway(tmp_path, capsys):
    """Bow-quarter JONSWAP sea, Tp/T0 0.9, 30 min: the engine derives the heave from the IMU's
    orientation and specific force and gives T0 within 2 % (truth within 2σ), D within 3σ of the
    equivalent linear damping, and GM = (2CB/T0)² within its σ."""
    bag, params, legs = voyage(tmp_path, "bow_quarter", [leg(30, 12.0, SHIP)], SHIP)
    result = analyze(tmp_path, bag, params, capsys)
    truth = legs[0]
    assert result["period_source"] == "seaway", result["no_estimate_reason"]
    assert result["seaway"]["method"] == "frf_heave"
    t0, t0_std = result["natural_period_s"], result["natural_period_std_s"]
    assert abs(t0 / truth["natural_period_s"] - 1) < 0.02
    assert abs(t0 - truth["natural_period_s"]) < 2 * t0_std
    assert result["no_estimate_reason"] is None
    damping = result["damping"]
    assert damping is not None and abs(damping["D"] - truth["damping_equivalent"]) < 3 * damping["D_std"]
    assert abs(result["gm_m"] - truth["gm_m"]) < 2 * result["gm_std_m"]


def test_the_trap_never_gives_the_wave_period(tmp_path, capsys):
    """A single-peaked sea at Tp/T0 0.55 and no accelerometer: T0 within 2 % or no estimate with its
    reason, never the waves' 0.55 T0."""
    bag, params, legs = voyage(
        tmp_path, "trap", [leg(30, 12.0, SHIP, tp_over_t0=0.55, mu_deg=90.0)], SHIP, heave=False, seed=7
    )
    result = analyze(tmp_path, bag, params, capsys)
    truth_t0 = legs[0]["natural_period_s"]
    if result["period_source"] == "seaway":
        assert abs(result["natural_period_s"] / truth_t0 - 1) < 0.02
    else:
        assert result["natural_period_s"] is None or result["period_source"] == "random_decrement"
        assert result["seaway"]["no_estimate_reason"]
    if result["natural_period_s"] is not None:
        assert abs(result["natural_period_s"] / truth_t0 - 0.55) > 0.1


def test_a_gm_drop_at_sea_raises_gm_change_with_t0_and_gm_before_and_after(tmp_path, capsys):
    """An hour at T0 10 s, then two at 10/√0.9 s (GM 10 % down), short-crested bow-quarter seas at
    5 kn: gm_change within two 30-min windows of the change (the issue's target; it comes at
    4,966 s, in the first window that holds mostly the new GM), with T0 and GM before and after."""
    ship = Ship(beam_m=16.0, length_m=90.0, zeta=0.03, b2_per_rad=0.1)
    waves = (WaveSystem(1.0, 11.0, 3.3, 110.0, 2.0),)
    legs = [
        scale_to_roll(Leg(duration_s, t0, waves, 5.0), ship, 2.0 * DEG)
        for duration_s, t0 in ((3600.0, 10.0), (7200.0, 10.0 / math.sqrt(0.9)))
    ]
    bag, params, truth = voyage(tmp_path, "gm_drop", legs, ship, seed=21)
    result = analyze(tmp_path, bag, params, capsys)
    changes = [e for e in result["events"] if e["kind"] == "gm_change" and e["level"] == "WARN"]
    assert changes, [e["message"] for e in result["events"]]
    first = changes[0]
    assert 3600.0 < first["time_s"] <= 3600.0 + 2 * 1800.0
    inputs = first["inputs"]
    assert inputs["natural_period_after_s"] / inputs["natural_period_before_s"] == pytest.approx(
        1 / math.sqrt(0.9), abs=0.03
    )
    assert inputs["gm_after_m"] < inputs["gm_before_m"]
    gm_before = truth[0]["gm_m"]
    assert abs(inputs["gm_before_m"] - gm_before) < 2 * inputs["gm_before_std_m"]
    assert "GM lower" in first["message"]


def test_the_live_node_publishes_the_seaway_t0_on_diagnostics(tmp_path):
    """20 min of a beam sea played at 60x into the real node: its stability status on /diagnostics
    carries period_source seaway and T0 within 2 % of the truth."""
    bag, params, legs = voyage(
        tmp_path,
        "beam",
        [leg(20, 8.0, SHIP, tp_over_t0=1.0, mu_deg=90.0)],
        SHIP,
        seed=11,
        params={"seaway": {"update_period_s": 60.0}},
    )
    result = demo.run_live(bag, params, rate=60.0, domain_id=DOMAIN, out=lambda _: None, log_dir=tmp_path)
    assert result.error is None, result.error
    stability = result.view.latest["stability"].values
    assert stability["period_source"] == "seaway", stability.get("no_estimate_reason")
    assert float(stability["natural_period_s"]) == pytest.approx(legs[0]["natural_period_s"], rel=0.02)
    assert stability["seaway_method"] in seaway_rules.STANDS_ALONE
    assert float(stability["seaway_natural_period_std_s"]) > 0
