"""The engine's shortcuts give the numbers of the plain computations they replace, bit for bit.

Each shortcut is compared with `==` against the computation it stands for, written out here as
it was before (numpy calls on the whole arrays): the half-period fit with its medians taken in
Python (`decay.fit_half_period`, `decay.robust_sigma`), the roll^2-pitch coupling computed only
when the onset decision needs it (`onset.CouplingWindow.coupling_at`).
"""

import math
import random

import numpy as np
import pytest

from roll_monitor.core.estimation import decay
from roll_monitor.core.estimation.cycles import HalfCycle
from roll_monitor.core.risk.onset import CouplingWindow, OnsetDetector
from test_onset import V, W0, half_cycles, mathieu


def numpy_robust_sigma(values):
    return 1.4826 * float(np.median(np.abs(values - np.median(values))))


def numpy_fit_half_period(half_cycles, outlier_sigma=3.0):
    """The least-squares fit of t_k = k Td/2 + δ s_k + c_run on numpy arrays throughout."""
    times, index, run, direction = (np.asarray(column) for column in decay._crossings(half_cycles))
    index = index.astype(float)
    A = np.column_stack([index, direction] + [(run == r).astype(float) for r in np.unique(run)])
    keep = np.ones(len(times), bool)
    for _ in range(6):
        columns = np.any(A[keep] != 0, axis=0)
        used = A[keep][:, columns]
        if keep.sum() < used.shape[1] + 2:
            return None
        coef, *_ = np.linalg.lstsq(used, times[keep], rcond=None)
        residual = times - A[:, columns] @ coef
        scale = max(numpy_robust_sigma(residual[keep]), 1e-4 * abs(coef[0]))
        new_keep = keep & (np.abs(residual) <= outlier_sigma * scale)
        if np.array_equal(new_keep, keep):
            break
        keep = new_keep
    else:
        return None
    dof = keep.sum() - used.shape[1]
    if dof < 1 or coef[0] <= 0:
        return None
    rss = float(np.sum((times[keep] - used @ coef) ** 2))
    cov = np.linalg.pinv(used.T @ used) * rss / dof
    return float(coef[0]), float(math.sqrt(max(cov[0, 0], 0.0))), int(keep.sum())


def windows(count, seed=5):
    """Windows of 3 to 40 half cycles of a 7 s oscillation: jittered, some with outlying
    durations, gaps (with and without a new sequence), same-sign extremes, stamps near 1e9 s."""
    rng = random.Random(seed)
    for trial in range(count):
        t = rng.uniform(0, 1e9) if trial % 3 == 0 else 0.0
        sequence, window = 0, []
        for i in range(rng.randint(3, 40)):
            duration = rng.uniform(2, 8) if trial % 5 == 0 else 3.5 + rng.gauss(0, 0.3)
            if rng.random() < 0.05:
                duration *= 3
            if rng.random() < 0.08:
                sequence += rng.randint(0, 1)
                t += rng.uniform(0, 5)
            extreme = (-1) ** i * rng.uniform(0.001, 0.1) * (1 if rng.random() > 0.05 else -1)
            window.append(HalfCycle(t, t + duration, t + duration / 2, extreme, rng.gauss(0, 0.01), sequence))
            t += duration
        yield window


@pytest.mark.parametrize("outlier_sigma", [3.0, 2.0])
def test_fit_half_period_is_the_numpy_fit_bit_for_bit(outlier_sigma):
    fitted = 0
    for window in windows(3000):
        expected = numpy_fit_half_period(window, outlier_sigma)
        assert decay.fit_half_period(window, outlier_sigma) == expected
        without_std = decay.fit_half_period(window, outlier_sigma, with_std=False)
        assert without_std == (None if expected is None else (expected[0], None, expected[2]))
        fitted += expected is not None
    assert fitted > 2000  # most windows give a fit: the comparison is not between Nones


def test_fit_half_period_recovers_the_half_period_and_the_crossing_offset():
    # crossings of a 9 s oscillation whose up-crossings come 0.05 s late (a level error)
    window = [
        HalfCycle(4.5 * k + 0.05 * (k % 2), 4.5 * (k + 1) + 0.05 * ((k + 1) % 2), 0, (-1) ** k, 0, 0) for k in range(12)
    ]
    half, std, used = decay.fit_half_period(window)
    assert half == pytest.approx(4.5, abs=1e-12) and std < 1e-9 and used == 13


def test_robust_sigma_is_numpys_median_bit_for_bit():
    rng = np.random.default_rng(3)
    for n in range(1, 60):
        values = rng.normal(0.0, rng.uniform(1e-6, 10.0), n)
        assert decay.robust_sigma(values) == numpy_robust_sigma(values)
    assert decay.robust_sigma(rng.normal(0.0, 2.0, 100_001)) == pytest.approx(2.0, rel=0.01)  # σ of normal data


def detector_events(t, roll, pitch, te, lazy: bool):
    """The onset detector per roll half cycle, with the coupling as a value or as a function."""
    detector, window = OnsetDetector(V), CouplingWindow(V)
    events, asked, i = [], [0], 0
    for time_s, amplitude, half in half_cycles(t, roll):
        while i < t.size and t[i] <= time_s:
            window.add(t[i], roll[i], pitch[i])
            i += 1
        if lazy:
            measure = window.coupling_at(te)

            def coupling(measure=measure):
                asked[0] += 1
                return measure()
        else:
            coupling = window.value(te)
        event = detector.update(time_s, amplitude, half, te, "pitch", coupling=coupling)
        if event is not None:
            events.append(event)
    return events, asked[0]


@pytest.mark.parametrize("coupled", [True, False])
def test_coupling_asked_for_only_at_a_candidate_onset_gives_the_same_alerts(coupled):
    t, phi = mathieu(0.3, 2 * W0)  # parametric roll growing at 2 Te
    rng = np.random.default_rng(1)
    pitch = math.radians(2.0) * (np.cos(2 * W0 * t + 0.7) if coupled else rng.normal(0, 1, t.size))
    eager, _ = detector_events(t, phi, pitch, math.pi / W0, lazy=False)
    lazy, asked = detector_events(t, phi, pitch, math.pi / W0, lazy=True)
    assert lazy == eager
    assert (eager[0].inputs["roll_pitch_coupling"] > 0.9) if coupled else eager == []
    assert 0 < asked < len(half_cycles(t, phi))  # asked only once the other conditions held
