"""A glitching IMU clock must not blind the monitor (issue 12, section 1): offline replays.

The voyage is the simulator's harbour_decay (T0 8.0 s, D 0.03, 150 s at 20 Hz). Mid-voyage, at
60 s, the IMU stamps a burst of samples wrong, as a driver restarting before its clock syncs
(1970), a 32-bit time roll-over (2038), a GPS week or leap-second fault (+1 day) or a time zone
slip (-1 h) would; the samples' values stay right. The bag keeps the recorder's order (the
order of arrival), as `ros2 bag record` does. Truth is the clean voyage's replay and the
simulator's parameters: the tolerances are the decay tolerances of test_bags_truth (T0 0.5 %,
D 10 %, GM 2 %). The rule under test is core/timebase.py's vote (docs/timebase.md).
"""

from __future__ import annotations

import functools
import json
import os
import re

import numpy as np
import pytest
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Float64, String

from test_node import Harness, decay_roll, imu_msg, statuses, wait_for
from roll_monitor.cli import main
from roll_monitor.core.monitor import RollMonitor
from roll_monitor.core.results import ERROR, OK, STALE, WARN
from roll_monitor.core.timebase import TimeBaseConfig
from roll_monitor.io.bag_writer import BagWriter
from roll_monitor.io.replay import replay, to_json
from roll_monitor.ros.diagnostics import Part
from roll_monitor.ros.node import RollMonitorNode
from roll_monitor.sim.simulate import load_scenario, params_document, simulate

BURST_AT_S = 60.0
EPOCH_1970_S = 3.2
YEAR_2038_S = 2_147_483_000.0
DAY_S, HOUR_S = 86400.0, 3600.0
CONFIRM = TimeBaseConfig()


@functools.cache
def voyage():
    return simulate(load_scenario("harbour_decay"))


def write_bag(path, imu_stamps):
    """The recording in arrival order (true time), each IMU sample with `imu_stamps[i]`."""
    rec = voyage()
    order = [(t, 0, "imu", i) for i, t in enumerate(rec.imu_t_s.tolist())]
    order += [(t, 1, "speed", i) for i, t in enumerate(rec.speed_t_s.tolist())]
    order += [(t, 2, "heading", i) for i, t in enumerate(rec.heading_t_s.tolist())]
    order.sort()
    with BagWriter(path) as writer:
        for _, _, kind, i in order:
            if kind == "imu":
                writer.write_imu(
                    float(imu_stamps[i]),
                    tuple(rec.imu_orientation_xyzw[i]),
                    tuple(rec.imu_angular_velocity[i]),
                    tuple(rec.imu_linear_acceleration[i]),
                )
            elif kind == "speed":
                writer.write_speed(float(rec.speed_t_s[i]), float(rec.speed_mps[i]))
            else:
                writer.write_heading(float(rec.heading_t_s[i]), float(rec.heading_deg[i]))
    params = path.with_suffix(".params.yaml")
    params.write_text(yaml.safe_dump(params_document(rec.params)))
    return path, params


def burst_stamps(value_s, duration_s, at_s=BURST_AT_S, for_good=False):
    """The voyage's stamps with `duration_s` of samples from `at_s` on stamped from `value_s`
    (a clock step when `for_good`: every later stamp moves too). Returns (stamps, burst mask)."""
    rec = voyage()
    t = rec.imu_t_s.copy()
    start = rec.imu_t_s[0]
    burst = (t >= start + at_s) & ((t < start + at_s + duration_s) | for_good)
    t[burst] = value_s + (t[burst] - t[burst][0])
    return t, burst


def analyze(tmp_path, name, stamps):
    """(analyze JSON, replay outcome, bag, params file) of the voyage with these IMU stamps."""
    bag, params = write_bag(tmp_path / f"{name}.mcap", stamps)
    parameters = yaml.safe_load(params.read_text())["/**"]["ros__parameters"]
    flat = {f"ship.{k}": v for k, v in parameters["ship"].items()}
    outcome = replay([bag], flat)
    return to_json(outcome), outcome, bag, params


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """The analyze JSON of the voyage without a wrong stamp."""
    return analyze(tmp_path_factory.mktemp("clean"), "clean", voyage().imu_t_s)[0]


def assert_same_estimates(result, clean):
    assert result["natural_period_s"] == pytest.approx(clean["natural_period_s"], rel=0.005)
    assert result["natural_period_s"] == pytest.approx(voyage().truth["natural_period_s"], rel=0.005)
    assert result["damping"]["D"] == pytest.approx(clean["damping"]["D"], rel=0.10)
    assert result["gm_m"] == pytest.approx(clean["gm_m"], rel=0.02)
    assert result["duration_s"] == pytest.approx(clean["duration_s"], abs=0.1)
    assert all(0.0 <= e["time_s"] <= result["duration_s"] for e in result["events"]), result["events"]


RATE = 20.0
BURSTS = {
    "1970": lambda: EPOCH_1970_S,
    "2038": lambda: YEAR_2038_S,
    "+1 day": lambda: voyage().imu_t_s[0] + BURST_AT_S + DAY_S,
    "-1 h": lambda: voyage().imu_t_s[0] + BURST_AT_S - HOUR_S,
}


@pytest.mark.parametrize("where", BURSTS)
@pytest.mark.parametrize("duration_s", [1.0, 5.0])
def test_a_burst_of_wrong_stamps_costs_at_most_a_few_seconds(tmp_path, clean, where, duration_s):
    """1 s (shorter than confirm_s: never followed, only its own samples lost) and 5 s (followed,
    then left: confirm_s lost at each change, the samples on the burst's timeline used)."""
    stamps, burst = burst_stamps(BURSTS[where](), duration_s)
    result, outcome, _, _ = analyze(tmp_path, "burst", stamps)
    assert_same_estimates(result, clean)
    lost = result["imu_messages"] - result["samples_used"]
    if duration_s < CONFIRM.confirm_s:
        assert lost == burst.sum() and result["clock_steps"] == 0
    else:
        assert result["clock_steps"] == 2  # onto the burst's timeline and back
        assert lost <= 2 * (CONFIRM.confirm_s * RATE + 1)  # about 3 s
    assert result["rejected_fraction"] == pytest.approx(lost / result["imu_messages"], abs=1e-6)
    assert "behind" in result["rejected_reason"] or "ahead" in result["rejected_reason"]
    # The level while the stamps are wrong: an input WARN at the burst's start, on the voyage's time.
    warned = [
        e for e in result["events"] if e["kind"] == "input" and e["level"] == "WARN" and "timeline" in e["message"]
    ]
    assert warned and abs(warned[0]["time_s"] - BURST_AT_S) <= 1.0, result["events"]
    print(
        f"{where:>6} {duration_s:.0f} s: lost {lost} samples ({lost / RATE:.2f} s), "
        f"T0 {result['natural_period_s']:.4f} (clean {clean['natural_period_s']:.4f}), "
        f"D {result['damping']['D']:.4f} (clean {clean['damping']['D']:.4f}), GM {result['gm_m']:.4f} "
        f"(clean {clean['gm_m']:.4f}), duration {result['duration_s']} s, steps {result['clock_steps']}"
    )


def run_analyze(capsys, bag, params, out):
    with pytest.raises(SystemExit) as stop:
        main(["analyze", str(bag), "--params", str(params), "--json", str(out), "--quiet"])
    err = capsys.readouterr().err
    return stop.value.code, err, json.loads(out.read_text())


def test_sixty_epoch_stamped_samples_mid_voyage_are_named_and_the_rest_used(tmp_path, clean, capsys):
    """Before: every later sample rejected as a time jump (1,211 of 3,001 used), T0 from the first
    minute, exit 0, silent."""
    stamps, burst = burst_stamps(EPOCH_1970_S, 60 / RATE)
    assert burst.sum() == 60
    _, _, bag, params = analyze(tmp_path, "epoch60", stamps)
    code, err, result = run_analyze(capsys, bag, params, tmp_path / "out.json")
    assert code == 0
    assert_same_estimates(result, clean)
    # 3 s of them: followed after confirm_s and left again, confirm_s of the good stamps lost
    assert result["imu_messages"] - result["samples_used"] <= 60
    assert result["clock_steps"] == 2
    lines = err.strip().splitlines()
    assert (
        len(lines) == 1
        and "warning" in lines[0]
        and "samples rejected: stamps 1.7e9 s behind the timeline" in lines[0]
        and "IMU clock stepped 2 times" in lines[0]
    ), err
    assert result["rejected_fraction"] == pytest.approx(60 / result["imu_messages"], abs=1e-6)
    assert result["rejected_fraction"] > 0.01


def test_stamps_that_go_backwards_for_good_are_followed(tmp_path, clean, capsys):
    """A clock step of -1 h at 60 s that stays (before: 5,880 of 6,000 rejected, exit 0, silent)."""
    stamps, _ = burst_stamps(voyage().imu_t_s[0] + BURST_AT_S - HOUR_S, 0.0, for_good=True)
    _, _, bag, params = analyze(tmp_path, "step", stamps)
    code, err, result = run_analyze(capsys, bag, params, tmp_path / "out.json")
    assert code == 0
    assert_same_estimates(result, clean)
    assert result["clock_steps"] == 1
    lost = result["imu_messages"] - result["samples_used"]
    assert lost <= CONFIRM.confirm_s * RATE + 1
    step = [e for e in result["events"] if "clock_step_s" in e["inputs"]]
    assert len(step) == 1 and step[0]["inputs"]["clock_step_s"] == pytest.approx(-HOUR_S, abs=1.0)
    assert step[0]["time_s"] == pytest.approx(BURST_AT_S + CONFIRM.confirm_s, abs=0.2)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "IMU clock stepped 1 time" in lines[0], err


def test_a_clean_voyage_warns_of_nothing(tmp_path, clean, capsys):
    _, _, bag, params = analyze(tmp_path, "clean2", voyage().imu_t_s)
    code, err, result = run_analyze(capsys, bag, params, tmp_path / "out.json")
    assert (code, err, result["rejected_fraction"], result["rejected_reason"], result["clock_steps"]) == (
        0,
        "",
        0.0,
        None,
        0,
    )


# --- live: a real node over real DDS on localhost (test_node's harness: simulated time) -------------


LIVE_DOMAIN = 100 + os.getpid() % 100  # private, apart from test_node's 10..100
LIVE_VOYAGE_S = 1_765_000_000.0  # the node clock and the good stamps: 2025


class LiveVoyage:
    """The decay of test_node (T0 2.0 s, D 0.03, 50 Hz) released at LIVE_VOYAGE_S; the node clock
    (simulated, the receive clock) follows true time, a sample's stamp may be wrong."""

    def __init__(self, domain):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.harness = Harness(self.context)
        self.t = LIVE_VOYAGE_S
        self.harness.set_clock(self.t)
        self.published = 0
        self.estimate_times = []  # node clock when a ~/natural_period message arrived
        self.harness.probe.create_subscription(
            Float64, "/roll_monitor/natural_period", lambda _: self.estimate_times.append(self.harness.clock_t), 10
        )
        self.arrays: list[DiagnosticArray] = self.harness.diagnostics

    def run(self, seconds, stamp=None):
        """`seconds` of samples; `stamp(k)` gives the k-th sample's (wrong) stamp, None the true one."""
        for k in range(round(seconds * 50)):
            self.t = round(self.t + 0.02, 6)
            if round((self.t - LIVE_VOYAGE_S) * 50) % 5 == 0:
                self.harness.set_clock(self.t)
            stamp_s = self.t if stamp is None else stamp(k)
            self.harness.publish_imu(imu_msg(stamp_s, *decay_roll(self.t - LIVE_VOYAGE_S)))
            self.published += 1
        self.harness.set_clock(self.t)

    def statuses_between(self, start_s, end_s):
        found = []
        for array in list(self.arrays):
            t = array.header.stamp.sec + array.header.stamp.nanosec * 1e-9
            if start_s < t <= end_s + 1e-6:
                found.append((t, statuses(array)))
        return found

    def status(self):
        return self.harness.status(imu=False)

    def close(self):
        self.harness.close()
        rclpy.try_shutdown(context=self.context)


def live_burst_value(where, at_s):
    return {"1970": EPOCH_1970_S, "2038": YEAR_2038_S, "+1 day": at_s + DAY_S, "-1 h": at_s - HOUR_S}[where]


def assert_decay_estimates(stability_values):
    t0 = float(stability_values["natural_period_s"])
    assert abs(t0 - 2.0) <= 0.01 * 2.0, stability_values  # test_node's tolerances: T0 1 %, D 10 %
    assert abs(float(stability_values["damping_D"]) - 0.03) <= 0.1 * 0.03, stability_values


@pytest.mark.parametrize(
    "where, duration_s", [("1970", 1.0), ("2038", 1.0), ("+1 day", 1.0), ("-1 h", 1.0), ("1970", 5.0)]
)
def test_live_a_burst_of_wrong_stamps_warns_and_costs_at_most_a_few_seconds(where, duration_s):
    index = list(BURSTS).index(where) + (4 if duration_s > 1 else 0)
    live = LiveVoyage(LIVE_DOMAIN + index)
    try:
        live.run(10.0)
        start = live.t
        value = live_burst_value(where, start)
        live.run(duration_s, stamp=lambda k: value + k * 0.02)
        end = live.t
        live.run(16.0)
        level, message, values = live.status()["roll_monitor: stability"]
        during = live.statuses_between(start, end + 1.0)
        assert during, "no status during the burst"
        for _, status in during:  # the level during the burst
            inputs = status["roll_monitor: inputs"]
            assert inputs[0] == WARN, inputs
            assert status["roll_monitor: stability"][0] == OK
        assert any(
            "IMU stamps going backwards" in s["roll_monitor: inputs"][1]
            or "IMU stamps far ahead" in s["roll_monitor: inputs"][1]
            for _, s in during
        ), during
        every = live.statuses_between(LIVE_VOYAGE_S, live.t)
        assert all(s["roll_monitor: inputs"][0] < ERROR for _, s in every[1:])  # never blind
        assert level == OK, message
        assert_decay_estimates(values)
        lost = live.published - live.harness.node.engine.health.samples
        confirm = TimeBaseConfig()
        if duration_s < confirm.confirm_s:
            assert lost == round(duration_s * 50)
        else:
            assert lost <= 2 * (confirm.confirm_s * 50 + 1)
        print(
            f"live {where:>6} {duration_s:.0f} s: lost {lost} samples ({lost / 50:.2f} s), "
            f"T0 {float(values['natural_period_s']):.4f} s, D {float(values['damping_D']):.4f}, "
            f"inputs during: {[s['roll_monitor: inputs'][1][:90] for _, s in during]}"
        )
    finally:
        live.close()


def test_live_no_sample_used_for_the_timeout_is_error_named_and_the_estimates_go_stale():
    """Stamps that form no timeline (1970 and 2038 alternating, as two broken clocks would):
    every one rejected, whatever arrives. After node.imu_timeout_s (2 s) of that: inputs ERROR
    naming the count and the cause, the estimates STALE and no longer republished; then the
    good stamps come back and so does everything."""
    live = LiveVoyage(LIVE_DOMAIN + 9)
    try:
        live.run(12.0)
        start = live.t
        live.run(4.0, stamp=lambda k: (EPOCH_1970_S if k % 2 else YEAR_2038_S) + k * 0.02)
        end = live.t
        stale = [(t, s) for t, s in live.statuses_between(start + 2.5, end + 1e-6)]
        assert stale, "no status 2.5 s into the garbage"
        for _, status in stale:
            level, message, values = status["roll_monitor: inputs"]
            assert level == ERROR and "no IMU sample used for" in message, message
            assert re.search(
                r"\d[\d,]* samples rejected: stamps (1\.8e9 s behind|3\.8e8 s ahead of) the timeline", message
            ), message
            for name in ("stability", "roll", "resonance", "advisory"):
                assert status[f"roll_monitor: {name}"][0] == STALE, status[f"roll_monitor: {name}"]
            assert status["roll_monitor: stability"][1].startswith("stale: no IMU sample used for")
            assert "T0 2.0" in status["roll_monitor: stability"][1]  # the last estimate, said to be stale
        assert not [t for t in live.estimate_times if start + 2.5 < t <= end]  # ~/natural_period paused
        live.run(3.0)
        status = live.status()
        assert status["roll_monitor: inputs"][0] == WARN  # the rejections of the last minute still show
        assert status["roll_monitor: stability"][0] == OK
        assert_decay_estimates(status["roll_monitor: stability"][2])
        print(f"live garbage: {[s['roll_monitor: inputs'][1][:120] for _, s in stale][:1]}")
    finally:
        live.close()


def test_live_a_wrong_type_on_the_imu_topic_is_named_when_no_good_imu_arrives():
    """Only a std_msgs/String publisher on /imu/data: the inputs status says both that no IMU
    data came and why (before, only "no IMU data since start")."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=LIVE_DOMAIN + 10)
    node = RollMonitorNode(context=context)
    other = rclpy.Context()  # one type per topic per participant
    rclpy.init(context=other, domain_id=LIVE_DOMAIN + 10)
    wrong = rclpy.create_node("roll_monitor_wrong_imu", context=other)
    wrong.create_publisher(String, "/imu/data", 10)
    probe = rclpy.create_node("roll_monitor_probe_type", context=context)
    seen = []
    probe.create_subscription(DiagnosticArray, "/diagnostics", seen.append, 10)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(probe)
    try:

        def named():
            executor.spin_once(timeout_sec=0.05)
            found = [statuses(a)["roll_monitor: inputs"] for a in seen]
            return next((s for s in found if s[0] == ERROR and "std_msgs/msg/String" in s[1]), None)

        level, message, _ = wait_for(named, "the wrong type named on an ERROR status", timeout=20.0)
        assert message.startswith("no IMU data since start"), message
        assert re.search(r"/imu/data from \S+ is std_msgs/msg/String, expected sensor_msgs/msg/Imu", message), message
    finally:
        executor.shutdown()
        node.destroy_node()
        probe.destroy_node()
        wrong.destroy_node()
        rclpy.try_shutdown(context=other)
        rclpy.try_shutdown(context=context)


# --- status that tells the truth (issue 12, section 3) --------------------------------------------


def test_imu_rate_is_the_rate_of_the_last_second_of_stamps():
    """A 10 kHz flood with 40 us of stamp jitter, then 50 Hz. Before: an exponential average of
    1/dt, which jitter biases (9.4k-59k Hz shown) and which took 8 s to come back to 50 Hz."""
    engine = RollMonitor()
    rng = np.random.default_rng(1)
    flood = 1000.0 + np.arange(20000) * 1e-4 + rng.uniform(-4e-5, 4e-5, 20000)
    for t in flood:
        engine.add_attitude(float(t), 0.0, 0.0, 0.0)
    assert engine.health.imu_rate_hz == pytest.approx(10000.0, rel=0.01)
    calm = flood[-1] + 0.02 * np.arange(1, 200)
    rates = []
    for t in calm:
        engine.add_attitude(float(t), 0.0, 0.0, 0.0)
        rates.append(engine.health.imu_rate_hz)
    back = next(i for i, r in enumerate(rates) if abs(r - 50.0) < 0.5)
    assert calm[back] - flood[-1] <= 1.0 + 0.02  # one window
    assert all(abs(r - 50.0) < 0.5 for r in rates[back:])


def test_a_status_keeps_every_reason_when_its_level_rises():
    part = Part("inputs", OK, "all inputs fresh", {})
    part.raise_to(WARN, "/imu/data from /x is std_msgs/msg/String, expected sensor_msgs/msg/Imu")
    part.raise_to(ERROR, "no IMU data since start (5.0 s)")
    part.raise_to(WARN, "stale: speed 40 s")
    assert part.level == ERROR
    assert part.message == (
        "no IMU data since start (5.0 s); /imu/data from /x is std_msgs/msg/String, "
        "expected sensor_msgs/msg/Imu; stale: speed 40 s"
    )
