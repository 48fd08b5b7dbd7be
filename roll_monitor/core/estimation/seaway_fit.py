"""Spectral fits behind the seaway T0 estimator: the frequency response of roll against an
excitation proxy (heave acceleration or pitch), and the roll spectrum alone.

Spectra are Welch averages (Hann segments, 50 % overlap) of K segment FFTs X_k, Y_k
(Bendat & Piersol, *Random Data*, 4th ed. 2010, §11.5–11.6)::

    Gxx = mean |X_k|²,  Gyy = mean |Y_k|²,  Gxy = mean conj(X_k) Y_k,
    H1 = Gxy / Gxx,     γ² = |Gxy|² / (Gxx Gyy),
    σ(|H1|)/|H1| ≈ √((1 − γ²) / (2 K γ²))            (Bendat & Piersol eq. 9.90)

Roll per unit excitation is a second-order system times a slowly varying complex gain (the
moment per unit heave acceleration is k sin μ / ωe² · ω0² r, constant in beam seas at rest and
slowly varying with speed, heading and the ship's size)::

    H(ω) = (c0 + c1 (ω − ωc)/ωc) / (ω0² − ω² + 2 i ζ ω0 ω)

fitted by weighted least squares (residuals divided by the Bendat–Piersol σ) with the linear
gains c projected out (variable projection, Golub & Pereyra 1973), over (ln ω0, ln ζ). On roll
alone the Welch roll spectrum is fitted by ``Gyy = A (ω/ωc)^p / |ω0² − ω² + 2iζω0ω|²``
(a resonance times a locally smooth, power-law sea) in the log domain.

Uncertainty of ln ω0: the larger of the delete-one-segment jackknife over the K Welch segments
(Efron & Stein 1981; Thomson & Chave 1991 for spectra) and the fit covariance scaled by the
misfit, plus in quadrature a resolution floor (a quarter of the Welch bin width over ω0) and, for
the frequency response, the shift of ln ω0 when the gain polynomial gets one more degree (the
gain model's own error). ζ from the fit is the equivalent linear damping at the observed roll level (stochastic
linearisation, Roberts & Spanos 1990), corrected for the widening of the resonance by the Welch
estimate's spectral window (``spectral_window``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from roll_monitor.core.estimation import levenberg_marquardt, spectral_window

ZETA_BOUNDS = (0.003, 0.5)
MIN_FIT_COHERENCE = 0.1  # bins with less γ² carry almost no weight anyway
SUPPORT = 0.3  # coherent bins are counted within ω0 (1 ± SUPPORT)
RESOLUTION_FRACTION = 0.25  # σ floor of ln ω0: this fraction of the Welch bin width over ω0
P_BOUND = 12.0  # bound on the smooth factor's log-log coefficients
NOISE_MARGIN = 10.0  # spectral ratio: bins where both spectra stand this far above their noise floor
PROXY_DYNAMIC_RANGE = 1e-3  # and the proxy within this fraction of its peak (both the ratio and the response)


@dataclass(frozen=True)
class Segments:
    """Per-segment FFTs (rows) of the roll y and of each proxy; f in rad/s."""

    omega: np.ndarray
    roll: np.ndarray
    proxies: dict


@dataclass(frozen=True)
class Fit:
    omega0: float
    zeta: float  # as fitted: widened by the Welch window (damping() corrects it)
    std_ln_omega0: float  # the larger of jackknife and scaled-covariance σ of ln ω0
    std_zeta: float
    band: tuple  # (ω_lo, ω_hi) of the bins used, rad/s
    bins_below: int  # used bins below ω0 and above it
    bins_above: int
    coherence: float  # mean γ² over the band (1 on roll alone)
    misfit: float  # reduced χ²
    std_ln_omega0_random: float = 0.0  # the statistical part alone: the delete-one-segment jackknife
    # the ζ this fit finds in its own model with damping ζ seen through the Welch window (None: as fitted)
    apparent_zeta: Callable[[float], float] | None = field(default=None, compare=False, repr=False)

    def damping(self) -> tuple[float, float]:
        """(D, σD): ζ corrected for the widening of the resonance by the Welch window, σ scaled by
        the correction's slope (``spectral_window.corrected_damping``; infinite when the resonance
        is no wider than the window). Computed when asked: only the reported fit's D is."""
        if self.apparent_zeta is None:
            return self.zeta, self.std_zeta
        zeta, slope = spectral_window.corrected_damping(self.zeta, ZETA_BOUNDS, self.apparent_zeta)
        return zeta, self.std_zeta * slope

    def window_zeta(self) -> float | None:
        """The least ζ a resonance can show through the Welch window: what this fit finds in its own
        model with the least damping it allows (ZETA_BOUNDS[0]), windowed; None without a window model."""
        return None if self.apparent_zeta is None else self.apparent_zeta(ZETA_BOUNDS[0])


def segment_starts(n_samples: int, nperseg: int) -> np.ndarray:
    """The first sample of each half-overlapping Welch segment of nperseg samples in n_samples."""
    return np.arange(0, n_samples - nperseg + 1, nperseg // 2)


def segment_ffts(fs_hz: float, nperseg: int, roll: np.ndarray, proxies: dict, exclude=None) -> Segments:
    """Hann-windowed, linearly detrended segments with 50 % overlap, FFT of each; without the
    segments that hold a sample where `exclude` (a boolean array like roll) is True."""
    starts = segment_starts(roll.size, nperseg)
    if exclude is not None:
        spoiled = np.r_[0, np.cumsum(exclude)]
        starts = starts[spoiled[starts + nperseg] == spoiled[starts]]
    window = np.hanning(nperseg)
    ramp = np.linspace(-1.0, 1.0, nperseg)

    def ffts(x):
        seg = x[starts[:, None] + np.arange(nperseg)]  # (segments, nperseg), none at all included
        slope = seg @ ramp / (ramp @ ramp)
        seg = seg - seg.mean(axis=1, keepdims=True) - slope[:, None] * ramp
        return np.fft.rfft(seg * window, axis=1)

    omega = 2 * math.pi * np.fft.rfftfreq(nperseg, 1.0 / fs_hz)
    return Segments(omega, ffts(roll), {name: ffts(x) for name, x in proxies.items()})


def _gain_basis(omega, centre, degree):
    """The slowly varying gain's polynomial terms ((ω − ωc)/ωc)^j, j = 0…degree, on a new last axis."""
    return ((omega - centre) / centre)[..., None] ** np.arange(degree + 1)


def _frf_model(theta, omega, h1, weight, centre, degree):
    """For each row of θ = (ln ω0, ln ζ) (B × 2) with its h1 and weight (B × m): the weighted
    residuals of the frequency-response model with the gains projected out, as [real; imaginary]
    (variable projection, Golub & Pereyra 1973), and their Jacobian ∂r/∂θ (Golub & Pereyra 1973,
    eq. 4.6): with A = W B(θ), A = QR, c = A⁺y, r = Ac − y and P⊥ = I − QQᴴ,
    ∂r/∂θj = P⊥ (∂A/∂θj) c − Q R⁻ᴴ (∂A/∂θj)ᴴ r. Every column of B is the resonance
    R(ω) = 1/(ω0² − ω² + 2iζω0ω) times a polynomial, so ∂A/∂θj = (∂ ln R/∂θj) A with
    ∂ ln R/∂ ln ω0 = −R (2ω0² + 2iζω0ω) and ∂ ln R/∂ ln ζ = −R 2iζω0ω."""
    omega0, zeta = np.exp(theta[:, :1]), np.exp(theta[:, 1:2])
    damping = 2j * zeta * omega0 * omega
    resonance = 1.0 / (omega0**2 - omega**2 + damping)
    a = (resonance * weight)[:, :, None] * _gain_basis(omega, centre, degree)  # A = W B(θ), B × m × (degree + 1)
    q, upper = np.linalg.qr(a)
    q_h = np.conj(np.swapaxes(q, 1, 2))
    y = (h1 * weight)[:, :, None]
    fitted = q @ (q_h @ y)
    r = fitted - y
    dlog = np.stack([-resonance * (2 * omega0**2 + damping), -resonance * damping], axis=2)
    da_c = dlog * fitted  # (∂A/∂θj) c, since A c is the fitted response
    first = da_c - q @ (q_h @ da_c)
    second = q @ np.linalg.solve(np.conj(np.swapaxes(upper, 1, 2)), np.conj(np.swapaxes(a, 1, 2)) @ (np.conj(dlog) * r))
    jac = first - second
    return np.concatenate([r[:, :, 0].real, r[:, :, 0].imag], axis=1), np.concatenate([jac.real, jac.imag], axis=1)


def _log_model(theta, omega, log_target, centre):
    """For each row of θ = (ln ω0, ln ζ, ln A, p_1…) (B × p) with its log_target (B × m): the
    residuals of the log-domain resonance-times-power-law model and ∂r/∂θ. With
    R = (ω0² − ω²)² + (2ζω0ω)², ∂ ln R/∂ ln ω0 = (4ω0²(ω0² − ω²) + 8ζ²ω0²ω²)/R and
    ∂ ln R/∂ ln ζ = 8ζ²ω0²ω²/R; 1 for ln A, x^j for p_j."""
    omega0, zeta, log_a = np.exp(theta[:, :1]), np.exp(theta[:, 1:2]), theta[:, 2:3]
    w2, o2 = omega**2, omega0**2
    damping_term = 8 * zeta**2 * o2 * w2
    resonance = (o2 - w2) ** 2 + damping_term / 2
    powers = np.log(omega / centre)[:, None] ** np.arange(1, theta.shape[1] - 2)  # m × (p − 3)
    residuals = log_a + theta[:, 3:] @ powers.T - np.log(resonance) - log_target
    columns = [-(4 * o2 * (o2 - w2) + damping_term) / resonance, -damping_term / resonance, np.ones_like(resonance)]
    smooth_columns = np.broadcast_to(powers, resonance.shape + powers.shape[1:])
    return residuals, np.concatenate([np.stack(columns, axis=2), smooth_columns], axis=2)


def _solve(model, theta0, lower, upper, *args) -> levenberg_marquardt.Solution:
    """Each row of theta0 solved with its row of every batched argument (2-D arrays are per row)."""
    return levenberg_marquardt.solve(lambda theta: model(theta, *args), theta0, lower, upper)


def _best_start(solution: levenberg_marquardt.Solution) -> levenberg_marquardt.Solution:
    """The start (row) with the least cost; the first of equals."""
    return solution.row(int(np.argmin(solution.cost)))


def _noise_floor(spectrum, omega) -> float:
    """A channel's noise floor: the median of its spectrum over the top quarter of the frequency
    axis (0.75–1 × Nyquist), above any sea the ship meets."""
    return float(np.median(spectrum[omega >= 0.75 * omega[-1]]))


def _with_support(fit: Fit, omega, usable) -> Fit:
    """The fit with bins_below / bins_above: the usable bins within ω0 (1 ± SUPPORT) on each side."""
    below = np.count_nonzero(usable & (omega >= fit.omega0 * (1 - SUPPORT)) & (omega < fit.omega0))
    above = np.count_nonzero(usable & (omega <= fit.omega0 * (1 + SUPPORT)) & (omega > fit.omega0))
    return replace(fit, bins_below=int(below), bins_above=int(above))


def _std_from_cov(result, n_params_total):
    m = result.fun.size
    dof = max(m - n_params_total, 1)
    s2 = float(result.fun @ result.fun) / dof
    try:
        cov = np.linalg.inv(result.jac.T @ result.jac) * s2
    except np.linalg.LinAlgError:
        return None, s2
    return cov, s2


def jackknife_variance(estimates: np.ndarray) -> np.ndarray:
    """Delete-one jackknife variance of each column of K leave-one-out estimates (rows):
    (K − 1)/K Σ (θ_(i) − θ̄)² (Efron & Stein 1981, *Ann. Statist.* 9)."""
    k = estimates.shape[0]
    return (k - 1) / k * np.sum((estimates - estimates.mean(axis=0)) ** 2, axis=0)


def _fit_with_sigma(best, cov, s2, jackknife_rows, richer, resolution, band_omega, coherence) -> Fit:
    """The Fit at the solution θ = (ln ω0, ln ζ, …) with σ(ln ω0): the larger of the delete-one-segment
    jackknife (Efron & Stein 1981: (K − 1)/K Σ (θ_(i) − θ̄)²) and the misfit-scaled covariance, with
    the resolution floor and the shift to the richer model's ω0 in quadrature; σ(ln ζ) the same way,
    with the shift of the richer model's ζ in quadrature."""
    jack_var = jackknife_variance(np.asarray(jackknife_rows))
    omega0, zeta = math.exp(best.x[0]), math.exp(best.x[1])
    std_ln_w = math.sqrt(
        max(cov[0, 0], jack_var[0]) + (RESOLUTION_FRACTION * resolution / omega0) ** 2 + (richer.x[0] - best.x[0]) ** 2
    )
    return Fit(
        omega0,
        zeta,
        std_ln_w,
        zeta * math.sqrt(max(cov[1, 1], jack_var[1]) + (richer.x[1] - best.x[1]) ** 2),
        (float(band_omega[0]), float(band_omega[-1])),
        int(np.count_nonzero(band_omega < omega0)),
        int(np.count_nonzero(band_omega > omega0)),
        coherence,
        s2,
        math.sqrt(jack_var[0]),
    )


def frf_fit(seg: Segments, proxy: str, omega_range, min_coherence=0.3, degree=1, span=(0.6, 1.7)) -> Fit | None:
    """Fit H1(roll / proxy) with the second-order model; None if no coherent band holds a resonance.

    bins_below / bins_above count the bins with γ² ≥ min_coherence within ω0 (1 ± SUPPORT)."""
    x, y = seg.proxies[proxy], seg.roll
    k = x.shape[0]
    gxx = np.mean(np.abs(x) ** 2, axis=0)
    gyy = np.mean(np.abs(y) ** 2, axis=0)
    gxy = np.mean(np.conj(x) * y, axis=0)
    omega = seg.omega
    with np.errstate(divide="ignore", invalid="ignore"):
        h1 = gxy / gxx
        coh = np.abs(gxy) ** 2 / (gxx * gyy)
    in_range = (omega >= omega_range[0]) & (omega <= omega_range[1]) & np.isfinite(coh)
    if not np.any(in_range):
        return None
    # noise in the proxy biases H1 = H Gss / (Gss + Gnn) (Bendat & Piersol 2010, ch. 6; Antoni,
    # Wagstaff & Henrio 2004, IEEE Trans. Instrum. Meas. 53): where the proxy stands barely above its
    # noise that factor peaks with the proxy's own spectrum and fakes a resonance at the waves'
    # peak; NOISE_MARGIN above the floor keeps it within 10 %
    good = (
        in_range
        & (coh >= MIN_FIT_COHERENCE)
        & (gxx >= PROXY_DYNAMIC_RANGE * np.max(gxx[in_range]))
        & (gxx >= NOISE_MARGIN * _noise_floor(gxx, omega))
    )
    if np.count_nonzero(good) < 6:
        return None
    score = np.where(good, np.abs(h1) * coh, 0.0)
    omega_init = float(omega[int(np.argmax(score))])
    point: _FrfBand | None = None
    for _ in range(3):  # re-centre the band on the fitted resonance
        band = good & (omega >= omega_init * span[0]) & (omega <= omega_init * span[1])
        if np.count_nonzero(band) < 2 * (degree + 1) + 3:
            return None
        point = _FrfBand(omega[band], x[:, band], y[:, band], h1[band], coh[band], k, degree, omega_init)
        if abs(point.omega0 / omega_init - 1) < 0.02:
            break
        omega_init = point.omega0
    assert point is not None  # the loop ran at least once
    fit = point.with_uncertainty(float(omega[1] - omega[0]))
    return None if fit is None else _with_support(fit, omega, (coh >= min_coherence) & good)


class _FrfBand:
    """The weighted least-squares fit of the frequency-response model over one band (three damping
    starts); its uncertainty (jackknife, gain-model term) only for the band finally kept."""

    def __init__(self, omega, xb, yb, h1, coh, k, degree, omega_init):
        self.omega, self.xb, self.yb, self.h1, self.coh, self.k, self.degree = omega, xb, yb, h1, coh, k, degree
        self.centre = float(np.mean(omega))
        self.weight = 1.0 / (np.abs(h1) * np.sqrt((1 - np.clip(coh, 0, 0.999)) / (2 * k * np.clip(coh, 1e-3, 1))))
        self.lower = [math.log(omega[0] * 0.8), math.log(ZETA_BOUNDS[0])]
        self.upper = [math.log(omega[-1] * 1.2), math.log(ZETA_BOUNDS[1])]
        ln_omega = min(max(math.log(omega_init), self.lower[0] + 1e-6), self.upper[0] - 1e-6)
        starts = [[ln_omega, math.log(zeta0)] for zeta0 in (0.02, 0.05, 0.15)]
        self.best = _best_start(self._solve(starts, self.h1, self.weight, degree))
        self.omega0 = math.exp(self.best.x[0])

    def _solve(self, theta0, h1, weight, degree):
        """theta0 (B × 2) with h1 and weight of one row each (m) or per row (B × m)."""
        rows = (len(theta0), self.omega.size)
        h1, weight = np.broadcast_to(h1, rows), np.broadcast_to(weight, rows)
        return _solve(_frf_model, theta0, self.lower, self.upper, self.omega, h1, weight, self.centre, degree)

    def with_uncertainty(self, resolution) -> Fit | None:
        """The Fit with σ: the larger of the delete-one-segment jackknife and the misfit-scaled
        covariance, with the resolution floor and the gain-model term in quadrature; None if singular."""
        best, k, degree = self.best, self.k, self.degree
        cov, s2 = _std_from_cov(best, 2 + 2 * (degree + 1))
        if cov is None:
            return None
        # jackknife: row i of each spectrum leaves Welch segment i out
        px, py, pxy = np.abs(self.xb) ** 2, np.abs(self.yb) ** 2, np.conj(self.xb) * self.yb
        gxx, gyy, gxy = ((p.sum(axis=0) - p) / (k - 1) for p in (px, py, pxy))
        h = gxy / gxx
        c = np.clip(np.abs(gxy) ** 2 / (gxx * gyy), 1e-3, 0.999)
        w = 1.0 / (np.abs(h) * np.sqrt((1 - c) / (2 * (k - 1) * c)))
        rows = self._solve(np.tile(best.x, (k, 1)), h, w, degree).x
        # gain-model error: how far ω0 moves when the gain gets one more polynomial degree
        richer = self._solve([best.x], self.h1, self.weight, degree + 1).row(0)
        fit = _fit_with_sigma(best, cov, s2, rows, richer, resolution, self.omega, float(np.mean(self.coh)))
        gains = self._gains()
        return replace(fit, apparent_zeta=lambda zeta: self._apparent_zeta(zeta, gains, resolution))

    def _gains(self) -> np.ndarray:
        """The fitted gain polynomial's coefficients c (the linear parameters variable projection
        leaves out), by weighted least squares at the solution (ω0, ζ)."""
        omega0, zeta = np.exp(self.best.x)
        resonance = 1.0 / (omega0**2 - self.omega**2 + 2j * zeta * omega0 * self.omega)
        design = (resonance * self.weight)[:, None] * _gain_basis(self.omega, self.centre, self.degree)
        return np.linalg.lstsq(design, self.h1 * self.weight, rcond=None)[0]

    def _apparent_zeta(self, zeta, gains, bin_width) -> float:
        """ζ fitted, as the data were, to the Welch estimate of the fitted response (gains c) with damping ζ."""
        omega0 = math.exp(self.best.x[0])

        def response(w):
            return (_gain_basis(w, self.centre, self.degree) @ gains) / (omega0**2 - w**2 + 2j * zeta * omega0 * w)

        h1 = spectral_window.windowed(response, self.omega, bin_width)
        theta = [[self.best.x[0], math.log(zeta)]]
        return math.exp(self._solve(theta, h1, self.weight, self.degree).x[0, 1])


class _LogBand:
    """Fit ``log G = log A + Σ_j p_j ln^j(ω/ωc) − ln|ω0² − ω² + 2iζω0ω|²`` (j = 1…degree) to
    log_target(keep) over the band (three damping starts); its uncertainty only for the band kept.

    σ(ln ω0): the larger of the jackknife over the K segments (log_target of all segments but one)
    and the misfit-scaled covariance; then, in quadrature, the resolution floor and the shift of
    ln ω0 when the smooth factor gets one more degree (how much the answer rests on its shape)."""

    def __init__(self, omega, band, log_target, k, peak, degree):
        self.ob, self.log_target, self.k, self.degree = omega[band], log_target, k, degree
        self.resolution = float(omega[1] - omega[0])
        self.centre = float(np.mean(self.ob))
        self.lower = [math.log(self.ob[0] * 0.8), math.log(ZETA_BOUNDS[0]), -np.inf] + [-P_BOUND] * degree
        self.upper = [math.log(self.ob[-1] * 1.2), math.log(ZETA_BOUNDS[1]), np.inf] + [P_BOUND] * degree
        self.target = log_target(np.ones(k, bool))
        w_start = min(max(math.log(peak), self.lower[0] + 1e-6), self.upper[0] - 1e-6)
        log_a0 = float(np.max(self.target)) + math.log((2 * 0.05 * peak**2) ** 2)
        starts = [[w_start, math.log(z), log_a0 + 2 * math.log(z / 0.05)] + [0.0] * degree for z in (0.02, 0.05, 0.15)]
        self.best = _best_start(self._fit(self.target, starts))
        self.omega0 = math.exp(self.best.x[0])

    def _fit(self, target, theta0, deg=None):
        """theta0 (B × p, p ≤ 3 + deg: padded with zeros) with target of one row (m) or per row (B × m)."""
        deg = self.degree if deg is None else deg
        extra = [-P_BOUND] * (deg - self.degree), [P_BOUND] * (deg - self.degree)
        lo, hi = self.lower[: 3 + deg] + extra[0], self.upper[: 3 + deg] + extra[1]
        theta0 = np.asarray(theta0, float)[:, : 3 + deg]
        theta0 = np.pad(theta0, ((0, 0), (0, 3 + deg - theta0.shape[1])))
        target = np.broadcast_to(target, (theta0.shape[0], self.ob.size))
        return _solve(_log_model, theta0, lo, hi, self.ob, target, self.centre)

    def with_uncertainty(self) -> tuple[Fit, list] | None:
        """(Fit with σ, [p_1…]); None if the covariance is singular."""
        best, k, ob = self.best, self.k, self.ob
        cov, s2 = _std_from_cov(best, 3 + self.degree)
        if cov is None:
            return None
        targets = np.stack([self.log_target(np.arange(k) != drop) for drop in range(k)])
        rows = self._fit(targets, np.tile(best.x, (k, 1))).x
        richer = self._fit(self.target, [best.x], self.degree + 1).row(0)
        fitted = _fit_with_sigma(best, cov, s2, rows, richer, self.resolution, ob, 1.0)
        return replace(fitted, apparent_zeta=self._apparent_zeta), [float(v) for v in best.x[3:]]

    def _apparent_zeta(self, zeta) -> float:
        """ζ fitted, as the data were, to the Welch estimate of the fitted spectrum with damping ζ."""
        theta = self.best.x.copy()
        theta[1] = math.log(zeta)

        def spectrum(w):
            log_model, _ = _log_model(theta[None, :], w.ravel(), np.zeros((1, w.size)), self.centre)
            return np.exp(log_model[0]).reshape(w.shape)

        target = np.log(spectral_window.windowed(spectrum, self.ob, self.resolution))
        return math.exp(self._fit(target, [theta]).x[0, 1])


def spectrum_fit(seg: Segments, omega_range, span=(0.6, 1.7)) -> tuple[Fit, float] | None:
    """Fit the roll spectrum alone: a resonance times a power-law sea (fit, exponent p), jackknife σ."""
    y = seg.roll
    omega = seg.omega
    gyy = np.mean(np.abs(y) ** 2, axis=0)
    in_range = (omega >= omega_range[0]) & (omega <= omega_range[1])
    if not np.any(in_range):
        return None
    peak = float(omega[in_range][int(np.argmax(gyy[in_range]))])
    band = (omega >= peak * span[0]) & (omega <= peak * span[1]) & (omega > 0)
    if np.count_nonzero(band) < 8:
        return None
    result = _LogBand(
        omega, band, lambda keep: np.log(np.mean(np.abs(y[keep][:, band]) ** 2, axis=0)), y.shape[0], peak, 1
    ).with_uncertainty()
    if result is None:
        return None
    return result[0], result[1][0]


def ratio_fit(seg: Segments, proxy: str, omega_range, span=(0.6, 1.7)) -> tuple[Fit, float] | None:
    """Fit the ratio of the roll spectrum to a proxy's, ``Gyy/Gxx = A (ω/ωc)^p |H(ω)|²``: (fit, p).

    Roll and the proxy are driven by the same waves, roll through the ship's resonance. Where both
    respond to long waves in proportion to the wave slope or the vertical acceleration (roll moment
    ∝ k sin μ, pitch ∝ k cos μ, heave acceleration ∝ ωe²), the waves' spectrum cancels from the
    ratio of the two auto-spectra and leaves |H|² times a smooth factor, whatever the coherence:
    short-crested seas, which decorrelate roll from heave and pitch, leave the ratio alone as long
    as the spreading does not change across the resonance (the ship as a wave buoy: Nielsen 2006,
    *Marine Structures* 19, 33–69; auto-spectra as in Bendat & Piersol §9.2). Bins count only where
    both spectra stand NOISE_MARGIN above their noise floors (the median of the top quarter of the
    frequency axis, above any sea) and the proxy within PROXY_DYNAMIC_RANGE of its peak. Support
    counts (bins_below/above) are the usable bins within ω0 (1 ± SUPPORT)."""
    x, y = seg.proxies[proxy], seg.roll
    omega = seg.omega
    gxx = np.mean(np.abs(x) ** 2, axis=0)
    gyy = np.mean(np.abs(y) ** 2, axis=0)
    in_range = (omega >= omega_range[0]) & (omega <= omega_range[1]) & (omega > 0)
    if not np.any(in_range) or not np.any(gxx[in_range] > 0):
        return None
    usable = (
        in_range
        & (gxx >= NOISE_MARGIN * _noise_floor(gxx, omega))
        & (gyy >= NOISE_MARGIN * _noise_floor(gyy, omega))
        & (gxx >= PROXY_DYNAMIC_RANGE * np.max(gxx[in_range]))
    )
    if np.count_nonzero(usable) < 8:
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(usable, gyy / gxx, 0.0)
    peak = float(omega[int(np.argmax(ratio))])
    point: _LogBand | None = None
    for _ in range(3):  # re-centre the band on the fitted resonance
        band = usable & (omega >= peak * span[0]) & (omega <= peak * span[1])
        if np.count_nonzero(band) < 8:
            return None

        def log_ratio(keep, band=band):
            return np.log(
                np.mean(np.abs(y[keep][:, band]) ** 2, axis=0) / np.mean(np.abs(x[keep][:, band]) ** 2, axis=0)
            )

        point = _LogBand(omega, band, log_ratio, y.shape[0], peak, 1)
        if abs(point.omega0 / peak - 1) < 0.02:
            break
        peak = point.omega0
    assert point is not None  # the loop ran at least once
    result = point.with_uncertainty()
    if result is None:
        return None
    fit, (slope,) = result
    return _with_support(fit, omega, usable), slope


def _spectrum_within(seg: Segments, name: str, omega_range) -> tuple[np.ndarray, np.ndarray]:
    """(Welch spectrum of a proxy or of "roll" at every bin, mask of the bins within omega_range)."""
    x = seg.roll if name == "roll" else seg.proxies[name]
    return np.mean(np.abs(x) ** 2, axis=0), (seg.omega >= omega_range[0]) & (seg.omega <= omega_range[1])


def peak_omega(seg: Segments, name: str, omega_range) -> float | None:
    """Frequency of the largest Welch-spectrum bin of a proxy (or of "roll") within omega_range (rad/s)."""
    gxx, inside = _spectrum_within(seg, name, omega_range)
    if not np.any(inside) or not np.any(gxx[inside] > 0):
        return None
    return float(seg.omega[inside][int(np.argmax(gxx[inside]))])


def roll_share(seg: Segments, omega0: float, omega_range) -> float:
    """Roll's Welch spectrum at ω0 (the largest of the bin nearest it and its two neighbours) over
    roll's largest bin within omega_range: how much of the roll a resonance at ω0 carries."""
    gyy, inside = _spectrum_within(seg, "roll", omega_range)
    k = int(np.argmin(np.abs(seg.omega - omega0)))
    top = float(np.max(gyy[inside])) if np.any(inside) else 0.0
    return float(np.max(gyy[max(k - 1, 0) : k + 2])) / top if top > 0 else 0.0


def mean_period(seg: Segments, name: str, omega_range) -> tuple[float, float] | None:
    """(T1, σ(ln T1)): the mean encounter period 2π m0/m1 of a proxy's Welch spectrum within
    omega_range (s), the sea's own period as the ship meets it whatever her roll (T1 of
    DNV-RP-C205), and the delete-one-segment jackknife σ of its logarithm: how far two windows in
    one sea may differ."""
    x = seg.roll if name == "roll" else seg.proxies[name]
    inside = (seg.omega >= omega_range[0]) & (seg.omega <= omega_range[1])
    power = np.abs(x[:, inside]) ** 2  # one row per Welch segment
    m0, m1 = power.sum(axis=1), power @ seg.omega[inside]
    if not m1.sum() > 0:
        return None
    std_ln = 0.0
    if m0.size > 1:
        left_out = np.log(np.maximum(m0.sum() - m0, 1e-300) / np.maximum(m1.sum() - m1, 1e-300))
        std_ln = math.sqrt(float(jackknife_variance(left_out[:, None])[0]))
    return 2 * math.pi * float(m0.sum() / m1.sum()), std_ln
