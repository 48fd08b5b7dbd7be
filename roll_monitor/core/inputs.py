"""Inputs to the engine: the facts about the incoming messages that the node and the replay share,
and the engine's gate for them (time base, validation, freshness: `InputGate`).

REP-145 (ROS Enhancement Proposal 145, "Conventions for IMU Sensor Drivers"): a sensor_msgs/Imu
field the sensor does not provide has element 0 of its covariance matrix set to -1.

Speed over ground from a geometry_msgs/TwistStamped: the magnitude of the horizontal velocity,
V = sqrt(vx^2 + vy^2), m/s (REP-103 body frame: x forward, y to port).
"""
from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np

from roll_monitor.core.results import InputHealth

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


MAX_FORWARD_JUMP_S = 86400.0  # a stamp a day ahead of the last is corrupt, not a gap
REANCHOR_AFTER = 50  # consecutive backward stamps that mean the clock itself was reset


class InputGate:
    """The engine's time base, input validation and freshness.

    Time comes only from the samples' stamps: `last_t` is the latest accepted IMU stamp, `now`
    the latest stamp on any input (or the node's clock, `advance`). A stamp that is not finite,
    a day ahead, a duplicate or behind the last is rejected and counted; REANCHOR_AFTER backward
    stamps in a row are a clock reset, and the gate follows the new time line (`on_reanchor`
    lets the engine drop what it stamped on the old one). Rejections are reported through
    `notice` at the 1st, 10th, 100th, ... so a storm of bad samples cannot flood the log.
    Speed, heading and wave values are kept with their stamp and are used only while younger
    than `timeout_s`.
    """

    def __init__(self, notice, on_reanchor):
        self.health = asdict(InputHealth())  # mutable counters; snapshots get a frozen copy
        self.last_t: float | None = None
        self.now: float | None = None
        self.backwards = 0  # consecutive samples stamped before the last one
        self.values: dict[str, tuple[float, float]] = {}  # name -> (stamp, value), SI
        self.changed = False  # a speed/heading/wave change not yet evaluated
        self._notice = notice  # (time, message) -> None
        self._on_reanchor = on_reanchor

    def frozen_health(self) -> InputHealth:
        return InputHealth(**self.health)

    def count(self, **increments) -> None:
        for key, value in increments.items():
            self.health[key] += value

    def reject(self, counter: str, message: str) -> None:
        """Count a rejected input; report it at the 1st, 10th, 100th, ... time."""
        self.health[counter] += 1
        count = self.health[counter]
        if math.log10(count).is_integer():
            self._notice(self.last_t, f"{count} {message}")

    def reject_nonfinite(self) -> None:
        self.reject("rejected_nonfinite", "sample(s) with a non-finite stamp or value rejected")

    def accept_time(self, t_s) -> bool:
        """True for an IMU stamp the engine takes (see the class docstring for the rest)."""
        if not isinstance(t_s, (int, float)) or not math.isfinite(t_s):
            self.reject_nonfinite()
            return False
        last = self.last_t
        if last is not None and t_s - last > MAX_FORWARD_JUMP_S:
            self.reject("rejected_time_jump", f"sample(s) stamped more than {MAX_FORWARD_JUMP_S:.0f} s ahead rejected")
            return False
        if last is not None and t_s <= last:
            if t_s == last:
                self.count(rejected_duplicate=1)
                return False
            self.backwards += 1
            if self.backwards < REANCHOR_AFTER:
                self.count(rejected_time_backwards=1)
                if self.backwards == 1:
                    self._notice(last, f"time went backwards by {last - t_s:.3g} s; sample rejected")
                return False
            # a clock reset (or one absurd stamp before): follow the new time line from this sample
            self._notice(t_s, f"{REANCHOR_AFTER} samples in a row behind the last stamp: clock re-anchored")
            self.last_t = self.now = None
            self.values.clear()
            self._on_reanchor()
        self.backwards = 0
        return True

    def takes_fast(self, t_s: float) -> bool:
        """A finite stamp after the last and less than a day ahead: `accept_time`'s fast path
        (batches), which then only resets the backward count."""
        last = self.last_t
        if last is None or last < t_s <= last + MAX_FORWARD_JUMP_S:
            self.backwards = 0
            return True
        return False

    def sample(self, t: float) -> None:
        """An accepted IMU sample at `t`: the rate (exponential average), the time base, the count."""
        health = self.health
        rate = health["imu_rate_hz"]
        if self.last_t is not None:
            instant = 1.0 / (t - self.last_t)
            rate = instant if rate is None else rate + 0.01 * (instant - rate)
        self.last_t = t
        self.now = t if self.now is None else max(self.now, t)
        health["samples"] += 1
        health["imu_rate_hz"], health["last_imu_time_s"] = rate, t

    def advance(self, now_s: float | None) -> None:
        """The node's clock: lets inputs go stale without new samples."""
        if now_s is not None and math.isfinite(now_s):
            self.now = now_s if self.now is None else max(self.now, now_s)

    def valid(self, t_s, value, name: str, low: float, high: float, unit: str) -> bool:
        """A finite stamp and a value in [low, high] (SI); the message shows `unit` (deg for angles)."""
        ok = all(isinstance(v, (int, float)) and math.isfinite(v) for v in (t_s, value)) and low <= value <= high
        if not ok:
            to_unit = math.degrees if unit == "deg" else float
            last = f"{to_unit(value):.6g} {unit}" if isinstance(value, (int, float)) else repr(value)
            self.reject("rejected_input_values", f"{name} value(s) rejected (last {last}, expected "
                        f"{to_unit(low):g} to {to_unit(high):g} {unit})")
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
