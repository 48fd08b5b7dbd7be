"""Memory: the engine's RSS while it is fed 24 h of 100 Hz samples (and speed/heading at 1 Hz).

Runs in its own process (`memory_bench.py HOURS RATE` prints one JSON line) so that nothing
else lives in the heap. RSS is read from /proc/self/status after every simulated hour;
growth is counted from the end of the first hour (the engine's windows are full by then).
Baseline in the same run: the same loop, generating the same samples, with no engine.
"""

from __future__ import annotations

import gc
import json
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

CHUNK_S = 600.0  # samples generated 10 min at a time (the generator's own memory is bounded)


def feed_hours(hours: float, rate_hz: float, with_engine: bool) -> dict:
    from roll_monitor.core.monitor import RollMonitor

    engine = RollMonitor({"ship.beam_m": 16.0, "ship.length_m": 100.0, "ship.draught_m": 6.0}) if with_engine else None
    signal = common.RollSignal()
    per_second = int(rate_hz)
    rss = [common.rss_mb()]
    events = 0
    chunks = int(round(hours * 3600.0 / CHUNK_S))
    for chunk in range(chunks):
        t = chunk * CHUNK_S + np.arange(int(CHUNK_S * rate_hz)) / rate_hz
        arrays = signal.imu(t)
        for second in range(int(CHUNK_S)):
            part = slice(second * per_second, (second + 1) * per_second)
            if engine is not None:
                stamp = float(arrays["t_s"][part.start])
                engine.set_speed(stamp, 6.0)
                engine.set_heading(stamp, 0.8)
                engine.add_imu_batch(
                    *(
                        arrays[k][part]
                        for k in (
                            "t_s",
                            "orientation_xyzw",
                            "has_orientation",
                            "angular_velocity",
                            "linear_acceleration",
                        )
                    )
                )
        if engine is not None:
            events += len(engine.pop_events())  # the node pops them every second; offline they are kept
        if (chunk + 1) % int(3600.0 / CHUNK_S) == 0:
            gc.collect()
            rss.append(common.rss_mb())
    samples = engine.health.samples if engine is not None else 0
    return {"rss_mb": rss, "samples": samples, "events": events}


def bench(hours: float, rate_hz: float = 100.0) -> dict:
    results = {}
    for name, engine in (("baseline", "0"), ("engine", "1")):
        out = subprocess.run(
            [sys.executable, os.path.abspath(__file__), str(hours), str(rate_hz), engine],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        results[name] = json.loads(out.strip().splitlines()[-1])
    engine, base = results["engine"]["rss_mb"], results["baseline"]["rss_mb"]
    growth = max(engine[1:]) - engine[1] if len(engine) > 1 else float("nan")
    base_growth = max(base[1:]) - base[1] if len(base) > 1 else float("nan")
    print(f"  {results['engine']['samples']} samples ({hours:g} h at {rate_hz:g} Hz) + speed/heading at 1 Hz")
    print(f"  engine RSS per hour (MB): {' '.join(f'{m:.1f}' for m in engine)}")
    print(f"  baseline (no engine) RSS: {' '.join(f'{m:.1f}' for m in base)}")
    print(
        f"  growth after hour 1: engine {growth:.2f} MB, baseline {base_growth:.2f} MB; "
        f"final RSS {engine[-1]:.1f} MB = {common.ratio(engine[-1], base[-1]):.2f} x baseline"
    )
    print(f"  target growth < 5 MB: {'PASS' if growth < 5.0 else 'FAIL'}")
    return {
        "hours": hours,
        "rate_hz": rate_hz,
        "engine": results["engine"],
        "baseline": results["baseline"],
        "growth_mb": growth,
        "baseline_growth_mb": base_growth,
    }


if __name__ == "__main__":
    print(json.dumps(feed_hours(float(sys.argv[1]), float(sys.argv[2]), sys.argv[3] == "1")))
