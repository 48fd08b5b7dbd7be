"""The seaway source of T0: the engine's samples into the seaway estimator, its window estimates
into the GM-change test.

Per IMU sample the engine gives the stamp, roll, pitch and the heave acceleration: the vertical
component of the specific force in the earth frame less gravity,

    a_heave = (R f)_z - g = -sin θ f_x + sin φ cos θ f_y + cos φ cos θ f_z - g

(f the accelerometer's specific force in the body frame, REP-145: +g upwards at rest; R the
body-to-earth rotation of roll φ and pitch θ; the yaw does not enter the vertical). Samples are
handed to the estimator
in batches of BATCH, so its numpy work is not paid per sample. Every `seaway.update_period_s`
of samples the estimator analyses its window (`SeawayEstimator.estimate`); each estimate goes to
the GM-change test (`GmChangeDetector`), and the last one that gave T0 stays the seaway T0 until
a newer one replaces it. Before each analysis the estimator is told the ship's speed, when fresh:
below g/(4V) no encounter frequency can fold (St. Denis & Pierson 1953), so the heave response
may stand there without a second method (`SeawayEstimator.set_encounter`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from roll_monitor.core.config import SeawaySettings
from roll_monitor.core.estimation.gm_change import GmChange, GmChangeDetector
from roll_monitor.core.results import Damping

if TYPE_CHECKING:
    from roll_monitor.core.estimation.seaway import SeawayConfig, SeawayEstimate, SeawayEstimator

G = 9.80665  # standard gravity, m/s²
BATCH = 256  # samples per hand-over to the estimator: 2.6 s at 100 Hz, 26 s at 10 Hz, against 60 s between estimates
MIN_DURATION_FRACTION = 0.6  # an estimate needs this share of the window (18 of 30 min)


def heave_acceleration(roll_rad: float, pitch_rad: float, specific_force_body) -> float:
    """a_heave = (R f)_z - g, m/s² (NaN without an accelerometer, or with one that is not 3 numbers)."""
    if specific_force_body is None or len(specific_force_body) != 3:
        return math.nan
    if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in specific_force_body):
        return math.nan
    fx, fy, fz = specific_force_body
    cp = math.cos(pitch_rad)
    return -math.sin(pitch_rad) * fx + math.sin(roll_rad) * cp * fy + math.cos(roll_rad) * cp * fz - G


def heave_accelerations(roll_rad: np.ndarray, pitch_rad: np.ndarray, specific_force_body: np.ndarray) -> np.ndarray:
    """`heave_acceleration` for many samples ((N,) angles, (N, 3) forces; NaN rows stay NaN)."""
    f = np.asarray(specific_force_body, float)
    cp = np.cos(pitch_rad)
    return -np.sin(pitch_rad) * f[:, 0] + np.sin(roll_rad) * cp * f[:, 1] + np.cos(roll_rad) * cp * f[:, 2] - G


def estimator_config(settings: SeawaySettings) -> SeawayConfig:
    from roll_monitor.core.estimation.seaway import SeawayConfig  # loaded with the estimator, when it is used

    return replace(
        SeawayConfig(),
        window_s=settings.window_s,
        update_period_s=settings.update_period_s,
        analysis_rate_hz=settings.analysis_rate_hz,
        min_duration_s=MIN_DURATION_FRACTION * settings.window_s,
    )


class SeawaySource:
    """`latest`: the last window estimate (with its reason when it gave no T0); `accepted`: the
    last one that gave T0; `changes`: GM changes found since the caller last took them."""

    def __init__(self, settings: SeawaySettings, speed_m_s: Callable[[], float | None] = lambda: None):
        """`speed_m_s()`: the ship's speed now, m/s, or None when not known (or stale)."""
        self._speed_m_s = speed_m_s
        self.latest: SeawayEstimate | None = None
        self.accepted: SeawayEstimate | None = None
        self.changes: list[GmChange] = []
        # rows (t, roll, pitch, heave) not handed over yet: tuples from `add`, (m, 4) arrays from `add_many`
        self._pending: list = []
        self._pending_count = 0
        self._made: SeawayEstimator | None = None  # the estimator, made at the first hand-over
        self._detector = GmChangeDetector()
        self.settings = settings

    @property
    def _estimator(self) -> SeawayEstimator:
        if self._made is None:  # imported here: with seaway.enabled false the estimator never loads
            from roll_monitor.core.estimation.seaway import SeawayEstimator

            self._made = SeawayEstimator(estimator_config(self.settings))
        return self._made

    def configure(self, settings: SeawaySettings) -> None:
        """New settings; a new window or cadence starts a new estimator (history lost, said by `latest`)."""
        if self._made is not None and self._made.config != estimator_config(settings):
            self._made = None  # made afresh, with the new settings, at the next hand-over
            self._detector = GmChangeDetector()
        self.settings = settings

    def restart(self) -> None:
        """The clock re-anchored: the window's stamps, and the GM-change test's window times, belong
        to the old timeline (after a step back the test would take every new window for one that
        overlaps the last): both start afresh; the latest estimates stay."""
        self._pending.clear()
        self._pending_count = 0
        self._made = None  # made afresh at the next hand-over
        self._detector = GmChangeDetector()

    def add(self, t: float, roll: float, pitch: float, heave: float) -> bool:
        """One sample; True when a new window estimate was made (see `latest`, `changes`)."""
        if not self.settings.enabled:
            return False
        self._pending.append((t, roll, pitch, heave))
        self._pending_count += 1
        return self._pending_count >= BATCH and self._hand_over() and self.estimate()

    def add_many(self, t: np.ndarray, roll: np.ndarray, pitch: np.ndarray, heave: np.ndarray, start: int = 0):
        """`add` of the samples [start:] of the arrays, up to the first that completes a hand-over
        after which a window estimate is due: that sample's index, or None when none is. Call
        `estimate` then, with the engine as it is at that sample (the speed at that moment), and
        again from the next sample on. The estimator gets the same samples and makes its estimates
        at the same samples as with `add`, the hand-overs between two estimates in one piece."""
        if not self.settings.enabled or start >= len(t):
            return None
        t, roll, pitch, heave = t[start:], roll[start:], pitch[start:], heave[start:]
        rows = np.column_stack([t, roll, pitch, heave])
        # sample c completes a hand-over where pending + c + 1 is a multiple of BATCH
        first_end = BATCH - self._pending_count - 1
        due = self._estimator.first_due(t)
        if due is not None:
            end = first_end + BATCH * max(0, -(-(due - first_end) // BATCH))  # the first hand-over at or after it
            if end < len(rows):
                self._queue(rows[: end + 1])
                self._hand_over()
                return start + end
        complete = first_end + 1 + BATCH * ((len(rows) - first_end - 1) // BATCH) if len(rows) > first_end else 0
        if complete:
            self._queue(rows[:complete])
            self._hand_over()
        if complete < len(rows):
            self._queue(rows[complete:])
        return None

    def _queue(self, rows: np.ndarray) -> None:
        """Rows of samples (t, roll, pitch, heave) to wait for the next hand-over."""
        self._pending.append(rows)
        self._pending_count += len(rows)

    def _hand_over(self) -> bool:
        """The pending samples to the estimator; True when a window estimate is due."""
        pending = self._pending
        if all(isinstance(row, tuple) for row in pending):
            columns = np.array(pending, float).T
        else:
            columns = np.vstack([np.asarray(row, float).reshape(-1, 4) for row in pending]).T
        pending.clear()
        self._pending_count = 0
        t, roll, pitch, heave = columns
        self._estimator.add(t, roll, pitch, heave)
        return self._estimator.due()

    def estimate(self) -> bool:
        """The window estimate that is due (`add_many`), with the ship's speed now; True."""
        self._estimator.set_encounter(speed_m_s=self._speed_m_s())
        estimate = self._estimator.estimate()
        self.latest = estimate
        if estimate.natural_period_s is not None:
            self.accepted = estimate
        change = self._detector.update(estimate)
        if change is not None:
            self.changes.append(change)
        return True

    def damping(self) -> Damping | None:
        """The accepted window's D: the equivalent linear damping at the roll level it saw (no
        amplitude dependence is identified: D1 = D, D2 = 0), at the amplitude √2 σφ of that roll."""
        seaway = self.accepted
        if seaway is None or seaway.damping is None or seaway.damping_std is None or seaway.roll_std_rad is None:
            return None
        return Damping(seaway.damping, seaway.damping_std, seaway.damping, 0.0, math.sqrt(2.0) * seaway.roll_std_rad, 0)

    def no_estimate_reason(self) -> str:
        """Why T0 is not measured, while it is not (no free decay, and no seaway window gave one)."""
        if not self.settings.enabled:
            return "no free decay yet, and the seaway estimator is off (seaway.enabled)"
        if self.latest is None:
            need_min = self.settings.window_s * MIN_DURATION_FRACTION / 60
            return f"no free decay yet, and less roll history than the seaway estimator needs ({need_min:.0f} min)"
        return f"no free decay yet; seaway: {self.latest.no_estimate_reason}"
