"""Fleet benchmark: `roll-monitor fleet` throughput, voyages per minute, on 1 and 2 Dask workers.

A generated fleet (3 ships, irregular_seaway at 50 Hz with speed, heading and waves at 1 Hz,
each voyage its own seed) is analysed from scratch (`plan(force=True)` + `complete`, the tables
written) by: the sequential executor in this process (no Dask: the baseline), and a local
dask.distributed cluster of 1 and of 2 single-threaded worker processes on 127.0.0.1. The
cluster's start and a warm-up that imports the engine in every worker are timed apart from the
run. The ratio 2 workers / 1 worker is the scaling measured in the same run; on a machine
shared with other work it stays below 2.
"""

from __future__ import annotations

import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

SHIPS = 3


def generate(directory: str, voyages: int, seconds: float) -> str:
    """ROOT with `voyages` bags spread over SHIPS ship folders, each with its params.yaml."""
    from roll_monitor.sim import simulate

    root = os.path.join(directory, "fleet_bench", f"{voyages}x{seconds:.0f}s")
    for i in range(voyages):
        ship = os.path.join(root, f"ship{i % SHIPS}")
        bag = os.path.join(ship, f"voyage{i // SHIPS:03d}.mcap")
        if os.path.exists(bag):
            continue
        scenario = simulate.apply_overrides(
            simulate.load_scenario("irregular_seaway"),
            [
                f"duration_s={seconds - 0.02}",
                "sensors.rate_hz=50",
                f"seed={100 + i}",
                f"start_time_s={1.7e9 + i * 86400}",
            ],
        )
        simulate.write_recording(simulate.simulate(scenario), bag)
        params = bag.replace(".mcap", ".params.yaml")
        os.replace(params, os.path.join(ship, "params.yaml"))
        os.remove(bag.replace(".mcap", ".truth.yaml"))
    return root


WARM_MODULES = ("roll_monitor.core.monitor", "roll_monitor.io.replay", "roll_monitor.fleet.tasks")


def _warm(run_everywhere=None):
    """Import what a task imports (here, or in every worker with `client.run`), so the timed run
    measures analysis, not start-up."""
    import importlib

    for name in WARM_MODULES:
        if run_everywhere is None:
            importlib.import_module(name)
        else:
            run_everywhere(importlib.import_module, name)


def _timed_run(root: str, out: str, execute) -> tuple[float, dict]:
    from roll_monitor.fleet import run

    start = time.perf_counter()
    summary = run.complete(run.plan(root, out, force=True, log=lambda line: None), execute, log=lambda line: None)
    return time.perf_counter() - start, summary.analysed


def _on_cluster(root: str, out: str, workers: int) -> dict:
    from roll_monitor.cli.fleet import cluster_client
    from roll_monitor.fleet import run

    start = time.perf_counter()
    with cluster_client(None, workers) as client:
        _warm(client.run)
        pids = client.run(os.getpid)
        started = time.perf_counter() - start
        seconds, analysed = _timed_run(root, out, run.on_dask(client))
    return {"cluster_start_s": started, "run_s": seconds, "analysed": analysed, "worker_pids": len(set(pids.values()))}


def bench(directory: str, voyages: int, seconds: float) -> dict:
    from roll_monitor.fleet import run

    start = time.perf_counter()
    root = generate(directory, voyages, seconds)
    generated = time.perf_counter() - start
    _warm()
    sequential_s, analysed = _timed_run(root, os.path.join(directory, "fleet_bench_out_seq"), run.sequential)
    results = {"sequential": {"run_s": sequential_s, "analysed": analysed}}
    for workers in (1, 2):
        results[f"dask_{workers}"] = _on_cluster(root, os.path.join(directory, f"fleet_bench_out_{workers}"), workers)
    hours = voyages * seconds / 3600.0
    print(
        f"  fleet: {voyages} voyages x {seconds:.0f} s at 50 Hz over {SHIPS} ships ({hours:.1f} h of recordings; "
        f"generated in {generated:.0f} s), load average {os.getloadavg()[0]:.2f}"
    )
    for name, figures in results.items():
        rate = voyages / figures["run_s"] * 60.0
        extra = f", cluster start {figures['cluster_start_s']:.1f} s" if "cluster_start_s" in figures else ""
        print(
            f"  {name:10s} {figures['run_s']:7.2f} s  {rate:7.1f} voyages/min  "
            f"{hours * 3600 / figures['run_s']:7.0f} x real time  {figures['analysed']}{extra}"
        )
        figures["voyages_per_minute"] = rate
    one, two = results["dask_1"]["run_s"], results["dask_2"]["run_s"]
    print(
        f"  2 workers / 1 worker: {common.ratio(one, two):.2f} x the voyages per minute; "
        f"1 worker / sequential: {common.ratio(sequential_s, one):.2f} x"
    )
    return {
        "voyages": voyages,
        "seconds_each": seconds,
        "results": results,
        "two_over_one": common.ratio(one, two),
        "one_over_sequential": common.ratio(sequential_s, one),
    }


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory(prefix="roll_monitor_fleet_bench_") as temp:
        bench(temp, int(sys.argv[1]) if len(sys.argv) > 1 else 6, float(sys.argv[2]) if len(sys.argv) > 2 else 300.0)
