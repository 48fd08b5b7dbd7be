"""Offline replay: bag records into the engine, exactly as the node feeds it live.

Degrees in the messages become radians in `core.inputs.feed_input`, which the node uses too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from roll_monitor.io import mcap_reader as bag
from roll_monitor.io.mcap_reader import read_bag
from roll_monitor.io.records import (
    HeadingRecord,
    ImuBatch,
    ImuRecord,
    ImuSpan,
    SpeedRecord,
    WaveDirectionRecord,
    WavePeriodRecord,
)
from roll_monitor.core.monitor import RollMonitor
from roll_monitor.core.alerts import Alert, AlertKind
from roll_monitor.core.inputs import feed_input, rejection_summary
from roll_monitor.core.results import LEVEL_NAMES, Snapshot


@dataclass
class Replay:
    """What one replay produced: the final snapshot, every event, and what went wrong.
    `start_s`, `end_s`: the accepted timeline (`accepted_timeline`)."""

    snapshot: Snapshot
    events: list[Alert]
    start_s: float | None
    end_s: float | None
    imu_messages: int
    problems: list[str] = field(default_factory=list)


SLOW_INPUTS = {
    SpeedRecord: ("speed", "speed_mps"),
    HeadingRecord: ("heading", "heading_deg"),
    WavePeriodRecord: ("wave_period", "period_s"),
    WaveDirectionRecord: ("wave_direction", "from_deg"),
}  # record type -> (core.inputs.feed_input name, the record's field in the message's unit)
MERGED_SAMPLES = 4096  # IMU samples per add_imu_batch call, the slow inputs between them passed along


def feed(engine: RollMonitor, record) -> None:
    """Hand one bag record (or ImuBatch) to the engine: IMU fields as the node gives them, the slow
    inputs through `core.inputs.feed_input`, the mapping the node uses too."""
    if isinstance(record, ImuBatch):
        engine.add_imu_batch(
            record.t_s,
            record.orientation,
            record.has_orientation,
            record.angular_velocity,
            record.linear_acceleration,
            record.has_angular_velocity,
            record.has_linear_acceleration,
            attitude=record.attitude,
        )
    elif isinstance(record, ImuRecord):
        engine.add_imu(record.t_s, record.orientation_xyzw, record.angular_velocity, record.linear_acceleration)
    elif type(record) in SLOW_INPUTS:
        name, value = SLOW_INPUTS[type(record)]
        feed_input(engine, name, record.t_s, getattr(record, value))


class _Merged:
    """ImuBatch runs and the slow inputs between them, fed as one `add_imu_batch` call of about
    MERGED_SAMPLES samples: the engine sees the same sequence, with fewer calls."""

    def __init__(self, engine: RollMonitor):
        self.engine = engine
        self.batches: list[ImuBatch] = []
        self.inputs: list[tuple[int, str, float, float]] = []  # (samples before it, name, t_s, value)
        self.samples = 0

    def add(self, record) -> None:
        if isinstance(record, ImuSpan):  # a chunk's IMU rows and the slow inputs between them
            self.inputs.extend((self.samples + rows, *slow) for rows, *slow in record.inputs)
            record = record.batch
        if isinstance(record, ImuBatch):
            self.batches.append(record)
            self.samples += len(record.t_s)
            if self.samples >= MERGED_SAMPLES:
                self.flush()
        elif self.batches and type(record) in SLOW_INPUTS:
            name, value = SLOW_INPUTS[type(record)]
            self.inputs.append((self.samples, name, record.t_s, getattr(record, value)))
        else:  # anything else in its place: after what came before it
            self.flush()
            feed(self.engine, record)

    def flush(self) -> None:
        if not self.batches:
            return
        batches = self.batches
        fields = (
            "t_s",
            "orientation",
            "has_orientation",
            "angular_velocity",
            "linear_acceleration",
            "has_angular_velocity",
            "has_linear_acceleration",
        )  # add_imu_batch's arguments in its order
        joined = [np.concatenate([getattr(b, name) for b in batches]) for name in fields]
        attitude = None
        if all(b.attitude is not None for b in batches):
            attitude = tuple(np.concatenate([b.attitude[k] for b in batches]) for k in (0, 1))
        self.engine.add_imu_batch(*joined, attitude=attitude, inputs=self.inputs)
        self.batches, self.inputs, self.samples = [], [], 0


class _Voyage:
    """Start, end and IMU count over all the bags of one replay."""

    def __init__(self):
        self.start = self.end = None
        self.imu = 0

    def saw(self, record):
        if isinstance(record, ImuSpan):  # its stamps are finite (decoded from integers): any order gives the max
            stamps = [t for _, _, t, _ in record.inputs]
            if len(record.batch.t_s):
                stamps.append(float(record.batch.t_s.max()))
            if not stamps:
                return
            starts_with_input = record.inputs and (record.inputs[0][0] == 0 or not len(record.batch.t_s))
            first = record.inputs[0][2] if starts_with_input else float(record.batch.t_s[0])
            last, self.imu = max(stamps), self.imu + len(record.batch.t_s)
        elif isinstance(record, ImuBatch):
            first, last, self.imu = float(record.t_s[0]), float(record.t_s.max()), self.imu + len(record.t_s)
        else:
            first = last = record.t_s
            self.imu += isinstance(record, ImuRecord)
        if self.start is None:
            self.start = first
        self.end = last if self.end is None else max(self.end, last)


def replay(
    paths,
    parameters: dict,
    topics: dict | None = None,
    progress=None,
    engine: RollMonitor | None = None,
    on_record=None,
    progress_records=None,
) -> Replay:
    """Replay one voyage (one or more bags, in order) through one engine.

    Records reach the engine in file order. Without `on_record`, runs of IMU messages come
    decoded in bulk (`bag.read_batches`) and go to `RollMonitor.add_imu_batch` about
    MERGED_SAMPLES at a time, with the speed, heading and wave records between them passed
    along at their place, so the engine sees the sequence of the per-record path. With
    `on_record(engine, record)`, every record is fed on its own and `on_record` called after it.

    `progress(path)` is called after each file; `progress_records(done, total)` about once
    per MCAP chunk and at the end of each file, with the messages read so far on the replayed
    topics and their total from the file's summary (None when it has none: truncated files).
    """
    engine = engine or RollMonitor(parameters)
    problems: list[str] = []
    events: list[Alert] = []
    voyage = _Voyage()
    for path in paths:
        counter = _Progress(path, topics, progress_records)
        if on_record is None:
            merged = _Merged(engine)
            for record in bag.read_batches(path, topics, problems, on_message=counter.on_message, spans=True):
                voyage.saw(record)
                merged.add(record)
            merged.flush()
        else:
            for record in read_bag(path, topics, problems, on_message=counter.on_message):
                voyage.saw(record)
                feed(engine, record)
                on_record(engine, record)
        counter.finish()
        events.extend(engine.pop_events())
        if progress is not None:
            progress(path)
    snapshot = engine.snapshot()
    start, end = accepted_timeline(snapshot.health)
    if start is None:  # no IMU sample used: the records' own stamps
        start, end = voyage.start, voyage.end
    return Replay(snapshot, events, start, end, voyage.imu, problems)


def accepted_timeline(health) -> tuple[float | None, float | None]:
    """(start, end) of the voyage's accepted timeline, stamps on its first timeline's scale:
    the first and the last IMU sample used, the clock steps the time base followed taken out
    (`timeline_shift_s`), so that a burst of wrong stamps or a clock step shifts neither."""
    if health.first_imu_time_s is None:
        return None, None
    return health.first_imu_time_s, health.last_imu_time_s - health.timeline_shift_s


class _Progress:
    """Counts the messages read on the replayed topics for `progress_records(done, total)`:
    called every `total / chunks` messages (about once per MCAP chunk) and at the end."""

    def __init__(self, path, topics, callback):
        self.callback = callback
        self.done = 0
        self.total, chunks = bag.summary_counts(path, topics) if callback is not None else (None, 0)
        self.every = max(1, self.total // chunks) if self.total and chunks else 4096

    @property
    def on_message(self):
        """The reader's hook, told of the messages read: None (no call per message) without a callback."""
        return self.step if self.callback is not None else None

    def step(self, count: int = 1):
        before, self.done = self.done, self.done + count
        if self.callback is not None and self.done // self.every > before // self.every:
            self.callback(self.done, self.total)

    def finish(self):
        if self.callback is not None:
            self.callback(self.done, self.total)


def _rounded(value, digits=6):
    """JSON number: rounded; None for no estimate and for inf/NaN (Te riding with the waves is inf)."""
    return None if value is None or not math.isfinite(value) else round(float(value), digits)


def _json_inputs(inputs: dict) -> dict:
    """An event's inputs with non-finite numbers written as null (strict JSON)."""
    return {
        key: None if isinstance(value, float) and not math.isfinite(value) else value
        for key, value in (inputs or {}).items()
    }


def _seaway_json(estimate) -> dict | None:
    """The latest seaway window estimate (None before the first window)."""
    if estimate is None:
        return None
    return {
        "natural_period_s": _rounded(estimate.natural_period_s),
        "natural_period_std_s": _rounded(estimate.natural_period_std_s),
        "damping_D": _rounded(estimate.damping),
        "damping_D_std": _rounded(estimate.damping_std),
        "method": estimate.method,
        "coherence": _rounded(estimate.coherence, 3),
        "roll_std_deg": _rounded(None if estimate.roll_std_rad is None else math.degrees(estimate.roll_std_rad), 3),
        "window_s": _rounded(estimate.window_end_s - estimate.window_start_s, 1)
        if estimate.window_start_s is not None
        else None,
        "no_estimate_reason": estimate.no_estimate_reason,
    }


def voyage_times(events, start_s: float) -> list[float]:
    """Each event's time on the voyage's accepted timeline, s from `start_s`: the timeline
    shift in force when it was raised (the re-anchor notices carry it) taken out."""
    shift, times = 0.0, []
    for event in events:
        shift = event.inputs.get("timeline_shift_s", shift) if event.kind is AlertKind.INPUT else shift
        times.append(event.time_s - shift - start_s)
    return times


def rejected_fraction(result: Replay) -> float | None:
    """The fraction of the IMU messages read that the engine did not use."""
    if not result.imu_messages:
        return None
    return max(0, result.imu_messages - result.snapshot.health.samples) / result.imu_messages


def to_json(result: Replay) -> dict:
    """The analyze JSON (docs/bags.md): fields with no estimate are null."""
    snap = result.snapshot
    damping = snap.damping
    stability = snap.stability
    start = result.start_s or 0.0
    health = snap.health
    fraction = rejected_fraction(result)
    return {
        "natural_period_s": _rounded(snap.natural_period_s),
        "natural_period_std_s": _rounded(snap.natural_period_std_s),
        "damped_period_s": _rounded(snap.damped_period_s),
        "period_source": snap.period_source,
        "no_estimate_reason": snap.no_estimate_reason,
        "seaway": _seaway_json(snap.seaway),
        "damping": None
        if damping is None
        else {
            "D": _rounded(damping.D),
            "D_std": _rounded(damping.D_std),
            "D1": _rounded(damping.D1),
            "D2_per_rad": _rounded(damping.D2_per_rad),
            "at_amplitude_deg": _rounded(math.degrees(damping.at_amplitude_rad), 3),
        },
        "gm_m": _rounded(stability.gm_m),
        "gm_std_m": _rounded(stability.gm_std_m),
        "rolling_coefficient": _rounded(stability.rolling_coefficient),
        "rolling_coefficient_source": stability.rolling_coefficient_source,
        "rolling_coefficient_relative_std": _rounded(stability.rolling_coefficient_relative_std),
        "gm_basis": stability.gm_basis,
        "gm_reference_m": _rounded(stability.reference_gm_m),
        "gm_reference_period_s": _rounded(stability.reference_period_s),
        "no_gm_reason": stability.no_gm_reason,
        "cycles_used": snap.cycles_used,
        "encounter_period_s": _rounded(snap.encounter_period_s),
        "encounter_source": snap.encounter_source,
        "wave_periods_from_pitch_s": [_rounded(tw, 3) for tw in snap.wave_periods_from_pitch_s],
        "mean_roll_deg": _rounded(None if snap.mean_roll_rad is None else math.degrees(snap.mean_roll_rad), 3),
        "duration_s": _rounded(None if result.end_s is None else result.end_s - start, 3),
        "imu_messages": result.imu_messages,
        "samples_used": health.samples,
        "rejected_fraction": _rounded(fraction),
        "rejected_reason": rejection_summary(health) if fraction else None,
        "clock_steps": health.reanchors,
        "rejected": {
            "nonfinite": health.rejected_nonfinite,
            "bad_quaternion": health.rejected_bad_quaternion,
            "normalised_quaternion": health.normalised_quaternion,
            "time_backwards": health.rejected_time_backwards,
            "duplicate_stamp": health.rejected_duplicate,
            "time_jump": health.rejected_time_jump,
            "no_attitude": health.rejected_no_attitude,
            "input_values": health.rejected_input_values,
            "gaps": health.gaps,
        },
        "problems": result.problems,
        "events": [
            {
                "time_s": round(t, 3),
                "kind": e.kind.value,
                "level": LEVEL_NAMES.get(e.level, str(e.level)),
                "message": e.message,
                "inputs": _json_inputs(e.inputs),
            }
            for e, t in zip(result.events, voyage_times(result.events, start), strict=True)
        ],
    }
