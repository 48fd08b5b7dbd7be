"""The natural roll period T0 and damping D: free decays first, else the random decrement.

Per roll half cycle: the half cycle continues the current free-decay run when its amplitude has
not grown beyond noise and its duration matches the run's (forced or irregular roll breaks it).
A run of at least 2 * estimation.min_cycles half cycles is fitted (`decay.analyse`: half periods
and the logarithmic decrement) and taken as a decay when the amplitudes really fall. While the
roll is forced, every RANDOM_DECREMENT_EVERY half cycles the random decrement signature of the
recent roll is fitted the same way (`randomdec.RandomDecrement`). Either estimate is refused
when its period is locked to the waves: roll at Te (synchronous) or 2 Te (parametric) in
regular waves is forced, not free.
"""

from __future__ import annotations

from collections import deque

from roll_monitor.core.config import EstimationConfig
from roll_monitor.core.estimation.cycles import HalfCycle
from roll_monitor.core.estimation.decay import DecayResult, analyse, decay_points
from roll_monitor.core.estimation.randomdec import RandomDecrement

DECAY_MAX_GROWTH = 1.10  # one noisy step; is_decaying judges the run as a whole
DECAY_DURATION_TOLERANCE = 0.1
WAVE_LOCK_TOLERANCE = 0.05  # roll period within 5 % of Te or 2 Te in regular waves: forced
MIN_DECAY_DAMPING = 5e-4  # D below this is not told apart from steady forced roll
RANDOM_DECREMENT_EVERY = 20  # half cycles between random-decrement updates


def continues_decay(run, hc: HalfCycle) -> bool:
    """Amplitude not grown beyond noise and duration close to the last full cycle's.

    Across a gap only the amplitude is checked: the fit gives each uninterrupted run its
    own intercept and pairs no extremes across the gap, so a decay survives a dropout.
    """
    last = run[-1]
    if hc.sequence != last.sequence or hc.t_start != last.t_end:
        return hc.amplitude <= DECAY_MAX_GROWTH * last.amplitude
    typical = 0.5 * (last.duration + run[-2].duration) if len(run) > 1 else last.duration
    return (
        hc.amplitude <= DECAY_MAX_GROWTH * last.amplitude
        and abs(hc.duration - typical) <= DECAY_DURATION_TOLERANCE * typical
    )


def is_decaying(result: DecayResult) -> bool:
    """Free decay only if the amplitudes really fall: steady forced roll has D ≈ 0, build-up D < 0."""
    damping = result.damping
    return damping is not None and damping.D > max(3.0 * damping.D_std, MIN_DECAY_DAMPING)


def locked_to_waves(result: DecayResult, wave_te_s: float | None) -> bool:
    """Roll at Te or 2 Te (`wave_te_s`: None when the waves are irregular or unknown): forced."""
    if wave_te_s is None:
        return False
    return any(abs(result.damped_period_s / (k * wave_te_s) - 1.0) <= WAVE_LOCK_TOLERANCE for k in (1, 2))


def plausible_free_response(result: DecayResult, wave_te_s: float | None) -> bool:
    """A signature that does not decay, or that only repeats the encounter period, is forced roll."""
    if result.damping is None or not 0.002 < result.damping.D < 0.5:
        return False
    return not locked_to_waves(result, wave_te_s)


class NaturalPeriodEstimator:
    """The latest accepted estimate (`estimate`, `source`: "decay", "random_decrement" or "none")."""

    def __init__(self, config: EstimationConfig):
        self.roll_cycles: deque[HalfCycle] = deque()
        self.decay_run: deque[HalfCycle] = deque()
        self.random_decrement = RandomDecrement()
        self.estimate: DecayResult | None = None
        self.source = "none"
        self._since_rd = 0
        self.configure(config)

    def configure(self, config: EstimationConfig) -> None:
        """New settings; the half cycles seen so far are kept (up to the new window)."""
        self.config = config
        self.roll_cycles = deque(self.roll_cycles, maxlen=2 * config.window_cycles + 3)
        self.decay_run = deque(self.decay_run, maxlen=2 * config.window_cycles + 3)

    def add(self, t: float, roll_about_mean_rad: float) -> None:
        """One roll sample about the mean roll, for the random decrement grid."""
        self.random_decrement.add(t, roll_about_mean_rad)

    def add_many(self, times_s: list[float], rolls_about_mean_rad: list[float]) -> None:
        """`add` of each sample in turn."""
        self.random_decrement.add_many(times_s, rolls_about_mean_rad)

    def restart(self) -> None:
        """A gap or a clock re-anchored: the random decrement grid must stay uniform."""
        self.random_decrement.reset()

    def decay_half_cycle(self, hc: HalfCycle, wave_te_s) -> DecayResult | None:
        """Take a roll half cycle into the decay run; return a new decay estimate, if any.
        `wave_te_s()` gives Te when the roll could be locked to regular waves (else None)."""
        self.roll_cycles.append(hc)
        durations = sorted(h.duration for h in self.roll_cycles)
        self.random_decrement.configure(durations[len(durations) // 2])
        run = self.decay_run
        if run and not continues_decay(run, hc):
            run.clear()
        run.append(hc)
        if len(run) >= 2 * self.config.min_cycles:
            result = analyse(list(run), self.config.reference_amplitude_rad, self.config.outlier_sigma)
            if result is not None and is_decaying(result) and not locked_to_waves(result, wave_te_s()):
                return self._accept(result, "decay")
        return None

    def random_decrement_half_cycle(self, pitch_te_s: float | None, wave_te_s) -> DecayResult | None:
        """After `decay_half_cycle`: every RANDOM_DECREMENT_EVERY half cycles without a recent
        decay, the random decrement estimate (its spectral mode skips the pitch Te), if plausible."""
        self._since_rd += 1
        decay_recent = self.source == "decay" and len(self.decay_run) >= 2 * self.config.min_cycles
        if not self.config.random_decrement or decay_recent or self._since_rd < RANDOM_DECREMENT_EVERY:
            return None
        self._since_rd = 0
        result = self.random_decrement.estimate(
            self.config.reference_amplitude_rad, self.config.outlier_sigma, pitch_te_s
        )
        if result is not None and plausible_free_response(result, wave_te_s()):
            return self._accept(result, "random_decrement")
        return None

    def _accept(self, result: DecayResult, source: str) -> DecayResult:
        self.estimate, self.source = result, source
        return result

    def damping_points(self):
        """(φm, D) of every half-cycle pair in the current estimate's window (for the report)."""
        return decay_points(list(self.decay_run)) if self.source == "decay" else ([], [])

    @property
    def last_amplitude_rad(self) -> float | None:
        return self.roll_cycles[-1].amplitude if self.roll_cycles else None
