"""Which of the seaway estimator's methods gives T0, and why none does: the checks each method
must pass, the confirmation and disagreement rules, and the combination of the methods that agree.

The methods (``seaway_fit``) are ranked: heave response, roll/heave ratio, roll/pitch ratio,
pitch response, roll spectrum. The first that passes every check, if it is one of the first three
(STANDS_ALONE), is reported when a second one
that passes every check agrees with it (within 2σ combined plus AGREEMENT_FLOOR of T0), or, where
no encounter fold can be near it, a proxy method alone (STANDS_ALONE, with MIN_SUPPORT_BINS on
each side, for a frequency response γ² ≥ ALONE_MIN_COHERENCE, and the resonance where the waves
excite it: at periods no shorter than its proxy's spectral peak with roll there within
MIN_ROLL_SHARE of its peak, or where roll's own spectrum peaks; a heave method never on a
proxy's spectral peak), and never when another method
that passes every check disagrees with it: then the sea does not show one resonance
(swell and wind sea from other directions bend one method's smooth factor, and which cannot be
told). Only a proxy method (STANDS_ALONE) leads: the pitch response (pitch's own response, no
pitch in beam seas) and the roll spectrum (the waves' peak pulls it) may confirm one, never give T0
themselves, alone or together. Where they are weak, known to find resonances that are not roll's
(the pitch response always, the roll spectrum on the waves' steeply rising flank), they neither
overrule nor enter the mean. A spectral ratio and the roll spectrum
do not confirm each other: both are fits of the roll spectrum; and the roll spectrum, whose sea is
a power law where a ratio has the measured proxy, does not overrule the heave response and both
ratios agreeing. The report is the inverse-variance mean
of the agreeing methods with the smallest σ scaled up by the Birge ratio (Birge 1932, Phys. Rev. 40).
A spectral ratio that stands alone adds to its σ, in quadrature, its shift from the roll spectrum
where that passes every check and is not weak: two models of one spectrum that part show a model
error that neither fit's σ holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from roll_monitor.core.estimation import seaway_fit


@dataclass(frozen=True)
class SeawayEstimate:
    """One window's result; natural_period_s is None with no_estimate_reason saying why."""

    natural_period_s: float | None
    natural_period_std_s: float | None
    damping: float | None  # equivalent linear damping ratio D at the observed roll level
    damping_std: float | None
    method: str  # one of METHOD_ORDER, or "none"
    window_start_s: float | None
    window_end_s: float | None
    roll_std_rad: float | None
    coherence: float | None  # mean γ² over the fitted band (frequency-response methods)
    no_estimate_reason: str | None
    # the statistical part of σ(T0) alone (delete-one-segment jackknife), without the scaled fit
    # covariance, the resolution floor and the gain-model term: biases that stay put while the sea does
    natural_period_random_std_s: float | None = None
    # what the sea looks like to the ship, independent of its roll: (mean encounter period of the
    # heave acceleration s, of pitch s, ln(σ pitch / σ heave), the jackknife σ of the two periods'
    # logarithms); NaN where a channel is absent
    sea_signature: tuple | None = None


def no_estimate(reason, start, end, roll_std=None, method="none", coherence=None) -> SeawayEstimate:
    return SeawayEstimate(None, None, None, None, method, start, end, roll_std, coherence, reason)


FOLD_BAND = 0.8  # with a fold at ωf, the fits use frequencies below FOLD_BAND ωf only
FOLD_LIMIT = 0.7  # and a resonance above FOLD_LIMIT ωf cannot be told from the fold
RANGE_MARGIN = 0.1  # a resonance must lie this fraction of ω0 inside the band searched
PEAK_TOLERANCE = 0.1  # a resonance within this fraction of a proxy's spectral peak may be that peak
ROLL_PEAK_SPAN = 1.7  # roll's own spectral peak is looked for within ω0 / ROLL_PEAK_SPAN … ω0 × ROLL_PEAK_SPAN
MIN_ROLL_SHARE = 1 / 3  # a resonance standing alone carries roll within this fraction of roll's peak there
AGREEMENT_FLOOR = 0.01  # two methods agree within 2 σ combined plus this fraction of T0
MIN_FRF_SUPPORT_BINS = 2  # a frequency response needs this many coherent bins on each side of ω0 (within ±30 %)
MIN_SUPPORT_BINS = 3  # a spectral ratio needs this many usable Welch bins on each side of ω0 (within ±30 %)
MAX_SEA_SLOPE = 8.0  # the roll spectrum is weak where its sea factor rises faster than ω^8 through T0
MAX_RATIO_SLOPE = 5.0  # a spectral ratio's smooth factor may vary at most as ω^±5 (pitch: waves ≥ the ship)
ALONE_MIN_COHERENCE = 0.6  # and only where roll follows the proxy that closely (mean γ² over the band)
STANDS_ALONE = ("frf_heave", "ratio_heave", "ratio_pitch")  # only these lead; below any fold they need no second
METHOD_ORDER = ("frf_heave", "ratio_heave", "ratio_pitch", "frf_pitch", "roll_spectrum")  # most trusted first


@dataclass(frozen=True)
class _Candidate:
    method: str
    fit: seaway_fit.Fit
    # a method known to find resonances that are not roll's in some seas: it may confirm another
    # method, but its disagreement does not overrule one, and it does not enter the mean
    weak: bool = False

    @property
    def period_s(self):
        return 2 * math.pi / self.fit.omega0

    @property
    def relative_std(self):
        return self.fit.std_ln_omega0


def decide(seg, proxies, omega_range, cfg, start, end, roll_std, known_fold=None, lowest_fold=None) -> SeawayEstimate:
    """Run every method; the first in METHOD_ORDER that passes every check, if it is a proxy method
    (STANDS_ALONE), is kept if another method that passes every check agrees with it, or, when the
    lowest fold the speed allows (lowest_fold, g/4V in rad/s; None: speed unknown) is well above it,
    alone; but never when another method that passes every check, and is not weak, disagrees with
    it (the roll spectrum does not, against two confirming methods). T0 is the inverse-variance
    mean of the agreeing methods that are not weak, σ the smallest of theirs scaled by the Birge
    ratio. With the waves' directions
    known, the fold is where it is (known_fold, rad/s; None: directions unknown): fits stay below
    it and a resonance near it is refused. The directions
    only ever make the rules stricter: a wave direction from a forecast or a wave radar may be off,
    and in bow seas at speed, where no system folds, a heave response with a roll of 0.5° stood
    alone at 5.41 ± 0.05 s for a ship of 8 s."""
    if not proxies:
        return no_estimate(
            "roll alone (no heave, no pitch signal) cannot tell the ship's resonance from the waves' peak",
            start,
            end,
            roll_std,
        )
    if known_fold is not None and math.isfinite(known_fold):
        omega_range = (omega_range[0], min(omega_range[1], FOLD_BAND * known_fold))
    peaks = {name: seaway_fit.peak_omega(seg, name, omega_range) for name in proxies}
    reasons, fitted, trusted = [], [], []  # reasons: (method, why it gives no T0)
    for method, candidate, problem in _checked_methods(seg, proxies, omega_range, cfg, known_fold, peaks):
        if candidate is not None:
            fitted.append(candidate)
            if problem is None:
                trusted.append(candidate)
        if problem:
            reasons.append((method, problem))
    trusted.sort(key=lambda c: METHOD_ORDER.index(c.method))
    if not trusted:
        return no_estimate("; ".join(why for _, why in reasons), start, end, roll_std)
    best = trusted[0]
    if best.method not in STANDS_ALONE:
        # two methods that each find resonances not roll's agree by chance: the pitch response
        # 7.80 s and the roll spectrum 7.60 s, both short, made 7.66 ± 0.10 s for a ship of 8 s
        # (−4.3 %, 3.4σ); through a rough IMU another 8 s ship came out 7.65 ± 0.11 s
        leads = (
            "neither the heave response nor a spectral ratio passes"
            if "heave" in proxies
            else "the roll/pitch ratio does not pass"
        )
        why = "; ".join(why for method, why in reasons if method in STANDS_ALONE)
        return no_estimate(
            f"{best.method} gives T0 ≈ {best.period_s:.1f} s, but {leads} its checks ({why}), and the pitch "
            "response and the roll spectrum are not trusted without one: they find resonances that are not "
            "roll's in some seas",
            start,
            end,
            roll_std,
            best.method,
            best.fit.coherence,
        )
    confirming = [c for c in trusted if c is not best and _agree(best, c) and _independent(best, c)]
    # two methods that pass every check and disagree: a sea of more than one system (swell and wind
    # sea from other directions) bends one method's smooth factor; which one cannot be told
    # the roll spectrum takes the sea for a power law where a ratio divides the measured proxy out:
    # against three methods on two proxies that agree, its dissent is its sea model's
    outvoted = len([c for c in confirming if not c.weak]) >= 2
    conflicting = [
        c
        for c in trusted
        if c is not best and not c.weak and not _agree(best, c) and not (outvoted and c.method == "roll_spectrum")
    ]
    if conflicting:
        others = ", ".join(f"{c.method} {c.period_s:.1f} ± {c.period_s * c.relative_std:.1f} s" for c in conflicting)
        return no_estimate(
            f"the methods disagree: {best.method} gives T0 ≈ {best.period_s:.1f} ± "
            f"{best.period_s * best.relative_std:.1f} s, {others}: the sea does not show one resonance",
            start,
            end,
            roll_std,
            best.method,
            best.fit.coherence,
        )
    # no fold can be near the resonance: a proxy method stands alone
    alone = (
        lowest_fold is not None
        and best.fit.omega0 <= FOLD_LIMIT * lowest_fold
        and best.fit.coherence >= ALONE_MIN_COHERENCE
        and min(best.fit.bins_below, best.fit.bins_above) >= MIN_SUPPORT_BINS
        and _excited(best, peaks, seg)
    )
    if not confirming and not alone:
        others = ", ".join(f"{c.method} {c.period_s:.1f} s" for c in fitted if c is not best) or "none"
        return no_estimate(
            f"{best.method} gives T0 ≈ {best.period_s:.1f} s but no independent method confirms it (others: {others})",
            start,
            end,
            roll_std,
            best.method,
            best.fit.coherence,
        )
    # a weak method vouches for the lead but neither moves T0 nor sets σ: what makes it weak is a
    # bias of its own (the roll spectrum on the sea's steep flank pulled 5.7 % short, σ 1.5 %, and
    # with its σ the mean was 13.71 ± 0.21 s for 14.5 s; without it 13.76 ± 0.30 s)
    # a spectral ratio that nothing independent confirms, where the roll spectrum (the other fit of
    # the same spectrum) is sound: where they part, one fit's smooth factor is wrong, and neither σ
    # holds that. On a single-summation sea a roll/pitch ratio stood alone at 15.28 ± 0.25 s for
    # 14.5 s (+5.4 %, 3.2σ), the roll spectrum at 14.88 s
    model_shift = 0.0
    if not confirming and best.method.startswith("ratio_"):
        spectrum = next((c for c in trusted if c.method == "roll_spectrum" and not c.weak), None)
        if spectrum is not None:
            model_shift = abs(math.log(spectrum.period_s / best.period_s))
    return _report([best, *(c for c in confirming if not c.weak)], cfg, start, end, roll_std, model_shift)


def _checked_methods(seg, proxies, omega_range, cfg, known_fold, peaks):
    """Each method in turn as (method, candidate, problem): candidate None where there is no fit or its
    σ is above the limit, problem None where the candidate passes every check (the reason otherwise)."""
    for name in ("heave", "pitch"):
        method = f"frf_{name}"
        if name not in proxies:
            continue
        fit = seaway_fit.frf_fit(seg, name, omega_range, cfg.min_coherence, degree=cfg.gain_degree)
        if fit is None:
            yield method, None, f"roll and {name} are not coherent over a band that holds a resonance"
            continue
        problem = _uncertain(fit, name, cfg)
        if problem is not None:
            yield method, None, problem
            continue
        problem = (
            _frf_problem(fit, name)
            or _narrower_than_window(fit)
            or _near_fold(fit, known_fold)
            or _at_range_edge(fit, omega_range)
        )
        if name == "pitch" and problem is None:
            problem = _at_peak(fit, peaks.get("pitch"), "pitch")
        # pitch's own response (no pitch in beam seas, zeros where the ship spans whole
        # wavelengths) can make a roll/pitch resonance that is not roll's
        yield method, _Candidate(method, fit, weak=name == "pitch"), problem
    for name in ("heave", "pitch"):
        method = f"ratio_{name}"
        if name not in proxies:
            continue
        ratio = seaway_fit.ratio_fit(seg, name, omega_range)
        if ratio is None:
            yield method, None, f"the roll and {name} spectra stand above their noise in too few bins"
            continue
        fit, slope = ratio
        problem = _uncertain(fit, f"roll/{name} spectra", cfg)
        if problem is not None:
            yield method, None, problem
            continue
        problem = (
            _ratio_problem(fit, slope, name)
            or _narrower_than_window(fit)
            or _near_fold(fit, known_fold)
            or _at_range_edge(fit, omega_range)
        )
        yield method, _Candidate(method, fit), problem
    result = seaway_fit.spectrum_fit(seg, omega_range)
    if result is None:
        yield "roll_spectrum", None, "the roll spectrum has too few bins around its peak"
        return
    fit, sea_slope = result
    problem = _uncertain(fit, "roll spectrum", cfg)
    if problem is not None:
        yield "roll_spectrum", None, problem
        return
    problem = _narrower_than_window(fit) or _near_fold(fit, known_fold) or _at_range_edge(fit, omega_range)
    for name, peak in peaks.items():
        problem = problem or _at_peak(fit, peak, name)
    # on the sea's steeply rising flank the roll peak is pulled towards the waves' (for
    # Pierson–Moskowitz d ln S/d ln ω = −5 + 5 (ωp/ω)⁴, MAX_SEA_SLOPE at Tp = 0.78 T0)
    yield "roll_spectrum", _Candidate("roll_spectrum", fit, weak=sea_slope > MAX_SEA_SLOPE), problem


def _report(group, cfg, start, end, roll_std, model_shift=0.0) -> SeawayEstimate:
    """The estimate from the agreeing methods, the lead first: T0 their inverse-variance mean, σ the
    smallest of theirs scaled by the Birge ratio, plus in quadrature model_shift (a shift of ln T0
    between two models of the same data) times T0; D the lead's when its σ allows."""
    weights = [1 / (c.period_s * c.relative_std) ** 2 for c in group]
    t0 = sum(w * c.period_s for w, c in zip(weights, group, strict=True)) / sum(weights)
    # one window's data behind every method: σ is not shrunk by √n, but scaled up by the Birge ratio
    # when the methods scatter more than their σ say (Birge 1932, Phys. Rev. 40)
    chi2 = sum(w * (c.period_s - t0) ** 2 for w, c in zip(weights, group, strict=True))
    birge = max(1.0, math.sqrt(chi2 / (len(group) - 1))) if len(group) > 1 else 1.0
    std = math.hypot(birge * min(c.period_s * c.relative_std for c in group), model_shift * t0)
    # which methods confirm changes from window to window in one sea, and with them the mean: their
    # spread is scatter the GM-change test must take as random
    spread = max(abs(c.period_s - t0) for c in group)
    random_std = min(max(birge * min(c.period_s * c.fit.std_ln_omega0_random for c in group), spread), std)
    lead = group[0]
    damping = damping_std = None
    zeta, zeta_std = lead.fit.damping()
    if zeta_std <= cfg.max_damping_relative_std * zeta:
        damping, damping_std = zeta, zeta_std
    return SeawayEstimate(
        t0, std, damping, damping_std, lead.method, start, end, roll_std, lead.fit.coherence, None, random_std
    )


def _agree(a: _Candidate, b: _Candidate) -> bool:
    tolerance = 2 * math.hypot(a.period_s * a.relative_std, b.period_s * b.relative_std) + AGREEMENT_FLOOR * a.period_s
    return abs(a.period_s - b.period_s) <= tolerance


def _uncertain(fit, label, cfg) -> str | None:
    if fit.std_ln_omega0 > cfg.max_relative_std:
        return (
            f"{label}: T0 ≈ {2 * math.pi / fit.omega0:.1f} s but σ {100 * fit.std_ln_omega0:.1f} % is above "
            f"{100 * cfg.max_relative_std:.0f} %"
        )
    return None


def _at_range_edge(fit, omega_range) -> str | None:
    """A resonance within RANGE_MARGIN of the band searched: what lies beyond it, which would show
    the far side of the resonance, was not looked at, and a fit there is an extrapolation."""
    if fit.omega0 * (1 + RANGE_MARGIN) > omega_range[1] or fit.omega0 * (1 - RANGE_MARGIN) < omega_range[0]:
        shortest, longest = 2 * math.pi / omega_range[1], 2 * math.pi / omega_range[0]
        return (
            f"T0 ≈ {2 * math.pi / fit.omega0:.1f} s lies at the edge of the periods searched "
            f"({shortest:.1f}–{longest:.1f} s): what lies beyond it was not looked at"
        )
    return None


def _narrower_than_window(fit) -> str | None:
    """A resonance fitted narrower than the Welch window shows the least-damped one: no resonance
    looks like that through the window (Percival & Walden 1993, §6.3: the estimate is the spectrum
    convolved with the window), so the fit has put its peak between bins, on noise or on a shape
    that is not a resonance. Seen at Tp/T0 0.5 in a short-crested sea at rest: heave responses at
    9.2–10.9 s with ζ 0.003–0.014 (the window's least 0.020–0.024) for a ship of 14.5 s, σ under
    2 %. On the bench grids no estimate's lead came within 1.7 times the window's least."""
    least = fit.window_zeta()
    if least is not None and fit.zeta < least:
        return (
            f"T0 ≈ {2 * math.pi / fit.omega0:.1f} s but the fitted resonance (ζ {fit.zeta:.3f}) is narrower than "
            f"the Welch window shows any (ζ ≥ {least:.3f}): not a resonance the data can show"
        )
    return None


def _near_fold(fit, fold) -> str | None:
    if fold is not None and fit.omega0 > FOLD_LIMIT * fold:
        return (
            f"T0 ≈ {2 * math.pi / fit.omega0:.1f} s is too close to where the encounter frequency folds "
            f"({2 * math.pi / fold:.1f} s, waves from astern at speed): the fold, not the ship's resonance"
        )
    return None


def _independent(a: _Candidate, b: _Candidate) -> bool:
    """Whether b's agreement with a confirms it: a spectral ratio Gyy/Gxx and the roll spectrum Gyy
    are one fit of the same roll spectrum wherever the proxy's spectrum is smooth across T0, and
    share its bias there (seen: a roll/pitch ratio and the roll spectrum both 5.3 % short, σ 1.9 %,
    under a swell with a wind sea from abeam)."""
    pair = {a.method, b.method}
    return not ("roll_spectrum" in pair and any(m.startswith("ratio_") for m in pair))


def _excited(candidate: _Candidate, peaks: dict, seg) -> bool:
    """Whether a proxy method's resonance is one the waves excite, as its response model is written
    for. Not a heave method's on any proxy's spectral peak (within PEAK_TOLERANCE), the trap; else
    at periods no shorter than its proxy's spectral peak (within PEAK_TOLERANCE), where roll and
    the proxy answer the long waves (heave RAO → 1, pitch following the slope), and carrying roll:
    roll's spectrum there at least MIN_ROLL_SHARE of its peak near it (Tp/T0 0.5 at rest in
    short-crested seas: heave responses and roll/heave ratios stood alone 22–39 % short where roll's
    spectrum held 1–26 % of its peak; on the bench grids every lone resonance held 44 % or more); or
    where roll's own spectrum peaks (within PEAK_TOLERANCE of ω0, looked for within ω0/1.7–1.7 ω0,
    the span of the fits), as it does when a sea of longer period (Tp/T0 > 1) drives the resonance
    from its falling flank. Beyond the proxy's peak, towards short periods, the ship filters the proxy (waves shorter
    than the ship) and the sea's spectrum falls, and the shape of that filter may pass for a
    resonance; but roll does not peak there, it peaks with the waves (seen at Tp/T0 0.5 at rest: a
    heave response at 4.9 s with γ² 0.64 for a ship of 14.5 s, in waves of 7.25 s)."""
    peak = peaks.get(candidate.method.split("_", 1)[1])
    omega0 = candidate.fit.omega0
    # a heave method with its resonance on a proxy's spectral peak is the issue's trap ("the roll
    # peak coincides with the heave peak"): the other heave method can confirm a true one, so it
    # does not stand alone (roll/pitch ratios do, at Tp/T0 ≈ 1 without heave nothing else can)
    if candidate.method.endswith("_heave") and any(_on_peak(omega0, p) for p in peaks.values()):
        return False
    span = (omega0 / ROLL_PEAK_SPAN, omega0 * ROLL_PEAK_SPAN)
    if peak is not None and omega0 <= (1 + PEAK_TOLERANCE) * peak:
        return seaway_fit.roll_share(seg, omega0, span) >= MIN_ROLL_SHARE
    roll_peak = seaway_fit.peak_omega(seg, "roll", span)
    return _on_peak(omega0, roll_peak)


def _on_peak(omega0: float, peak_omega: float | None) -> bool:
    """Whether a resonance at omega0 lies within PEAK_TOLERANCE of a spectral peak (None: no peak)."""
    return peak_omega is not None and abs(omega0 / peak_omega - 1) < PEAK_TOLERANCE


def _at_peak(fit, peak_omega, label) -> str | None:
    if _on_peak(fit.omega0, peak_omega):
        return (
            f"the roll peak ({2 * math.pi / fit.omega0:.1f} s) coincides with the {label} peak "
            f"({2 * math.pi / peak_omega:.1f} s): the waves' period, not the ship's"
        )
    return None


def _ratio_problem(fit, slope, label) -> str | None:
    """Why a spectral-ratio fit cannot be trusted, or None: the proxy must stand above its noise on
    both sides of the resonance, and its response to the waves must stay smooth across it."""
    t0 = 2 * math.pi / fit.omega0
    side = _thin_side(fit, MIN_SUPPORT_BINS)
    if side:
        return (
            f"roll/{label} spectra: the fitted resonance ({t0:.1f} s) has too little {label} above its noise at "
            f"periods {side} than it"
        )
    if abs(slope) > MAX_RATIO_SLOPE:
        return (
            f"roll/{label} spectra: T0 ≈ {t0:.1f} s but the {label} does not follow the waves smoothly across "
            f"it (log-log slope {slope:+.1f}: waves shorter than the ship?)"
        )
    return None


def _frf_problem(fit, label) -> str | None:
    """Why a frequency-response fit cannot be trusted, or None."""
    side = _thin_side(fit, MIN_FRF_SUPPORT_BINS)
    if side:
        return (
            f"the fitted resonance ({2 * math.pi / fit.omega0:.1f} s) lies at the edge of the band where roll "
            f"follows the {label}: the waves carry too little energy at periods {side} than it"
        )
    return None


def _thin_side(fit, needed) -> str | None:
    """The side of the resonance with fewer than `needed` usable bins, in periods: below ω0 are the
    periods "longer" than T0, above it the "shorter"; None when both sides have enough."""
    if fit.bins_below < needed:
        return "longer"
    if fit.bins_above < needed:
        return "shorter"
    return None
