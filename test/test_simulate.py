"""The roll simulator against closed-form physics, and its bags, sidecars and CLI."""

import argparse
import hashlib
import math
import os

import numpy as np
import pytest
import yaml
from scipy.integrate import trapezoid

from roll_monitor.core import config as params
from roll_monitor.sim import simulate

DEG = math.pi / 180


def extremes(t, x):
    """Times and values of the roll extremes (parabolic refinement between samples)."""
    i = np.flatnonzero((np.abs(x[1:-1]) >= np.abs(x[:-2])) & (np.abs(x[1:-1]) > np.abs(x[2:]))) + 1
    y0, y1, y2 = x[i - 1], x[i], x[i + 1]
    d = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    return t[i] + d * (t[1] - t[0]), y1 - 0.25 * (y0 - y2) * d


def decay(t0=8.0, zeta=0.05, b2=0.0, c3=0.0, roll_deg=4.0, duration=200.0, rate=20.0):
    return simulate.simulate(
        {
            "duration_s": duration,
            "ship": {"natural_period_s": t0, "zeta": zeta, "b2_per_rad": b2, "c3_per_rad2": c3},
            "initial": {"roll_deg": roll_deg},
            "sensors": {"rate_hz": rate},
        }
    )


# ------------------------------------------------------------ physics


def test_linear_decay_matches_closed_form():
    """φ = φ0 e^(−ζω0t)(cos ωd t + ζ/√(1−ζ²) sin ωd t), ωd = ω0√(1−ζ²): measured error 9e-9 φ0."""
    zeta, t0, phi0 = 0.05, 8.0, 4 * DEG
    rec = decay(t0, zeta)
    w0 = 2 * math.pi / t0
    wd = w0 * math.sqrt(1 - zeta**2)
    exact = (
        phi0 * np.exp(-zeta * w0 * rec.t) * (np.cos(wd * rec.t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * rec.t))
    )
    assert np.max(np.abs(rec.roll - exact)) < 1e-6 * phi0


def test_damped_period_from_zero_crossings():
    """Zero-crossing period = 2π/(ω0√(1−ζ²)): T0 10 s, ζ 0.1 → Td 10.0504 s."""
    rec = decay(10.0, 0.1, roll_deg=5.0, duration=60.0, rate=50.0)
    x, t = rec.roll, rec.t
    i = np.flatnonzero(np.sign(x[:-1]) != np.sign(x[1:]))
    crossings = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    measured = 2 * np.mean(np.diff(crossings))
    assert measured == pytest.approx(10.0 / math.sqrt(1 - 0.1**2), rel=1e-4)
    assert rec.truth["damped_period_s"] == pytest.approx(10.050378, abs=1e-5)


def test_quadratic_damping_half_cycle_ratio_matches_equivalent_linearisation():
    """Λ½ = ln|φn/φn+1| = πD/√(1−D²) with D = ζ + 4 b2 φm/(3π): measured within 0.1 % from 12° down."""
    zeta, b2 = 0.02, 0.3
    rec = decay(20.0, zeta, b2=b2, roll_deg=12.0, duration=400.0, rate=50.0)
    _, peaks = extremes(rec.t, rec.roll)
    amplitude = np.abs(peaks)
    assert amplitude.size > 20
    measured = np.log(amplitude[:-1] / amplitude[1:])
    d_eq = zeta + 4 * b2 / (3 * math.pi) * 0.5 * (amplitude[:-1] + amplitude[1:])
    np.testing.assert_allclose(measured, math.pi * d_eq / np.sqrt(1 - d_eq**2), rtol=0.005)
    # The quadratic part is significant: at 10° it is more than the linear part.
    assert 4 * b2 / (3 * math.pi) * 10 * DEG > zeta
    assert rec.truth["damping_D2_per_rad"] == pytest.approx(4 * b2 / (3 * math.pi), rel=1e-6)


def parametric(h, zeta=0.02, t0=20.0, detuning=0.0, duration=1000.0):
    """Head seas at zero speed: ωe = ω = 2ω0(1 + detuning), no direct roll moment (sin 180° = 0)."""
    return simulate.simulate(
        {
            "duration_s": duration,
            "ship": {"natural_period_s": t0, "zeta": zeta},
            "waves": {
                "kind": "regular",
                "mu_deg": 180.0,
                "period_s": t0 / 2 / (1 + detuning),
                "height_m": 1.0,
                "parametric_h": h,
            },
            "initial": {"roll_deg": 1.0},
            "sensors": {"rate_hz": 10.0},
        }
    )


def growth_rate(rec):
    t, peaks = extremes(rec.t, rec.roll)
    late = slice(len(t) // 4, None)
    return np.polyfit(t[late], np.log(np.abs(peaks[late])), 1)[0]


@pytest.mark.parametrize("factor", [0.7, 1.3])
def test_parametric_roll_grows_only_above_the_damped_mathieu_threshold(factor):
    """Principal zone ωe = 2ω0: growth rate ω0(h/4 − ζ), threshold h = 4ζ (Nayfeh & Mook 1979, ch. 5).

    h = 0.7·4ζ decays at −0.00189 1/s, h = 1.3·4ζ grows at +0.00188 1/s (theory ±0.001885).
    """
    zeta, t0 = 0.02, 20.0
    h = factor * 4 * zeta
    rec = parametric(h, zeta, t0)
    rate = growth_rate(rec)
    theory = 2 * math.pi / t0 * (h / 4 - zeta)
    assert rate == pytest.approx(theory, rel=0.05)
    final = np.max(np.abs(rec.roll[-200:]))
    assert (final > 3 * DEG) if factor > 1 else (final < 0.3 * DEG)


def test_parametric_roll_decays_outside_the_unstable_zone():
    """h = 0.3, ζ = 0.02: unstable only for |ωe/2ω0 − 1| < √((h/4)² − ζ²) = 0.072; at 0.15 it decays."""
    assert growth_rate(parametric(0.3, detuning=0.0, duration=200.0)) > 0
    rec = parametric(0.3, detuning=0.15)
    assert np.max(np.abs(rec.roll[-500:])) < 0.5 * DEG


def test_encounter_frequency_seed_example():
    """Taylan (2010), worked encounter example: 20 kn, μ = 60°, Tw = 12 s → ωe = 0.38 rad/s."""
    we = simulate.encounter_frequency(2 * math.pi / 12, 20 * simulate.KNOT, math.radians(60))
    assert we == pytest.approx(0.38, abs=0.005)


@pytest.mark.parametrize("gamma", [1.0, 3.3])
def test_jonswap_spectrum_area_is_hs_squared_over_16(gamma):
    """m0 = ∫S dω = Hs²/16 (A_γ normalisation good to ~1 % for γ ≤ 3.3)."""
    omega = np.linspace(0.05, 10.0, 100_000)
    assert trapezoid(simulate.jonswap(omega, 4.0, 10.0, gamma), omega) == pytest.approx(1.0, rel=0.01)


def test_irregular_roll_is_narrow_banded_at_t0():
    rec = simulate.simulate(simulate.apply_overrides(simulate.load_scenario("irregular_seaway"), ["duration_s=1000"]))
    spectrum = np.abs(np.fft.rfft(rec.roll - rec.roll.mean())) ** 2
    freq = np.fft.rfftfreq(rec.roll.size, 1 / rec.truth["sample_rate_hz"])
    smooth = np.convolve(spectrum, np.ones(31) / 31, mode="same")
    peak_period = 1 / freq[np.argmax(smooth[1:]) + 1]
    # Roll is narrow-banded at the natural period although the waves peak at Tp = 16 s.
    assert peak_period == pytest.approx(rec.truth["natural_period_s"], rel=0.06)


def test_a749_rolling_period():
    """IMO A.749: C = 0.373 + 0.023·11/4 − 0.043·0.6 = 0.41045; T0 = 2CB/√GM = 8.0127 s for GM 1.27 m."""
    assert simulate.imo_rolling_coefficient(11.0, 4.0, 60.0) == pytest.approx(0.41045, abs=1e-9)
    truth = simulate.simulate(simulate.load_scenario("harbour_decay")).truth
    assert truth["natural_period_s"] == pytest.approx(2 * 0.41045 * 11 / math.sqrt(1.27), abs=1e-5)
    assert truth["gm_m"] == 1.27


# ------------------------------------------------------------ sensor model


def sensor_run(**sensors):
    return simulate.simulate(
        {
            "duration_s": 600.0,
            "ship": {"natural_period_s": 10.0, "zeta": 0.05},
            "voyage": {"heading_deg": 30.0},
            "initial": {"roll_deg": 5.0},
            "sensors": {"rate_hz": 20.0, **sensors},
        }
    )


def rpy(q):
    x, y, z, w = q.T
    return (
        np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)),
        np.arcsin(2 * (w * y - z * x)),
        np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)),
    )


def test_sensor_model_list_noise_drops_jitter_bias():
    rec = sensor_run(list_deg=1.5, roll_noise_deg=0.2, dropped_fraction=0.05, jitter_s=0.005, gyro_bias_deg_s=0.1)
    n = rec.t.size
    assert rec.imu_t_s.size == n - round(0.05 * n)
    nominal = 1_700_000_000.0 + np.round((rec.imu_t_s - 1_700_000_000.0) * 20) / 20
    index = np.round((nominal - 1_700_000_000.0) * 20).astype(int)
    assert np.std(rec.imu_t_s - nominal) == pytest.approx(0.005, rel=0.05)
    assert np.all(np.diff(rec.imu_t_s) > 0)
    roll, pitch, yaw = rpy(rec.imu_orientation_xyzw)
    error = roll - rec.roll[index]
    assert np.mean(error) / DEG == pytest.approx(1.5, abs=0.01)
    assert np.std(error) / DEG == pytest.approx(0.2, rel=0.05)
    assert np.allclose(yaw, math.radians(90 - 30))  # ENU yaw = 90° − compass heading
    gyro_error = rec.imu_angular_velocity[:, 0] - np.gradient(rec.roll, rec.t)[index]
    assert np.mean(gyro_error) / DEG == pytest.approx(0.1, abs=0.002)
    accel = rec.imu_linear_acceleration
    assert np.allclose(np.linalg.norm(accel, axis=1), 9.80665)
    assert np.allclose(np.arctan2(accel[:, 1], accel[:, 2]), rec.roll[index] + 1.5 * DEG)


def test_sensor_model_clean_and_without_orientation():
    clean = sensor_run()
    roll, _, _ = rpy(clean.imu_orientation_xyzw)
    assert np.max(np.abs(roll - clean.roll)) < 1e-12
    assert clean.imu_t_s.size == clean.t.size
    blind = sensor_run(orientation=False)
    assert not blind.imu_has_orientation and not np.any(blind.imu_orientation_xyzw)


def test_inputs_at_1hz_and_wave_sensor_optional():
    scenario = simulate.apply_overrides(simulate.load_scenario("head_sea_parametric"), ["duration_s=30"])
    rec = simulate.simulate(scenario)
    assert np.allclose(np.diff(rec.speed_t_s), 1.0) and rec.speed_t_s.size == 31
    assert np.allclose(rec.speed_mps, 8 * 1852 / 3600)
    assert np.allclose(rec.heading_deg, 300.0)
    assert np.allclose(rec.wave_from_deg, 300.0)  # head seas come from ahead
    assert np.allclose(rec.wave_period_s, 13.39)
    quartering = simulate.simulate(
        simulate.apply_overrides(simulate.load_scenario("quartering_sea_parametric"), ["duration_s=30"])
    )
    assert quartering.wave_t_s.size == 0 and "waves.period_s" not in quartering.params
    assert np.ptp(quartering.pitch) > 1 * DEG  # the encounter period is there, in pitch


# ------------------------------------------------------------ scenarios

SCENARIOS = simulate.bundled()


def test_bundled_scenarios_exist():
    assert set(SCENARIOS) >= {
        "harbour_decay",
        "large_ship_decay",
        "beam_sea_synchronous",
        "head_sea_parametric",
        "quartering_sea_parametric",
        "irregular_seaway",
    }


def test_scenarios_do_what_they_say():
    """Full-length runs: the properties each scenario is designed for, from its truth."""
    truth = {name: simulate.simulate(simulate.load_scenario(name)).truth for name in SCENARIOS}
    hd, ls = truth["harbour_decay"], truth["large_ship_decay"]
    assert 55 <= hd["length_m"] <= 70 and hd["natural_period_s"] == pytest.approx(8.0, rel=0.05)
    assert 25 <= ls["natural_period_s"] <= 30 and ls["initial_roll_deg"] == 12.0
    assert ls["damping_D2_per_rad"] * 12 * DEG > ls["zeta"]  # quadratic damping dominates at 12°
    bs = truth["beam_sea_synchronous"]
    assert bs["mu_deg"] == 90 and bs["tuning_T0_over_Te"] == pytest.approx(1.0, abs=0.02)
    assert bs["first_exceeds_10_deg_time_s"] is not None and bs["initial_roll_deg"] <= 1.0
    for name, mu in (("head_sea_parametric", (170, 180)), ("quartering_sea_parametric", (30, 45))):
        ps = truth[name]
        assert mu[0] <= ps["mu_deg"] <= mu[1]
        assert ps["tuning_T0_over_Te"] == pytest.approx(2.0, abs=0.03)
        assert ps["parametric_threshold_h"] == pytest.approx(4 * ps["zeta"], rel=0.05)  # tuned: s ≈ 0
        assert ps["parametric_h"] > 3 * ps["parametric_threshold_h"]
        assert ps["initial_roll_deg"] <= 0.5 and ps["max_abs_roll_deg"] > 20
        assert ps["wave_length_m"] == pytest.approx(ps["length_m"], rel=0.05)
    ir = truth["irregular_seaway"]
    te, t0 = ir["encounter_period_s"], ir["natural_period_s"]
    assert abs(te / t0 - 1) > 0.3 and abs(te / (t0 / 2) - 1) > 1.0 and ir["wave_period_s"] / t0 > 1.4
    assert ir["duration_s"] >= 60 * t0 and 3 < ir["max_abs_roll_deg"] < 15


@pytest.mark.parametrize("name", SCENARIOS)
def test_scenario_loads_and_simulates_short(name):
    scenario = simulate.load_scenario(name)
    assert scenario["name"] == name and scenario["description"]
    rec = simulate.simulate(simulate.apply_overrides(scenario, ["duration_s=20"]))
    assert rec.t[-1] == pytest.approx(20.0) and np.all(np.isfinite(rec.roll))
    params.validate(rec.params)


def test_overrides_and_errors():
    base = simulate.load_scenario("harbour_decay")
    changed = simulate.apply_overrides(base, ["ship.zeta=0.07", "waves.kind=regular", "sensors.waves=true"])
    assert changed["ship"]["zeta"] == 0.07 and changed["waves"]["kind"] == "regular" and changed["sensors"]["waves"]
    assert base["ship"]["zeta"] == 0.03  # the original is untouched
    for bad in (["ship.zet=1"], ["ship.zeta"], ["ship.zeta=abc"], ["waves.kind=choppy"], ["ship.zeta=1.5"]):
        with pytest.raises(simulate.ScenarioError):
            simulate.apply_overrides(base, bad)
    with pytest.raises(simulate.ScenarioError):
        simulate.load_scenario("no_such_scenario")
    with pytest.raises(simulate.ScenarioError, match="capsizes"):  # h = 0.8 ≫ 4ζ, linear GZ: unbounded growth
        simulate.simulate(
            simulate.apply_overrides(
                simulate.load_scenario("head_sea_parametric"),
                ["waves.parametric_h=0.8", "ship.c3_per_rad2=0", "ship.b2_per_rad=0"],
            )
        )


def test_fixed_seed_is_deterministic_and_seed_matters():
    scenario = simulate.apply_overrides(simulate.load_scenario("irregular_seaway"), ["duration_s=60"])
    a, b = simulate.simulate(scenario), simulate.simulate(scenario)
    for field in ("roll", "imu_t_s", "imu_orientation_xyzw", "imu_angular_velocity", "speed_mps"):
        assert np.array_equal(getattr(a, field), getattr(b, field))
    assert not np.array_equal(a.roll, simulate.simulate(scenario, seed=7).roll)  # new wave phases


# ------------------------------------------------------------ bags


def test_written_bag_sidecars_and_bytes(tmp_path):
    pytest.importorskip("rclpy")
    bag = pytest.importorskip("roll_monitor.io.mcap_reader")
    scenario = simulate.apply_overrides(simulate.load_scenario("large_ship_decay"), ["duration_s=60"])
    rec = simulate.simulate(scenario)
    paths = simulate.write_recording(rec, tmp_path / "a.mcap")
    assert [p.name for p in paths] == ["a.mcap", "a.truth.yaml", "a.params.yaml"]
    simulate.write_recording(simulate.simulate(scenario), tmp_path / "b.mcap")
    digest = [hashlib.sha256((tmp_path / f"{s}.mcap").read_bytes()).hexdigest() for s in "ab"]
    assert digest[0] == digest[1]
    loaded = params.load_yaml(tmp_path / "a.params.yaml")
    assert loaded["ship.beam_m"] == 48.0 and loaded["ship.gm_reference_m"] == pytest.approx(2.0)
    assert isinstance(
        yaml.safe_load((tmp_path / "a.params.yaml").read_text())["/**"]["ros__parameters"]["ship"]["max_speed_kn"],
        float,
    )
    assert yaml.safe_load((tmp_path / "a.truth.yaml").read_text()) == rec.truth
    problems = []
    records = list(bag.read_bag(tmp_path / "a.mcap", problems=problems))
    assert problems == []
    imu = [r for r in records if isinstance(r, bag.ImuRecord)]
    assert len(imu) == rec.truth["imu_samples"] == rec.imu_t_s.size
    roll, _, _ = rpy(np.array([r.orientation_xyzw for r in imu]))
    assert np.allclose(roll, rpy(rec.imu_orientation_xyzw)[0])
    assert sum(isinstance(r, bag.SpeedRecord) for r in records) == 61


def test_bundled_bags_load(tmp_path):
    """Every bags/<scenario>.mcap has sidecars that load and agree with a fresh simulation."""
    bags = os.path.join(os.path.dirname(__file__), "..", "bags")
    for name in SCENARIOS:
        stem = os.path.join(bags, name)
        if not os.path.exists(stem + ".mcap"):
            pytest.skip("bags not generated (bags/make_bags.py)")
        params.load_yaml(stem + ".params.yaml")
        truth = yaml.safe_load(open(stem + ".truth.yaml"))
        assert truth == simulate.simulate(simulate.load_scenario(name)).truth


# ------------------------------------------------------------ CLI


def cli(*argv):
    from roll_monitor.cli import simulate as command

    parser = argparse.ArgumentParser(prog="roll-monitor")
    command.add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["simulate", *argv])
    return args.run(args)


def test_cli(tmp_path, capsys):
    assert cli("--list") == 0 and "head_sea_parametric" in capsys.readouterr().out
    assert cli("no_such", "--out", str(tmp_path / "x.mcap")) == 2
    assert "no such scenario" in capsys.readouterr().err
    assert cli("harbour_decay", "--out", str(tmp_path / "x.mcap"), "--set", "ship.zet=1") == 2
    assert cli("harbour_decay", "--out", str(tmp_path / "x.mcap"), "--set", "nonsense") == 2
    assert cli("harbour_decay") == 2
    pytest.importorskip("rclpy")
    out = tmp_path / "x.mcap"
    assert cli("harbour_decay", "--out", str(out), "--set", "duration_s=10", "--seed", "3") == 0
    assert out.exists() and (tmp_path / "x.truth.yaml").exists() and (tmp_path / "x.params.yaml").exists()
    assert yaml.safe_load((tmp_path / "x.truth.yaml").read_text())["seed"] == 3
