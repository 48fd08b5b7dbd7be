"""The seaway estimator's rules for which method gives T0, on fits placed by hand (the fits
themselves are tested against the simulator in test_seaway.py), and on the seaways that showed
why each rule is there."""

import math

import numpy as np
import pytest

from roll_monitor.core.estimation import seaway_fit, seaway_rules
from roll_monitor.core.estimation.seaway import SeawayConfig, SeawayEstimator
from roll_monitor.sim.seaway import Leg, Sensors, Ship, WaveSystem, simulate_voyage

RANGE = (2 * math.pi / 35.0, 2 * math.pi / 4.0)


def fit(period_s, std=0.01, coherence=0.9, bins=4):
    omega0 = 2 * math.pi / period_s
    return seaway_fit.Fit(omega0, 0.05, std, 0.005, (0.6 * omega0, 1.7 * omega0), bins, bins, coherence, 1.0, std)


def decide(
    monkeypatch,
    frf=None,
    ratio=None,
    spectrum=None,
    peaks=None,
    fold=math.inf,
    known_fold=None,
    sea_slope=0.0,
    channels=("heave", "pitch"),
    roll_share=1.0,
):
    """decide() with the fits given per method ({"heave": Fit} for frf and ratio; spectrum a Fit,
    its sea factor rising as ω^sea_slope), the proxies' spectral peaks (rad/s), the lowest fold the
    speed allows (math.inf: at rest; None: speed unknown) and the fold the wave directions give
    (None: directions unknown); channels: the proxies the IMU gives; roll_share: roll's spectrum
    at any ω0 over its peak near it."""
    frf, ratio, peaks = frf or {}, ratio or {}, peaks or {}
    monkeypatch.setattr(seaway_fit, "roll_share", lambda seg, *a: roll_share)
    monkeypatch.setattr(seaway_fit, "frf_fit", lambda seg, name, *a, **k: frf.get(name))
    monkeypatch.setattr(seaway_fit, "ratio_fit", lambda seg, name, *a: (ratio[name], 0.0) if name in ratio else None)
    monkeypatch.setattr(seaway_fit, "spectrum_fit", lambda seg, *a: None if spectrum is None else (spectrum, sea_slope))
    monkeypatch.setattr(seaway_fit, "peak_omega", lambda seg, name, *a: peaks.get(name))
    proxies = dict.fromkeys(channels)
    return seaway_rules.decide(None, proxies, RANGE, SeawayConfig(), 0.0, 1800.0, 0.03, known_fold, fold)


def test_a_heave_response_below_the_heave_peak_stands_alone_where_no_fold_can_be(monkeypatch):
    """T0 13 s, waves peaking at 10 s (Tp/T0 0.77): the roll peak sits on the waves', only the heave
    response sees the ship; at rest no fold can be near, so it stands alone."""
    est = decide(monkeypatch, frf={"heave": fit(13.0)}, peaks={"heave": 2 * math.pi / 10.0})
    assert est.natural_period_s == pytest.approx(13.0) and est.method == "frf_heave"


def test_a_resonance_stands_alone_only_where_it_carries_roll(monkeypatch):
    """The same heave response at 13 s with the waves at 10 s, but roll's spectrum there a tenth of
    its peak: a resonance the waves excite carries roll (within a third of roll's peak near it),
    so this one is not trusted alone. Confirmed by a second method it still gives T0."""
    heave_peak = {"heave": 2 * math.pi / 10.0}
    quiet = decide(monkeypatch, frf={"heave": fit(13.0)}, peaks=heave_peak, roll_share=0.1)
    assert quiet.natural_period_s is None
    assert "frf_heave gives T0 ≈ 13.0 s but no independent method confirms it" in quiet.no_estimate_reason
    confirmed = decide(
        monkeypatch, frf={"heave": fit(13.0)}, ratio={"heave": fit(13.1)}, peaks=heave_peak, roll_share=0.1
    )
    assert confirmed.natural_period_s == pytest.approx(13.05, abs=0.05)


def test_a_heave_method_on_a_proxys_peak_does_not_stand_alone(monkeypatch):
    """Tp/T0 0.5 at rest, an 11 s ship (L 110 m): the heave response stood alone at 5.70 ± 0.11 s, where
    roll peaked with the waves at 5.7 s and pitch at 6.15 s, while the ship's filtering pushed the
    heave's own peak to 6.8 s. A heave method on any proxy's peak needs the other heave method to
    confirm it; a roll/pitch ratio there, at Tp/T0 ≈ 1 without heave, still stands alone."""
    peaks = {"heave": 2 * math.pi / 6.76, "pitch": 2 * math.pi / 6.15, "roll": 2 * math.pi / 5.68}
    est = decide(monkeypatch, frf={"heave": fit(5.70, 0.11 / 5.70)}, peaks=peaks)
    assert est.natural_period_s is None
    assert "frf_heave gives T0 ≈ 5.7 s but no independent method confirms it" in est.no_estimate_reason
    both = decide(monkeypatch, frf={"heave": fit(5.70, 0.11 / 5.70)}, ratio={"heave": fit(5.75, 0.01)}, peaks=peaks)
    assert both.natural_period_s == pytest.approx(5.72, abs=0.03)
    synchronous = {"pitch": 2 * math.pi / 14.6, "roll": 2 * math.pi / 14.6}
    ratio = decide(monkeypatch, ratio={"pitch": fit(14.6)}, peaks=synchronous, channels=("pitch",))
    assert ratio.natural_period_s == pytest.approx(14.6) and ratio.method == "ratio_pitch"


def test_a_heave_response_at_periods_shorter_than_the_heave_peak_stands_alone_only_where_roll_peaks(monkeypatch):
    """Waves peaking at 7.25 s for a ship of 14.5 s (Tp/T0 0.5) at rest: the heave response put a
    resonance at 4.9 s, where the ship filters the heave out (γ² 0.64, three bins each side), while
    roll peaked with the waves. A swell of 1.6 T0 drives an 11 s ship from its falling flank, and
    roll peaks at the resonance: there the response stands alone."""
    filtered = {"heave": 2 * math.pi / 7.25, "roll": 2 * math.pi / 7.25}
    est = decide(monkeypatch, frf={"heave": fit(4.9, coherence=0.64)}, peaks=filtered)
    assert est.natural_period_s is None
    assert "frf_heave gives T0 ≈ 4.9 s but no independent method confirms it" in est.no_estimate_reason
    swell = {"heave": 2 * math.pi / 17.6, "roll": 2 * math.pi / 11.1}
    assert decide(monkeypatch, frf={"heave": fit(11.0)}, peaks=swell).natural_period_s == pytest.approx(11.0)
    away = {"heave": 2 * math.pi / 17.6, "roll": 2 * math.pi / 12.5}  # roll peaks 12 % from the resonance
    assert decide(monkeypatch, frf={"heave": fit(11.0)}, peaks=away).natural_period_s is None


def test_wave_directions_never_let_a_method_stand_alone_above_the_speeds_lowest_fold(monkeypatch):
    """Bow seas at 15 kn: no wave system folds (known fold at infinity), but at this speed a
    following sea would fold at g/(4V) = 0.318 rad/s, and a resonance at 13 s (0.483 rad/s) lies
    above 0.7 of it. The directions may come from a forecast: they only make the rules stricter."""
    speed_fold = 9.80665 / (4 * 15 * 0.514444)
    est = decide(
        monkeypatch, frf={"heave": fit(13.0)}, peaks={"heave": 2 * math.pi / 10.0}, fold=speed_fold, known_fold=math.inf
    )
    assert est.natural_period_s is None and "no independent method confirms it" in est.no_estimate_reason
    slow = decide(
        monkeypatch, frf={"heave": fit(30.0)}, peaks={"heave": 2 * math.pi / 20.0}, fold=speed_fold, known_fold=math.inf
    )
    assert slow.natural_period_s == pytest.approx(30.0)  # below 0.7 g/(4V): it stands alone


def test_a_resonance_near_the_edge_of_the_periods_searched_gives_no_t0(monkeypatch):
    """A heave response at 4.3 s, within 10 % of the 4 s the estimator searches down to: its far side
    was not looked at (a noisy IMU in head seas at 15 kn put one at 4.2 s for an 8 s ship)."""
    est = decide(monkeypatch, frf={"heave": fit(4.3)}, ratio={"heave": fit(4.3)}, peaks={"heave": 2 * math.pi / 3.0})
    assert est.natural_period_s is None
    assert "T0 ≈ 4.3 s lies at the edge of the periods searched (4.0–35.0 s)" in est.no_estimate_reason
    inside = decide(monkeypatch, frf={"heave": fit(4.6)}, ratio={"heave": fit(4.6)}, peaks={"heave": 2 * math.pi / 3.0})
    assert inside.natural_period_s == pytest.approx(4.6)


def test_a_ratio_and_the_roll_spectrum_do_not_confirm_each_other(monkeypatch):
    """A roll/pitch ratio and the roll spectrum rest on the same roll spectrum: their agreement (26 s
    ship, both about 5 % short) confirms nothing. A frequency response does confirm the ratio."""
    shared = decide(monkeypatch, ratio={"pitch": fit(24.6, 0.02)}, spectrum=fit(24.4, 0.02), fold=None)
    assert shared.natural_period_s is None
    assert "ratio_pitch gives T0 ≈ 24.6 s but no independent method confirms it" in shared.no_estimate_reason
    confirmed = decide(monkeypatch, frf={"heave": fit(24.8, 0.02)}, ratio={"pitch": fit(24.6, 0.02)}, fold=None)
    assert confirmed.natural_period_s == pytest.approx(24.7, abs=0.1)


def test_a_weak_method_confirms_but_neither_moves_t0_nor_sets_its_sigma(monkeypatch):
    """Bow sea at 15 kn with 0.56° of roll, 14.5 s ship, waves met at 7.9 s: the heave response gave
    13.59 ± 0.30 s, the roll/heave ratio 14.09 ± 0.43 s, and the roll spectrum, on the sea's steep
    flank (weak), 13.67 ± 0.21 s. Weighted in with its σ, the spectrum made it 13.71 ± 0.21 s:
    5.5 % short at σ 1.5 %, confidently wrong. It still confirms: alone with the heave response
    it lets that stand, at the heave response's own value and σ."""
    speed_fold = 9.80665 / (4 * 15 * 0.514444)  # no stand-alone for a resonance at 13.6 s
    methods = {
        "frf": {"heave": fit(13.59, 0.30 / 13.59)},
        "spectrum": fit(13.67, 0.21 / 13.67),
        "peaks": {"heave": 2 * math.pi / 7.87},
        "fold": speed_fold,
        "sea_slope": 9.0,  # above MAX_SEA_SLOPE: weak
    }
    est = decide(monkeypatch, ratio={"heave": fit(14.09, 0.43 / 14.09)}, **methods)
    mean = (13.59 / 0.30**2 + 14.09 / 0.43**2) / (1 / 0.30**2 + 1 / 0.43**2)  # the two that are not weak
    assert est.natural_period_s == pytest.approx(mean) and est.natural_period_std_s == pytest.approx(0.30)
    assert est.method == "frf_heave"
    vouched = decide(monkeypatch, **methods)
    assert vouched.natural_period_s == pytest.approx(13.59) and vouched.natural_period_std_s == pytest.approx(0.30)
    strong = decide(monkeypatch, **{**methods, "sea_slope": 2.0})  # not weak: it is weighed in
    assert strong.natural_period_std_s == pytest.approx(0.21)


def test_the_pitch_response_and_the_roll_spectrum_do_not_give_t0_together(monkeypatch):
    """No heave, 8 s ship (grid 777): the pitch response 7.80 ± 0.10 s and the roll spectrum
    7.60 ± 0.09 s agreed, both short; on the bench their mean was 7.66 ± 0.10 s, 4.3 % short at 3.4σ. Each
    finds resonances that are not roll's, so together they give no T0; a roll/pitch ratio that
    agrees with the pitch response does."""
    pair = {"frf": {"pitch": fit(7.80, 0.10 / 7.80)}, "spectrum": fit(7.60, 0.09 / 7.60), "fold": None}
    est = decide(monkeypatch, **pair, sea_slope=-8.6)
    assert est.natural_period_s is None and est.method == "frf_pitch"
    assert "the pitch response and the roll spectrum are not trusted without one" in est.no_estimate_reason
    assert "neither the heave response nor a spectral ratio passes its checks" in est.no_estimate_reason
    no_heave = decide(monkeypatch, **pair, sea_slope=-8.6, channels=("pitch",))
    assert no_heave.natural_period_s is None
    lead_reason = "but the roll/pitch ratio does not pass its checks (the roll and pitch spectra stand above"
    assert lead_reason in no_heave.no_estimate_reason
    led = decide(monkeypatch, **pair, ratio={"pitch": fit(7.90, 0.10 / 7.90)}, sea_slope=-8.6)
    assert led.method == "ratio_pitch" and led.natural_period_s == pytest.approx(7.90)


def test_a_ratio_standing_alone_carries_its_shift_from_the_roll_spectrum_in_its_sigma(monkeypatch):
    """No heave, a 14.5 s ship in a beam sea at 1.6 T0 (an ergodic simulator, grid 777): the roll/pitch
    ratio stood alone at 15.28 ± 0.25 s (+5.4 %, 3.2σ), the roll spectrum, sound there, at
    14.88 ± 0.19 s. Both fit one roll spectrum, so the spectrum cannot confirm the ratio, but where
    they part one smooth factor is wrong: σ gains ln(15.28/14.88) × T0 in quadrature, 0.47 s. A
    spectrum on the sea's steep flank (weak) adds nothing, nor does one where a heave response
    confirms the ratio."""
    methods = {
        "ratio": {"pitch": fit(15.28, 0.25 / 15.28)},
        "spectrum": fit(14.88, 0.19 / 14.88),
        "peaks": {"pitch": 2 * math.pi / 21.8, "roll": 2 * math.pi / 15.0},
        "channels": ("pitch",),
    }
    alone = decide(monkeypatch, **methods, sea_slope=0.2)
    assert alone.method == "ratio_pitch" and alone.natural_period_s == pytest.approx(15.28)
    assert alone.natural_period_std_s == pytest.approx(math.hypot(0.25, 15.28 * math.log(15.28 / 14.88)))
    assert abs(alone.natural_period_s - 14.5) < 2 * alone.natural_period_std_s
    assert decide(monkeypatch, **methods, sea_slope=9.0).natural_period_std_s == pytest.approx(0.25)
    confirmed = decide(
        monkeypatch, **{**methods, "channels": ("heave", "pitch")}, frf={"heave": fit(15.1, 0.3 / 15.1)}, sea_slope=0.2
    )
    assert confirmed.method == "frf_heave" and confirmed.natural_period_std_s < 0.3


def test_segments_holding_a_long_gap_are_left_out():
    """With 300-sample segments at 50 % overlap over 1500 samples (9 segments), a gap at samples
    700–760 spoils the three segments that overlap it."""
    x = np.random.default_rng(1).standard_normal(1500)
    exclude = np.zeros(1500, bool)
    exclude[700:760] = True
    assert seaway_fit.segment_ffts(4.0, 300, x, {}).roll.shape[0] == 9
    assert seaway_fit.segment_ffts(4.0, 300, x, {}, exclude).roll.shape[0] == 6


def recording(waves, speed_kn=0.0, minutes=20, zeta=0.039, b2=0.25, bias=0.076, seed=1, rate_hz=5.0):
    """A seaway on the bench's 14.5 s ship (B 24 m, L 160 m), the waves' Hs as given."""
    ship = Ship(beam_m=24.0, length_m=160.0, zeta=zeta, b2_per_rad=b2)
    leg = Leg(minutes * 60.0, 14.5, waves, speed_kn)
    return simulate_voyage([leg], ship, Sensors(rate_hz=rate_hz, accel_bias_m_s2=bias), seed=seed)


def estimate(rec, keep=None, speed_m_s=None, **config):
    """The estimate over the whole recording (samples where keep), with the speed when given."""
    keep = np.ones(rec.t_s.size, bool) if keep is None else keep
    window = rec.t_s[-1] - rec.t_s[0] + 1
    est = SeawayEstimator(SeawayConfig(window_s=window, min_duration_s=window - 60, **config))
    columns = (rec.t_s, rec.roll_rad, rec.pitch_rad, rec.heave_accel_m_s2)
    est.add(*(column[keep] for column in columns))
    if speed_m_s is not None:
        est.set_encounter(speed_m_s)
    return est.estimate()


@pytest.mark.parametrize("seed", [1019, 1036])
def test_a_resonance_narrower_than_the_welch_window_shows_any_gives_no_t0(seed):
    """JONSWAP at Tp/T0 0.5 (7.25 s for the 14.5 s ship) at rest, short-crested (s = 2), heave in the
    IMU: the sea holds nothing at the ship's period. Without this rule the heave response stood alone
    at 10.93 ± 0.16 and 10.64 ± 0.15 s (25 % short, σ 1.5 %), at the long end of the band where
    roll follows the heave, with ζ 0.014 and 0.003. Through the Welch window even an undamped
    resonance looks wider (ζ 0.024 and 0.023), so no resonance in the data looks like that fit."""
    rec = recording((WaveSystem(15.28, 7.25, 3.3, 60.0, 2.0),), zeta=0.0391, b2=0.250, bias=0.0765, seed=seed)
    est = estimate(rec, speed_m_s=0.0)
    assert est.natural_period_s is None
    assert "is narrower than the Welch window shows any" in est.no_estimate_reason


def test_a_heave_response_narrower_than_the_welch_window_on_a_small_ship_gives_no_t0():
    """Tp/T0 0.5 at rest, 45° off the bow, short-crested (s = 2), 40 min, an 8 s ship (B 12 m, L 60 m):
    without the rule the heave response stood alone at 6.00 ± 0.10 s (25 % short, σ 1.7 %) with
    ζ 0.003, where the window's least is 0.010."""
    ship = Ship(beam_m=12.0, length_m=60.0, zeta=0.0203, b2_per_rad=0.250)
    leg = Leg(2400.0, 8.0, (WaveSystem(3.778, 4.0, 3.3, 45.0, 2.0),), 0.0)
    rec = simulate_voyage([leg], ship, Sensors(accel_bias_m_s2=0.045), seed=1032)
    est = estimate(rec, speed_m_s=0.0)
    assert est.natural_period_s is None
    assert "T0 ≈ 6.0 s but the fitted resonance (ζ 0.003) is narrower than the Welch window" in est.no_estimate_reason


@pytest.mark.parametrize(("seed", "period"), [(1009, "10.7"), (1010, "10.0")])
def test_a_heave_response_where_roll_is_quiet_gives_no_t0(seed, period):
    """The same sea at Tp/T0 0.5 with other waves: the heave response stood alone at 10.71 ± 0.28 and
    10.02 ± 0.33 s for the 14.5 s ship (26 and 31 % short), at periods longer than the heave's
    peak, where roll's spectrum holds under a third of its peak (which is with the waves). A
    resonance the waves excite is amplified about 1/(2ζ)² over the sea around it; this is not."""
    rec = recording((WaveSystem(15.28, 7.25, 3.3, 60.0, 2.0),), zeta=0.0391, b2=0.250, bias=0.0765, seed=seed)
    est = estimate(rec, speed_m_s=0.0)
    assert est.natural_period_s is None
    assert f"frf_heave gives T0 ≈ {period} s but no independent method confirms it" in est.no_estimate_reason


def test_a_swell_longer_than_the_roll_period_at_rest_gives_t0_from_one_method():
    """Swell at 1.6 T0 and a wind sea at 0.8 T0 from 60° off it, at rest, an 11 s ship (B 18 m,
    L 110 m), 20 min: the heave response has σ 4.3 % and the roll/heave ratio 4.0 %, at the 4 %
    limit, and the roll spectrum shares the roll/pitch ratio's roll spectrum, so nothing confirms
    the ratio. Roll peaks at its resonance, not with the swell, so the ratio stands alone (it gave
    no T0 while a resonance shorter than the swell's period never stood alone)."""
    waves = (WaveSystem(4.839, 17.704, 5.0, 45.0, 6.0), WaveSystem(3.871, 8.852, 1.0, -15.0, 2.0))
    ship = Ship(beam_m=18.0, length_m=110.0, zeta=0.0476, b2_per_rad=0.2576)
    rec = simulate_voyage([Leg(1200.0, 11.0, waves, 0.0)], ship, Sensors(accel_bias_m_s2=-0.092), seed=1026)
    est = estimate(rec, speed_m_s=0.0)
    assert est.natural_period_s == pytest.approx(11.0, rel=0.02), est.no_estimate_reason
    assert abs(est.natural_period_s - 11.0) <= 2 * est.natural_period_std_s


def test_a_long_gap_in_the_imu_leaves_its_segments_out():
    """An 80 s dropout and 3 % of the samples lost in 20 min at Tp/T0 0.56 (swell and wind sea) at
    rest: interpolated across, the gap gave the heave response 12.93 ± 0.20 s for the 14.5 s ship.
    Without the Welch segments that hold it, no method is sure enough."""
    waves = (WaveSystem(2.062, 8.143, 5.0, 60.0, 8.0), WaveSystem(1.649, 4.072, 1.0, 120.0, 2.0))
    rec = recording(waves, zeta=0.03097, b2=0.2178, bias=0.0364, seed=1002)
    rng = np.random.default_rng([3040, 9, 80])
    keep = rng.random(rec.t_s.size) > 0.03
    gap_start = rng.uniform(60.0, 1200.0 - 60.0 - 80.41)
    keep &= ~((rec.t_s >= gap_start) & (rec.t_s < gap_start + 80.41))
    est = estimate(rec, keep, speed_m_s=0.0)
    assert est.natural_period_s is None or abs(est.natural_period_s / 14.5 - 1) < 0.05, est


def test_a_proxy_with_long_gaps_where_roll_has_none_is_left_out_not_bridged():
    """The accelerometer drops out for 12 s in every 150 s while roll and pitch go on (8 % of the
    heave missing). Bridged, the heave would hand the fits its slow ramps; its gaps spoil every
    300 s Welch segment, so the heave is left out of the window and roll keeps its segments: the
    estimate is the one without heave. With pitch gone the same way, the reason says so."""
    rec = recording((WaveSystem(3.0, 13.0, 3.3, 120.0),), seed=3)
    clean = estimate(rec)
    assert clean.method == "frf_heave" and abs(clean.natural_period_s - 14.5) <= 2 * clean.natural_period_std_s
    heave, gaps = rec.heave_accel_m_s2.copy(), (rec.t_s % 150.0) < 12.0
    rec.heave_accel_m_s2[gaps] = np.nan
    gapped = estimate(rec)
    rec.heave_accel_m_s2[:] = np.nan
    without_heave = estimate(rec)
    assert gapped.natural_period_s == without_heave.natural_period_s and gapped.method == "ratio_pitch"
    assert abs(gapped.natural_period_s - 14.5) <= 2 * gapped.natural_period_std_s
    rec.heave_accel_m_s2 = np.where(gaps, np.nan, heave)
    rec.pitch_rad[gaps] = np.nan
    both = estimate(rec)
    assert both.natural_period_s is None
    assert both.no_estimate_reason.startswith("heave and pitch left out (gaps longer than 1 s where roll has none)")


def test_an_imu_slower_than_the_bins_is_said_and_its_rate_cures_it():
    """A 2 Hz attitude sensor leaves every other 4 Hz bin empty: the reason says so and names the
    parameter; with the bins at 2 Hz a beam-quarter sea at Tp/T0 0.9 gives T0 within 2 %."""
    rec = recording((WaveSystem(3.0, 13.0, 3.3, 120.0),), minutes=30, seed=3, rate_hz=2.0)
    slow = estimate(rec)
    assert slow.natural_period_s is None and "seaway.analysis_rate_hz" in slow.no_estimate_reason
    matched = estimate(rec, analysis_rate_hz=2.0)
    assert matched.natural_period_s == pytest.approx(14.5, rel=0.02), matched.no_estimate_reason


def test_the_roll_spectrum_does_not_overrule_three_methods_on_two_proxies(monkeypatch):
    """An 8 s ship in a swell of 1.2 T0 with a wind sea from 60° off it, at rest (grid 9001): the heave
    response (7.99 s), the roll/heave ratio (8.04 s) and the roll/pitch ratio (8.01 s) agree; the
    roll spectrum, which takes the sea for a power law across its band, has 8.50 ± 0.18 s. Against
    three such methods its dissent is its sea model's. Against one or two it still leaves no
    estimate."""
    three = {"frf": {"heave": fit(7.99, 0.006)}, "ratio": {"heave": fit(8.04, 0.009), "pitch": fit(8.01, 0.016)}}
    est = decide(monkeypatch, **three, spectrum=fit(8.50, 0.021))
    assert est.natural_period_s == pytest.approx(8.0, abs=0.05) and est.method == "frf_heave"
    two = decide(
        monkeypatch, frf={"heave": fit(7.99, 0.006)}, ratio={"heave": fit(8.04, 0.009)}, spectrum=fit(8.50, 0.021)
    )
    assert two.natural_period_s is None and "the methods disagree" in two.no_estimate_reason
    one = decide(monkeypatch, ratio={"pitch": fit(8.01, 0.01)}, spectrum=fit(8.50, 0.021), channels=("pitch",))
    assert one.natural_period_s is None and "the methods disagree" in one.no_estimate_reason
