"""Offline replay benchmark: `roll-monitor analyze` on a generated 1 h, 50 Hz recording.

Baselines in the same run, on the same file: (a) plain iteration with the `mcap` reader and
no decoding, (b) a loop that deserialises every message with `rclpy.serialization`.
Also shown: our tolerant reader alone (per message and in bulk) and the per-record replay
path, to tell decoding from engine time.

Whole processes (what a user waits for, imports included): `roll-monitor analyze` (defaults,
and with `seaway.enabled: false`, which leaves the seaway estimator's own cost out) against a
process that only iterates the file with `mcap`, on the recording and on one six times as long,
for time per recording hour (linear?) and peak RSS (independent of the length?). With the
environment variable REPLAY_BENCH_BEFORE=DIR (a source tree of an earlier commit, e.g. made
with `git archive COMMIT | tar -x -C DIR`), that tree's analyze runs too, as the "before".
Each tree's modules are byte-compiled first (`compileall`), as an installed package's are
(and as mcap's in site-packages are): with PYTHONDONTWRITEBYTECODE set and no caches, every
analyze process would otherwise compile roll_monitor again (about 0.06 s CPU here).
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402


def generate(directory: str, seconds: float, rate_hz: float = 50.0) -> tuple[str, str]:
    """The irregular_seaway scenario (JONSWAP, speed/heading/waves at 1 Hz) for `seconds`: a bag
    with exactly seconds × rate_hz IMU messages, and its params file."""
    from roll_monitor.sim import simulate

    path = os.path.join(directory, f"replay_bench_{seconds:.0f}s.mcap")
    if not os.path.exists(path):
        scenario = simulate.apply_overrides(
            simulate.load_scenario("irregular_seaway"),
            [f"duration_s={seconds - 1.0 / rate_hz}", f"sensors.rate_hz={rate_hz}"],
        )
        simulate.write_recording(simulate.simulate(scenario), path)
    return path, path.replace(".mcap", ".params.yaml")


def seaway_off_params(params_path: str) -> str:
    """A copy of the params file with `seaway.enabled: false` (beside it)."""
    path = params_path.replace(".params.yaml", ".seaway_off.params.yaml")
    with open(params_path) as source:
        text = source.read()
    with open(path, "w") as out:
        out.write(text.rstrip("\n") + "\n    seaway:\n      enabled: false\n")
    return path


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

    types = {
        "sensor_msgs/msg/Imu": Imu,
        "geometry_msgs/msg/TwistStamped": TwistStamped,
        "std_msgs/msg/Float64": Float64,
    }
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


_PLAIN_MCAP = (
    "import sys\nfrom mcap.reader import make_reader\n"
    "with open(sys.argv[1], 'rb') as f:\n    sum(1 for _ in make_reader(f).iter_messages())"
)
_ANALYZE = "import sys\nfrom roll_monitor.cli import main\nsys.exit(main(sys.argv[1:]))"


# The child's own peak RSS (VmHWM), said on stderr as it exits: rusage's ru_maxrss of a child
# starts from its parent's size at the fork, which would count this benchmark's own memory.
_PEAK = (
    "import atexit, sys\n"
    "def _peak():\n"
    "    with open('/proc/self/status') as f:\n"
    "        sys.stderr.write(next(l for l in f if l.startswith('VmHWM:')))\n"
    "atexit.register(_peak)\n"
)


def process(code: str, args: list, folder: str, source: str | None = None) -> dict:
    """Wall time, CPU time (user + system, os.wait4's rusage of that child) and peak RSS of
    `python -c code args` as a whole process, run in `folder` (not this repository, which `-c`
    would put first on sys.path); `source` first on PYTHONPATH."""
    env = dict(os.environ)
    if source:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, (source, env.get("PYTHONPATH"))))
    start = time.perf_counter()
    child = subprocess.Popen(
        [sys.executable, "-c", _PEAK + code, *args],
        env=env,
        cwd=folder,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - start
    stderr = child.stderr.read()
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"{code.splitlines()[-1]} {args} exited with {status}: {stderr[-500:]}")
    peak_kb = int(stderr.rsplit("VmHWM:", 1)[1].split()[0])
    return {"wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime, "peak_rss_mb": peak_kb / 1024.0}


def byte_compile(tree: str) -> None:
    """Write the bytecode caches of `tree`/roll_monitor (the parent's PYTHONDONTWRITEBYTECODE aside)."""
    import compileall

    compileall.compile_dir(os.path.join(tree, "roll_monitor"), quiet=1)


def processes(directory: str, seconds: float, repeat: int) -> dict:
    """The whole-process runs on the recording (best of `repeat`, taking turns) and on one 6x as long (once)."""
    before = os.environ.get("REPLAY_BENCH_BEFORE")
    for tree in filter(None, (os.path.dirname(os.path.dirname(os.path.abspath(__file__))), before)):
        byte_compile(tree)
    results = {}
    for length, turns in ((seconds, repeat), (6 * seconds, 1)):
        path, params_path = generate(directory, length)
        out = os.path.join(directory, f"replay_bench_{length:.0f}s.json")
        analyze_args = ["analyze", path, "--params", params_path, "--json", out, "--quiet"]
        off = ["analyze", path, "--params", seaway_off_params(params_path), "--json", out + ".off", "--quiet"]
        runs = {
            "plain_mcap": (_PLAIN_MCAP, [path], None),
            "analyze": (_ANALYZE, analyze_args, None),
            "analyze_no_seaway": (_ANALYZE, off, None),
        }
        if before:
            runs["analyze_before"] = (_ANALYZE, analyze_args, before)
            runs["analyze_no_seaway_before"] = (_ANALYZE, off, before)
        figures = {name: [] for name in runs}
        for _ in range(turns):
            for name, (code, args, source) in runs.items():
                figures[name].append(process(code, args, directory, source))
        results[length] = {
            name: {key: min(run[key] for run in values) for key in values[0]} for name, values in figures.items()
        }
    return results


def print_processes(seconds: float, results: dict) -> dict:
    short, long = results[seconds], results[6 * seconds]
    print(
        f"  whole processes (imports included): {seconds / 60:g} min and {6 * seconds / 60:g} min recordings "
        "(the seaway estimator loads at its first samples; scipy.signal only with the random decrement, "
        "estimation.random_decrement)"
    )
    for name in short:
        s, g = short[name], long[name]
        print(
            f"  {name:15s} {s['wall_s']:7.3f} s wall {s['cpu_s']:7.3f} s CPU {s['peak_rss_mb']:6.1f} MB | "
            f"{6:g}x longer: {g['wall_s']:7.3f} s {g['cpu_s']:7.3f} s CPU {g['peak_rss_mb']:6.1f} MB | "
            f"CPU ratio {g['cpu_s'] / s['cpu_s']:5.2f} (linear: 6), "
            f"RSS ratio {g['peak_rss_mb'] / s['peak_rss_mb']:5.2f}"
        )
    a, t, off = short["analyze"], short["plain_mcap"], short["analyze_no_seaway"]
    over_plain = a["cpu_s"] / t["cpu_s"]  # CPU time: the machine may be shared, wall time says less
    off_over_plain = off["cpu_s"] / t["cpu_s"]
    print(
        f"  seaway.enabled false: analyze process / plain mcap process (CPU) {off_over_plain:.2f} x -> "
        f"{'PASS' if off_over_plain < 1 else 'FAIL'}, {seconds / off['cpu_s']:.0f} x real time; the seaway "
        f"estimator adds {a['cpu_s'] - off['cpu_s']:.2f} s CPU"
    )
    growth = long["analyze"]["peak_rss_mb"] / a["peak_rss_mb"]
    linear = long["analyze"]["cpu_s"] / (6 * a["cpu_s"])
    print(
        f"  target analyze process faster than the plain mcap process (CPU): {over_plain:.2f} x -> "
        f"{'PASS' if over_plain < 1 else 'FAIL'};  goal 10000 x real time: {seconds / a['cpu_s']:.0f} x -> "
        f"{'PASS' if seconds / a['cpu_s'] >= 10000 else 'FAIL'}"
    )
    print(
        f"  CPU per recording hour, 6x / 1x: {linear:.2f} (1 = linear); peak RSS 6x / 1x: {growth:.2f} -> "
        f"{'PASS' if growth < 1.1 else 'FAIL'} (target < 1.1)"
    )
    if "analyze_before" in short:
        b, lb = short["analyze_before"], long["analyze_before"]
        nb = short["analyze_no_seaway_before"]
        print(
            f"  seaway.enabled false, now / before: {off['cpu_s'] / nb['cpu_s']:.2f} x CPU; before / plain mcap "
            f"process {nb['cpu_s'] / t['cpu_s']:.2f} x, {seconds / nb['cpu_s']:.0f} x real time"
        )
        print(
            f"  analyze now / before: {a['cpu_s'] / b['cpu_s']:.2f} x CPU, {a['wall_s'] / b['wall_s']:.2f} x wall, "
            f"{a['peak_rss_mb'] / b['peak_rss_mb']:.2f} x peak RSS; 6x longer: "
            f"{long['analyze']['cpu_s'] / lb['cpu_s']:.2f} x CPU, "
            f"{long['analyze']['peak_rss_mb'] / lb['peak_rss_mb']:.2f} x peak RSS"
        )
    return {
        "processes": results,
        "analyze_over_plain_process": over_plain,
        "analyze_no_seaway_over_plain_process": off_over_plain,
        "rss_growth_6x": growth,
        "time_per_hour_6x_over_1x": linear,
    }


def detector_kernels(path: str, repeat: int) -> dict:
    """The two half-cycle detectors over the recording's roll and pitch (`cycles_batch.update_many`,
    what a replay runs twice per sample): cycles_batch.py run by the interpreter against the
    installed module, compiled where setup.py could (best of `repeat` each, taking turns)."""
    import importlib.util

    from roll_monitor.core.estimation import cycles_batch
    from roll_monitor.core.estimation.attitude import quaternions_to_rpy
    from roll_monitor.core.estimation.cycles import CycleDetector
    from roll_monitor.io import mcap_reader as bag

    source = os.path.join(os.path.dirname(cycles_batch.__file__), "cycles_batch.py")
    spec = importlib.util.spec_from_file_location("cycles_batch_interpreted", source)
    interpreted = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(interpreted)
    arrays = bag.read_imu_arrays(path)
    rpy, _ = quaternions_to_rpy(arrays["orientation"])
    t, signals = arrays["t_s"].tolist(), (rpy[:, 0].tolist(), rpy[:, 1].tolist())

    def run(update_many):
        return [update_many(CycleDetector(), t, x, with_levels=False)[0] for x in signals]

    kernels = {"interpreted": interpreted.update_many, "installed": cycles_batch.update_many}
    times = common.best_of({name: lambda kernel=kernel: run(kernel) for name, kernel in kernels.items()}, repeat)
    compiled = not cycles_batch.__file__.endswith(".py")
    same = run(interpreted.update_many) == run(cycles_batch.update_many)
    print(
        f"  half-cycle detectors, roll and pitch ({len(t)} samples each): interpreted {times['interpreted']:.3f} s, "
        f"installed ({'compiled' if compiled else 'interpreted: no Cython or no C compiler at install'}) "
        f"{times['installed']:.3f} s -> {times['interpreted'] / times['installed']:.1f} x; half cycles "
        f"{'identical' if same else 'DIFFER'}"
    )
    return {
        "detector_s": times,
        "detector_compiled": compiled,
        "detector_speedup": times["interpreted"] / times["installed"],
    }


def bench(directory: str, seconds: float, repeat: int) -> dict:
    from roll_monitor.io import mcap_reader as bag
    from roll_monitor.core import config as params
    from roll_monitor.io import replay

    start = time.perf_counter()
    path, params_path = generate(directory, seconds)
    generated = time.perf_counter() - start
    parameters = params.load_yaml(params_path)
    imu = len(bag.read_imu_arrays(path)["t_s"])
    out = os.path.join(directory, f"replay_bench_{seconds:.0f}s.json")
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
    print(
        f"  recording: {seconds:.0f} s at 50 Hz, {imu} IMU messages, {os.path.getsize(path) / 1e6:.1f} MB "
        f"(generated in {generated:.1f} s); best of {repeat}, the runs taking turns"
    )
    for name, value in times.items():
        print(
            f"  {name:22s} {value:7.3f} s  {value / a:6.2f} x (a)  {value / b:6.2f} x (b)  "
            f"{seconds / value:8.0f} x real time"
        )
    print(
        f"  target analyze <= 0.5 x (b): {t / b:.2f} x -> {'PASS' if t <= 0.5 * b else 'FAIL'};  "
        f"goal >= 10000 x real time and faster than (a): {seconds / t:.0f} x, {t / a:.2f} x (a) -> "
        f"{'PASS' if seconds / t >= 10000 and t < a else 'FAIL'}"
    )
    kernels = detector_kernels(path, repeat)
    whole = print_processes(seconds, processes(directory, seconds, repeat))
    return {
        "seconds": seconds,
        "imu_messages": imu,
        "times_s": times,
        "analyze_over_a": t / a,
        "analyze_over_b": t / b,
        "real_time_factor": seconds / t,
        **kernels,
        **whole,
    }
