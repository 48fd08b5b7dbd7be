"""Parametric roll onset, detected from the roll itself, one roll half-cycle at a time.

Parametric resonance (principal zone) locks the roll to half the encounter frequency: each roll
half-cycle lasts one encounter period (Tr = 2 Te), and the amplitude grows geometrically
(negative apparent damping) while the roll is still small — from 4 deg to 26 deg in about two
cycles in the TopTier model tests (MARIN TopTier notice; docs/method.md). The damped Mathieu equation
phi'' + 2 D w0 phi' + w0^2 (1 + h cos we t) phi = 0 at we = 2 w0 grows by
exp(2 pi (h/4 - D)) per roll cycle (first-order averaging).

The detector fires `parametric_onset` when, over the last N half-cycles
(`resonance.onset_window_half_cycles`):

1. every roll cycle (two successive half-cycles) is within `resonance.onset_period_tolerance` of
   2 Te (period lock, Tr ~ 2 Te; full cycles, because in quartering seas direct excitation at Te
   makes the half-cycles alternate long/short; Te from the wave input or from the pitch period,
   so it works without a wave sensor);
2. every amplitude exceeds the one a full cycle earlier (same side, immune to a mean offset);
3. the mean growth per cycle, (a_last / a_first)^(2/(N-1)), is at least
   `resonance.onset_min_growth_per_cycle` (apparent damping D_app = -ln(g)/sqrt(4 pi^2 + ln(g)^2)
   < 0, the logarithmic decrement formula (docs/method.md) with the sign of growth);
4. the latest amplitude is at least `resonance.onset_min_amplitude_deg` (above sensor noise);
5. when pitch is available: the roll^2-pitch coupling (`roll_pitch_coupling`, Galeazzi, Blanke &
   Poulsen, "Early detection of parametric roll resonance on container ships", IEEE TCST 2013:
   temporal correlation of the square of roll with pitch) is at least `resonance.onset_min_coupling`.
   In parametric roll phi^2 oscillates at we, phase-locked to pitch; in synchronous or irregular
   roll it is not (the third moment of Gaussian motions vanishes).

Synchronous build-up (Tr ~ Te) fails 1; irregular roll fails 1 (its periods scatter), 2 (its
envelope does not grow steadily) or, when pitch is given, 5. After firing it re-arms when the
amplitude over the window has stopped growing (growth per cycle < 1), emitting an OK alert,
unless the roll it announced stands (`roll_limit` or `parametric_risk` above OK): then the
level is kept and one alert at that level says "onset over, parametric roll continues"; a
fully developed parametric roll is not a cleared onset.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from itertools import pairwise
from collections import deque

import numpy as np

from roll_monitor.core.config import OnsetConfig
from roll_monitor.core.alerts import Alert, AlertKind, AlertLatches
from roll_monitor.core.results import ERROR, LEVEL_NAMES, OK

# While one of these stands, an onset whose growth stopped is over, not cleared.
ONSET_CONTINUES = (AlertKind.ROLL_LIMIT, AlertKind.PARAMETRIC_RISK)


class OnsetDetector:
    """Feed `update()` once per roll half-cycle; it returns an Alert when onset starts or ends.

    The level goes through the PARAMETRIC_ONSET latch of `latches` (the engine's, or its own):
    ERROR when every condition above holds; it holds while the amplitude still grows
    (growth per cycle >= 1) and clears at once when it stops growing.
    """

    def __init__(self, config: OnsetConfig, latches: AlertLatches | None = None):
        self.half_cycles: deque[tuple[float, float, float]] = deque()  # (end s, amplitude rad, duration s)
        self.latches = latches if latches is not None else AlertLatches()
        self.rejected = 0
        self._continues_said = False  # "onset over, parametric roll continues" raised for this onset
        self.configure(config)

    def configure(self, config: OnsetConfig) -> None:
        """Apply new settings; the half cycles seen so far are kept."""
        self.window = config.onset_window_half_cycles
        self.period_tolerance = config.onset_period_tolerance
        self.min_growth = config.onset_min_growth_per_cycle
        self.min_amplitude = config.onset_min_amplitude_rad
        self.min_coupling = config.onset_min_coupling
        self.half_cycles = deque(self.half_cycles, maxlen=self.window)

    @property
    def active(self) -> bool:
        return self.latches.level(AlertKind.PARAMETRIC_ONSET) > OK

    def update(
        self,
        time_s: float,
        amplitude_rad: float,
        half_period_s: float,
        encounter_period_s: float | None = None,
        encounter_source: str = "none",
        pitch_amplitude_rad: float | None = None,
        coupling: float | None | Callable[[], float | None] = None,
    ) -> Alert | None:
        """One half-cycle: its end time, amplitude about the mean, duration; Te and its source; optional
        pitch amplitude (reported) and roll^2-pitch coupling (`roll_pitch_coupling`, a gate when given).
        `coupling` may be a function giving it (`CouplingWindow.coupling_at`), called only when the
        decision or an alert needs the value: once the other conditions of an onset hold."""
        values = (time_s, amplitude_rad, half_period_s)
        if not all(math.isfinite(v) for v in values) or amplitude_rad <= 0.0 or half_period_s <= 0.0:
            self.rejected += 1
            return None
        self.half_cycles.append((time_s, amplitude_rad, half_period_s))
        if len(self.half_cycles) < self.window:
            return None
        amplitudes = [a for _, a, _ in self.half_cycles]
        halves = [p for _, _, p in self.half_cycles]
        growth = (amplitudes[-1] / amplitudes[0]) ** (2.0 / (self.window - 1))
        te_known = encounter_period_s is not None and math.isfinite(encounter_period_s) and encounter_period_s > 0
        te = encounter_period_s if te_known else None
        # full cycles (two successive half cycles) against 2 Te: in quartering seas the direct
        # excitation at Te makes the half cycles alternate long/short while the cycle stays 2 Te
        cycles = [a + b for a, b in pairwise(halves)]
        locked = te is not None and all(abs(c / (2.0 * te) - 1.0) <= self.period_tolerance for c in cycles)
        steady = all(b > a for a, b in zip(amplitudes, amplitudes[2:], strict=False))
        measured: list[float | None] = []  # the coupling, once asked for

        def coupling_value() -> float | None:
            if not measured:
                measured.append(coupling() if callable(coupling) else coupling)
            return measured[0]

        def coupled() -> bool:
            value = coupling_value()
            return value is None or value >= self.min_coupling

        onset = locked and steady and growth >= self.min_growth and amplitudes[-1] >= self.min_amplitude and coupled()

        def describe(level: int) -> tuple[str, dict]:
            inputs = self._inputs(
                amplitudes, halves, growth, encounter_period_s, encounter_source, pitch_amplitude_rad, coupling_value()
            )
            if level == OK:
                return "roll amplitude no longer growing", inputs
            assert te is not None  # the level rises only at an onset, which needs a known Te
            period = sum(halves) * 2.0 / len(halves)
            return (
                f"parametric roll starting: amplitude {math.degrees(amplitudes[-1]):.1f} deg growing "
                f"x{growth:.2f} per cycle, roll period {period:.1f} s = {period / te:.2f} Te "
                f"(Te {te:.1f} s from {encounter_source})"
            ), inputs

        was_active = self.active
        standing = {kind: self.latches.level(kind) for kind in ONSET_CONTINUES if self.latches.level(kind) > OK}
        alert = self.latches.update(
            AlertKind.PARAMETRIC_ONSET,
            time_s,
            ERROR if onset else OK,
            describe,
            hold_level=ERROR if growth >= 1.0 or (was_active and standing) else OK,
        )
        if not self.active:
            self._continues_said = False
        elif growth < 1.0 and alert is None and standing and not self._continues_said:
            self._continues_said = True
            message, inputs = describe(OK)
            named = ", ".join(f"{kind.value} {LEVEL_NAMES[level]}" for kind, level in standing.items())
            return Alert(
                time_s,
                AlertKind.PARAMETRIC_ONSET,
                self.latches.level(AlertKind.PARAMETRIC_ONSET),
                f"onset over, parametric roll continues ({message}; {named})",
                inputs,
            )
        return alert

    @staticmethod
    def _inputs(amplitudes, halves, growth, te, source, pitch_amplitude, coupling):
        lam = -math.log(growth)  # decrement per cycle, negative while growing
        return {
            "amplitudes_rad": list(amplitudes),
            "half_periods_s": list(halves),
            "growth_per_cycle": growth,
            "apparent_damping": lam / math.sqrt(4.0 * math.pi**2 + lam**2),
            "encounter_period_s": te,
            "encounter_source": source,
            "pitch_amplitude_rad": pitch_amplitude,
            "roll_pitch_coupling": coupling,
        }


def roll_pitch_coupling(time_s, roll_rad, pitch_rad, encounter_period_s: float) -> float | None:
    """Temporal roll^2-pitch correlation in [0, 1] over the samples given (use the last
    `resonance.coupling_window_periods` Te), after Galeazzi, Blanke & Poulsen (2013).

    x = phi^2 / <phi^2>_Te - 1 (phi about its mean, <.>_Te a one-Te moving average, which removes
    the growth of the envelope), rho = max over lags |tau| <= Te/2 of corr(x(t + tau), theta(t)).
    Samples are resampled to Te/40. None when there are fewer than three Te of samples or no motion.
    """
    t = np.asarray(time_s, dtype=float)
    good = np.isfinite(t) & np.isfinite(roll_rad) & np.isfinite(pitch_rad)
    t, roll, pitch = t[good], np.asarray(roll_rad, float)[good], np.asarray(pitch_rad, float)[good]
    te = encounter_period_s
    if not (te is not None and math.isfinite(te) and te > 0) or t.size < 3 or t[-1] - t[0] < 3 * te:
        return None
    order = np.argsort(t)
    dt = te / 40.0
    grid = np.arange(t[order][0], t[order][-1], dt)
    roll = np.interp(grid, t[order], roll[order])
    pitch = np.interp(grid, t[order], pitch[order])
    square = (roll - roll.mean()) ** 2
    average = np.convolve(square, np.ones(40) / 40, mode="same")
    if not np.all(average[40:-40] > 0):
        return None
    x = (square / np.where(average > 0, average, 1.0) - 1.0)[40:-40]
    y = pitch[40:-40] - pitch[40:-40].mean()
    if not y.std() > 0:
        return None
    return max_lagged_correlation(x, y, 20)


def max_lagged_correlation(x, y, max_lag: int) -> float:
    """max over |L| <= max_lag of |Pearson corr(x[k + L], y[k])| over the overlapping samples.

    All lags at once from sums: the cross products from np.correlate, the per-lag sums and
    sums of squares of each overlap from cumulative sums (cov = Sxy - Sx Sy / m, same for the
    variances), so the cost is a few array passes instead of one demeaned pass per lag.
    """
    n = x.size
    lags = np.arange(-max_lag, max_lag + 1)
    lags = lags[np.abs(lags) < n - 1]
    m = n - np.abs(lags)
    sxy = np.correlate(x, y, mode="full")[lags + n - 1]  # sum_k x[k + L] y[k]

    def overlap_sums(values, shift):
        """Sums of values and values^2 over the overlap, values[shift:] for shift >= 0 else values[:n + shift]."""
        s1 = np.concatenate(([0.0], np.cumsum(values)))
        s2 = np.concatenate(([0.0], np.cumsum(values * values)))
        lo, hi = np.maximum(shift, 0), n + np.minimum(shift, 0)
        return s1[hi] - s1[lo], s2[hi] - s2[lo]

    sx, sxx = overlap_sums(x, lags)  # x[k + L]: x[L:] or x[:n + L]
    sy, syy = overlap_sums(y, -lags)  # y[k]: y[:n - L] or y[-L:]
    cov = sxy - sx * sy / m
    norm = np.sqrt(np.clip(sxx - sx * sx / m, 0.0, None) * np.clip(syy - sy * sy / m, 0.0, None))
    valid = norm > 0
    return float(np.max(np.abs(cov[valid]) / norm[valid])) if np.any(valid) else 0.0


class CouplingWindow:
    """The last `resonance.coupling_window_periods` Te of (t, roll, pitch) samples, for
    `roll_pitch_coupling`. `add()` per IMU sample, `value(Te)` per roll half-cycle."""

    POINTS_PER_PERIOD = 40  # samples kept per Te: memory stays bounded at any IMU rate

    def __init__(self, config: OnsetConfig):
        self.samples: deque[tuple[float, float, float]] = deque()  # (t s, roll rad, pitch rad)
        self._spacing = 0.0
        self._next_s = -math.inf  # keep the next sample at or after this time
        self.configure(config)

    def configure(self, config: OnsetConfig) -> None:
        """Apply resonance.coupling_window_periods; the samples kept so far stay."""
        self.periods = config.coupling_window_periods
        self.samples = deque(self.samples, maxlen=int(self.periods * self.POINTS_PER_PERIOD * 4))

    def clear(self) -> None:
        """Forget the samples (a clock reset: the window must not span two time lines)."""
        self.samples.clear()
        self._next_s = -math.inf

    def add(self, time_s: float, roll_rad: float, pitch_rad: float) -> None:
        if time_s >= self._next_s:
            self.samples.append((time_s, roll_rad, pitch_rad))
            self._next_s = time_s + self._spacing

    def add_many(self, times_s: list[float], rolls_rad: list[float], pitches_rad: list[float]) -> None:
        """`add` of each sample in turn (times increasing): only the kept ones are visited."""
        samples, spacing, next_s, start, stop = self.samples, self._spacing, self._next_s, 0, len(times_s)
        while start < stop:
            start = bisect.bisect_left(times_s, next_s, start, stop)  # the first time >= next_s
            if start == stop:
                break
            time_s = times_s[start]
            samples.append((time_s, rolls_rad[start], pitches_rad[start]))
            next_s = time_s + spacing
            start += 1
        self._next_s = next_s

    def value(self, encounter_period_s: float | None) -> float | None:
        """`roll_pitch_coupling` over the last `coupling_window_periods` Te (None without samples or Te)."""
        return self.coupling_at(encounter_period_s)()

    def coupling_at(self, encounter_period_s: float | None) -> Callable[[], float | None]:
        """`value`'s step on the window (the spacing from Te, the samples older than the window
        dropped), and a function computing the coupling of the window as it is now: the numpy work
        only when asked for, and to be asked before the next `add`."""
        if not self.samples or encounter_period_s is None or not math.isfinite(encounter_period_s):
            return _no_coupling
        self._spacing = encounter_period_s / self.POINTS_PER_PERIOD
        self._next_s = self.samples[-1][0] + self._spacing
        start = self.samples[-1][0] - self.periods * encounter_period_s
        while self.samples and self.samples[0][0] < start:
            self.samples.popleft()

        def coupling() -> float | None:
            t, roll, pitch = (np.array(column) for column in zip(*self.samples, strict=True))
            return roll_pitch_coupling(t, roll, pitch, encounter_period_s)

        return coupling


def _no_coupling() -> None:
    return None
