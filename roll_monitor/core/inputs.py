"""Inputs to the engine: the facts about the incoming messages that the node and the replay share,
and the engine's gate for them (time base, validation, freshness: `InputGate`).

REP-145 (ROS Enhancement Proposal 145, "Conventions for IMU Sensor Drivers"): a sensor_msgs/Imu
field the sensor does not provide has element 0 of its covariance matrix set to -1.

Speed over ground from a geometry_msgs/TwistStamped: the magnitude of the horizontal velocity,
V = sqrt(vx^2 + vy^2), m/s (REP-103 body frame: x forward, y to port).
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from dataclasses import asdict

import numpy as np

from roll_monitor.core.results import InputHealth
from roll_monitor.core.timebase import Stamp, TimeBase, TimeBaseConfig

# The engine's inputs and the ROS topic each comes on by default (relative: in the node's
# namespace), shared by the node's topics.* parameters and the bag reader.
TOPIC_DEFAULTS = {
    "imu": "imu/data",  # sensor_msgs/Imu, REP-103 FLU body frame
    "speed": "speed",  # geometry_msgs/TwistStamped
    "heading": "heading",  # std_msgs/Float64, deg true
    "wave_period": "wave/period",  # std_msgs/Float64, s
    "wave_direction": "wave/direction",  # std_msgs/Float64, deg true (waves come from)
}

NOT_PROVIDED = -1.0  # REP-145: covariance[0] of a field the sensor does not provide


def provided(covariance0: float) -> bool:
    """True unless covariance[0] marks the field as not provided (REP-145: -1)."""
    return covariance0 != NOT_PROVIDED


def provided_array(covariance0: np.ndarray) -> np.ndarray:
    """`provided` for many messages at once: a bool array, True where covariance[0] != -1."""
    return np.asarray(covariance0, float) != NOT_PROVIDED


def speed_from_twist(linear_x: float, linear_y: float) -> float:
    """Speed, m/s, from a twist's linear velocity: |(x, y)| (the vertical part is not speed)."""
    return math.hypot(linear_x, linear_y)


def feed_input(engine, name: str, t_s: float, value: float) -> None:
    """The one mapping from a slow input message to the engine, for the node and the replay alike:
    `name` is a TOPIC_DEFAULTS key other than "imu", `value` in the message's unit (speed m/s,
    heading deg true, wave period s, wave direction deg true the waves come from); angles
    become radians here."""
    if name == "speed":
        engine.set_speed(t_s, value)
    elif name == "heading":
        engine.set_heading(t_s, math.radians(value))
    elif name == "wave_period":
        engine.set_wave_period(t_s, value)
    elif name == "wave_direction":
        engine.set_wave_direction(t_s, math.radians(value))
    else:
        raise ValueError(f"{name}: not a slow input ({', '.join(k for k in TOPIC_DEFAULTS if k != 'imu')})")


RATE_WINDOW_S = 1.0  # imu_rate_hz: the accepted stamps of the last second ...
RATE_WINDOW_SAMPLES = 4096  # ... at most this many (a flood cannot grow the window)
OFF_TIMELINE_NOTICE_S = 10.0  # a run of stamps off the timeline is noticed at most this often (timeline time)
IMU_REJECTIONS = (
    "rejected_nonfinite",
    "rejected_bad_quaternion",
    "rejected_time_backwards",
    "rejected_duplicate",
    "rejected_time_jump",
    "rejected_no_attitude",
)


REJECTION_CAUSES = {
    "rejected_nonfinite": "NaN/infinite stamps or values",
    "rejected_bad_quaternion": "zero or NaN quaternions",
    "rejected_time_backwards": "stamps {offset} s behind the timeline",
    "rejected_duplicate": "duplicate stamps",
    "rejected_time_jump": "stamps {offset} s ahead of the timeline",
    "rejected_no_attitude": "neither orientation nor gyro + accelerometer",
}


def seconds_text(value_s: float) -> str:
    """A time offset for people: 0.3, 42, 3,600, 86,400, then 1.7e9."""
    value_s = abs(value_s)
    if value_s >= 1e6:
        mantissa, exponent = f"{value_s:.1e}".split("e")
        return f"{mantissa}e{int(exponent)}"
    return f"{value_s:,.0f}" if value_s >= 10 else f"{value_s:.2g}"


def rejection_summary(health, run: bool = False) -> str | None:
    """Say why IMU samples were rejected, e.g. "2,431 samples rejected: stamps 1.7e9 s behind the timeline":
    the samples rejected (over the voyage, or with `run` since the last one used) and their main cause."""
    if run:
        count, cause = health.unused_run, health.unused_run_cause
    else:
        counts = {counter: getattr(health, counter) for counter in IMU_REJECTIONS}
        count, cause = sum(counts.values()), max(counts, key=counts.__getitem__)
    if not count or cause is None:
        return None
    # the offset of a stamp of that cause: with stamps both behind and ahead, the last rejected may be the other
    offset_s = {"rejected_time_backwards": health.time_behind_s, "rejected_time_jump": health.time_ahead_s}.get(cause)
    offset = seconds_text(offset_s) if offset_s is not None else "?"
    return f"{count:,} samples rejected: " + REJECTION_CAUSES[cause].format(offset=offset)


class InputGate:
    """The engine's time base, input validation and freshness.

    Time comes only from the samples' stamps: `last_t` is the latest accepted IMU stamp, `now`
    the latest stamp on any input (or the node's clock, `advance`). Which stamps are on the
    voyage's timeline is `timebase.TimeBase`'s vote: a stamp that is not finite, a duplicate,
    behind the timeline or too far ahead of it is rejected and counted (with its offset from
    the timeline, `time_offset_s`); a run of stamps that forms a timeline of its own for
    `confirm_s` is a clock step, and the gate follows it (`on_reanchor` lets the engine drop
    what it stamped on the old one; the notice carries the step in its inputs). The voyage's
    accepted timeline is the stamps with the steps taken out: `stamp - timeline_shift_s`
    (the first timeline's scale; each new one continues the old one a sample interval later).
    Rejections are reported through `notice` at the 1st, 10th, 100th, ... of each kind, and
    at the start of a run of stamps off the timeline, so a storm of bad samples cannot flood
    the log. `unused_run` counts the IMU samples rejected since the last one used, by cause.
    Speed, heading and wave values are kept with their stamp and are used only while younger
    than `timeout_s`.
    """

    def __init__(self, notice, on_reanchor, timebase: TimeBaseConfig | None = None):
        self.health = asdict(InputHealth())  # mutable counters; snapshots get a frozen copy
        self.last_t: float | None = None
        self.now: float | None = None
        self.values: dict[str, tuple[float, float]] = {}  # name -> (stamp, value), SI
        self.changed = False  # a speed/heading/wave change not yet evaluated
        self._notice = notice  # (time, message, inputs=None) -> None
        self._on_reanchor = on_reanchor
        self._base = TimeBase(TimeBaseConfig() if timebase is None else timebase)
        self._run: dict[str, int] = {}  # rejected_* counter -> IMU samples rejected since the last used one
        self._off_noticed_at: float | None = None  # timeline time of the last off-timeline run notice
        self._window: deque[float] = deque(maxlen=RATE_WINDOW_SAMPLES)

    def frozen_health(self) -> InputHealth:
        run = self._run
        cause = max(run, key=run.__getitem__) if run else None
        return InputHealth(**{**self.health, "unused_run": sum(run.values()), "unused_run_cause": cause})

    def count(self, **increments) -> None:
        for key, value in increments.items():
            self.health[key] += value
            if key in IMU_REJECTIONS:
                self._run[key] = self._run.get(key, 0) + value

    def reject(self, counter: str, message: str) -> None:
        """Count a rejected input; report it at the 1st, 10th, 100th, ... time."""
        self.count(**{counter: 1})
        count = self.health[counter]
        if math.log10(count).is_integer():
            self._notice(self.last_t, f"{count} {message}")

    def reject_nonfinite(self) -> None:
        self.reject("rejected_nonfinite", "sample(s) with a non-finite stamp or value rejected")

    def accept_time(self, t_s) -> bool:
        """True for an IMU stamp the engine takes (see the class docstring for the rest)."""
        verdict = self._base.accept(t_s)
        if verdict is Stamp.ACCEPTED:
            return True
        if verdict is Stamp.NONFINITE:
            self.reject_nonfinite()
        elif verdict is Stamp.DUPLICATE:
            self.count(rejected_duplicate=1)
        elif verdict is Stamp.REANCHORED:
            self._reanchor(t_s)
            return True
        else:
            offset = self._base.offset_s
            assert offset is not None  # the time base sets it with every BEHIND or AHEAD verdict
            self.health["time_offset_s"] = offset
            self.health["time_behind_s" if verdict is Stamp.BEHIND else "time_ahead_s"] = offset
            where = "behind" if verdict is Stamp.BEHIND else "ahead of"
            last_t, noticed_at = self.last_t, self._off_noticed_at
            if (
                not self._run.get("rejected_time_backwards")
                and not self._run.get("rejected_time_jump")
                and (noticed_at is None or last_t is None or abs(last_t - noticed_at) >= OFF_TIMELINE_NOTICE_S)
            ):
                self._off_noticed_at = last_t
                self._notice(
                    self.last_t,
                    f"IMU stamp {seconds_text(offset)} s {where} the timeline: rejected "
                    f"(followed only if such stamps go on for {self._base.config.confirm_s:g} s)",
                )
            self.reject(
                "rejected_time_backwards" if verdict is Stamp.BEHIND else "rejected_time_jump",
                f"IMU stamp(s) off the timeline rejected (last {seconds_text(offset)} s {where} it)",
            )
        return False

    def _reanchor(self, t_s: float) -> None:
        """A clock step confirmed: follow the new timeline from this sample on."""
        health, step = self.health, self._base.step_s
        assert step is not None  # the time base sets it with every REANCHORED verdict
        rate = health["imu_rate_hz"]
        health["timeline_shift_s"] += step - (1.0 / rate if rate else 0.0)
        health["reanchors"] += 1
        self._notice(
            t_s,
            f"IMU clock stepped by {'-' if step < 0 else '+'}{seconds_text(step)} s: "
            f"timeline re-anchored after {sum(self._run.values())} samples rejected",
            {"clock_step_s": step, "timeline_shift_s": health["timeline_shift_s"]},
        )
        self.last_t = self.now = None
        self.values.clear()
        self._window.clear()
        self._on_reanchor()

    def takes_fast(self, t_s: float) -> bool:
        """A finite stamp that continues the timeline: `accept_time`'s fast path (batches)."""
        if self._base.continues(t_s):
            self._base.accept(t_s)
            return True
        return False

    @property
    def max_step_s(self) -> float:
        """The longest step that continues the timeline (`TimeBaseConfig.max_step_s`)."""
        return self._base.config.max_step_s

    def continues(self, t_s: float) -> bool:
        """True when `takes_fast(t_s)` would take the stamp (t_s finite)."""
        return self._base.continues(t_s)

    def take_run(self, stamps: list[float]) -> None:
        """`takes_fast` of each of `stamps`, known to continue the timeline one after the other."""
        self._base.accept_run(stamps[-1], len(stamps))

    def sample_many(self, stamps: list[float], start: int, stop: int) -> None:
        """`sample` of each of stamps[start:stop] (increasing: a run `take_run` took)."""
        if stop - start < 2 or stamps[stop - 1] - stamps[stop - 2] > RATE_WINDOW_S:
            for t in stamps[start:stop]:  # the rate keeps an earlier sample's value: say it as sample() does
                self.sample(t)
            return
        health, window, last = self.health, self._window, stamps[stop - 1]
        # `sample`'s window: the stamps within RATE_WINDOW_S of the last (last - t is monotonic in t,
        # so they are a tail of the run, found by bisection, and the earlier window goes whole)
        first = bisect.bisect_left(stamps, last - RATE_WINDOW_S, start, stop)
        while first > start and not last - stamps[first - 1] > RATE_WINDOW_S:
            first -= 1
        while last - stamps[first] > RATE_WINDOW_S:
            first += 1
        if first > start:
            window.clear()
        window.extend(stamps[max(first, stop - RATE_WINDOW_SAMPLES) : stop])
        while last - window[0] > RATE_WINDOW_S:
            window.popleft()
        health["imu_rate_hz"] = (len(window) - 1) / (last - window[0])  # 2+ samples within the window
        self.last_t = last
        self.now = last if self.now is None else max(self.now, last)
        health["samples"] += stop - start
        health["last_imu_time_s"] = last
        if health["first_imu_time_s"] is None:
            health["first_imu_time_s"] = stamps[start]
        if self._run:
            self._run = {}

    def sample(self, t: float) -> None:
        """An accepted IMU sample at `t`: the rate (accepted stamps over the last RATE_WINDOW_S),
        the time base, the count."""
        health, window = self.health, self._window
        window.append(t)
        while t - window[0] > RATE_WINDOW_S:
            window.popleft()
        if len(window) > 1 and t > window[0]:
            health["imu_rate_hz"] = (len(window) - 1) / (t - window[0])
        self.last_t = t
        self.now = t if self.now is None else max(self.now, t)
        health["samples"] += 1
        health["last_imu_time_s"] = t
        if health["first_imu_time_s"] is None:
            health["first_imu_time_s"] = t
        if self._run:
            self._run = {}

    def advance(self, now_s: float | None) -> None:
        """The node's clock: lets inputs go stale without new samples."""
        if now_s is not None and math.isfinite(now_s):
            self.now = now_s if self.now is None else max(self.now, now_s)

    def valid(self, t_s, value, name: str, low: float, high: float, unit: str) -> bool:
        """A finite stamp and a value in [low, high] (SI); the message shows `unit` (deg for angles)."""
        ok = (
            isinstance(t_s, (int, float))
            and math.isfinite(t_s)
            and isinstance(value, (int, float))
            and math.isfinite(value)
            and low <= value <= high
        )
        if not ok:
            to_unit = math.degrees if unit == "deg" else float
            last = f"{to_unit(value):.6g} {unit}" if isinstance(value, (int, float)) else repr(value)
            self.reject(
                "rejected_input_values",
                f"{name} value(s) rejected (last {last}, expected {to_unit(low):g} to {to_unit(high):g} {unit})",
            )
        return ok

    def store(self, name: str, t_s: float, value: float, **health) -> None:
        """Keep a speed/heading/wave value; it is evaluated at the next IMU sample or output.
        They usually come together: one check for all of them instead of one each, and no
        passing mix of a new speed and an old heading."""
        self.values[name] = (t_s, value)
        self.now = t_s if self.now is None else max(self.now, t_s)
        if health:
            self.health.update(health)
        self.changed = True

    def value(self, name: str, timeout_s: float) -> float | None:
        """The latest value of an input, or None once it is older than `timeout_s`."""
        stamped = self.values.get(name)
        if stamped is None:
            return None
        t, value = stamped
        return value if self.now is None or self.now - t <= timeout_s else None

    @property
    def evaluation_time(self) -> float | None:
        """When a pending input change is checked: the latest IMU stamp (the latches' timeline;
        the node clock in `now` may lead it), or the input's own stamp when there is no IMU."""
        return self.last_t if self.last_t is not None else self.now
