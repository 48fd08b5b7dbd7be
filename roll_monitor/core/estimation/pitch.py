"""The encounter period Te measured from pitch: pitch responds at the encounter frequency, so two
pitch half periods (a least-squares fit over the last PITCH_WINDOW, `decay.fit_half_period`) are Te."""

from __future__ import annotations

from collections import deque

import numpy as np

from roll_monitor.core.estimation.cycles import HalfCycle
from roll_monitor.core.estimation.decay import fit_half_period

PITCH_WINDOW = 16  # pitch half cycles for the measured encounter period
MIN_PITCH_HALF_CYCLES = 6


class PitchEncounter:
    """`add(half cycle)` per pitch half cycle; `period_s` is Te from pitch (None until measured)."""

    def __init__(self):
        self.cycles: deque[HalfCycle] = deque(maxlen=PITCH_WINDOW)
        self.period_s: float | None = None

    def add(self, hc: HalfCycle, outlier_sigma: float) -> None:
        """Refit Te once per pitch half cycle."""
        self.cycles.append(hc)
        self.period_s = None
        if len(self.cycles) >= MIN_PITCH_HALF_CYCLES:
            fitted = fit_half_period(list(self.cycles), outlier_sigma, with_std=False)
            if fitted is not None:
                self.period_s = 2 * fitted[0]

    def is_regular(self) -> bool:
        """Regular waves: the pitch half periods scatter by less than 10 %."""
        durations = np.array([hc.duration for hc in self.cycles])
        return len(durations) > 2 and durations.std() < 0.1 * durations.mean()

    @property
    def last_amplitude_rad(self) -> float | None:
        return self.cycles[-1].amplitude if self.cycles else None
