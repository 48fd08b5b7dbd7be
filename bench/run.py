"""roll_monitor benchmarks (`make bench`): replay, engine, node, memory, seaway, hostile files, fleet
and an opt-in soak.

Each benchmark prints its figures and the ratio to a baseline measured in the same run.
Generated inputs go to a temporary directory, never into the repository.

    .venv/bin/python bench/run.py                       # all but the soak (about 12 min)
    .venv/bin/python bench/run.py --quick               # shorter runs (about 2 min)
    .venv/bin/python bench/run.py --only replay,engine --profile
    .venv/bin/python bench/run.py --only soak --soak-minutes 10
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

ALL = ("replay", "engine", "node", "memory", "seaway", "hostile", "fleet", "soak")


def parse(argv=None):
    parser = argparse.ArgumentParser(description="roll_monitor benchmarks")
    parser.add_argument(
        "--only",
        default="replay,engine,node,memory,seaway,hostile,fleet",
        help=f"comma-separated subset of {','.join(ALL)} (default: all but soak)",
    )
    parser.add_argument("--quick", action="store_true", help="short runs: 10 min recording, 10 s node runs, 2 h memory")
    parser.add_argument(
        "--soak-minutes",
        type=float,
        default=0.0,
        help="run the soak (node at 1 kHz with random faults) this long; 0 = skip (default)",
    )
    parser.add_argument("--profile", action="store_true", help="print the engine's hot spots (cProfile)")
    parser.add_argument("--json", metavar="OUT", help="also write every figure as JSON")
    parser.add_argument("--keep", metavar="DIR", help="generate inputs in DIR and keep them (default: a temp dir)")
    args = parser.parse_args(argv)
    args.only = [name.strip() for name in args.only.split(",") if name.strip()]
    unknown = set(args.only) - set(ALL)
    if unknown:
        parser.error(f"unknown benchmark(s) {sorted(unknown)}; choose from {','.join(ALL)}")
    if args.soak_minutes and "soak" not in args.only:
        args.only.append("soak")
    return args


def main(argv=None) -> int:
    args = parse(argv)
    common.setup_ros_environment()  # before anything imports rclpy
    info = common.machine()
    print(
        f"machine: {info['cpu']}, {info['nproc']} CPUs, Python {info['python']}, {info['system']}, "
        f"load average {os.getloadavg()[0]:.2f} at start"
    )
    results = {"machine": info, "quick": args.quick, "load_average_start": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory(prefix="roll_monitor_bench_") as temp:
        directory = args.keep or temp
        os.makedirs(directory, exist_ok=True)
        for name in args.only:
            if name == "soak" and not args.soak_minutes:
                print("\n[soak] skipped (give --soak-minutes N)")
                continue
            print(f"\n[{name}]", flush=True)
            start = time.perf_counter()
            results[name] = run(name, args, directory)
            print(f"  ({time.perf_counter() - start:.0f} s)", flush=True)
    results["load_average_end"] = os.getloadavg()[0]
    if args.json:
        with open(args.json, "w") as file:
            json.dump(results, file, indent=2, default=str)
    return 0


def run(name: str, args, directory: str) -> dict:
    if name == "replay":
        import replay_bench

        return replay_bench.bench(directory, 600.0 if args.quick else 3600.0, 1 if args.quick else 5)
    if name == "engine":
        import engine_bench

        return engine_bench.bench(600.0 if args.quick else 3600.0, profile=args.profile)
    if name == "node":
        import node_bench

        return node_bench.bench(10.0 if args.quick else 60.0)
    if name == "memory":
        import memory_bench

        return memory_bench.bench(2.0 if args.quick else 24.0)
    if name == "seaway":
        import seaway_bench

        return seaway_bench.bench(args.quick)
    if name == "fleet":
        import fleet_bench

        return fleet_bench.bench(directory, 6 if args.quick else 12, 300.0 if args.quick else 1200.0)
    if name == "hostile":
        import hostile_bench

        return hostile_bench.bench(directory, small=args.quick)
    import node_bench

    return node_bench.soak(args.soak_minutes)


if __name__ == "__main__":
    sys.exit(main())
