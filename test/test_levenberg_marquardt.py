"""The bounded Levenberg–Marquardt solver behind the seaway fits, on problems whose solutions are known
outside the code: test problems with closed-form minima (Moré, Garbow & Hillstrom 1981, ACM TOMS 7),
a bounded minimum, and scipy's `least_squares` on the seaway models themselves."""

import math

import numpy as np
import pytest
from scipy.optimize import least_squares

from roll_monitor.core.estimation import levenberg_marquardt, seaway_fit


def rosenbrock(theta):
    """Moré, Garbow & Hillstrom problem 1: r = (10 (θ2 − θ1²), 1 − θ1), minimum 0 at (1, 1)."""
    x1, x2 = theta[:, 0], theta[:, 1]
    r = np.stack([10 * (x2 - x1**2), 1 - x1], axis=1)
    jac = np.zeros((len(theta), 2, 2))
    jac[:, 0, 0], jac[:, 0, 1], jac[:, 1, 0] = -20 * x1, 10.0, -1.0
    return r, jac


def test_rosenbrock_from_the_standard_start():
    solution = levenberg_marquardt.solve(rosenbrock, [[-1.2, 1.0]], [-np.inf] * 2, [np.inf] * 2).row(0)
    np.testing.assert_allclose(solution.x, [1.0, 1.0], atol=1e-6)
    assert solution.cost < 1e-12


def test_a_batch_solves_each_problem_as_alone():
    """Problems in one batch converge at their own pace: each row as when solved alone."""
    starts = [[-1.2, 1.0], [0.5, 0.5], [2.0, -1.0]]
    batch = levenberg_marquardt.solve(rosenbrock, starts, [-3.0] * 2, [3.0] * 2)
    for b, start in enumerate(starts):
        alone = levenberg_marquardt.solve(rosenbrock, [start], [-3.0] * 2, [3.0] * 2)
        np.testing.assert_allclose(batch.x[b], alone.x[0], rtol=1e-12)
        np.testing.assert_allclose(batch.x[b], [1.0, 1.0], atol=1e-6)


def test_exponential_decay_is_recovered_exactly():
    """y = a e^(−b t) sampled without noise: the fit returns a and b."""
    t = np.linspace(0.0, 5.0, 40)
    y = 2.5 * np.exp(-0.7 * t)

    def model(theta):
        a, b = theta[:, :1], theta[:, 1:]
        e = np.exp(-b * t)
        return a * e - y, np.stack([e, -a * t * e], axis=2)

    solution = levenberg_marquardt.solve(model, [[1.0, 0.1]], [0.0, 0.0], [10.0, 10.0]).row(0)
    np.testing.assert_allclose(solution.x, [2.5, 0.7], rtol=1e-8)


def test_minimum_outside_the_box_lands_on_its_bound():
    """½((θ1 − 3)² + (θ2 + 1)²) over θ1 ≤ 2, θ2 ≥ 0: the constrained minimum is (2, 0)."""

    def model(theta):
        return theta - np.array([3.0, -1.0]), np.broadcast_to(np.eye(2), (len(theta), 2, 2))

    solution = levenberg_marquardt.solve(model, [[0.5, 0.5]], [-5.0, 0.0], [2.0, 5.0]).row(0)
    np.testing.assert_allclose(solution.x, [2.0, 0.0], atol=1e-12)
    assert solution.cost == pytest.approx(0.5 * (1.0 + 1.0))


def test_returns_residuals_and_jacobian_at_the_solution():
    solution = levenberg_marquardt.solve(rosenbrock, [[0.0, 0.0]], [-2.0, -2.0], [2.0, 2.0]).row(0)
    r, jac = (v[0] for v in rosenbrock(solution.x[None]))
    np.testing.assert_array_equal(solution.fun, r)
    np.testing.assert_array_equal(solution.jac, jac)
    assert solution.cost == pytest.approx(0.5 * float(r @ r))


def noisy_resonance(seed=3):
    """A second-order frequency response 1/(ω0² − ω² + 2iζω0ω) with 5 % complex noise, ω0 = 0.6 rad/s."""
    rng = np.random.default_rng(seed)
    omega = np.linspace(0.35, 1.0, 50)
    h = 1.0 / (0.6**2 - omega**2 + 2j * 0.06 * 0.6 * omega)
    h = h * (1 + 0.05 * (rng.standard_normal(omega.size) + 1j * rng.standard_normal(omega.size)))
    return omega, h, np.ones_like(omega) / np.abs(h)


def test_frequency_response_fit_agrees_with_scipy():
    """The seaway frequency-response model (variable projection) solved here and by scipy's trust-region
    reflective least_squares reaches the same (ln ω0, ln ζ)."""
    omega, h, weight = noisy_resonance()
    args = (omega, h[None], weight[None], float(np.mean(omega)), 1)
    lower, upper = [math.log(0.3), math.log(0.003)], [math.log(1.2), math.log(0.5)]
    start = [math.log(0.55), math.log(0.05)]
    ours = levenberg_marquardt.solve(lambda th: seaway_fit._frf_model(th, *args), [start], lower, upper).row(0)
    theirs = least_squares(
        lambda th: seaway_fit._frf_model(th[None], *args)[0][0],
        start,
        jac=lambda th: seaway_fit._frf_model(th[None], *args)[1][0],
        bounds=(lower, upper),
        x_scale="jac",
        xtol=1e-12,
        ftol=1e-12,
    )
    np.testing.assert_allclose(ours.x, theirs.x, atol=1e-6)
    assert ours.cost == pytest.approx(theirs.cost, rel=1e-9)
    assert math.exp(ours.x[0]) == pytest.approx(0.6, rel=0.01)


def test_frequency_response_jacobian_matches_central_differences():
    omega, h, weight = noisy_resonance()
    args = (omega, h[None], weight[None], float(np.mean(omega)), 1)
    theta = np.array([[math.log(0.62), math.log(0.08)]])
    _, jac = seaway_fit._frf_model(theta, *args)
    for j in range(2):
        step = np.zeros(2)
        step[j] = 1e-6
        numeric = (seaway_fit._frf_model(theta + step, *args)[0] - seaway_fit._frf_model(theta - step, *args)[0]) / 2e-6
        np.testing.assert_allclose(jac[:, :, j], numeric, rtol=1e-5, atol=1e-6 * np.max(np.abs(numeric)))


def test_log_spectrum_jacobian_matches_central_differences():
    omega = np.linspace(0.3, 1.0, 30)
    target = np.log(1.0 / ((0.6**2 - omega**2) ** 2 + (2 * 0.05 * 0.6 * omega) ** 2))
    theta = np.array([[math.log(0.58), math.log(0.07), 0.3, 1.5, -0.4]])
    _, jac = seaway_fit._log_model(theta, omega, target[None], 0.6)
    for j in range(theta.size):
        step = np.zeros(theta.size)
        step[j] = 1e-6
        numeric = (
            seaway_fit._log_model(theta + step, omega, target[None], 0.6)[0]
            - seaway_fit._log_model(theta - step, omega, target[None], 0.6)[0]
        ) / 2e-6
        np.testing.assert_allclose(jac[:, :, j], numeric, rtol=1e-5, atol=1e-7)
