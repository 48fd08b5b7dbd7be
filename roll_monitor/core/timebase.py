"""The IMU time base: which stamps belong to the voyage's timeline, and when the timeline moves.

An IMU driver that restarts before its clock syncs stamps a burst of samples in 1970; a GPS
week roll-over or a bad leap-second table puts a burst a day or an hour off; a real clock step
(a driver restart after sync, a gap of minutes in a recording) moves the timeline for good. The
engine must keep the good data on both sides of a burst, follow a real step, and never lock
onto a burst so that every correct stamp after it is rejected.

The rule (a two-timeline vote, the majority of recent stamps):

- A stamp within `max_step_s` after the last accepted one continues the timeline: accepted.
- Any other stamp (behind the last one, or further ahead) is held against a *candidate*
  timeline, which it starts or continues (continuing means: after the candidate's last stamp
  by at most `max_step_s`). It is rejected and counted, with its offset from the timeline.
- As many accepted samples on the current timeline as the candidate holds discard the
  candidate: a burst that ends costs only its own samples, and two sources interleaved at the
  same rate never move the timeline (the one in use is the tie-breaker).
- A candidate that has collected `confirm_samples` stamps spanning at least `confirm_s`, more
  than the current timeline received meanwhile, becomes the timeline (`REANCHORED`): the
  engine drops what is stamped on the old one. A burst shorter than `confirm_s` never moves
  the timeline; a longer one is followed and left again, each change costing `confirm_s` of
  samples; a real step costs `confirm_s` once.

The direction and size of a step do not matter: 1970, 2038, a day ahead or an hour behind
are decided alike. It reads no clock: the replay has none, and the node must decide as the
replay does; the node's receive clock referees only whether samples are being used at all
(the inputs status turns ERROR when none was used for node.imu_timeout_s). docs/timebase.md.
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
    # A longer forward step must be confirmed like a step back (a real gap that long loses confirm_s).
    max_step_s: float = 60.0
    confirm_samples: int = 10
    # Longer than a driver-restart burst (about 1 s), shorter than node.imu_timeout_s (2 s by
    # default), so that a followed clock step never reads as a blind monitor.
    confirm_s: float = 1.5

    def __post_init__(self):
        if not (self.max_step_s > 0 and self.confirm_s >= 0 and self.confirm_samples >= 2):
            raise ValueError(f"time base: invalid settings {self}")


class TimeBase:
    """Decides, stamp by stamp, whether an IMU sample is on the voyage's timeline."""

    def __init__(self, config: TimeBaseConfig = TimeBaseConfig()):
        self.config = config
        self.last_s: float | None = None  # last accepted stamp
        self.offset_s: float | None = None  # last rejected stamp minus the timeline's last stamp
        self.step_s: float | None = None  # at REANCHORED: the new timeline's first stamp minus the old one's last
        # The candidate timeline's first and last stamps, meaningful while _candidate_count > 0.
        self._candidate_first = 0.0
        self._candidate_last = 0.0
        self._candidate_count = 0
        self._timeline_since = 0  # samples accepted on the timeline since the candidate started

    def continues(self, t_s: float) -> bool:
        """True when `accept(t_s)` would be ACCEPTED (t_s finite)."""
        return self.last_s is None or 0.0 < t_s - self.last_s <= self.config.max_step_s

    def accept_run(self, last_s: float, count: int) -> None:
        """`accept` of `count` stamps that each continue the timeline (ACCEPTED), the last `last_s`."""
        self.last_s = float(last_s)
        if self._candidate_count:
            if self._timeline_since + count >= self._candidate_count:
                self._timeline_since, self._candidate_count = self._candidate_count, 0
            else:
                self._timeline_since += count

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
            if self._candidate_count:
                self._timeline_since += 1
                if self._timeline_since >= self._candidate_count:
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
            self._candidate_count, self._timeline_since = 1, 0
        if (
            self._candidate_count >= self.config.confirm_samples
            and self._candidate_last - self._candidate_first >= self.config.confirm_s
        ):
            self.step_s = self._candidate_first - last
            self.last_s = float(t_s)
            self._candidate_count = 0
            return Stamp.REANCHORED
        return Stamp.BEHIND if step < 0.0 else Stamp.AHEAD

    def _continues_candidate(self, t_s: float) -> bool:
        return self._candidate_count > 0 and 0.0 < t_s - self._candidate_last <= self.config.max_step_s
