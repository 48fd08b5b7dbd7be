"""Half-cycle detection and decrement analysis against closed forms.

A free decay φ(t) = A e^(−ζω0 t) cos(ωd t), ωd = ω0 √(1 − ζ²), has its level crossings exactly
Td/2 = π/ωd apart and successive opposite extremes in the exact ratio e^(πζ/√(1−ζ²)), so the
half-cycle logarithmic decrement Λ½ = πζ/√(1−ζ²) gives D = Λ½/√(π² + Λ½²) = ζ exactly and
T0 = Td √(1 − D²) = 2π/ω0.
"""

import math
from itertools import pairwise

import numpy as np
import pytest

from roll_monitor.core.estimation.cycles import CycleDetector, HalfCycle, level_from_extremes, parabolic_vertex
from roll_monitor.core.estimation.decay import analyse, decay_points, fit_half_period, half_cycle_damping

T0, ZETA, A = 12.0, 0.05, math.radians(15.0)
W0 = 2 * math.pi / T0
WD = W0 * math.sqrt(1 - ZETA**2)


def damped_cosine(t):
    return A * math.exp(-ZETA * W0 * t) * math.cos(WD * t)


def exact_half_cycles(n, offset_s=0.0, sequence=0):
    """The half cycles of the damped cosine from its closed form: crossings at ωd t = π/2 + kπ,
    extremes at ωd t = mπ − atan(ζ/√(1 − ζ²))."""
    phase = math.atan(ZETA / math.sqrt(1 - ZETA**2))
    cycles = []
    for k in range(n):
        start, end = (math.pi / 2 + k * math.pi) / WD, (math.pi / 2 + (k + 1) * math.pi) / WD
        t_ext = ((k + 1) * math.pi - phase) / WD
        cycles.append(
            HalfCycle(start + offset_s, end + offset_s, t_ext + offset_s, damped_cosine(t_ext), 0.0, sequence)
        )
    return cycles


def test_half_cycle_damping_inverts_the_log_decrement():
    ratio = math.exp(math.pi * ZETA / math.sqrt(1 - ZETA**2))
    assert half_cycle_damping(1.0, 1.0 / ratio) == pytest.approx(ZETA, rel=1e-12)
    assert half_cycle_damping(2.0, 2.0) == 0.0  # no decay, no damping


def test_decay_points_of_a_damped_cosine_are_zeta_whatever_the_heel():
    """Each pair's D is ζ up to the residual the four-extreme local level leaves, A(1−r)³/8
    (r = e^(−πζ/√(1−ζ²)) = 0.855 here: 0.04 % of A, 0.7 % on D); a static heel changes nothing."""
    cycles = exact_half_cycles(12)
    phi_m, d = decay_points(cycles)
    assert len(d) == len(cycles) - 3  # every pair with a neighbour on each side
    assert d == pytest.approx([ZETA] * len(d), rel=0.01)
    amplitudes = [hc.amplitude for hc in cycles]
    assert phi_m == pytest.approx([(a + b) / 2 for a, b in pairwise(amplitudes[1:])][: len(d)], rel=1e-3)
    heel = math.radians(2.0)
    heeled = [HalfCycle(hc.t_start, hc.t_end, hc.t_extreme, hc.extreme, heel, hc.sequence) for hc in cycles]
    assert decay_points(heeled)[1] == pytest.approx(d, rel=1e-9)


def test_analyse_a_damped_cosine_gives_td_exactly_and_t0_d_to_the_level_residual():
    result = analyse(exact_half_cycles(20), math.radians(5.0), 3.0)
    assert result.damped_period_s == pytest.approx(2 * math.pi / WD, rel=1e-9)  # crossings are exact
    assert result.damped_period_std_s == pytest.approx(0.0, abs=1e-9)
    assert result.damping.D == pytest.approx(ZETA, rel=0.01)
    assert result.damping.D2_per_rad == pytest.approx(0.0, abs=1e-3)  # linear damping: D does not grow with φm
    assert result.natural_period_s == pytest.approx(T0, rel=1e-4)  # T0 = Td √(1 − D²)
    assert result.natural_period_s == pytest.approx(
        result.damped_period_s * math.sqrt(1 - result.damping.D**2), rel=1e-12
    )
    assert result.cycles_used == pytest.approx(10.0)


def test_fit_half_period_cancels_the_up_down_crossing_offset():
    """Crossings at t_k = t0 + k Td/2 + (−1)^k δ (a slightly wrong mean level): Td/2 exactly."""
    half, delta = 3.7, 0.05
    times = [100.0 + k * half + (-1) ** k * delta for k in range(13)]
    cycles = [HalfCycle(a, b, 0.5 * (a + b), (-1) ** k * 0.1, 0.0, 0) for k, (a, b) in enumerate(pairwise(times))]
    fitted_half, std, used = fit_half_period(cycles, 3.0)
    assert fitted_half == pytest.approx(half, rel=1e-12) and std == pytest.approx(0.0, abs=1e-9) and used == 13


def test_parabolic_vertex_of_a_parabola_with_uneven_spacing():
    def x(t):
        return 2.0 - 3.0 * (t - 1.3) ** 2

    t_v, x_v = parabolic_vertex(1.0, x(1.0), 1.2, x(1.2), 1.7, x(1.7))
    assert (t_v, x_v) == (pytest.approx(1.3, rel=1e-12), pytest.approx(2.0, rel=1e-12))


def test_level_from_extremes_binomial_weights_leave_the_stated_residual():
    level, amplitude, r = 0.04, 0.2, 0.8
    extremes = [level + amplitude * (-r) ** n for n in range(1, 5)]
    # (E1 + 3E2 + 3E3 + E4)/8 leaves A(−r)(1 − r)³/8 (the docstring's A(1−r)³/8, with the sign of E1)
    assert level_from_extremes(extremes) == pytest.approx(level - amplitude * r * (1 - r) ** 3 / 8, rel=1e-12)
    undamped = [level + amplitude * (-1) ** n for n in range(1, 5)]
    assert level_from_extremes(undamped) == pytest.approx(level, abs=1e-15)
    assert level_from_extremes(extremes[:1]) is None


def test_detector_on_a_sampled_heeled_sine_finds_half_periods_amplitude_and_heel():
    period, heel, amplitude, rate = 10.0, math.radians(3.0), math.radians(8.0), 20.0
    detector = CycleDetector()
    found = []
    for t in np.arange(0.0, 200.0, 1.0 / rate):
        hc = detector.update(float(t), heel + amplitude * math.sin(2 * math.pi * t / period))
        if hc is not None:
            found.append(hc)
    steady = found[12:]  # once the level (smoothed over turning points) has settled
    assert len(found) >= 36
    assert [hc.duration for hc in steady] == pytest.approx([period / 2] * len(steady), rel=2e-3)
    assert [hc.amplitude for hc in steady] == pytest.approx([amplitude] * len(steady), rel=2e-3)
    assert detector.level == pytest.approx(heel, abs=math.radians(0.05))
    signs = [hc.extreme > 0 for hc in steady]
    assert all(a != b for a, b in pairwise(signs))  # successive half cycles swing to opposite sides


def test_detector_restarts_the_sequence_across_a_gap():
    detector = CycleDetector(max_gap_s=1.0)
    cycles = []
    for t in [*np.arange(0.0, 60.0, 0.05), *np.arange(70.0, 130.0, 0.05)]:
        hc = detector.update(float(t), math.sin(2 * math.pi * t / 8.0))
        if hc is not None:
            cycles.append(hc)
    before = [hc for hc in cycles if hc.t_end < 60.0]
    after = [hc for hc in cycles if hc.t_start > 70.0]
    assert before and after and len(before) + len(after) == len(cycles)  # none spans the gap
    assert {hc.sequence for hc in before} == {0} and {hc.sequence for hc in after} == {1}
