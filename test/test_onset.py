"""Parametric onset on synthetic roll: damped Mathieu (fires before 10 deg), synchronous build-up and
irregular non-resonant roll (never fire)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import lsim

from roll_monitor.core.config import OnsetConfig, ResonanceConfig
from roll_monitor.core.risk.onset import CouplingWindow, OnsetDetector, max_lagged_correlation, roll_pitch_coupling
from roll_monitor.core.risk.resonance import RiskTracker, assess
from roll_monitor.core.alerts import AlertKind
from roll_monitor.core.results import ERROR, OK, WARN

V, BANDS = OnsetConfig(), ResonanceConfig()
T0, D = 10.0, 0.03
W0 = 2 * math.pi / T0


def half_cycles(t, phi):
    """(end time, amplitude, duration) of each half-cycle between zero crossings (linear interpolation)."""
    sign = np.signbit(phi)
    idx = np.nonzero(sign[1:] != sign[:-1])[0]
    tz = t[idx] - phi[idx] * (t[idx + 1] - t[idx]) / (phi[idx + 1] - phi[idx])
    return [
        (tz[k], float(np.abs(phi[idx[k - 1] + 1 : idx[k] + 1]).max()), tz[k] - tz[k - 1]) for k in range(1, len(idx))
    ]


def feed(t, phi, te, source, te_noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    detector = OnsetDetector(V)
    fired = []
    for time_s, amplitude, half in half_cycles(t, phi):
        event = detector.update(time_s, amplitude, half, te * (1 + te_noise * rng.standard_normal()), source)
        if event is not None:
            fired.append((event, amplitude))
    return fired


def mathieu(h, we, duration=300.0, phi0_deg=0.3):
    t = np.arange(0.0, duration, 0.05)

    def rhs(time, y):
        return [y[1], -2 * D * W0 * y[1] - W0**2 * (1 + h * math.cos(we * time)) * y[0]]

    return t, solve_ivp(rhs, (0, duration), [math.radians(phi0_deg), 0.0], t_eval=t, rtol=1e-8, atol=1e-12).y[0]


def forced(t, moment):
    """phi'' + 2 D w0 phi' + w0^2 phi = w0^2 moment(t), from rest."""
    return lsim(([W0**2], [1.0, 2 * D * W0, W0**2]), moment, t)[1]


@pytest.mark.parametrize("source, noise", [("waves", 0.0), ("pitch", 0.03)])
def test_mathieu_build_up_fires_before_10_deg(source, noise):
    h = 0.3  # h > 4 D = 0.12: unstable; growth exp(2 pi (h/4 - D)) = 1.33 per cycle
    t, phi = mathieu(h, 2 * W0)
    assert np.degrees(np.abs(phi)).max() > 30.0  # it does become dangerous
    fired = feed(t, phi, te=math.pi / W0, source=source, te_noise=noise)
    event, amplitude = fired[0]
    t10 = t[np.argmax(np.abs(phi) > math.radians(10.0))]
    assert event.level == ERROR and event.kind == "parametric_onset"
    assert math.degrees(amplitude) < 10.0 and event.time_s < t10
    assert event.inputs["encounter_source"] == source and event.inputs["apparent_damping"] < 0
    assert 1.2 < event.inputs["growth_per_cycle"] < 1.45  # averaging theory: 1.33


@pytest.mark.parametrize(
    "t0, h, phi0_deg, noise_deg",
    [
        (10.0, 0.2, 0.3, 0.0),  # weak: exp(2 pi (0.05 - 0.03)) = 1.13 per cycle
        (25.0, 0.3, 0.1, 0.0),  # full-scale boxship period
        (1.2, 0.3, 0.3, 0.0),  # towing-tank model period: no constant assumes a scale
        (10.0, 0.3, 0.0, 0.5),  # from rest, seeded by small irregular roll (0.5 deg quasi-static moment)
    ],
)
def test_mathieu_fires_before_10_deg_at_any_scale_and_with_irregular_seed(t0, h, phi0_deg, noise_deg):
    w0, d = 2 * math.pi / t0, 0.03
    t = np.arange(0.0, 40 * t0, t0 / 200)
    moment = irregular_waves(t, 0.8 * t0, np.random.default_rng(5)) if noise_deg else np.zeros_like(t)
    if noise_deg:
        moment *= math.radians(noise_deg) * 2 * d / np.abs(moment).max()

    def rhs(time, y):
        return [
            y[1],
            -2 * d * w0 * y[1] - w0**2 * (1 + h * math.cos(2 * w0 * time)) * y[0] + w0**2 * np.interp(time, t, moment),
        ]

    phi = solve_ivp(
        rhs, (0, t[-1]), [math.radians(phi0_deg), 0.0], t_eval=t, rtol=1e-8, atol=1e-12, max_step=t0 / 50
    ).y[0]
    t10 = t[np.argmax(np.abs(phi) > math.radians(10.0))]
    event, amplitude = feed(t, phi, te=t0 / 2, source="pitch", te_noise=0.03)[0]
    assert event.level == ERROR and math.degrees(amplitude) < 10.0 and event.time_s < t10


def test_mathieu_below_threshold_never_fires():
    t, phi = mathieu(0.1, 2 * W0, phi0_deg=3.0)  # h = 0.1 < 4 D: decays
    assert feed(t, phi, te=math.pi / W0, source="waves") == []


def test_synchronous_build_up_never_fires():
    t = np.arange(0.0, 600.0, 0.05)
    phi = forced(t, math.radians(15.0) * 2 * D * np.cos(W0 * t))  # beam seas, Te = T0: grows to 15 deg
    assert np.degrees(np.abs(phi)).max() == pytest.approx(15.0, abs=0.3)
    assert feed(t, phi, te=T0, source="waves") == []
    assert feed(t, phi, te=T0, source="pitch", te_noise=0.03) == []


def irregular_waves(t, peak_period, rng):
    """Unit-peak Pierson-Moskowitz-shaped random process (120 components, random phases)."""
    wp = 2 * math.pi / peak_period
    omegas = np.linspace(0.4, 2.5, 120) * wp
    spectrum = omegas**-5 * np.exp(-1.25 * (wp / omegas) ** 4)
    amplitudes = np.sqrt(spectrum / spectrum.max())
    phases = rng.uniform(0, 2 * math.pi, omegas.size)
    return (amplitudes[:, None] * np.cos(omegas[:, None] * t + phases[:, None])).sum(axis=0)


@pytest.mark.parametrize("peak_period, seed", [(7.0, 0), (14.0, 1), (7.0, 2), (14.0, 3)])
def test_irregular_non_resonant_roll_never_fires(peak_period, seed):
    t = np.arange(0.0, 3000.0, 0.1)
    phi = forced(t, 0.01 * irregular_waves(t, peak_period, np.random.default_rng(seed)))
    assert np.degrees(np.abs(phi)).max() > 5.0  # real rolling, not noise
    assert feed(t, phi, te=peak_period, source="waves") == []


def feed_with_pitch(t, roll, pitch, te, use_coupling=True):
    detector, window = OnsetDetector(V), CouplingWindow(V)
    fired, i = [], 0
    for time_s, amplitude, half in half_cycles(t, roll):
        while i < t.size and t[i] <= time_s:
            window.add(t[i], roll[i], pitch[i])
            i += 1
        coupling = window.value(te) if use_coupling else None
        event = detector.update(time_s, amplitude, half, te, "pitch", coupling=coupling)
        if event is not None:
            fired.append((event, amplitude))
    return fired


def test_mathieu_with_pitch_coupling_fires_before_10_deg():
    t, phi = mathieu(0.3, 2 * W0)
    pitch = math.radians(2.0) * np.cos(2 * W0 * t + 0.7)  # pitch at we, any phase
    event, amplitude = feed_with_pitch(t, phi, pitch, math.pi / W0)[0]
    assert event.level == ERROR and math.degrees(amplitude) < 10.0
    assert event.inputs["roll_pitch_coupling"] > 0.9


@pytest.mark.parametrize("seed", [0, 1])
def test_irregular_roll_at_twice_te_needs_the_pitch_coupling(seed):
    # Random roll at T0 = 2 Te with independent pitch at Te: half periods lock to Te and the envelope
    # sometimes grows steadily, so amplitude alone is fooled; the roll^2-pitch coupling is not.
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 3000.0, 0.1)
    roll = forced(t, 0.01 * irregular_waves(t, T0, rng))
    pitch = math.radians(2.0) * irregular_waves(t, T0 / 2, rng)
    assert feed_with_pitch(t, roll, pitch, T0 / 2, use_coupling=False) != []
    assert feed_with_pitch(t, roll, pitch, T0 / 2) == []


def test_roll_pitch_coupling_values():
    te = 5.0
    t = np.arange(0.0, 8 * te, 0.02)
    pitch = np.cos(2 * math.pi * t / te)
    parametric = np.exp(0.02 * t) * np.cos(math.pi * t / te + 0.4)  # roll at we/2, growing
    synchronous = np.cos(2 * math.pi * t / te)  # roll at we: roll^2 at 2 we
    assert roll_pitch_coupling(t, parametric, pitch, te) > 0.98
    assert roll_pitch_coupling(t, synchronous, pitch, te) < 0.1
    assert roll_pitch_coupling(t[:100], parametric[:100], pitch[:100], te) is None  # < 3 Te of data


def test_max_lagged_correlation_closed_forms():
    rng = np.random.default_rng(3)
    x = rng.standard_normal(4000)
    shifted = np.concatenate((np.zeros(7), x[:-7]))  # y[k] = x[k - 7]: corr(x[k + L], y[k]) = 1 at L = -7
    assert max_lagged_correlation(x, shifted, 20) == pytest.approx(1.0, abs=1e-9)
    assert max_lagged_correlation(x, shifted, 5) < 0.1  # the true lag is outside the search
    noisy = shifted + rng.standard_normal(x.size)  # equal-variance independent noise: rho = 1/sqrt(2)
    assert max_lagged_correlation(x, noisy, 20) == pytest.approx(1 / math.sqrt(2), abs=0.03)
    assert max_lagged_correlation(x, 3.0 - 2.0 * shifted, 20) == pytest.approx(1.0, abs=1e-9)  # |rho|, any offset
    assert max_lagged_correlation(x, np.ones(x.size), 20) == 0.0  # no motion: no correlation


def test_clears_when_growth_stops_and_rejects_bad_input():
    detector = OnsetDetector(V)
    te = 5.0
    events = [detector.update(i * te, math.radians(0.5) * 1.15**i, te, te, "waves") for i in range(8)]
    assert [e.level for e in events if e] == [ERROR]
    later = [detector.update((8 + i) * te, math.radians(3.0) * 0.9**i, te, te, "waves") for i in range(8)]
    assert [e.level for e in later if e] == [OK]
    assert detector.update(float("nan"), 0.1, te, te) is None and detector.rejected == 1
    assert detector.update(100.0, 0.1, te, None) is None  # no Te: no onset claim


def test_an_onset_over_while_the_roll_limit_stands_keeps_its_level_and_says_why():
    """A fully developed parametric roll (growth stopped, amplitude at the roll limit) is not a
    cleared onset: one alert at the onset's level says it continues; it clears once the roll
    limit does."""
    detector = OnsetDetector(V)
    te = 5.0
    events = [detector.update(i * te, math.radians(0.5) * 1.15**i, te, te, "waves") for i in range(8)]
    assert [e.level for e in events if e] == [ERROR]
    detector.latches.update(AlertKind.ROLL_LIMIT, 40.0, WARN, lambda _: ("roll amplitude 21 deg", {}))
    steady = [detector.update((8 + i) * te, math.radians(21.0) * 0.99**i, te, te, "waves") for i in range(8)]
    said = [e for e in steady if e]
    assert [(e.level, e.kind) for e in said] == [(ERROR, AlertKind.PARAMETRIC_ONSET)]
    assert said[0].message.startswith("onset over, parametric roll continues") and "roll_limit WARN" in said[0].message
    assert detector.latches.level(AlertKind.PARAMETRIC_ONSET) == ERROR
    detector.latches.update(AlertKind.ROLL_LIMIT, 90.0, OK, lambda _: ("roll amplitude 8 deg", {}))
    calm = [detector.update((16 + i) * te, math.radians(8.0) * 0.9**i, te, te, "waves") for i in range(2)]
    assert [e.level for e in calm if e] == [OK]


def test_in_a_mathieu_build_up_the_band_warns_at_small_roll_and_onset_fires_below_10_deg():
    """Damped Mathieu, h = 0.3 at we = 2 w0 (principal zone), from 0.3 deg: the parametric band
    is ERROR from the inputs alone while the roll is still at its initial 0.3 deg, and the onset
    detector, which needs the roll itself to grow, fires later but before 10 deg."""
    t, phi = mathieu(0.3, 2 * W0)
    te = math.pi / W0
    tracker, detector = RiskTracker(BANDS), OnsetDetector(V)
    risk_events, onset_events = [], []
    for time_s, amplitude, half in half_cycles(t, phi):
        for event in tracker.update(time_s, assess(T0, te, BANDS, damping=D, mu_rad=math.pi, encounter_source="pitch")):
            risk_events.append((event, amplitude))
        event = detector.update(time_s, amplitude, half, te, "pitch")
        if event:
            onset_events.append((event, amplitude))
    ((risk, risk_amplitude),) = risk_events
    (onset, onset_amplitude), *_ = onset_events
    assert (risk.kind, risk.level, onset.level) == ("parametric_risk", ERROR, ERROR)
    assert math.degrees(risk_amplitude) < 0.5 and risk.time_s < onset.time_s
    assert math.degrees(onset_amplitude) < 10.0


@pytest.mark.parametrize("stem", ["head_sea_parametric", "quartering_sea_parametric"])
def test_the_parametric_bags_never_read_as_cleared_in_developed_parametric_roll(stem):
    """Their truth: fully developed parametric roll at 21-23 deg to the end (max_abs_roll_deg);
    the onset is over, but the status must not turn OK ("cleared")."""
    from pathlib import Path

    import yaml

    from roll_monitor.core import config as params
    from roll_monitor.io.replay import replay

    bags = Path(__file__).resolve().parents[1] / "bags"
    truth = yaml.safe_load((bags / f"{stem}.truth.yaml").read_text())
    assert truth["max_abs_roll_deg"] > 20.0
    outcome = replay([bags / f"{stem}.mcap"], params.load_yaml(str(bags / f"{stem}.params.yaml")))
    onsets = [e for e in outcome.events if e.kind is AlertKind.PARAMETRIC_ONSET]
    assert [e.level for e in onsets] == [ERROR, ERROR]
    assert onsets[1].message.startswith("onset over, parametric roll continues")
    assert outcome.snapshot.alert_levels[AlertKind.PARAMETRIC_ONSET] == ERROR
