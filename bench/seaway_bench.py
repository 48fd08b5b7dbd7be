"""Seaway T0 benchmark: the estimator on a grid of simulated seaways, and the GM-change test.

    .venv/bin/python bench/seaway_bench.py            # 60 seaways + change tests (a few minutes, one core)
    .venv/bin/python bench/seaway_bench.py --quick    # 16 seaways, fewer voyages

Each seaway is drawn (fixed seed) over ship size (T0 8–27 s), Tp/T0 0.55–1.6, spectrum shape
(Pierson–Moskowitz, JONSWAP γ 2–7, swell + wind sea), encounter angle 45–150°, speed 0–15 kn,
20 or 40 min, roll σ 0.5–4°, long- or short-crested, with or without heave in the IMU. Per
method (the raw fits, and the shipped estimator with its no-estimate rules): within 2 %, within
5 %, no estimate, confidently wrong (off > 5 % while σ < 2 % of T0), 2σ coverage.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace

import numpy as np

from roll_monitor.core.estimation import seaway_fit
from roll_monitor.core.estimation.gm_change import GmChangeDetector
from roll_monitor.core.estimation.seaway import CHANNELS, SeawayConfig, SeawayEstimator, segment_length
from roll_monitor.core.risk.encounter import KNOT
from roll_monitor.sim.seaway import Leg, Sensors, Ship, WaveSystem, scale_to_roll, simulate_voyage

SHIPS = (  # (T0 s, B m, L m)
    (8.0, 12.0, 60.0),
    (11.0, 18.0, 110.0),
    (14.5, 24.0, 160.0),
    (19.0, 32.0, 230.0),
    (26.0, 40.0, 300.0),
)
RATIOS = (0.55, 0.7, 0.85, 1.0, 1.2, 1.6)
SHAPES = ("pm", "jonswap", "swell+wind")


GRID_SEED = 2026
ROUGH_SENSORS = {
    "rate_hz": 10.0,
    "roll_noise_rad": math.radians(0.2),
    "gyro_noise_rad_s": math.radians(0.1),
    "accel_noise_m_s2": 0.1,
}


def draw_case(i: int, grid_seed: int = GRID_SEED, rough: bool = False):
    """The i-th seaway of the grid (deterministic for a grid seed); `rough`: the same seaway through
    a rougher IMU (ROUGH_SENSORS, and an accelerometer bias up to ±0.3 m/s²)."""
    rng = np.random.default_rng([grid_seed, i])
    t0, beam, length = SHIPS[i % len(SHIPS)]
    ratio = RATIOS[(i // len(SHIPS)) % len(RATIOS)] * float(rng.uniform(0.97, 1.03))
    shape = SHAPES[i % len(SHAPES)]
    mu = float(rng.choice([45.0, 60.0, 90.0, 120.0, 150.0]))
    spreading = float(rng.choice([0.0, 0.0, 2.0, 6.0]))
    tp = ratio * t0
    if shape == "pm":
        waves = (WaveSystem(1.0, tp, 1.0, mu, spreading),)
    elif shape == "jonswap":
        waves = (WaveSystem(1.0, tp, float(rng.choice([2.0, 3.3, 7.0])), mu, spreading),)
    else:  # swell at Tp, wind sea at half its period from 30–60° off
        waves = (
            WaveSystem(1.0, tp, 5.0, mu, min(spreading, 6.0) or 8.0),
            WaveSystem(0.8, 0.5 * tp, 1.0, mu + float(rng.choice([-60.0, 30.0, 60.0])), 2.0),
        )
    ship = Ship(
        beam_m=beam, length_m=length, zeta=float(rng.uniform(0.02, 0.06)), b2_per_rad=float(rng.uniform(0.0, 0.3))
    )
    leg = Leg(float(rng.choice([1200.0, 2400.0])), t0, waves, float(rng.choice([0.0, 5.0, 10.0, 15.0])))
    roll_std = math.radians(float(rng.uniform(0.5, 4.0)))
    leg = scale_to_roll(leg, ship, roll_std)
    heave = bool(i % 2 == 0)
    sensors = Sensors(heave=heave, accel_bias_m_s2=float(rng.uniform(-0.1, 0.1)))
    if rough:
        bias = float(np.random.default_rng([grid_seed, i, 7]).uniform(-0.3, 0.3))
        sensors = replace(sensors, accel_bias_m_s2=bias, **ROUGH_SENSORS)
    label = (
        f"T0 {t0:4.1f} Tp/T0 {ratio:4.2f} {shape:10s} mu {mu:3.0f} V {leg.speed_kn:2.0f} s {spreading:.0f} "
        f"{leg.duration_s / 60:2.0f} min {'heave' if heave else 'no heave'}"
    )
    return leg, ship, sensors, label, ratio, heave


def run_case(i: int, config: SeawayConfig, grid_seed: int = GRID_SEED, rough: bool = False):
    leg, ship, sensors, label, ratio, heave = draw_case(i, grid_seed, rough)
    rec = simulate_voyage([leg], ship, sensors, seed=1000 + i)
    truth = rec.legs[0]
    est = SeawayEstimator(
        SeawayConfig(
            **{
                **config.__dict__,
                "window_s": leg.duration_s,
                "min_duration_s": min(config.min_duration_s, leg.duration_s - 60),
            }
        )
    )
    est.add(rec.t_s, rec.roll_rad, rec.pitch_rad, rec.heave_accel_m_s2)
    shipped = est.estimate()
    rows = {"shipped": (shipped.natural_period_s, shipped.natural_period_std_s, shipped.no_estimate_reason)}
    est.set_encounter(leg.speed_kn * KNOT, [math.radians(w.mu_deg) for w in leg.waves])  # as from log + wave input
    known = est.estimate()
    rows["shipped_enc"] = (known.natural_period_s, known.natural_period_std_s, known.no_estimate_reason)
    est.set_encounter(leg.speed_kn * KNOT)  # a speed log only: the waves taken as following
    speed_only = est.estimate()
    rows["shipped_speed"] = (
        speed_only.natural_period_s,
        speed_only.natural_period_std_s,
        speed_only.no_estimate_reason,
    )
    rows.update(raw_fits(est, config))
    return {
        "label": label,
        "t0": truth["natural_period_s"],
        "d_eq": truth["damping_equivalent"],
        "ratio": ratio,
        "heave": heave,
        "rows": rows,
        "damping": (speed_only.damping, speed_only.damping_std),  # D of the row the node runs
        "roll_deg": math.degrees(truth["roll_std_rad"]),
    }


def raw_fits(est: SeawayEstimator, config: SeawayConfig) -> dict:
    """Each candidate method without the shipped no-estimate rules (only: a fit came out)."""
    t, values = est._window()
    roll = values[:, 0]
    columns = {name: values[:, CHANNELS.index(name)] for name in ("heave", "pitch")}
    proxies = {name: x for name, x in columns.items() if np.all(np.isfinite(x))}
    seg = seaway_fit.segment_ffts(config.analysis_rate_hz, segment_length(roll.size, config), roll, proxies)
    omega_range = (2 * math.pi / config.period_range_s[1], 2 * math.pi / config.period_range_s[0])
    out = {}
    for name in ("heave", "pitch"):
        fit = seaway_fit.frf_fit(seg, name, omega_range, config.min_coherence) if name in proxies else None
        out[f"frf_{name}"] = _row(fit)
    fit = seaway_fit.frf_fit(seg, "heave", omega_range, config.min_coherence, degree=2) if "heave" in proxies else None
    out["frf_heave2"] = _row(fit)
    for name in ("heave", "pitch"):
        ratio = seaway_fit.ratio_fit(seg, name, omega_range) if name in proxies else None
        out[f"ratio_{name}"] = _row(ratio[0] if ratio else None)
    result = seaway_fit.spectrum_fit(seg, omega_range)
    out["roll_spectrum"] = _row(result[0] if result else None)
    out["slope"] = (result[1], 0, None) if result else (None, None, None)
    return out


def _row(fit):
    if fit is None:
        return None, None, "no fit"
    t0 = 2 * math.pi / fit.omega0
    return t0, t0 * fit.std_ln_omega0, None


def score(results, method, subset=None):
    n = within2 = within5 = none = wrong = covered = estimates = 0
    for r in results:
        if subset and not subset(r):
            continue
        n += 1
        t0, std, _ = r["rows"][method]
        if t0 is None:
            none += 1
            continue
        estimates += 1
        err = abs(t0 / r["t0"] - 1)
        within2 += err <= 0.02
        within5 += err <= 0.05
        wrong += err > 0.05 and std < 0.02 * r["t0"]
        covered += abs(t0 - r["t0"]) <= 2 * std
    return {
        "n": n,
        "within_2pct": within2,
        "within_5pct": within5,
        "no_estimate": none,
        "confidently_wrong": wrong,
        "coverage_2sigma": covered / estimates if estimates else float("nan"),
    }


def print_table(results):
    subsets = {
        "whole grid": None,
        "heave, Tp/T0 >= 0.7": lambda r: r["heave"] and r["ratio"] >= 0.68,
        "no heave": lambda r: not r["heave"],
    }
    print(
        f"  {'method':14s} {'subset':22s} {'n':>3s} {'<=2%':>5s} {'<=5%':>5s} {'none':>5s} {'wrong':>5s} {'2σ cov':>7s}"
    )
    table = {}
    methods = ("shipped", "shipped_enc", "shipped_speed", "frf_heave", "frf_heave2", "frf_pitch")
    for method in (*methods, "ratio_heave", "ratio_pitch", "roll_spectrum"):
        for name, subset in subsets.items():
            s = score(results, method, subset)
            table[f"{method}/{name}"] = s
            print(
                f"  {method:14s} {name:22s} {s['n']:3d} {s['within_2pct']:5d} {s['within_5pct']:5d} "
                f"{s['no_estimate']:5d} {s['confidently_wrong']:5d} {s['coverage_2sigma']:7.2f}"
            )
    return table


def damping_score(results) -> dict:
    """D of the estimates the node reports (speed known) against the simulator's D_eq at the roll
    level simulated (ζ + b2 √(8/π) σv / (2 ω0), Roberts & Spanos 1990): of the T0 estimates, how
    many also give D, the median |D / D_eq − 1|, how many lie within 25 %, and the 2σ coverage."""
    given = [r for r in results if r["damping"][0] is not None]
    errors = sorted(abs(r["damping"][0] / r["d_eq"] - 1) for r in given)
    covered = sum(abs(r["damping"][0] - r["d_eq"]) <= 2 * r["damping"][1] for r in given)
    return {
        "t0_estimates": sum(r["rows"]["shipped_speed"][0] is not None for r in results),
        "with_damping": len(given),
        "median_relative_error": float(np.median(errors)) if errors else float("nan"),
        "within_25pct": sum(e <= 0.25 for e in errors),
        "coverage_2sigma": covered / len(given) if given else float("nan"),
    }


def change_voyages(n_voyages: int, window_s: float = 1800.0):
    """A 10 % GM drop (T0 × 1/√0.9) after 3 windows; windows of the shipped estimator, non-overlapping."""
    flagged = []
    for k in range(n_voyages):
        rng = np.random.default_rng([77, k])
        t0 = float(rng.uniform(10.0, 20.0))
        ship = Ship(beam_m=2.0 * t0, length_m=12.0 * t0, zeta=0.03, b2_per_rad=0.1)
        mu = float(rng.choice([60.0, 90.0, 120.0]))
        waves = (WaveSystem(1.0, t0 * float(rng.uniform(0.8, 1.3)), 3.3, mu, 2.0),)
        before = scale_to_roll(Leg(3 * window_s, t0, waves, 8.0), ship, math.radians(2.0))
        after = scale_to_roll(Leg(3 * window_s, t0 / math.sqrt(0.9), waves, 8.0), ship, math.radians(2.0))
        rec = simulate_voyage([before, after], ship, Sensors(), seed=500 + k)
        events = _detect(rec, window_s, [before, after])
        windows_after = [e["window_index"] - 3 for e in events if e["window_index"] >= 3]
        early = [e for e in events if e["window_index"] < 3]
        flagged.append(bool(windows_after) and windows_after[0] <= 1 and not early)
        print(
            f"  voyage {k}: T0 {t0:.1f} -> {t0 / math.sqrt(0.9):.1f} s, flags at windows "
            f"{[e['window_index'] for e in events]} (change after window 2): "
            f"{'flagged within two windows' if flagged[-1] else 'not flagged within two windows (or flagged early)'}"
        )
    return flagged


def steady_voyage(hours: float, window_s: float = 1800.0, seed: int = 9):
    """A steady ship through changing seas and headings, one leg per window; returns the flags."""
    rng = np.random.default_rng([88, seed])
    t0 = 14.0
    ship = Ship(beam_m=24.0, length_m=160.0, zeta=0.03, b2_per_rad=0.15)
    legs = []
    for _ in range(int(round(hours * 3600 / window_s))):
        ratio = float(rng.uniform(0.6, 1.6))
        mu = float(rng.choice([45.0, 60.0, 90.0, 120.0, 150.0]))
        gamma = float(rng.choice([1.0, 3.3, 7.0]))
        waves = (WaveSystem(1.0, ratio * t0, gamma, mu, float(rng.choice([0.0, 2.0, 6.0]))),)
        legs.append(
            scale_to_roll(
                Leg(window_s, t0, waves, float(rng.choice([0.0, 8.0, 15.0]))),
                ship,
                math.radians(float(rng.uniform(0.7, 3.5))),
            )
        )
    rec = simulate_voyage(legs, ship, Sensors(), seed=seed)
    return _detect(rec, window_s, legs)


SAME_SEAS = (  # (T0 s, Tp/T0, mu deg, speed kn, gamma, spreading s, roll deg)
    (10.0, 0.8, 90.0, 0.0, 1.0, 0.0, 1.5),
    (19.0, 1.1, 150.0, 12.0, 3.3, 6.0, 2.5),
    (12.0, 1.4, 60.0, 5.0, 7.0, 2.0, 1.0),
    (16.0, 0.95, 120.0, 10.0, 3.3, 2.0, 3.0),
)


def steady_same_sea_voyage(hours: float, window_s: float = 1800.0, seed: int = 70):
    """Four steady ships, each in one steady sea for hours/4 (new waves every window): the case where
    the detector takes the gain-model bias as common to all windows; returns the flags."""
    flags = []
    for k, (t0, ratio, mu, speed, gamma, spreading, roll_deg) in enumerate(SAME_SEAS):
        ship = Ship(beam_m=1.8 * t0, length_m=11 * t0, zeta=0.03, b2_per_rad=0.15)
        waves = (WaveSystem(1.0, ratio * t0, gamma, mu, spreading),)
        leg = scale_to_roll(Leg(window_s, t0, waves, speed), ship, math.radians(roll_deg))
        legs = [leg] * int(round(hours / len(SAME_SEAS) * 3600 / window_s))
        flags += _detect(simulate_voyage(legs, ship, Sensors(), seed=seed + k), window_s, legs)
    return flags


def window_estimates(rec, window_s, speeds_kn):
    """The shipped estimator on successive, non-overlapping windows of the recording, told the
    ship's speed in each (speeds_kn[w], as the engine tells it from the speed log)."""
    config = SeawayConfig(window_s=window_s, min_duration_s=window_s - 60)
    per_window = int(round(window_s * 5.0))
    estimates = []
    for w in range(rec.t_s.size // per_window):
        est = SeawayEstimator(config)
        part = slice(w * per_window, (w + 1) * per_window)
        est.add(
            rec.t_s[part],
            rec.roll_rad[part],
            rec.pitch_rad[part],
            rec.heave_accel_m_s2[part],
        )
        est.set_encounter(speeds_kn[w] * KNOT)
        estimates.append(est.estimate())
    return estimates


def detect(estimates, **detector_args):
    detector = GmChangeDetector(**detector_args)
    events = []
    for w, estimate in enumerate(estimates):
        change = detector.update(estimate)
        if change is not None:
            events.append({"window_index": w, **change.__dict__})
    return events


def _detect(rec, window_s, legs):
    """Windows of window_s, each told the speed of the leg it lies in."""
    ends = np.cumsum([leg.duration_s for leg in legs])
    speeds = [legs[int(np.searchsorted(ends, (w + 0.5) * window_s))].speed_kn for w in range(int(ends[-1] // window_s))]
    return detect(window_estimates(rec, window_s, speeds))


def _shown(r, method):
    t0, std, reason = r["rows"][method]
    return f"{t0:6.2f} ± {std:4.2f} ({100 * (t0 / r['t0'] - 1):+5.1f} %)" if t0 else f"none: {reason}"


def cpu_at_100_hz(minutes: float) -> float:
    """Fraction of one core the estimator takes when fed 100 Hz samples in batches of 10 (as a node's
    drain would), estimating every update_period_s: process time over simulated time."""
    leg = scale_to_roll(
        Leg(minutes * 60.0, 12.0, (WaveSystem(1.0, 11.0, 3.3, 120.0, 2.0),), 5.0), Ship(), math.radians(2.0)
    )
    rec = simulate_voyage([leg], Ship(), Sensors(rate_hz=100.0), seed=3)
    est = SeawayEstimator()
    start = time.process_time()
    for i in range(0, rec.t_s.size, 10):
        part = slice(i, i + 10)
        est.update(
            rec.t_s[part],
            rec.roll_rad[part],
            rec.pitch_rad[part],
            rec.heave_accel_m_s2[part],
        )
    return (time.process_time() - start) / (minutes * 60.0)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="16 seaways, 2 change voyages, 6 steady hours")
    parser.add_argument("--verbose", action="store_true", help="print every seaway")
    parser.add_argument(
        "--grid-seed", type=int, default=GRID_SEED, help="draw another grid of seaways (an out-of-sample check)"
    )
    parser.add_argument(
        "--cases", type=int, default=None, help="number of seaways (default 60, each Tp/T0 ten times; 16 with --quick)"
    )
    parser.add_argument(
        "--rough-sensors",
        action="store_true",
        help="the same seaways through a rougher IMU: 10 Hz, roll and pitch noise 0.2°, gyro 0.1°/s, "
        "accelerometer noise 0.1 m/s² and bias up to ±0.3 m/s²",
    )
    args = parser.parse_args(argv)
    bench(args.quick, args.verbose, args.grid_seed, args.cases, args.rough_sensors)
    return 0


def bench(
    quick: bool = False, verbose: bool = True, grid_seed: int = GRID_SEED, n_cases: int | None = None, rough=False
) -> dict:
    config = SeawayConfig()
    n_cases = n_cases or (16 if quick else 60)
    start = time.perf_counter()
    results = []
    for i in range(n_cases):
        r = run_case(i, config, grid_seed, rough)
        results.append(r)
        if verbose:
            shown = " | ".join(_shown(r, m) for m in ("shipped", "shipped_enc", "shipped_speed"))
            raw = " ".join(
                f"{m}={v[0]:.2f}" if v[0] else f"{m}=-" for m, v in r["rows"].items() if not m.startswith("shipped")
            )
            print(f"  {i:2d} {r['label']} roll {r['roll_deg']:.1f}° T0 {r['t0']:5.2f} -> {shown} | {raw}", flush=True)
    print(f"  ({n_cases} seaways in {time.perf_counter() - start:.0f} s)")
    table = print_table(results)
    damping = damping_score(results)
    print(
        f"  D (shipped + speed): given with {damping['with_damping']} of {damping['t0_estimates']} T0 estimates; "
        f"median |D/D_eq - 1| {100 * damping['median_relative_error']:.0f} %, "
        f"{damping['within_25pct']} within 25 %, 2σ coverage {damping['coverage_2sigma']:.2f}"
    )
    flagged = change_voyages(2 if quick else 5)
    hours = 6.0 if quick else 24.0
    false_flags = steady_voyage(hours)
    same_sea_flags = steady_same_sea_voyage(hours)
    cpu = cpu_at_100_hz(20.0 if quick else 60.0)
    print(
        f"  estimator CPU fed at 100 Hz, estimating every {config.update_period_s:.0f} s: {100 * cpu:.2f} % of a core"
    )
    print(f"  10 % GM drop flagged within two windows: {sum(flagged)}/{len(flagged)} voyages")
    print(f"  steady ship, {hours:.0f} h through changing seas and headings: {len(false_flags)} false flags")
    print(
        f"  steady ships, {hours:.0f} h in four steady seas (new waves every window): {len(same_sea_flags)} false flags"
    )
    return {
        "table": table,
        "damping": damping,
        "gm_drop_flagged": sum(flagged),
        "gm_drop_voyages": len(flagged),
        "steady_hours": hours,
        "false_flags": len(false_flags),
        "same_sea_false_flags": len(same_sea_flags),
        "cpu_fraction_100hz": cpu,
    }


if __name__ == "__main__":
    sys.exit(main())
