"""Online half-cycle detector for an oscillating angle (roll or pitch), O(1) per sample.

A half cycle runs from one crossing of the mean level to the next; it holds the extreme
between them. The detector:

- tracks the mean level (static list/heel, drifting slowly) from the turning points of a
  zig-zag detector, which needs no level: four successive extremes P1..P4 of a
  decaying oscillation give the equilibrium (P1 + 3 P2 + 3 P3 + P4)/8
  (the decay cancels), smoothed over successive turning points;
- counts a crossing only when the signal goes from beyond +h to beyond −h about the level
  (Schmitt trigger). h is sized from the measured noise: the deviation of each sample from
  the chord of its neighbours has variance 1.5 σ² for white noise σ, and h = 6 σ, so noise
  cannot create crossings;
- interpolates crossing times linearly between samples (the mean of the first and last
  crossing inside one trigger transition, so noise at the crossing does not bias it) and
  refines each extreme with the parabola through its sample and its two neighbours;
- uses the stamps, so uneven rates and dropped samples are fine; a gap longer than
  `max_gap_s` (0 = auto: a tenth of the last half period, at least 10 sample intervals)
  restarts the cycle sequence instead of bridging it.

No constant assumes a scale: every time is the signal's own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

NOISE_HYSTERESIS = 6.0  # h = 6 σ
CHORD_TO_SIGMA = 1.0 / (math.sqrt(1.5) * math.sqrt(2.0 / math.pi))  # E|r| = σ √1.5 √(2/π)
NOISE_EMA = 0.01  # per-sample weight of the noise estimate
LEVEL_EMA = 0.5  # per-turning-point weight of the level estimate (smooths irregular roll)
MIN_HYSTERESIS = 1e-6  # rad; only matters for noise-free synthetic data
HYSTERESIS_PER_NOISE = NOISE_HYSTERESIS * CHORD_TO_SIGMA  # h per unit of the mean |chord deviation|


@dataclass(frozen=True)
class HalfCycle:
    """The signal between two successive level crossings."""

    t_start: float  # crossing that opens it, s
    t_end: float  # crossing that closes it, s
    t_extreme: float  # time of the refined extreme, s
    extreme: float  # signed extreme about the level, rad
    level: float  # mean level when the half cycle closes, rad
    sequence: int  # increments when a gap restarts the sequence

    @property
    def amplitude(self) -> float:
        return abs(self.extreme)

    @property
    def duration(self) -> float:
        return self.t_end - self.t_start


def parabolic_vertex(t0, x0, t1, x1, t2, x2) -> tuple[float, float]:
    """Vertex of the parabola through three points (uneven spacing allowed); (t1, x1) if degenerate."""
    d0, d2 = t0 - t1, t2 - t1
    denom = d0 * d2 * (d0 - d2)
    if denom == 0.0:
        return t1, x1
    a = (d2 * (x0 - x1) - d0 * (x2 - x1)) / denom
    b = (d0 * d0 * (x2 - x1) - d2 * d2 * (x0 - x1)) / denom
    if a == 0.0:
        return t1, x1
    dt = -b / (2.0 * a)
    if not min(d0, d2) <= dt <= max(d0, d2):
        return t1, x1
    return t1 + dt, x1 + b * dt / 2.0


def level_from_extremes(extremes) -> float | None:
    """Equilibrium of a decaying oscillation from its last 2 to 4 successive extremes.

    With E_n = L + A(−r)^n: (E1 + E2)/2 leaves A(1−r)/2, (E1 + 2E2 + E3)/4 leaves A(1−r)²/4
    and (E1 + 3E2 + 3E3 + E4)/8 leaves A(1−r)³/8 (binomial weights cancel the decay).
    """
    weights = {2: (1, 1), 3: (1, 2, 1), 4: (1, 3, 3, 1)}.get(len(extremes))
    if weights is None:
        return None
    return sum(w * e for w, e in zip(weights, extremes, strict=True)) / sum(weights)


class CycleDetector:
    """The detector's state, and `update(t, x)`: a HalfCycle when one completes, else None.

    `update` is the reference, written to be read. The engine runs the same steps through
    `cycles_batch` (`update_many`, `update_one`), compiled where it was built, which the tests
    hold to this one bit for bit."""

    def __init__(self, max_gap_s: float = 0.0):
        self.max_gap_s = max_gap_s
        self.sequence = 0
        self.noise_abs: float | None = None  # EMA of |chord deviation|
        self.dt_ema: float | None = None
        self.level: float | None = None
        self.last_half_period: float | None = None
        self._prev: tuple[float, float] | None = None  # the last two samples (t, x)
        self._prev2: tuple[float, float] | None = None
        self._zig: list[float] | None = None  # zig-zag: [direction, t_ext, x_ext, running min, running max]
        self._turns: list[float] = []  # last four turning-point values
        self._restart()

    # --- state -----------------------------------------------------------------
    def _restart(self):
        self.state = 0  # +1 above level + h, −1 below level − h, 0 unknown
        self._t_open: float | None = None  # crossing that opened the current half cycle
        # first and last level crossing inside the current trigger transition (both or neither)
        self._cross_first: float | None = None
        self._cross_last: float | None = None
        self._ext: list[float | bool] | None = None  # [|dev|, t, x, t_prev, x_prev, waiting_for_next, t_next, x_next]

    @property
    def hysteresis(self) -> float:
        noise = self.noise_abs
        return MIN_HYSTERESIS if noise is None else max(HYSTERESIS_PER_NOISE * noise, MIN_HYSTERESIS)

    def gap_limit(self) -> float:
        if self.max_gap_s > 0:
            return self.max_gap_s
        limit = 10.0 * (self.dt_ema or 0.0)
        if self.last_half_period:
            limit = max(limit, 0.1 * self.last_half_period)
        return limit if limit > 0 else math.inf

    def restart(self):
        """Start a new cycle sequence (after a gap or a clock reset); keep level and noise."""
        self.sequence += 1
        self._restart()
        self._zig = None
        self._turns.clear()  # extremes across a gap are not successive
        self._prev = self._prev2 = None

    # --- per sample ------------------------------------------------------------
    def update(self, t: float, x: float) -> HalfCycle | None:
        # The usual case of gap_limit, the dt average and the noise update are written out here
        # rather than called, as cycles_batch writes them.
        prev = self._prev
        if prev is not None:
            dt = t - prev[0]
            ema = self.dt_ema
            if self.max_gap_s > 0 or ema is None or self.last_half_period is None:
                limit = self.gap_limit()
            else:
                limit = max(10.0 * ema, 0.1 * self.last_half_period)
            if dt > limit or dt <= 0:
                self.restart()
                prev = None
            else:
                self.dt_ema = dt if ema is None else ema + 0.05 * (min(dt, 3 * ema) - ema)
                prev2 = self._prev2
                if prev2 is not None:  # noise: deviation of prev from the chord prev2 -> (t, x)
                    t0, x0 = prev2
                    r = abs(prev[1] - (x0 + (x - x0) * (prev[0] - t0) / (t - t0)))
                    noise = self.noise_abs
                    # an EMA that clips single jumps, so one spike does not inflate the band
                    self.noise_abs = r if noise is None else noise + NOISE_EMA * (min(r, 10 * noise + 1e-12) - noise)
        h = self.hysteresis
        self._update_zigzag(t, x, h)
        level = self.level
        result = self._update_trigger(t, x, h, prev, level) if level is not None else None
        self._prev2, self._prev = prev, (t, x)
        return result

    def _update_zigzag(self, t, x, h):
        if self._zig is None:
            self._zig = [0, t, x, x, x]  # direction, t_ext, x_ext, running min, running max
            return
        zig = self._zig
        if zig[0] == 0:  # direction not known yet: wait for a move of h either way
            zig[3], zig[4] = min(zig[3], x), max(zig[4], x)
            if x - zig[3] > h:
                zig[:3] = [1, t, x]
                self._turn(zig[3])
            elif zig[4] - x > h:
                zig[:3] = [-1, t, x]
                self._turn(zig[4])
            return
        if (x - zig[2]) * zig[0] >= 0:
            zig[1], zig[2] = t, x
        elif abs(x - zig[2]) > h:
            self._turn(zig[2])
            zig[:3] = [-zig[0], t, x]

    def _turn(self, value):
        turns = self._turns
        turns.append(value)
        if len(turns) > 4:
            turns.pop(0)
        estimate = level_from_extremes(turns)
        if estimate is None:
            return
        if self.level is None:
            self.level = estimate
        elif len(turns) == 4:  # the 2- and 3-point estimates only start a level, never move one
            self.level += LEVEL_EMA * (estimate - self.level)

    def _update_trigger(self, t, x, h, prev, level: float):
        state = self.state
        dev = x - level
        result = None
        if state != 0 and prev is not None:
            prev_dev = prev[1] - level
            if (prev_dev * state > 0) and (dev * state <= 0):  # crossed the level towards the other side
                tc = prev[0] + (t - prev[0]) * prev_dev / (prev_dev - dev) if prev_dev != dev else t
                if self._cross_first is None:
                    self._cross_first = tc
                self._cross_last = tc
            elif dev * state > h:  # back on our side: that was noise
                self._cross_first = self._cross_last = None
        if dev * state < -h or (state == 0 and abs(dev) > h):
            first, last = self._cross_first, self._cross_last
            if state != 0 and first is not None and last is not None:
                t_cross = 0.5 * (first + last)
                result = self._close(t_cross, level)
                self._t_open = t_cross
            self.state = 1 if dev > 0 else -1
            self._cross_first = self._cross_last = None
            self._ext = None
        self._track_extreme(t, x, dev, prev)
        return result

    def _track_extreme(self, t, x, dev, prev):
        ext = self._ext
        if ext is not None and ext[5]:  # the sample after the running extreme: refine now
            ext[5] = False
            ext[6], ext[7] = t, x
        if self.state != 0 and dev * self.state > 0 and (ext is None or abs(dev) > ext[0]):
            tp, xp = prev if prev is not None else (t, x)
            self._ext = [abs(dev), t, x, tp, xp, True, t, x]

    def _close(self, t_cross: float, level: float) -> HalfCycle | None:
        ext, t_open = self._ext, self._t_open
        if t_open is None or ext is None:
            return None
        self.last_half_period = t_cross - t_open
        _, t1, x1, t0, x0, waiting, t2, x2 = ext
        te, xe = (t1, x1) if waiting or t0 == t1 else parabolic_vertex(t0, x0, t1, x1, t2, x2)
        return HalfCycle(
            t_start=t_open, t_end=t_cross, t_extreme=te, extreme=xe - level, level=level, sequence=self.sequence
        )
