"""Engine cost per sample: every `RollMonitor.add_imu` call timed on its own (the node's path),
and, with the seaway estimator off, the mean CPU per sample of `add_imu` and of `add_imu_batch`
(the replay's bulk path) over the same samples.

The signal is narrow-band irregular roll (T0 10 s) and pitch (Te 7 s) at 50 Hz with speed
and heading at 1 Hz, so half cycles, decrement fits, random decrement and risk checks all
run. Baseline in the same run: `rclpy.serialization.deserialize_message` of one
sensor_msgs/Imu, which the node pays for every sample anyway.
"""

from __future__ import annotations

import cProfile
import io
import math
import os
import pstats
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

RATE_HZ = 50.0


def _percentiles(ns: np.ndarray) -> dict:
    us = ns / 1000.0
    return {
        "median_us": float(np.median(us)),
        "p99_us": float(np.percentile(us, 99)),
        "p999_us": float(np.percentile(us, 99.9)),
        "max_us": float(us.max()),
        "mean_us": float(us.mean()),
    }


def samples(seconds: float):
    t = np.arange(int(seconds * RATE_HZ)) / RATE_HZ
    arrays = common.RollSignal().imu(t)
    return arrays["t_s"].tolist(), [tuple(q) for q in arrays["orientation_xyzw"].tolist()]


def feed(engine, stamps, quaternions):
    clock = time.perf_counter_ns
    costs = np.empty(len(stamps), np.int64)
    slow = []
    next_slow = stamps[0]
    for i, (t, q) in enumerate(zip(stamps, quaternions, strict=True)):
        if t >= next_slow:
            next_slow += 1.0
            start = clock()
            engine.set_speed(t, 6.0)
            engine.set_heading(t, 0.8)
            slow.append(clock() - start)
        start = clock()
        engine.add_imu(t, q)
        costs[i] = clock() - start
    return costs, np.array(slow)


def feed_per_sample(engine, stamps, quaternions) -> float:
    """`feed` without timing each call: the CPU seconds of the whole loop."""
    start_cpu, next_slow = time.process_time(), stamps[0]
    for t, q in zip(stamps, quaternions, strict=True):
        if t >= next_slow:
            next_slow += 1.0
            engine.set_speed(t, 6.0)
            engine.set_heading(t, 0.8)
        engine.add_imu(t, q)
    return time.process_time() - start_cpu


def feed_batched(engine, stamps, quaternions) -> float:
    """The same samples and 1 Hz speed/heading through `add_imu_batch` (the replay's path), 4096
    samples a call with the inputs passed along; the CPU seconds it took."""
    t = np.array(stamps)
    q = np.array(quaternions)
    n = len(t)
    slow_at = np.flatnonzero(np.diff(np.floor(t - t[0]), prepend=-1.0) > 0).tolist()  # first sample of each second
    nan3 = np.full((n, 3), np.nan)
    start_cpu = time.process_time()
    for start in range(0, n, 4096):
        stop = min(n, start + 4096)
        inputs = [
            (i - start, name, float(t[i]), value)
            for i in slow_at
            if start <= i < stop
            for name, value in (("speed", 6.0), ("heading", math.degrees(0.8)))
        ]
        engine.add_imu_batch(
            t[start:stop],
            q[start:stop],
            np.ones(stop - start, bool),
            nan3[start:stop],
            nan3[start:stop],
            np.zeros(stop - start, bool),
            np.zeros(stop - start, bool),
            inputs=inputs,
        )
    return time.process_time() - start_cpu


def deserialise_costs(n: int) -> np.ndarray:
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import Imu

    data = serialize_message(Imu())
    clock = time.perf_counter_ns
    costs = np.empty(n, np.int64)
    for i in range(n):
        start = clock()
        deserialize_message(data, Imu)
        costs[i] = clock() - start
    return costs


def bench(seconds: float, profile: bool = False) -> dict:
    from roll_monitor.core.monitor import RollMonitor

    stamps, quaternions = samples(seconds)
    parameters = {"ship.beam_m": 16.0, "ship.length_m": 100.0, "ship.draught_m": 6.0}
    engine = RollMonitor(parameters)
    costs, slow = feed(engine, stamps, quaternions)
    snap = engine.snapshot()
    imu = _percentiles(costs)
    speed_heading = _percentiles(slow)
    base = _percentiles(deserialise_costs(min(len(stamps), 50_000)))
    print(
        f"  {len(stamps)} samples ({seconds:.0f} s at {RATE_HZ:.0f} Hz), T0 found {snap.natural_period_s or 0:.2f} s "
        f"({snap.period_source}), {snap.cycles_used} cycles"
    )
    print(
        f"  add_imu            median {imu['median_us']:6.1f} us  p99 {imu['p99_us']:7.1f} us  "
        f"p99.9 {imu['p999_us']:7.1f} us  max {imu['max_us']:8.1f} us  mean {imu['mean_us']:6.1f} us"
    )
    print(
        f"  set_speed+heading  median {speed_heading['median_us']:6.1f} us  p99 {speed_heading['p99_us']:7.1f} us "
        "(1 Hz each)"
    )
    print(
        f"  baseline rclpy deserialize Imu: median {base['median_us']:.1f} us -> add_imu median "
        f"{common.ratio(imu['median_us'], base['median_us']):.1f} x, "
        f"p99 {common.ratio(imu['p99_us'], base['median_us']):.1f} x"
    )
    print(f"  target median <= 20 us: {'PASS' if imu['median_us'] <= 20 else 'FAIL'}")
    no_seaway = {**parameters, "seaway.enabled": False}  # the engine's own cost: the estimator's is bench/seaway_bench
    per_sample_us = 1e6 * feed_per_sample(RollMonitor(no_seaway), stamps, quaternions) / len(stamps)
    batched_us = 1e6 * feed_batched(RollMonitor(no_seaway), stamps, quaternions) / len(stamps)
    print(
        f"  seaway.enabled false, CPU per sample on average: add_imu {per_sample_us:.2f} us, add_imu_batch "
        f"(the replay's path, 4096 a call) {batched_us:.2f} us = {common.ratio(batched_us, per_sample_us):.2f} x"
    )
    result = {
        "samples": len(stamps),
        "add_imu": imu,
        "no_seaway_add_imu_mean_us": per_sample_us,
        "no_seaway_add_imu_batch_mean_us": batched_us,
        "speed_heading": speed_heading,
        "baseline_deserialize": base,
    }
    if profile:
        result["profile"] = hot_spots(stamps, quaternions, parameters)
    return result


def hot_spots(stamps, quaternions, parameters, top: int = 18) -> str:
    """cProfile of the same feed: the functions with the most time of their own."""
    from roll_monitor.core.monitor import RollMonitor

    engine = RollMonitor(parameters)
    profiler = cProfile.Profile()
    profiler.enable()
    feed(engine, stamps, quaternions)
    profiler.disable()
    text = io.StringIO()
    stats = pstats.Stats(profiler, stream=text)
    stats.sort_stats("tottime").print_stats(top)
    stats.sort_stats("cumulative").print_stats(top)
    report = "\n".join(line for line in text.getvalue().splitlines() if line.strip())
    print(report)
    return report
