"""The IMU time base: which stamps belong to the voyage's timeline, and when the timeline moves.

An IMU driver that restarts before its clock syncs stamps a burst of samples in 1970; a GPS
week roll-over or a bad leap-second table puts a burst a day or an hour off; a real clock step
(a driver restart after sync, a gap of hours in a recording) moves the timeline for good. The
engine must keep the good data on both sides of a burst, follow a real step, and never lock
onto a burst so that every correct stamp after it is rejected.

The rule (a two-timeline vote):

- A stamp within `max_step_s` after the last accepted one continues the timeline: accepted.
- Any other stamp (behind the last one, or further ahead) is held against a *candidate*
  timeline, which it starts or continues (continuing means: after the candidate's last stamp
  by at most `max_step_s`). It is rejected and counted, with its offset from the timeline.
- One accepted sample on the current timeline discards the candidate: a burst that ends
  costs only its own samples.
- A candidate that has collected `confirm_samples` stamps spanning at least `confirm_s`,
  with no sample on the current timeline meanwhile, becomes the timeline (`REANCHORED`):
  the engine drops what is stamped on the old one. A burst shorter than that never moves
  the timeline; a real step costs at most `confirm_s` of samples (and `confirm_samples`).

This is the majority of recent stamps with the current timeline as the tie-breaker. It reads
no clock: in the node, the stamps alone decide, and the node's receive clock only reports
how long no sample has been used (the inputs status).
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass


class Stamp(enum.Enum):
    ACCEPTED = "accepted"
    REANCHORED = "reanchored"  # accepted, on a new timeline: drop what is stamped on the old one
    DUPLICATE = "duplicate"  # equal to the last accepted stamp
    BEHIND = "behind"  # before the timeline's last stamp
    AHEAD = "ahead"  # more than max_step_s after it
    NONFINITE = "nonfinite"


@dataclass(frozen=True)
class TimeBaseConfig:
    max_step_s: float = 60.0  # a longer forward step must be confirmed like a step back
    confirm_samples: int = 25
    confirm_s: float = 2.0

    def __post_init__(self):
        if not (self.max_step_s > 0 and self.confirm_s >= 0 and self.confirm_samples >= 2):
            raise ValueError(f"time base: invalid settings {self}")


class TimeBase:
    """Decides, stamp by stamp, whether an IMU sample is on the voyage's timeline."""

    def __init__(self, config: TimeBaseConfig = TimeBaseConfig()):
        self.config = config
        self.last_s: float | None = None  # last accepted stamp
        self.offset_s: float | None = None  # last rejected stamp minus the timeline's last stamp
        self._candidate_first: float | None = None
        self._candidate_last: float | None = None
        self._candidate_count = 0

    def accept(self, t_s: float) -> Stamp:
        if not isinstance(t_s, (int, float)) or not math.isfinite(t_s):
            return Stamp.NONFINITE
        last = self.last_s
        if last is None:
            self.last_s = float(t_s)
            return Stamp.ACCEPTED
        step = t_s - last
        if 0.0 < step <= self.config.max_step_s:
            self.last_s = float(t_s)
            self._candidate_count = 0
            return Stamp.ACCEPTED
        if step == 0.0:
            return Stamp.DUPLICATE
        self.offset_s = float(step)
        if self._continues_candidate(t_s):
            self._candidate_last = float(t_s)
            self._candidate_count += 1
        else:
            self._candidate_first = self._candidate_last = float(t_s)
            self._candidate_count = 1
        if (self._candidate_count >= self.config.confirm_samples
                and self._candidate_last - self._candidate_first >= self.config.confirm_s):
            self.last_s = float(t_s)
            self._candidate_count = 0
            return Stamp.REANCHORED
        return Stamp.BEHIND if step < 0.0 else Stamp.AHEAD

    def _continues_candidate(self, t_s: float) -> bool:
        return (self._candidate_count > 0
                and 0.0 < t_s - self._candidate_last <= self.config.max_step_s)
