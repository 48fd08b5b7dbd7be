"""Many IMU samples at once (offline replay): `RollMonitor.add_imu_batch`.

The quaternions convert with numpy. A run of samples that the per-sample path would take
without a question (clean attitude, each stamp continuing the timeline, the start-up gravity
check concluded) goes through the engine's steps in bulk: the two half-cycle detectors over the
whole run (`cycles_batch.update_many`), the time base and the input rate once, the seaway
samples as arrays (`SeawaySource.add_many`), the random-decrement grid and the coupling window
fed from lists. Only at the samples where something happens (a roll or pitch half cycle, a gap,
a seaway window estimate, a speed/heading/wave input fed before it or still pending) does the
engine do per-sample work, in the order `RollMonitor._add` does it. Every other sample takes `add_imu`'s path.

The results are bit for bit those of `add_imu` sample by sample (`test/test_batch_equivalence.py`,
on every bundled bag and on gaps, clock steps, NaNs and duplicates).
"""

from __future__ import annotations

import bisect

import numpy as np

from roll_monitor.core.estimation.attitude import quaternions_to_rpy
from roll_monitor.core.estimation.cycles_batch import update_many
from roll_monitor.core.estimation.seaway_source import heave_accelerations
from roll_monitor.core.inputs import feed_input


def add_imu_batch(
    engine,
    t_s,
    orientation_xyzw,
    has_orientation,
    angular_velocity,
    linear_acceleration,
    has_angular_velocity=None,
    has_linear_acceleration=None,
    attitude=None,
    inputs=(),
) -> int:
    """`RollMonitor.add_imu_batch` (see there); returns the number of samples accepted."""
    mounting = engine._mounting
    t_s = np.asarray(t_s, float)
    q = mounting.orientation_to_body(np.asarray(orientation_xyzw, float))
    has = np.asarray(has_orientation, bool)
    with np.errstate(all="ignore"):
        # a precomputed attitude is of the sensor's orientation: only usable when it is the body's
        rpy, status = quaternions_to_rpy(q) if attitude is None or not mounting.aligned else attitude
    clean = has & (status == 0) & np.isfinite(t_s) & np.all(np.isfinite(rpy), axis=1)
    gyro = mounting.vectors_to_body(np.asarray(angular_velocity, float))
    accel = mounting.vectors_to_body(np.asarray(linear_acceleration, float))
    with np.errstate(all="ignore"):
        heave = heave_accelerations(rpy[:, 0], rpy[:, 1], accel)
    if has_linear_acceleration is not None:
        heave[~np.asarray(has_linear_acceleration, bool)] = np.nan
    n = len(t_s)
    # runs: clean samples whose stamp steps forward by (0, max_step_s] from the one before
    with np.errstate(invalid="ignore"):
        steps = np.diff(t_s)
        continuing = np.concatenate([[True], (steps > 0) & (steps <= engine._inputs.max_step_s)])
    breaks = np.flatnonzero(~(clean & continuing)).tolist() + [n]
    stamps, roll, pitch, yaw = t_s.tolist(), rpy[:, 0].tolist(), rpy[:, 1].tolist(), rpy[:, 2].tolist()
    columns = (t_s, rpy[:, 0].copy(), rpy[:, 1].copy(), heave)
    gravity, gate = engine._gravity, engine._inputs
    inputs = list(inputs)
    next_input = 0  # inputs[next_input:] are not fed yet
    accepted = 0
    i = 0
    while i < n:
        while next_input < len(inputs) and inputs[next_input][0] <= i:
            feed_input(engine, *inputs[next_input][1:])
            next_input += 1
        t = stamps[i]
        if clean[i] and gate.continues(t):
            stop = breaks[bisect.bisect_right(breaks, i)]
            concluded_at = None
            if not gravity.done:  # the start-up gravity check: the run's samples one by one, the run
                for j in range(i, stop):  # ending with the one that concludes it (its alert after it)
                    if (has_linear_acceleration is None or has_linear_acceleration[j]) and engine._gravity_sample(
                        stamps[j], accel[j]
                    ):
                        stop, concluded_at = j + 1, j
                        break
            first_input = next_input
            while next_input < len(inputs) and inputs[next_input][0] < stop:
                next_input += 1
            during = [(at - i, *slow) for at, *slow in inputs[first_input:next_input]]
            _feed_run(engine, stamps, roll, pitch, yaw, columns, i, stop, during)
            if concluded_at is not None:
                engine._gravity_concluded(stamps[concluded_at])
            accepted += stop - i
            i = stop
            continue
        given_accel = has_linear_acceleration is None or has_linear_acceleration[i]
        if clean[i] and gate.takes_fast(t):
            took = engine._add(t, roll[i], pitch[i], yaw[i], float(heave[i]))
        elif not has[i]:
            given_gyro = has_angular_velocity is None or has_angular_velocity[i]
            took = engine._add_imu_body(
                t, None, tuple(gyro[i]) if given_gyro else None, tuple(accel[i]) if given_accel else None
            )
        else:  # anything doubtful takes the per-sample path, which counts and reports it
            took = engine._add_imu_body(t, tuple(q[i].tolist()), None, tuple(accel[i]) if given_accel else None)
        accepted += took
        if took and given_accel and not gravity.done:
            engine._check_gravity(t, accel[i])
        i += 1
    for _, *slow in inputs[next_input:]:
        feed_input(engine, *slow)
    return accepted


def _feed_run(engine, stamps, roll, pitch, yaw, columns, start: int, stop: int, inputs: list) -> None:
    """`RollMonitor._add` for each sample of [start, stop): clean, each stamp continuing the timeline;
    `inputs`: (index in the run, name, t_s, value) of the slow inputs fed before a sample (index >= 1)."""
    gate = engine._inputs
    input_at: dict[int, list] = {}
    for at, *slow in inputs:
        input_at.setdefault(at, []).append(slow)
    ts, rolls, pitches = stamps[start:stop], roll[start:stop], pitch[start:stop]
    gate.take_run(ts)
    roll_cycles, restarts, levels = update_many(engine._roll_detector, ts, rolls)
    pitch_cycles, _, _ = update_many(engine._pitch_detector, ts, pitches, with_levels=False)
    roll_at, pitch_at = dict(roll_cycles), dict(pitch_cycles)
    restart_at = set(restarts)
    marks = sorted(roll_at.keys() | pitch_at.keys() | restart_at | input_at.keys() | ({0} if gate.changed else set()))
    t_arr, roll_arr, pitch_arr, heave_arr = (column[start:stop] for column in columns)
    seaway = engine._seaway
    due = seaway.add_many(t_arr, roll_arr, pitch_arr, heave_arr)
    period, coupling = engine._period, engine._coupling
    count = stop - start

    def quiet(first: int, last: int) -> None:
        """Samples [first, last) of the run: nothing but the per-sample bookkeeping happens."""
        if last <= first:
            return
        gate.sample_many(ts, first, last)
        k = last - 1
        engine._roll, engine._pitch, engine._yaw = rolls[k], pitches[k], yaw[start + k]
        engine._encounter_source.yaw_rad = yaw[start + k]
        if levels[k] is None:
            return
        while levels[first] is None:  # a level, once found, stays: the samples before it are skipped
            first += 1
        times = ts[first:last]
        about_mean = [r - lv for r, lv in zip(rolls[first:last], levels[first:last], strict=True)]
        period.add_many(times, about_mean)
        coupling.add_many(times, about_mean, pitches[first:last])

    position, mark = 0, 0
    while True:
        upcoming = marks[mark] if mark < len(marks) else count
        if due is not None and due < upcoming:
            upcoming = due
        if upcoming >= count:
            break
        quiet(position, upcoming)
        i, t = upcoming, ts[upcoming]
        for slow in input_at.get(i, ()):
            feed_input(engine, *slow)
        changed = gate.changed  # a change pending at this sample is checked at its end, as in _add
        if i in restart_at:  # a gap: as in RollMonitor._add
            engine._restart_cycles(t)
        gate.sample(t)
        if due == i:
            seaway.estimate()
            engine._on_seaway_estimate(t)
            due = seaway.add_many(t_arr, roll_arr, pitch_arr, heave_arr, i + 1)
        engine._roll, engine._pitch, engine._yaw = rolls[i], pitches[i], yaw[start + i]
        engine._encounter_source.yaw_rad = yaw[start + i]
        level = levels[i]
        if level is not None:
            period.add(t, rolls[i] - level)
            coupling.add(t, rolls[i] - level, pitches[i])
        hc = roll_at.get(i)
        if hc is not None:
            engine._on_roll_half_cycle(hc)
        pitch_hc = pitch_at.get(i)
        if pitch_hc is not None:
            engine._pitch_te.add(pitch_hc, engine.config.estimation.outlier_sigma)
        if pitch_hc is not None or changed:
            engine._evaluate(t)
        position = i + 1
        while mark < len(marks) and marks[mark] <= i:
            mark += 1
    quiet(position, count)
