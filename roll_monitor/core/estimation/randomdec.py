"""Random decrement: a free-decay-like signature from forced (seaway) roll.

Ibrahim (1977), Vandiver et al. (1982): for a linear system under broad-band excitation the
average of the response segments that start where the response crosses a trigger level a,

    δ(τ) = (1/N) Σ s_i · x(t_i + τ),   x(t_i) = s_i·a, s_i = ±1,

is proportional to its free decay from the displacement a (the velocity terms cancel
because triggers with both slopes are averaged, and the excitation averages out). The
same zero-crossing and decrement analysis as for a real decay is then applied to δ(τ).

Before averaging, the history is band-passed around the roll mode: the highest spectral peak
that is not the encounter frequency measured from pitch (Asmussen 1997 band-passes each mode
in the same way). The signal is kept on a uniform grid of `points_per_half_period` samples per apparent half
period (set from the first measured half period: scale-free), in a bounded ring buffer.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from roll_monitor.core.estimation.cycles import CycleDetector, HalfCycle
from roll_monitor.core.estimation.cycles_batch import update_many
from roll_monitor.core.estimation.decay import DecayResult, analyse

POINTS_PER_HALF_PERIOD = 16
BUFFER_HALF_PERIODS = 400  # about 200 apparent cycles of history
SIGNATURE_HALF_PERIODS = 40
MIN_TRIGGERS = 60
# A spectrum that tells the roll mode from the waves' peaks needs a long record: about 125
# apparent cycles (20 min for a ship rolling at 10 s).
MIN_HISTORY_HALF_PERIODS = 250
BAND = (0.7, 1.4)  # band-pass around the roll mode, × its frequency
SIGNATURE_FLOOR = 0.2  # use the signature while it stands above this fraction of its start
EXCLUDE_TOLERANCE = 0.15  # a spectral peak this close to 1/Te is the waves' forcing
SPECTRAL_AGREEMENT = 0.03  # signature period within this of the spectral peak: keep it


class RandomDecrement:
    def __init__(self):
        self.dt: float | None = None
        self.buffer = np.zeros(0)
        self.count = 0
        self._last: tuple[float, float] | None = None  # (t, x) of the last input sample
        self._next_t = 0.0  # the next grid time (set with _last)

    def reset(self):
        """Forget the history (after a gap): the grid must stay uniform."""
        self._last = None
        self._next_t = 0.0
        self.count = 0

    def configure(self, half_period_s: float):
        """Choose the grid from an apparent half period; re-grid when it is off by 2×."""
        dt = half_period_s / POINTS_PER_HALF_PERIOD
        if self.dt is None or not 0.5 < dt / self.dt < 2.0:
            self.dt = dt
            self.buffer = np.zeros(BUFFER_HALF_PERIODS * POINTS_PER_HALF_PERIOD)
            self.reset()

    def add(self, t: float, x: float):
        """Linear interpolation of the samples onto the grid (O(1) amortised per sample)."""
        dt = self.dt
        if dt is None:
            return
        if self._last is None:
            self._last, self._next_t = (t, x), t
        t0, x0 = self._last
        while self._next_t <= t:
            frac = 0.0 if t == t0 else (self._next_t - t0) / (t - t0)
            self.buffer[self.count % len(self.buffer)] = x0 + frac * (x - x0)
            self.count += 1
            self._next_t += dt
        self._last = (t, x)

    def add_many(self, ts: list[float], xs: list[float]) -> None:
        """`add` of each (t, x) in turn, the same arithmetic on local variables."""
        dt = self.dt
        if dt is None or not ts:
            return
        buffer, size, count, next_t = self.buffer, len(self.buffer), self.count, self._next_t
        if self._last is None:
            self._last, next_t = (ts[0], xs[0]), ts[0]
        t0, x0 = self._last
        for t, x in zip(ts, xs, strict=True):
            while next_t <= t:
                frac = 0.0 if t == t0 else (next_t - t0) / (t - t0)
                buffer[count % size] = x0 + frac * (x - x0)
                count += 1
                next_t += dt
            t0, x0 = t, x
        self.count, self._next_t, self._last = count, next_t, (t0, x0)

    def history(self) -> np.ndarray:
        n = min(self.count, len(self.buffer))
        start = (self.count - n) % len(self.buffer)
        return np.roll(self.buffer, -start)[:n] if n == len(self.buffer) else self.buffer[:n].copy()

    def mode_band(self, x: np.ndarray, exclude_period_s: float | None):
        """(frequency, its standard error) of the roll mode: the highest peak of the Welch
        spectrum (zero-padded ×8), skipping a peak within EXCLUDE_TOLERANCE of the encounter
        frequency (the waves' own forcing); σ = half the half-power width / √segments."""
        from scipy.signal import find_peaks, welch  # scipy.signal loads only when a signature is computed

        assert self.dt is not None  # a history exists only once the grid is chosen
        nperseg = min(len(x) // 4, 64 * POINTS_PER_HALF_PERIOD)
        f, power = welch(x, fs=1.0 / self.dt, nperseg=nperseg, nfft=8 * nperseg)
        peaks, _ = find_peaks(power)
        peaks = peaks[f[peaks] * nperseg * self.dt > 4.0]  # not the drift below 4 cycles a segment
        if exclude_period_s:
            peaks = peaks[np.abs(f[peaks] * exclude_period_s - 1.0) > EXCLUDE_TOLERANCE]
        if len(peaks) == 0:
            return None
        peak = peaks[np.argmax(power[peaks])]
        half = power[peak] / 2
        low, high = peak, peak
        while low > 0 and power[low] > half:
            low -= 1
        while high < len(power) - 1 and power[high] > half:
            high += 1
        segments = max(2 * len(x) // nperseg - 1, 1)  # half-overlapping
        return f[peak], 0.25 * (f[high] - f[low]) / math.sqrt(segments)

    def signature(self, exclude_period_s: float | None = None):
        """(τ, δ(τ), number of triggers), or None with too little history.

        The history is first band-passed (zero phase, BAND around the mode of `mode_band`), as
        random-decrement practice does for one mode, so that wave-frequency roll does not mix in.
        """
        x = self.history()
        length = SIGNATURE_HALF_PERIODS * POINTS_PER_HALF_PERIOD
        if len(x) < MIN_HISTORY_HALF_PERIODS * POINTS_PER_HALF_PERIOD:
            return None
        x = x - x.mean()
        mode = self.mode_band(x, exclude_period_s)
        if mode is None:
            return None
        mode_hz = mode[0]
        from scipy.signal import butter, sosfiltfilt

        assert self.dt is not None
        nyquist = 0.5 / self.dt
        low, high = BAND[0] * mode_hz / nyquist, min(BAND[1] * mode_hz / nyquist, 0.95)
        x = sosfiltfilt(butter(2, [low, high], btype="bandpass", output="sos"), x)
        a = x.std()
        if a == 0:
            return None
        usable = x[: len(x) - length]
        triggers, signs = [], []
        for level, level_sign in ((a, 1.0), (-a, -1.0)):
            above = usable > level
            crossings = np.flatnonzero(above[1:] != above[:-1]) + 1
            triggers.append(crossings)
            signs.append(np.full(len(crossings), level_sign))
        idx, sign = np.concatenate(triggers), np.concatenate(signs)
        if len(idx) < MIN_TRIGGERS:
            return None
        segments = x[idx[:, None] + np.arange(length)[None, :]]
        signature = (sign[:, None] * segments).mean(axis=0)
        return np.arange(length) * self.dt, signature, len(idx)

    def estimate(
        self, reference_amplitude_rad: float, outlier_sigma: float, exclude_period_s: float | None = None
    ) -> DecayResult | None:
        """Decrement analysis of the signature, over the part that stands above its noise."""
        result = self.signature(exclude_period_s)
        if result is None:
            return None
        tau, signature, triggers = result
        noise_floor = 3.0 * signature.std() / math.sqrt(triggers) + 1e-12
        found, _, _ = update_many(CycleDetector(max_gap_s=math.inf), tau.tolist(), signature.tolist(), False)
        half_cycles: list[HalfCycle] = []
        for _, hc in found:
            if hc.amplitude < max(noise_floor, SIGNATURE_FLOOR * (half_cycles[0].amplitude if half_cycles else 0.0)):
                break
            half_cycles.append(hc)
        if len(half_cycles) < 5:
            return None
        # the signature's amplitudes are averages, not roll amplitudes: fit a constant D
        result = analyse(half_cycles, reference_amplitude_rad, outlier_sigma, amplitude_dependent=False)
        if result is None:
            return None
        x = self.history()
        frequency, frequency_std = self.mode_band(x - x.mean(), exclude_period_s)
        spectral = 1.0 / frequency
        if abs(result.damped_period_s / spectral - 1.0) <= SPECTRAL_AGREEMENT:
            return result
        # Another mode beats in the signature and biases its crossings (seen in bow-quartering
        # irregular seas): the spectral peak is then the better damped period.
        std = spectral * frequency_std / frequency
        factor = result.natural_period_s / result.damped_period_s
        return replace(
            result,
            damped_period_s=spectral,
            damped_period_std_s=std,
            natural_period_s=spectral * factor,
            natural_period_std_s=std * factor,
        )
