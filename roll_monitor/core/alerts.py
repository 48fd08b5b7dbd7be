"""Alerts: what the engine warns of, as typed values, and the one latch every level goes through.

An `Alert` is raised when the latched level of its `AlertKind` changes (or, for `INPUT`, once per
notice). Every latched kind goes through the same `LevelLatch`: it rises at once (a warning is
never delayed) and falls only once the level with the wider exit thresholds (`hold_level`) has
stayed below it for `clear_hold_s`. The resonance risks pass a clear hold of
`resonance.hold_periods` natural periods and band half-widths widened by `resonance.hysteresis`;
the other kinds pass their own level and no hold, so they follow it both ways at once.
Times are the samples' stamps; nothing here reads a clock.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum

from roll_monitor.core.results import LEVEL_NAMES, OK


class AlertKind(str, Enum):
    """What an alert is about; the value is its name in the analyze JSON, the log and /diagnostics."""

    SYNCHRONOUS_RISK = "synchronous_risk"
    PARAMETRIC_RISK = "parametric_risk"
    PARAMETRIC_ONSET = "parametric_onset"
    LOW_GM = "low_gm"
    GM_LOSS = "gm_loss"
    GM_CHANGE = "gm_change"  # a change of T0 between seaway windows (a sequential test on their σ)
    ROLL_LIMIT = "roll_limit"
    ENCOUNTER_CHECK = "encounter_check"  # Te from the wave input against Te from pitch
    MOUNTING_CHECK = "mounting_check"  # gravity in the body frame against imu.mount_*
    INPUT = "input"  # one-off notices: rejected samples, gaps, clock resets, C calibrated

    @property
    def latched(self) -> bool:
        """True for a kind with a level that holds until it changes; INPUT notices are one-off."""
        return self is not AlertKind.INPUT

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)


LATCHED_KINDS = tuple(kind for kind in AlertKind if kind.latched)
# Kinds whose level clears only after a hold time (resonance.hold_periods): their latch needs ordered stamps.
HELD_KINDS = (AlertKind.SYNCHRONOUS_RISK, AlertKind.PARAMETRIC_RISK)


@dataclass(frozen=True)
class Alert:
    """One alert as analyze and the node report it, with the inputs that raised it."""

    time_s: float
    kind: AlertKind
    level: int  # OK=0, WARN=1, ERROR=2 (the DiagnosticStatus byte values)
    message: str
    inputs: dict = field(default_factory=dict)


class LevelLatch:
    """A level (OK/WARN/ERROR) with hysteresis and a minimum hold time, on sample time stamps.

    `update(t, level, hold_level)`: `level` is the level with the entry thresholds, `hold_level`
    (>= level) the level with the wider exit thresholds. The latch rises to `level` at once
    and falls only when `hold_level` has stayed below the latched level for `clear_hold_s`; it
    then falls to the highest `hold_level` seen meanwhile. Times that are not finite, and with
    `ordered` (a hold time is measured) times that go backwards, are ignored (counted in
    `rejected_times`). Without `ordered` the latch takes evaluations in any time order (the
    engine checks at a half cycle's end, which can lie before the latest sample).
    """

    def __init__(self, clear_hold_s: float = 0.0, ordered: bool = True):
        self.clear_hold_s = clear_hold_s
        self.ordered = ordered
        self.level = OK
        self.rejected_times = 0
        self._last_time: float | None = None
        self._down_since: float | None = None
        self._down_max = OK

    def update(
        self, time_s: float, level: int, hold_level: int | None = None, clear_hold_s: float | None = None
    ) -> int | None:
        """Feed one evaluation; return the new latched level when it changed, else None."""
        if not math.isfinite(time_s) or (self.ordered and self._last_time is not None and time_s < self._last_time):
            self.rejected_times += 1
            return None
        self._last_time = time_s
        hold_level = level if hold_level is None else max(level, hold_level)
        if level > self.level:
            return self._set(level)
        if hold_level >= self.level:
            self._down_since = None
            return None
        if self._down_since is None:
            self._down_since, self._down_max = time_s, hold_level
        self._down_max = max(self._down_max, hold_level)
        clear_hold = self.clear_hold_s if clear_hold_s is None else clear_hold_s
        if time_s - self._down_since >= clear_hold:
            return self._set(self._down_max)
        return None

    def _set(self, level: int) -> int:
        self.level = level
        self._down_since = None
        return level

    def restart_clock(self) -> None:
        """The stamps restarted (clock reset): keep the level, forget the old times."""
        self._last_time = self._down_since = None


Describe = Callable[[int], tuple[str, dict]]  # new level -> (message, inputs), built only on a change


class AlertLatches:
    """One `LevelLatch` per latched AlertKind; `update` returns the Alert of a level change."""

    def __init__(self):
        self.latches = {kind: LevelLatch(ordered=kind in HELD_KINDS) for kind in LATCHED_KINDS}

    def update(
        self,
        kind: AlertKind,
        time_s: float,
        level: int,
        describe: Describe,
        hold_level: int | None = None,
        clear_hold_s: float = 0.0,
    ) -> Alert | None:
        new = self.latches[kind].update(time_s, level, hold_level, clear_hold_s)
        if new is None:
            return None
        message, inputs = describe(new)
        return Alert(time_s, kind, new, message, inputs)

    def level(self, kind: AlertKind) -> int:
        return self.latches[kind].level

    @property
    def levels(self) -> dict[AlertKind, int]:
        return {kind: latch.level for kind, latch in self.latches.items()}

    def restart_clock(self) -> None:
        for latch in self.latches.values():
            latch.restart_clock()


# An alert as key-values (the /diagnostics statuses carry them): `alert_<kind>` = its message,
# `alert_<kind>_level` = its level name; a reader takes kinds and levels from keys, not from text.
ALERT_KEY, ALERT_LEVEL_SUFFIX = "alert_", "_level"


def alert_values(kind: AlertKind, level: int, message: str) -> dict[str, str]:
    return {f"{ALERT_KEY}{kind.value}": message, f"{ALERT_KEY}{kind.value}{ALERT_LEVEL_SUFFIX}": LEVEL_NAMES[level]}


def alerts_in(values: dict) -> dict[AlertKind, tuple[str, str]]:
    """The alerts named in key-values written by `alert_values`: kind -> (level name, message)."""
    kinds = {f"{ALERT_KEY}{kind.value}": kind for kind in AlertKind}
    return {
        kinds[key]: (values.get(f"{key}{ALERT_LEVEL_SUFFIX}", ""), message)
        for key, message in values.items()
        if key in kinds
    }
