"""Shared pieces of the benchmarks: the machine, the ROS environment, a synthetic roll signal, timing."""

from __future__ import annotations

import math
import os
import platform
import sys
import tempfile
import time

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


def ros_environment(domain_id: int | None = None) -> dict:
    """os.environ plus what ROS needs here: localhost-only discovery, a private domain, logs in tmp."""
    env = dict(os.environ)
    env.update(
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        RMW_IMPLEMENTATION="rmw_fastrtps_cpp",
        AMENT_PREFIX_PATH=sys.prefix,
        ROS_LOG_DIR=os.path.join(tempfile.gettempdir(), "roll_monitor_bench_log"),
        PYTHONUNBUFFERED="1",
    )
    env["ROS_DOMAIN_ID"] = str(domain_id if domain_id is not None else 60 + os.getpid() % 40)
    return env


def setup_ros_environment():
    """Apply ros_environment() to this process (before importing rclpy)."""
    for key, value in ros_environment(int(os.environ.get("ROS_DOMAIN_ID", 60 + os.getpid() % 40))).items():
        os.environ.setdefault(key, value)


def machine() -> dict:
    model = "unknown"
    try:
        with open("/proc/cpuinfo") as file:
            model = next((line.split(":", 1)[1].strip() for line in file if line.startswith("model name")), model)
    except OSError:
        pass
    return {
        "cpu": model,
        "nproc": os.cpu_count(),
        "python": platform.python_version(),
        "system": f"{platform.system()} {platform.release()}",
    }


def rss_mb(pid: int | str = "self") -> float:
    """Resident set size of a process, MB (VmRSS in /proc/<pid>/status)."""
    with open(f"/proc/{pid}/status") as file:
        for line in file:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return math.nan


def cpu_seconds(pid: int) -> float:
    """utime + stime of a process, s (/proc/<pid>/stat fields 14 and 15)."""
    with open(f"/proc/{pid}/stat") as file:
        fields = file.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS


def best_of(functions: dict, repeat: int) -> dict:
    """Shortest wall time of `repeat` calls of each function, s (the least disturbed run).

    The calls take turns (a, b, c, a, b, c, ...): a slow spell of a noisy machine then hits
    every function alike instead of the ones that happened to run during it."""
    times = {name: [] for name in functions}
    for _ in range(repeat):
        for name, function in functions.items():
            start = time.perf_counter()
            function()
            times[name].append(time.perf_counter() - start)
    return {name: min(values) for name, values in times.items()}


class RollSignal:
    """Narrow-band irregular roll about T0 = 10 s and pitch about Te = 7 s (sums of 12
    sinusoids with fixed random phases), continuous at any time: chunks join seamlessly."""

    def __init__(
        self,
        seed: int = 1,
        period_s: float = 10.0,
        encounter_s: float = 7.0,
        roll_deg: float = 4.0,
        pitch_deg: float = 1.5,
    ):
        rng = np.random.default_rng(seed)
        self.roll_w = 2 * np.pi / period_s * (1 + 0.04 * rng.standard_normal(12))
        self.pitch_w = 2 * np.pi / encounter_s * (1 + 0.04 * rng.standard_normal(12))
        self.roll_a = np.radians(roll_deg) / np.sqrt(6) * rng.rayleigh(1.0, 12)
        self.pitch_a = np.radians(pitch_deg) / np.sqrt(6) * rng.rayleigh(1.0, 12)
        self.roll_p, self.pitch_p = rng.uniform(0, 2 * np.pi, 12), rng.uniform(0, 2 * np.pi, 12)

    def angles(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        roll = np.cos(np.outer(t, self.roll_w) + self.roll_p) @ self.roll_a
        pitch = np.cos(np.outer(t, self.pitch_w) + self.pitch_p) @ self.pitch_a
        return roll, pitch

    def imu(self, t: np.ndarray) -> dict:
        """add_imu_batch arguments for relative times t (s); stamps from 1.7e9 s."""
        from roll_monitor.sim.simulate import gravity_body, quaternion_xyzw

        roll, pitch = self.angles(t)
        return {
            "t_s": 1_700_000_000.0 + t,
            "orientation_xyzw": quaternion_xyzw(roll, pitch, np.zeros_like(t)),
            "has_orientation": np.ones(len(t), bool),
            "angular_velocity": np.zeros((len(t), 3)),
            "linear_acceleration": gravity_body(roll, pitch),
        }


def ratio(value: float, baseline: float) -> float:
    return value / baseline if baseline else math.nan
