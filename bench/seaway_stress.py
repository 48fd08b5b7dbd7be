"""Seaway T0 stress test: the estimator on cases the bench grid does not draw.

    .venv/bin/python bench/seaway_stress.py --all [--n 20]                 # every variant, tables (~12 min)
    .venv/bin/python bench/seaway_stress.py --variant yaw5_10 --n 8        # one variant (repeatable)
    .venv/bin/python bench/seaway_stress.py --variant V --case K [--control]   # one case, in full

Each case starts from a seaway of bench/seaway_bench.py (draw_case, at grid seeds other than the
bench's) and a variant changes it: sensor errors applied to the simulated signals (mounting
misalignment, slow IMUs, AHRS drift, a gyro-only IMU, lever arms, quantisation, dropouts, time-stamp
jitter and latency) or a sea or ship outside the grid (narrow spectra, crossing swells, Tp/T0 0.5
and 1.7, roll σ 0.5° and 4°, T0 5 s and 30 s). Per variant and per encounter mode (shipped: no
encounter information; speed: the ship's speed; enc: speed and wave directions): within 2 %,
within 5 %, no estimate, confidently wrong (off > 5 % while σ < 2 % of T0), 2σ coverage, and the
most common no-estimate reasons. Every confidently wrong case is then shown in full, with the raw
fits (each method without the no-estimate rules).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from collections import Counter
from dataclasses import asdict, replace

import numpy as np

from roll_monitor.core.estimation import seaway_fit
from roll_monitor.core.estimation.seaway import CHANNELS, SeawayConfig, SeawayEstimator, _fill, segment_length
from roll_monitor.core.risk.encounter import KNOT
from roll_monitor.sim.seaway import Leg, SeawayRecording, simulate_voyage

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import seaway_bench as bench  # noqa: E402
from seaway_stress_cases import MAX_CASES, Case, bench_case  # noqa: E402
from seaway_stress_variants import VARIANTS  # noqa: E402

D = math.radians
MODES = ("shipped", "speed", "enc")
DEFAULT_OUT = os.path.join(tempfile.gettempdir(), "seaway_stress.json")


# ----------------------------------------------------------------- running


def estimator(case: Case, rec: SeawayRecording) -> tuple[SeawayEstimator, SeawayConfig]:
    """An estimator with the case's config, its window the whole leg, fed the recording."""
    default = SeawayConfig()
    window = case.leg.duration_s
    cfg = replace(default, **case.config, window_s=window, min_duration_s=min(default.min_duration_s, window - 60))
    est = SeawayEstimator(cfg)
    est.add(rec.t_s, rec.roll_rad, rec.pitch_rad, rec.heave_accel_m_s2)
    return est, cfg


def estimates(est: SeawayEstimator, leg: Leg) -> dict:
    """The estimate per mode: without encounter information, with the speed, with speed and wave directions."""
    out = {"shipped": est.estimate()}
    est.set_encounter(leg.speed_kn * KNOT)
    out["speed"] = est.estimate()
    est.set_encounter(leg.speed_kn * KNOT, [D(w.mu_deg) for w in leg.waves])
    out["enc"] = est.estimate()
    return out


def wrong(row, t0: float) -> bool:
    """Confidently wrong: off by more than 5 % while claiming σ < 2 % of T0."""
    value, std = row[0], row[1]
    return value is not None and abs(value / t0 - 1) > 0.05 and std < 0.02 * t0


def any_wrong(result: dict) -> bool:
    return any(wrong(result["rows"][m], result["t0"]) for m in MODES)


def run(name: str, k: int, details: bool = False, control: bool = False) -> dict:
    """Case k of a variant (control: its bench case unchanged), simulated and estimated in every mode;
    with the raw fits when `details` or when an estimate is confidently wrong."""
    if control:
        case = bench_case(name, k)
        case.label = "CONTROL (bench case unchanged) " + case.label
    else:
        case = VARIANTS[name].make(name, k)
    rec = simulate_voyage([case.leg], case.ship, case.sensors, seed=1000 + case.params["grid_i"])  # the bench's seed
    truth = rec.legs[0]
    if case.post:
        rec = case.post(rec)
    est, cfg = estimator(case, rec)
    result = {
        "variant": name,
        "k": k,
        "label": case.label,
        "t0": truth["natural_period_s"],
        "roll_deg": math.degrees(truth["roll_std_rad"]),
        "d_eq": truth["damping_equivalent"],
        "params": case.params,
        "speed_kn": case.leg.speed_kn,
        "duration_s": case.leg.duration_s,
        "waves": [asdict(w) for w in case.leg.waves],
        "rows": {
            m: (e.natural_period_s, e.natural_period_std_s, e.no_estimate_reason, e.method, e.coherence)
            + (e.damping, e.damping_std)
            for m, e in estimates(est, case.leg).items()
        },
    }
    if details or any_wrong(result):
        try:
            result["raw"] = raw_fits(est, cfg)
        except Exception as exc:  # a diagnostic: a fit that fails on a degenerate window is reported, not fatal
            result["raw"] = repr(exc)
    return result


def raw_fits(est: SeawayEstimator, cfg: SeawayConfig) -> dict:
    """Each method without the no-estimate rules (as bench.raw_fits), on the channels as estimate()
    sees them (gaps filled), and the proxies' spectral peaks."""
    _t, values = est._window()
    usable = [np.mean(~np.isfinite(values[:, c])) <= cfg.max_gap_fraction for c in range(values.shape[1])]
    roll = _fill(values[:, 0])
    proxies = {}
    for name in ("heave", "pitch"):
        c = CHANNELS.index(name)
        if usable[c] and np.std(_fill(values[:, c])) > 0:
            proxies[name] = _fill(values[:, c])
    seg = seaway_fit.segment_ffts(cfg.analysis_rate_hz, segment_length(roll.size, cfg), roll, proxies)
    omega_range = (2 * math.pi / cfg.period_range_s[1], 2 * math.pi / cfg.period_range_s[0])
    out = {}
    for name in ("heave", "pitch"):
        fit = seaway_fit.frf_fit(seg, name, omega_range, cfg.min_coherence) if name in proxies else None
        out[f"frf_{name}"] = bench._row(fit)
    for name in ("heave", "pitch"):
        ratio = seaway_fit.ratio_fit(seg, name, omega_range) if name in proxies else None
        out[f"ratio_{name}"] = bench._row(ratio[0] if ratio else None)
    spectrum = seaway_fit.spectrum_fit(seg, omega_range)
    out["roll_spectrum"] = bench._row(spectrum[0] if spectrum else None)
    out["peaks"] = {name: 2 * math.pi / seaway_fit.peak_omega(seg, name, omega_range) for name in proxies}
    return out


# ----------------------------------------------------------------- reporting

TAGS = (  # (a phrase of a no-estimate reason's first clause, its short name in the tables)
    ("are not trusted without one", "pitch/spectrum only"),
    ("no independent method confirms", "unconfirmed"),
    ("gaps longer than", "long gaps"),
    ("methods disagree", "disagree"),
    ("narrower than the Welch window", "narrower than window"),
    ("has no roll angle", "gaps"),
    ("too little roll", "little roll"),
    ("roll alone", "no proxy"),
    ("only ", "short"),
    ("coincides with", "at proxy peak"),
    ("folds", "near fold"),
    ("edge of the periods", "range edge"),
    ("edge of the band", "thin FRF support"),
    ("too little", "thin ratio support"),
    ("does not follow the waves smoothly", "ratio slope"),
    ("is above", "σ too large"),
    ("not coherent", "not coherent"),
    ("stand above their noise", "ratio: few bins"),
    ("too few bins", "spectrum: few bins"),
)


def tag(reason: str) -> str:
    """A short name for a no-estimate reason (its first 30 characters if no tag fits)."""
    first = reason.split("; ")[0]
    for phrase, short in TAGS:
        if phrase in first:
            return short
    return first[:30]


def table_row(name: str, mode: str, results: list[dict]) -> str:
    """One variant in one mode: n, within 2 %, within 5 %, none, confidently wrong, 2σ coverage, reasons."""
    rows = [(r["rows"][mode], r["t0"]) for r in results]
    est = [(row, t0) for row, t0 in rows if row[0] is not None]
    within2 = sum(abs(row[0] / t0 - 1) <= 0.02 for row, t0 in est)
    within5 = sum(abs(row[0] / t0 - 1) <= 0.05 for row, t0 in est)
    n_wrong = sum(wrong(row, t0) for row, t0 in est)
    coverage = sum(abs(row[0] - t0) <= 2 * row[1] for row, t0 in est) / len(est) if est else float("nan")
    reasons = Counter(tag(row[2]) for row, _t0 in rows if row[0] is None).most_common(3)
    reasons_text = ", ".join(f"{t} {c}" for t, c in reasons)
    n = len(rows)
    counts = f"{n:3d} {within2:5d} {within5:5d} {n - len(est):5d} {n_wrong:5d} {coverage:6.2f}"
    return f"  {name:14s} {mode:8s} {counts}  {reasons_text}"


def table(results: list[dict], title: str):
    """The table of one family of variants."""
    print(f"\n== {title}")
    heads = f"{'n':>3s} {'<=2%':>5s} {'<=5%':>5s} {'none':>5s} {'wrong':>5s} {'2σcov':>6s}"
    print(f"  {'variant':14s} {'mode':8s} {heads}  most common reasons")
    for name in dict.fromkeys(r["variant"] for r in results):
        for mode in MODES:
            print(table_row(name, mode, [r for r in results if r["variant"] == name]))


def show(r: dict):
    """One case in full: the seaway, the truth, each mode's estimate or reason, the raw fits."""
    print(
        f"\n-- {r['variant']} case {r['k']}: {r['label']}; "
        f"true T0 {r['t0']:.2f} s, roll σ {r['roll_deg']:.2f}°, D_eq {r['d_eq']:.3f}"
    )
    print(f"   params {json.dumps(r['params'], default=float)}")
    print(f"   speed {r['speed_kn']} kn, {r['duration_s'] / 60:.0f} min, waves {json.dumps(r['waves'], default=float)}")
    for mode, (value, std, reason, method, coherence, damping, damping_std) in r["rows"].items():
        if value is None:
            print(f"   {mode:8s} none: {reason}")
        else:
            flag = "  <-- CONFIDENTLY WRONG" if wrong(r["rows"][mode], r["t0"]) else ""
            off = 100 * (value / r["t0"] - 1)
            d = "no D" if damping is None else f"D {damping:.3f} ± {damping_std:.3f}"
            t0 = f"{value:6.2f} ± {std:4.2f} s ({off:+5.1f} %)"
            print(f"   {mode:8s} {t0} by {method}, γ² {coherence:.2f}, {d}{flag}")
    if isinstance(r.get("raw"), str):
        print(f"   raw fits failed: {r['raw']}")
    elif "raw" in r:
        raw = dict(r["raw"])
        peaks = raw.pop("peaks", {})
        fits = " ".join(f"{m}={v[0]:.2f}±{v[1]:.2f}" if v[0] else f"{m}=-" for m, v in raw.items())
        print(f"   raw fits (no rules): {fits}; proxy peaks " + " ".join(f"{n} {p:.2f} s" for n, p in peaks.items()))


def run_variants(names: list[str], first: int, n: int, out: str) -> list[dict]:
    """Run cases first … first+n−1 of each variant, flagging confidently wrong cases as they come;
    the results so far are written to `out` (JSON) after each variant."""
    results, start = [], time.time()
    for name in names:
        for k in range(first, first + n):
            try:
                result = run(name, k)
            except Exception as exc:  # one failing case is reported, the others still run
                print(f"  {name} {k}: ERROR {exc!r}", flush=True)
                continue
            results.append(result)
            if any_wrong(result):
                print(f"  CONFIDENTLY WRONG: {name} case {k}", flush=True)
        print(f"  {name}: {n} cases, {time.time() - start:.0f} s so far", flush=True)
        with open(out, "w") as f:
            json.dump(results, f, default=float)
    return results


def damping_row(name: str, results: list[dict]) -> str:
    """One variant's D with the speed known (as the node runs): how many of the T0 estimates give D,
    the median |D/D_eq − 1| and the 2σ coverage of D against the simulator's D_eq."""
    t0_given = [r for r in results if r["rows"]["speed"][0] is not None]
    given = [(r["rows"]["speed"][5], r["rows"]["speed"][6], r["d_eq"]) for r in t0_given if r["rows"]["speed"][5]]
    errors = [abs(d / d_eq - 1) for d, _std, d_eq in given]
    median = f"{100 * float(np.median(errors)):9.0f} %" if errors else f"{'-':>11s}"
    coverage = sum(abs(d - d_eq) <= 2 * std for d, std, d_eq in given) / len(given) if given else float("nan")
    return f"  {name:14s} {len(given):4d} of {len(t0_given):3d} {median} {coverage:6.2f}"


def report(results: list[dict]):
    """The tables per family, D per variant, the variants' descriptions, and every confidently wrong case in full."""
    for family in dict.fromkeys(VARIANTS[r["variant"]].family for r in results):
        table([r for r in results if VARIANTS[r["variant"]].family == family], family)
    print("\n== damping D with the speed known, against the simulator's D_eq")
    print(f"  {'variant':14s} {'with D':>10s} {'median err':>11s} {'2σcov':>6s}")
    for name in dict.fromkeys(r["variant"] for r in results):
        print(damping_row(name, [r for r in results if r["variant"] == name]))
    print(damping_row("all", results))
    print("\nvariants:")
    for name in dict.fromkeys(r["variant"] for r in results):
        print(f"  {name}: {VARIANTS[name].text}")
    for r in results:
        if any_wrong(r):
            show(r)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--all", action="store_true", help="run every variant")
    which.add_argument(
        "--variant",
        action="append",
        choices=list(VARIANTS),
        metavar="V",
        help=f"run variant V (repeatable): {', '.join(VARIANTS)}",
    )
    parser.add_argument("--n", type=int, default=20, help="cases per variant (default 20)")
    parser.add_argument("--k0", type=int, default=0, help="index of the first case (default 0)")
    parser.add_argument("--case", type=int, metavar="K", help="show case K of each --variant in full (raw fits too)")
    parser.add_argument("--control", action="store_true", help="with --case: also the bench case without the change")
    parser.add_argument("--out", default=DEFAULT_OUT, help=f"results as JSON (default {DEFAULT_OUT})")
    args = parser.parse_args(argv)
    if args.case is not None:
        if args.variant is None:
            parser.error("--case needs --variant")
        if not 0 <= args.case < MAX_CASES:
            parser.error(f"--case must be in 0…{MAX_CASES - 1}")
        for name in args.variant:
            show(run(name, args.case, details=True))
            if args.control:
                show(run(name, args.case, details=True, control=True))
        return 0
    if args.control:
        parser.error("--control needs --case")
    if args.n < 1 or args.k0 < 0 or args.k0 + args.n > MAX_CASES:
        parser.error(f"cases --k0 … --k0 + --n − 1 must lie in 0…{MAX_CASES - 1}")
    names = list(VARIANTS) if args.all else args.variant
    report(run_variants(names, args.k0, args.n, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
