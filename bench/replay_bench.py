"""Offline replay benchmark: `roll-monitor analyze` on a generated 1 h, 50 Hz recording.

Baselines in the same run, on the same file: (a) plain iteration with the `mcap` reader and
no decoding, (b) a loop that deserialises every message with `rclpy.serialization`.
Also shown: our tolerant reader alone (per message and in bulk) and the per-record replay
path, to tell decoding from engine time.
"""
from __future__ import annotations

import contextlib
import io
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402


def generate(directory: str, seconds: float, rate_hz: float = 50.0) -> tuple[str, str]:
    """The irregular_seaway scenario (JONSWAP, speed/heading/waves at 1 Hz) for `seconds`: a bag
    with exactly seconds × rate_hz IMU messages, and its params file."""
    from roll_monitor.sim import simulate

    path = os.path.join(directory, "replay_bench.mcap")
    if not os.path.exists(path):
        scenario = simulate.apply_overrides(simulate.load_scenario("irregular_seaway"),
                                            [f"duration_s={seconds - 1.0 / rate_hz}", f"sensors.rate_hz={rate_hz}"])
        simulate.write_recording(simulate.simulate(scenario), path)
    return path, path.replace(".mcap", ".params.yaml")


def plain_mcap(path):
    from mcap.reader import make_reader

    with open(path, "rb") as file:
        return sum(1 for _ in make_reader(file).iter_messages())


def rclpy_deserialise(path):
    from geometry_msgs.msg import TwistStamped
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import Imu
    from std_msgs.msg import Float64

    types = {"sensor_msgs/msg/Imu": Imu, "geometry_msgs/msg/TwistStamped": TwistStamped,
             "std_msgs/msg/Float64": Float64}
    with open(path, "rb") as file:
        for schema, _, message in make_reader(file).iter_messages():
            deserialize_message(message.data, types[schema.name])


def analyze(path, params_path, out):
    from roll_monitor.cli import main

    with contextlib.redirect_stdout(io.StringIO()):
        try:
            main(["analyze", path, "--params", params_path, "--json", out, "--quiet"])
        except SystemExit as stop:
            if stop.code != 0:
                raise RuntimeError(f"analyze exited with {stop.code}") from None


def bench(directory: str, seconds: float, repeat: int) -> dict:
    from roll_monitor.io import mcap_reader as bag
    from roll_monitor.core import config as params
    from roll_monitor.io import replay

    start = time.perf_counter()
    path, params_path = generate(directory, seconds)
    generated = time.perf_counter() - start
    parameters = params.load_yaml(params_path)
    imu = len(bag.read_imu_arrays(path)["t_s"])
    out = os.path.join(directory, "replay_bench.json")
    runs = {
        "a_plain_mcap": lambda: plain_mcap(path),
        "b_rclpy_deserialise": lambda: rclpy_deserialise(path),
        "read_bag": lambda: sum(1 for _ in bag.read_bag(path)),
        "read_imu_arrays": lambda: bag.read_imu_arrays(path),
        "replay_per_record": lambda: replay.replay([path], parameters, on_record=lambda engine, record: None),
        "replay_batched": lambda: replay.replay([path], parameters),
        "analyze": lambda: analyze(path, params_path, out),
    }
    times = common.best_of(runs, repeat)
    a, b, t = times["a_plain_mcap"], times["b_rclpy_deserialise"], times["analyze"]
    print(f"  recording: {seconds:.0f} s at 50 Hz, {imu} IMU messages, {os.path.getsize(path) / 1e6:.1f} MB "
          f"(generated in {generated:.1f} s); best of {repeat}, the runs taking turns")
    for name, value in times.items():
        print(f"  {name:22s} {value:7.3f} s  {value / a:6.2f} x (a)  {value / b:6.2f} x (b)  "
              f"{seconds / value:8.0f} x real time")
    print(f"  target analyze <= 0.5 x (b): {t / b:.2f} x -> {'PASS' if t <= 0.5 * b else 'FAIL'};  "
          f"goal >= 10000 x real time and faster than (a): {seconds / t:.0f} x, {t / a:.2f} x (a) -> "
          f"{'PASS' if seconds / t >= 10000 and t < a else 'FAIL'}")
    return {"seconds": seconds, "imu_messages": imu, "times_s": times, "analyze_over_a": t / a,
            "analyze_over_b": t / b, "real_time_factor": seconds / t}
