"""The bulk path (`core.batch`, `cycles_batch.update_many` interpreted and compiled) == the
per-sample path, bit for bit.

The reference is the per-sample engine the node runs: each IMU sample through the time base
and `RollMonitor._add` (or, for anything doubtful, `add_imu`'s own path), each half-cycle
detector through `CycleDetector.update`, the slow inputs fed between the samples. The bulk
path must give exactly the same half cycles, levels, detector state, events (with their
times) and snapshots: compared with `==`, not within a tolerance. On every bundled bag, and on
streams made hostile on purpose: gaps, clock steps and bursts, duplicate and backward stamps,
NaN, zero and non-unit quaternions, samples without orientation or accelerometer, bad speed
values, and cuts of the batches at random places.
"""

import copy
import importlib.util
import itertools
import math
import os
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from roll_monitor.core import config as params
from roll_monitor.core.estimation.attitude import quaternions_to_rpy
from roll_monitor.core.estimation.cycles import CycleDetector
from roll_monitor.core.estimation import cycles_batch
from roll_monitor.core.estimation.seaway_source import heave_accelerations
from roll_monitor.core.inputs import feed_input
from roll_monitor.core.monitor import RollMonitor
from roll_monitor.core.results import WARN
from roll_monitor.io import mcap_reader, replay
from roll_monitor.io.records import ImuBatch

REPO = Path(__file__).resolve().parent.parent
BAGS = sorted(p.stem for p in (REPO / "bags").glob("*.mcap"))
T0 = 1_700_000_000.0
COMPILED = not cycles_batch.__file__.endswith(".py")  # built by setup.py where Cython and a C compiler were
SHIP = {"ship.beam_m": 16.0, "ship.length_m": 100.0, "ship.draught_m": 6.0}


# --- the half-cycle detector --------------------------------------------------------------
def per_sample_detector(detector, t, x, cuts):
    """`update` sample by sample; the detector's whole state at every cut."""
    cycles, restarts, levels, states = [], [], [], []
    for i, (ti, xi) in enumerate(zip(t, x, strict=True)):
        if i in cuts:
            states.append(copy.deepcopy(vars(detector)))
        sequence = detector.sequence
        hc = detector.update(ti, xi)
        if hc is not None:
            cycles.append((i, hc))
        if detector.sequence != sequence:
            restarts.append(i)
        levels.append(detector.level)
    return cycles, restarts, levels, states + [vars(detector)]


SOURCE = Path(cycles_batch.__file__).with_name("cycles_batch.py")


def interpreted_module():
    """cycles_batch.py run by the interpreter, whether or not the installed module is compiled."""
    spec = importlib.util.spec_from_file_location("cycles_batch_interpreted", SOURCE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


INTERPRETED = interpreted_module()
KERNELS = {"interpreted": INTERPRETED.update_many, "compiled": cycles_batch.update_many}
ONE_AT_A_TIME = {"interpreted": INTERPRETED.update_one, "compiled": cycles_batch.update_one}


def test_the_installed_detector_is_compiled_from_this_source():
    """setup.py compiles cycles_batch.py where it can and goes on without it where it cannot; on CI
    (or with ROLL_MONITOR_REQUIRE_COMPILED=1) it must not go on without it unnoticed. An edit of the
    .py or .pxd after the build leaves the compiled module stale, and it would shadow the edit."""
    if not COMPILED:
        message = f"cycles_batch runs interpreted ({SOURCE}): with Cython and a C compiler, `make setup` compiles it"
        if os.environ.get("CI") or os.environ.get("ROLL_MONITOR_REQUIRE_COMPILED"):
            pytest.fail(message)
        pytest.skip(message)
    built = Path(cycles_batch.__file__).stat().st_mtime
    for source in (SOURCE, SOURCE.with_suffix(".pxd")):
        assert source.stat().st_mtime <= built, f"{source} is newer than {cycles_batch.__file__}: `make setup`"


def chunked_detector(detector, t, x, cuts, update_many):
    """`update_many` over the pieces between the cuts."""
    cycles, restarts, levels, states = [], [], [], []
    for start, stop in itertools.pairwise([0, *cuts, len(t)]):
        if start:
            states.append(copy.deepcopy(vars(detector)))
        c, r, lv = update_many(detector, t[start:stop], x[start:stop])
        cycles += [(start + i, hc) for i, hc in c]
        restarts += [start + i for i in r]
        levels += lv
    return cycles, restarts, levels, states + [vars(detector)]


def detector_signals():
    """(name, t, x, max_gap_s): irregular roll with noise, then the same made hostile."""
    rng = np.random.default_rng(7)
    t = T0 + np.arange(0, 1200, 0.02)
    x = sum(a * np.cos(2 * math.pi * t / p + rng.uniform(0, 6.3)) for a, p in ((0.08, 10.0), (0.03, 12.5), (0.02, 8.3)))
    x = 0.01 + x + rng.normal(0, 0.002, len(t))
    yield "irregular", t, x, 0.0
    yield "fixed gap limit", t, x, 0.5
    yield "noise-free sine", t, 0.1 * np.sin(2 * math.pi * t / 9.0), 0.0
    yield "constant", t[:2000], np.full(2000, 0.02), 0.0
    hostile_t, hostile_x = t.copy(), x.copy()
    keep = np.ones(len(t), bool)
    keep[5000:5150] = False  # a 3 s gap
    keep[20000:21500] = False  # a 30 s gap
    hostile_t[9000] = hostile_t[8999]  # a duplicate stamp
    hostile_t[12000] = hostile_t[11990]  # a stamp back in time
    hostile_t[30000:] -= 86_400.0  # the clock steps back a day
    hostile_x[40000:40020] += 0.5  # a spike
    keep[50000:50005] = keep[50200:50207] = False  # dropouts shorter than the gap limit
    hostile_t[52000:53000] += rng.uniform(-0.008, 0.008, 1000)  # jittery stamps
    hostile_t[45000:45003] = hostile_t[44999] + np.array([1e-9, 2e-9, 3e-9])  # stamps 1 ns apart
    yield "hostile", hostile_t[keep], hostile_x[keep], 0.0


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize(
    "name, t, x, max_gap_s", list(detector_signals()), ids=lambda v: v if isinstance(v, str) else ""
)
def test_update_many_is_update_bit_for_bit(name, t, x, max_gap_s, kernel):
    if kernel == "compiled" and not COMPILED:
        pytest.skip("cycles_batch is not compiled here: see test_the_installed_detector_is_compiled")
    cuts = sorted(set(np.random.default_rng(len(name)).integers(1, len(t), len(t) // 150).tolist()))
    want = per_sample_detector(CycleDetector(max_gap_s), t.tolist(), x.tolist(), set(cuts))
    got = chunked_detector(CycleDetector(max_gap_s), t.tolist(), x.tolist(), cuts, KERNELS[kernel])
    assert got == want  # half cycles, restarts, the level after every sample, the state at every cut
    if name in ("irregular", "hostile"):
        assert len(want[0]) > 100  # the signal did cross: the comparison is not of empty lists
    if name == "hostile":
        assert len(want[1]) >= 4  # gaps, the duplicate, the step back: the sequence restarted


@pytest.mark.parametrize("kernel", ONE_AT_A_TIME)
def test_update_one_is_update_bit_for_bit(kernel):
    """The live engine's path: one sample per call, on the hostile signal."""
    if kernel == "compiled" and not COMPILED:
        pytest.skip("cycles_batch is not compiled here: see test_the_installed_detector_is_compiled_from_this_source")
    _, t, x, max_gap_s = list(detector_signals())[-1]
    reference, live = CycleDetector(max_gap_s), CycleDetector(max_gap_s)
    want = [reference.update(ti, xi) for ti, xi in zip(t.tolist(), x.tolist(), strict=True)]
    got = [ONE_AT_A_TIME[kernel](live, ti, xi) for ti, xi in zip(t.tolist(), x.tolist(), strict=True)]
    assert got == want and vars(live) == vars(reference)
    assert sum(hc is not None for hc in want) > 100


# --- the engine ---------------------------------------------------------------------------
def per_sample_batch(engine, t_s, q, has_q, gyro, accel, has_gyro, has_accel, inputs=()):
    """The reference for `add_imu_batch`: the slow inputs fed before their sample, then each
    sample on its own: a clean one whose stamp continues the timeline straight into `_add`
    with the attitude numpy gives (add_attitude's path), anything else through `add_imu`'s path."""
    with np.errstate(all="ignore"):
        rpy, status = quaternions_to_rpy(q)
        clean = has_q & (status == 0) & np.isfinite(t_s) & np.all(np.isfinite(rpy), axis=1)
        heave = heave_accelerations(rpy[:, 0], rpy[:, 1], accel)
    heave[~has_accel] = np.nan
    pending = list(inputs)
    for i in range(len(t_s)):
        while pending and pending[0][0] <= i:
            feed_input(engine, *pending.pop(0)[1:])
        t = float(t_s[i])
        if clean[i] and engine._inputs.takes_fast(t):
            took = engine._add(t, *rpy[i].tolist(), float(heave[i]))
        elif not has_q[i]:
            took = engine._add_imu_body(
                t, None, tuple(gyro[i]) if has_gyro[i] else None, tuple(accel[i]) if has_accel[i] else None
            )
        else:
            took = engine._add_imu_body(t, tuple(q[i].tolist()), None, tuple(accel[i]) if has_accel[i] else None)
        if took and has_accel[i] and not engine._gravity.done:
            engine._check_gravity(t, accel[i])
    for _, *slow in pending:
        feed_input(engine, *slow)


def assert_same_engine(bulk: RollMonitor, reference: RollMonitor, bulk_events=None):
    """Events (`bulk_events`: those a replay already took), snapshot and the per-sample state."""
    events = bulk.pop_events() if bulk_events is None else bulk_events
    assert [asdict(e) for e in events] == [asdict(e) for e in reference.pop_events()]
    assert asdict(bulk.snapshot()) == asdict(reference.snapshot())
    assert (bulk._roll, bulk._pitch, bulk._yaw, bulk._encounter_source.yaw_rad) == (
        reference._roll,
        reference._pitch,
        reference._yaw,
        reference._encounter_source.yaw_rad,
    )
    assert vars(bulk._roll_detector) == vars(reference._roll_detector)
    assert vars(bulk._pitch_detector) == vars(reference._pitch_detector)
    assert bulk._inputs.health == reference._inputs.health
    assert list(bulk._coupling.samples) == list(reference._coupling.samples)
    rd_bulk, rd_reference = bulk._period.random_decrement, reference._period.random_decrement
    assert (rd_bulk.count, rd_bulk._next_t, rd_bulk._last) == (
        rd_reference.count,
        rd_reference._next_t,
        rd_reference._last,
    )
    assert np.array_equal(rd_bulk.buffer, rd_reference.buffer)


def bag_records(name):
    return list(mcap_reader.read_batches(REPO / "bags" / f"{name}.mcap", None, []))


@pytest.mark.parametrize("name", BAGS)
def test_bundled_bag_bulk_equals_per_sample(name):
    """Every bundled bag: replay's merged add_imu_batch calls == each sample fed on its own."""
    parameters = params.load_yaml(REPO / "bags" / f"{name}.params.yaml")
    reference = RollMonitor(parameters)
    for record in bag_records(name):
        if isinstance(record, ImuBatch):
            per_sample_batch(
                reference,
                record.t_s,
                record.orientation,
                record.has_orientation,
                record.angular_velocity,
                record.linear_acceleration,
                record.has_angular_velocity,
                record.has_linear_acceleration,
            )
        else:
            replay.feed(reference, record)
    bulk = RollMonitor(parameters)
    result = replay.replay([REPO / "bags" / f"{name}.mcap"], parameters, engine=bulk)
    assert bulk._inputs.health["samples"] > 1000
    assert_same_engine(bulk, reference, result.events)


def hostile_stream(seconds=1500.0, rate_hz=50.0, seed=3):
    """Irregular roll (T0 10 s) and pitch (Te 7 s) with heave, speed and heading at 1 Hz, made hostile."""
    rng = np.random.default_rng(seed)
    t = T0 + np.arange(int(seconds * rate_hz)) / rate_hz
    roll = sum(a * np.cos(2 * math.pi * t / p + rng.uniform(0, 6.3)) for a, p in ((0.07, 10.0), (0.03, 11.0)))
    roll = roll + rng.normal(0, 0.001, len(t))
    pitch = 0.02 * np.cos(2 * math.pi * t / 7.0) + rng.normal(0, 0.0005, len(t))
    yaw = 0.3 + 0.05 * np.sin(2 * math.pi * t / 300.0)  # the ship yawing slowly
    cr, sr, cp, sp = np.cos(roll / 2), np.sin(roll / 2), np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)  # attitude.rpy_to_quaternion, row by row
    q = np.column_stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )
    accel = np.column_stack(
        [-9.81 * np.sin(pitch), 9.81 * np.sin(roll), 9.81 * np.cos(roll) + 0.5 * np.sin(2 * math.pi * t / 8.0)]
    )
    gyro = np.column_stack([np.gradient(roll, t), np.gradient(pitch, t), np.zeros(len(t))])
    has_q, has_gyro, has_accel = np.ones(len(t), bool), np.ones(len(t), bool), np.ones(len(t), bool)
    n = len(t)
    q[1000] = np.nan  # NaN quaternion
    q[1500] = 0.0  # zero quaternion
    q[2000] *= 1.01  # non-unit: normalised and counted
    t[3000] = t[2999]  # duplicate stamp
    t[4000:4010] = 0.5 + np.arange(10) * 0.02  # a burst stamped in 1970
    t[6000:6150] = np.nan  # ... then NaN stamps
    keep = np.ones(n, bool)
    keep[8000:8150] = False  # a 3 s gap
    t[10000:] += 3600.0  # the clock steps an hour ahead: re-anchored after confirm_s
    has_accel[12000:12500] = False  # the accelerometer absent (REP-145) for 10 s
    accel[12000:12500] = np.nan
    has_q[14000:14100] = False  # no orientation: gyro + gravity (the Kalman filter)
    q[14000:14100] = np.nan
    has_q[15000:15005], has_gyro[15000:15005] = False, False  # neither: rejected
    q[15000:15005] = np.nan
    accel[16000] = np.inf  # a broken accelerometer sample
    t[50000:] -= 7200.0  # the clock steps two hours back
    keep[60000:61500] = False  # a 30 s gap
    t, q, has_q, gyro, accel, has_gyro, has_accel = (a[keep] for a in (t, q, has_q, gyro, accel, has_gyro, has_accel))
    inputs = []
    for i in range(0, len(t), int(rate_hz)):  # speed and heading at 1 Hz, some bad
        stamp = float(t[i]) if math.isfinite(t[i]) else T0
        # stopped (Te = the waves' 10 s = the prior T0: synchronous risk) and under way, by turns
        speed = -1.0 if i % 37 == 0 else (0.0 if (i // 3000) % 2 else 6.0 + 0.01 * (i % 50))
        inputs += [(i, "speed", stamp, speed), (i, "heading", stamp, 30.0 + (i // 5000))]
        if i % 500 == 0:
            inputs += [(i, "wave_period", stamp, 10.0), (i, "wave_direction", stamp, 200.0)]
    return t, q, has_q, gyro, accel, has_gyro, has_accel, inputs


def record_estimates(engine, made: list):
    """`engine._on_seaway_estimate`, recording each window estimate with its time in `made`."""
    handle = engine._on_seaway_estimate

    def recorded(t):
        made.append((t, asdict(engine._seaway.latest)))
        handle(t)

    return recorded


@pytest.mark.parametrize("seaway", [False, True])
def test_hostile_stream_bulk_equals_per_sample(seaway):
    """Random cuts of the batches; the seaway estimator with its shortest window, so that its
    window estimates (and their events) happen inside the stream."""
    t, q, has_q, gyro, accel, has_gyro, has_accel, inputs = hostile_stream()
    parameters = {
        **SHIP,
        "ship.gm_reference_m": 1.56,  # the prior T0 about 10 s
        "resonance.hold_periods": 0.0,  # the risk follows the speed changes at once
        "seaway.enabled": seaway,
        "seaway.window_s": 600.0,
        "seaway.update_period_s": 60.0,
    }
    reference, bulk = RollMonitor(parameters), RollMonitor(parameters)
    estimates = {reference: [], bulk: []}  # (time, estimate) of every seaway window estimate
    for engine, made in estimates.items():
        engine._on_seaway_estimate = record_estimates(engine, made)
    per_sample_batch(reference, t, q, has_q, gyro, accel, has_gyro, has_accel, inputs)
    rng = np.random.default_rng(11)
    start = 0
    while start < len(t):
        stop = min(len(t), start + int(rng.integers(1, 6000)))
        inside = [(i - start, *rest) for i, *rest in inputs if start <= i < stop]
        bulk.add_imu_batch(
            t[start:stop],
            q[start:stop],
            has_q[start:stop],
            gyro[start:stop],
            accel[start:stop],
            has_gyro[start:stop],
            has_accel[start:stop],
            inputs=inside,
        )
        start = stop
    health = reference._inputs.health
    assert health["reanchors"] == 2 and health["gaps"] >= 2 and health["rejected_bad_quaternion"] >= 2
    assert health["rejected_time_backwards"] > 0 and health["rejected_duplicate"] > 0
    assert health["rejected_no_attitude"] == 5 and health["rejected_input_values"] > 0
    assert estimates[bulk] == estimates[reference]  # made at the same samples, the same numbers
    assert len(estimates[reference]) > (10 if seaway else -1)
    events = bulk.pop_events()
    risk = [e for e in events if e.kind.value == "synchronous_risk"]
    assert len(risk) > 10  # the speed changes raise and clear it: events at input changes are compared
    assert_same_engine(bulk, reference, events)


@pytest.mark.parametrize("accelerometer_from_s", [0.0, 7.3])
def test_start_up_gravity_check_in_bulk_equals_per_sample(accelerometer_from_s):
    """An IMU tilted 25 deg about x (the tolerance 15 deg) on its mounting (imu.mount_* left at 0): the start-up gravity
    check concludes with mounting_check WARN inside a bulk run, its alert after the sample that
    concluded it; with the accelerometer absent (REP-145) for the first seconds, it starts later."""
    *columns, inputs = hostile_stream()
    t, q, has_q, gyro, accel, has_gyro, has_accel = (column[:15_000] for column in columns)  # its first 300 s
    inputs = [slow for slow in inputs if slow[0] < len(t)]
    tilt = math.radians(25.0)
    accel = accel @ np.array([[1, 0, 0], [0, math.cos(tilt), math.sin(tilt)], [0, -math.sin(tilt), math.cos(tilt)]])
    missing = t < T0 + accelerometer_from_s
    has_accel, accel = has_accel & ~missing, np.where(missing[:, None], np.nan, accel)
    parameters = {**SHIP, "imu.gravity_check_s": 20.0}
    reference, bulk = RollMonitor(parameters), RollMonitor(parameters)
    per_sample_batch(reference, t, q, has_q, gyro, accel, has_gyro, has_accel, inputs)
    cuts = [0, 700, 1000, 1001, 2500, 6000, len(t)]
    for start, stop in itertools.pairwise(cuts):
        inside = [(i - start, *rest) for i, *rest in inputs if start <= i < stop]
        batch = (a[start:stop] for a in (t, q, has_q, gyro, accel, has_gyro, has_accel))
        bulk.add_imu_batch(*batch, inputs=inside)
    events = bulk.pop_events()
    mounting = [e for e in events if e.kind.value == "mounting_check"]
    assert len(mounting) == 1 and mounting[0].level == WARN
    assert mounting[0].time_s > T0 + accelerometer_from_s + 20.0
    assert math.degrees(reference._gravity.misalignment_rad) == pytest.approx(25.0, abs=1.0)
    assert_same_engine(bulk, reference, events)
