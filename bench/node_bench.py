"""Node benchmark and soak: `roll_monitor_node` as a subprocess, fed sensor_msgs/Imu from another process.

The node runs in its own process on a private ROS_DOMAIN_ID with localhost-only discovery.
A publisher process sends IMU messages paced at the target rate (plus speed and heading at
1 Hz); this process listens to /diagnostics and reads the node's `samples` key (samples the
engine accepted) and the node's CPU time from /proc/<pid>/stat. Baseline: a bare rclpy
subscriber (no engine) receiving the same stream, for the CPU floor of rclpy itself.

Also the child entry points: `node_bench.py publish RATE SECONDS [--faults]` and
`node_bench.py bare`; and `node_bench.py seaway [MINUTES]`, the node at 100 Hz with the seaway
estimator estimating (21 min: it needs 18 min of history).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import shutil
import subprocess
import sys
import threading
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

HERE = os.path.abspath(__file__)
FAULT_PER_SAMPLE = 0.002  # 2 faults a second at 1 kHz
FAULT_KINDS = ("nan", "inf", "zero", "scale", "huge", "back", "duplicate", "burst", "gap")
SEAWAY_KEYS = ("seaway_method", "seaway_natural_period_s", "seaway_no_estimate_reason")
FAULT_WEIGHTS = (1, 1, 1, 1, 1, 1, 1, 1, 0.1)  # gaps (0.1 to 3 s of silence) about every 45 s


# --- child: the publisher ---------------------------------------------------------------------


def publish(rate_hz: float, seconds: float, faults: bool, seed: int) -> dict:
    """Publish IMU at rate_hz for `seconds` (speed and heading at 1 Hz); with faults, a random
    mix of NaN/zero/non-unit quaternions, stamps backwards, duplicates, gaps, bursts and bad
    speed/heading values. Returns what was sent."""
    import rclpy
    from geometry_msgs.msg import TwistStamped
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Imu
    from std_msgs.msg import Float64

    rclpy.init()
    node = rclpy.create_node("roll_monitor_bench_publisher")
    imu_pub = node.create_publisher(Imu, "/imu/data", qos_profile_sensor_data)
    speed_pub = node.create_publisher(TwistStamped, "/speed", 10)
    heading_pub = node.create_publisher(Float64, "/heading", 10)
    deadline = time.monotonic() + 30.0
    while imu_pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(2.0)  # the subscriber's side of the match too: best-effort samples sent before it are lost
    rng = random.Random(seed)
    signal_ = common.RollSignal(seed=seed)
    msg, speed, heading = Imu(), TwistStamped(), Float64()
    msg.header.frame_id = "imu_link"
    sent = faulty = 0
    period = 1.0 / rate_hz
    start = time.monotonic()
    wall0 = time.time()
    next_slow = 0.0
    i = 0
    worst_late, worst_at = 0.0, 0
    last_stamp = None
    while True:
        due = start + i * period
        now = time.monotonic()
        if due - start >= seconds:
            break
        if due > now:
            time.sleep(due - now)
        elif now - due > worst_late:
            worst_late, worst_at = now - due, i
        elapsed = i * period
        stamp = wall0 + elapsed
        roll, pitch = (float(v[0]) for v in signal_.angles(np.array([elapsed])))
        q = (
            math.sin(roll / 2) * math.cos(pitch / 2),
            math.cos(roll / 2) * math.sin(pitch / 2),
            -math.sin(roll / 2) * math.sin(pitch / 2),
            math.cos(roll / 2) * math.cos(pitch / 2),
        )
        count = 1
        if faults and rng.random() < FAULT_PER_SAMPLE:
            faulty += 1
            kind = rng.choices(FAULT_KINDS, FAULT_WEIGHTS)[0]
            if kind == "nan":
                q = (math.nan, 0.0, 0.0, 1.0)
            elif kind == "inf":
                q = (0.0, math.inf, 0.0, 1.0)
            elif kind == "zero":
                q = (0.0, 0.0, 0.0, 0.0)
            elif kind == "scale":
                q = tuple(c * rng.choice([1e-3, 3.0, 1e6]) for c in q)
            elif kind == "huge":
                q = (1e300, 1e300, 0.0, 1.0)
            elif kind == "back":
                stamp -= rng.uniform(0.001, 100.0)
            elif kind == "duplicate" and last_stamp is not None:
                stamp = last_stamp
            elif kind == "gap":  # the IMU goes silent for up to 3 s
                i += int(rng.uniform(0.1, 3.0) * rate_hz)
                continue
            elif kind == "burst":
                count = rng.randint(2, 20)
        for _ in range(count):
            sec = math.floor(stamp)
            msg.header.stamp.sec, msg.header.stamp.nanosec = int(sec), min(int((stamp - sec) * 1e9), 999_999_999)
            o = msg.orientation
            o.x, o.y, o.z, o.w = q
            imu_pub.publish(msg)
            sent += 1
        last_stamp = stamp
        if elapsed >= next_slow:
            next_slow += 1.0
            bad = faults and rng.random() < 0.1
            speed.header.stamp = msg.header.stamp
            speed.twist.linear.x = rng.choice([math.nan, -5.0, 1e9]) if bad else 6.0
            speed_pub.publish(speed)
            heading.data = rng.choice([math.inf, 1e12, -720.0]) if bad else 45.0
            heading_pub.publish(heading)
        i += 1
    elapsed = time.monotonic() - start
    node.destroy_node()
    rclpy.try_shutdown()
    return {
        "sent": sent,
        "faulty": faulty,
        "seconds": elapsed,
        "worst_late_ms": 1000 * worst_late,
        "worst_late_at_s": worst_at * period,
    }


# --- child: the bare subscriber (baseline) ----------------------------------------------------


def bare() -> None:
    """Count sensor_msgs/Imu messages with a plain rclpy subscriber until SIGINT; print the count
    every 0.5 s and at the end (a child that hangs on exit and is killed has still told it)."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Imu

    rclpy.init()
    node = rclpy.create_node("roll_monitor_bench_bare")
    count = [0]

    def on_imu(msg):
        count[0] += 1

    def tell():
        print(json.dumps({"received": count[0]}), flush=True)

    node.create_subscription(Imu, "/imu/data", on_imu, qos_profile_sensor_data)
    node.create_timer(0.5, tell)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        tell()
        node.destroy_node()
        rclpy.try_shutdown()


# --- the orchestrator -------------------------------------------------------------------------


class DiagnosticsListener:
    """Latest values of the node's `roll_monitor: inputs` status, from a thread."""

    def __init__(self):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("roll_monitor_bench_listener", context=self.context)
        self.values: dict = {}
        self.stability: dict = {}
        self.seaway_seen: list = []  # distinct seaway window results, in order
        self.messages = 0
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        try:
            while self.context.ok():
                self.executor.spin_once(timeout_sec=0.1)
        except Exception:  # noqa: BLE001 - shutdown races end the thread
            pass

    def _on_diagnostics(self, array):
        for status in array.status:
            if status.name.endswith(": inputs"):
                self.values = {kv.key: kv.value for kv in status.values}
                self.messages += 1
            elif status.name.endswith(": stability"):
                self.stability = {kv.key: kv.value for kv in status.values}
                seaway = tuple(self.stability.get(k) for k in SEAWAY_KEYS)
                if any(v not in (None, "", "None", "n/a") for v in seaway) and seaway not in self.seaway_seen[-1:]:
                    self.seaway_seen.append(seaway)

    def samples(self) -> int:
        try:
            return int(self.values.get("samples", 0))
        except ValueError:
            return 0

    def wait_for(self, condition, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if condition():
                return True
            time.sleep(0.1)
        return False

    def close(self):
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self.context.try_shutdown()


def _node_command() -> list[str]:
    script = shutil.which("roll_monitor_node", path=os.path.dirname(sys.executable))
    return [script] if script else [sys.executable, "-m", "roll_monitor.ros.node"]


def _stop(process: subprocess.Popen, timeout: float = 10.0) -> str:
    """SIGINT, wait, kill (as the demo stops its node); the child's output."""
    from roll_monitor.cli.demo import stop

    stop(process, timeout)
    return process.stdout.read() if process.stdout else ""


def _publisher(rate_hz, seconds, env, faults=False, seed=1) -> subprocess.Popen:
    command = [sys.executable, HERE, "publish", str(rate_hz), str(seconds), "--seed", str(seed)]
    return subprocess.Popen(command + (["--faults"] if faults else []), env=env, stdout=subprocess.PIPE, text=True)


def run_node(rate_hz: float, seconds: float, env: dict, listener: DiagnosticsListener, ros_args=()) -> dict:
    """One sustained-rate run: published vs the node's samples, and the node's CPU share."""
    command = _node_command() + (["--ros-args", *ros_args] if ros_args else [])
    node = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        listener.values = {}
        if not listener.wait_for(lambda: "samples" in listener.values, 30.0):
            raise RuntimeError("the node published no /diagnostics within 30 s")
        publisher = _publisher(rate_hz, seconds, env)
        listener.wait_for(lambda: listener.samples() > 0, 30.0)
        cpu0, wall0, rss0 = common.cpu_seconds(node.pid), time.monotonic(), common.rss_mb(node.pid)
        out = publisher.communicate()[0]
        cpu1, wall1 = common.cpu_seconds(node.pid), time.monotonic()
        sent = json.loads(out.strip().splitlines()[-1])
        listener.wait_for(lambda: listener.samples() >= sent["sent"], 5.0)
        time.sleep(1.5)  # one more status after the last sample
        samples = listener.samples()
        return {
            "rate_hz": rate_hz,
            "seconds": sent["seconds"],
            "sent": sent["sent"],
            "samples": samples,
            "lost": sent["sent"] - samples,
            "cpu_percent": 100.0 * (cpu1 - cpu0) / (wall1 - wall0),
            "imu_queue_full": int(listener.values.get("imu_queue_full", 0)),
            "rss_mb": common.rss_mb(node.pid),
            "rss_start_mb": rss0,
            "publisher_worst_late_ms": sent["worst_late_ms"],
            "alive": node.poll() is None,
        }
    finally:
        _stop(node)


def run_bare(rate_hz: float, seconds: float, env: dict) -> dict:
    subscriber = subprocess.Popen([sys.executable, HERE, "bare"], env=env, stdout=subprocess.PIPE, text=True)
    try:
        time.sleep(2.0)
        publisher = _publisher(rate_hz, seconds, env)
        time.sleep(1.0)
        cpu0, wall0 = common.cpu_seconds(subscriber.pid), time.monotonic()
        out = publisher.communicate()[0]
        cpu1, wall1 = common.cpu_seconds(subscriber.pid), time.monotonic()
        sent = json.loads(out.strip().splitlines()[-1])
        time.sleep(1.0)  # two more counts printed after the last message
    finally:
        lines = _stop(subscriber).strip().splitlines()
    if not lines:
        raise RuntimeError(f"the bare subscriber reported nothing (exit code {subscriber.returncode})")
    received = json.loads(lines[-1])["received"]
    return {
        "rate_hz": rate_hz,
        "sent": sent["sent"],
        "received": received,
        "lost": sent["sent"] - received,
        "cpu_percent": 100.0 * (cpu1 - cpu0) / (wall1 - wall0),
    }


def bench(seconds: float) -> dict:
    common.setup_ros_environment()
    env = common.ros_environment(int(os.environ["ROS_DOMAIN_ID"]))
    listener = DiagnosticsListener()
    try:
        results = {"bare_1000": run_bare(1000.0, seconds, env)}
        for rate in (100.0, 1000.0):
            results[f"node_{int(rate)}"] = run_node(rate, seconds, env, listener)
    finally:
        listener.close()
    base = results["bare_1000"]["cpu_percent"]
    print(
        f"  bare rclpy subscriber @1000 Hz: {results['bare_1000']['received']}/{results['bare_1000']['sent']} "
        f"received, CPU {base:.1f} % of one core (baseline)"
    )
    for rate in (100, 1000):
        r = results[f"node_{rate}"]
        print(
            f"  node @{rate:5d} Hz for {r['seconds']:.0f} s: {r['samples']}/{r['sent']} samples, lost {r['lost']} "
            f"(polls that found the IMU queue full: {r['imu_queue_full']}), "
            f"CPU {r['cpu_percent']:.1f} % of one core ({common.ratio(r['cpu_percent'], base):.2f} x bare), "
            f"RSS {r['rss_mb']:.1f} MB, publisher worst lateness {r['publisher_worst_late_ms']:.1f} ms"
        )
    r = results["node_1000"]
    print(f"  target 1 kHz, no loss, < 25 % CPU: {'PASS' if r['lost'] == 0 and r['cpu_percent'] < 25 else 'FAIL'}")
    return results


def seaway_node(minutes: float) -> dict:
    """The node at 100 Hz for `minutes` with the seaway estimator analysing its window every 60 s
    once it holds the 18 min an estimate needs (default window 30 min): CPU over the whole run."""
    common.setup_ros_environment()
    env = common.ros_environment(int(os.environ["ROS_DOMAIN_ID"]))
    listener = DiagnosticsListener()
    try:
        result = run_node(100.0, minutes * 60.0, env, listener, ("-p", "seaway.update_period_s:=60.0"))
        result["seaway_results"] = [dict(zip(SEAWAY_KEYS, seen, strict=True)) for seen in listener.seaway_seen]
    finally:
        listener.close()
    print(
        f"  node @100 Hz for {result['seconds'] / 60:.0f} min with the seaway estimator: "
        f"{result['samples']}/{result['sent']} samples, CPU {result['cpu_percent']:.1f} % of one core, "
        f"{len(result['seaway_results'])} distinct seaway results on /diagnostics "
        f"(target < 10 %: {'PASS' if result['cpu_percent'] < 10 else 'FAIL'})"
    )
    for seen in result["seaway_results"]:
        print(f"    {seen}")
    return result


def soak(minutes: float) -> dict:
    """The node under 1 kHz with random faults for `minutes`: alive at the end, RSS flat."""
    common.setup_ros_environment()
    env = common.ros_environment(int(os.environ["ROS_DOMAIN_ID"]))
    listener = DiagnosticsListener()
    node = subprocess.Popen(_node_command(), env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rss = []
    try:
        if not listener.wait_for(lambda: "samples" in listener.values, 30.0):
            raise RuntimeError("the node published no /diagnostics within 30 s")
        publisher = _publisher(1000.0, 60.0 * minutes, env, faults=True, seed=7)
        cpu0, wall0 = common.cpu_seconds(node.pid), time.monotonic()
        while publisher.poll() is None:
            rss.append((time.monotonic() - wall0, common.rss_mb(node.pid)))
            time.sleep(min(30.0, 6.0 * minutes))
        cpu1, wall1 = common.cpu_seconds(node.pid), time.monotonic()
        sent = json.loads(publisher.stdout.read().strip().splitlines()[-1])
        time.sleep(2.0)
        rss.append((wall1 - wall0, common.rss_mb(node.pid)))
        alive = node.poll() is None and listener.wait_for(lambda: listener.messages > 0, 1.0)
        values = dict(listener.values)
    finally:
        _stop(node)
        listener.close()
    after_first_minute = [m for t, m in rss if t >= min(60.0, 0.2 * 60 * minutes)] or [rss[-1][1]]
    result = {
        "minutes": minutes,
        "sent": sent["sent"],
        "faulty": sent["faulty"],
        "alive": alive,
        "samples": int(values.get("samples", 0)),
        "callback_errors": values.get("callback_errors"),
        "rss_mb": [round(m, 1) for _, m in rss],
        "rss_growth_mb": max(after_first_minute) - after_first_minute[0],
        "cpu_percent": 100.0 * (cpu1 - cpu0) / (wall1 - wall0),
        "rejected": {k: values[k] for k in values if k.startswith("rejected_")},
    }
    print(
        f"  soak {minutes:g} min @1 kHz: {sent['sent']} sent ({sent['faulty']} faults), node alive: {alive}, "
        f"samples {result['samples']}, callback errors {result['callback_errors']}, "
        f"CPU {result['cpu_percent']:.1f} %"
    )
    print(f"  RSS over time {result['rss_mb']} MB: growth after the first minute {result['rss_growth_mb']:.2f} MB")
    print(f"  rejected by the engine: {result['rejected']}")
    return result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    pub = sub.add_parser("publish")
    pub.add_argument("rate_hz", type=float)
    pub.add_argument("seconds", type=float)
    pub.add_argument("--faults", action="store_true")
    pub.add_argument("--seed", type=int, default=1)
    sub.add_parser("bare")
    sea = sub.add_parser("seaway", help="the node at 100 Hz with the seaway estimator estimating")
    sea.add_argument("minutes", type=float, nargs="?", default=21.0)
    args = parser.parse_args(argv)
    common.setup_ros_environment()
    if args.command == "seaway":
        seaway_node(args.minutes)
    elif args.command == "publish":
        print(json.dumps(publish(args.rate_hz, args.seconds, args.faults, args.seed)), flush=True)
    else:
        bare()


if __name__ == "__main__":
    main()
