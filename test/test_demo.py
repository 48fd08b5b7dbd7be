"""roll-monitor demo: the console view (pure) and a live run into the real node over localhost DDS."""

import math
import os
import sys

import pytest

from roll_monitor.cli import demo
from roll_monitor.cli.demo import ConsoleView, Status
from roll_monitor.core.alerts import AlertKind, alert_values
from roll_monitor.core.results import OK, WARN

# Harbour rolling-period test of a 60 m coaster (IMO A.749(18) Annex 1): B 11 m, d 4 m, L 60 m,
# GM 1.27 m. T0 = 2 C B / sqrt(GM) with C = 0.373 + 0.023 B/d - 0.043 L/100 = 0.41045.
C_A749 = 0.373 + 0.023 * 11.0 / 4.0 - 0.043 * 60.0 / 100.0
T0_TRUE_S = 2.0 * C_A749 * 11.0 / math.sqrt(1.27)  # 8.0127 s
DOMAIN = 10 + (os.getpid() + 45) % 90  # private DDS domain; test_node uses 10 + pid % 90 (and + 1)


def _stability(t0="22.46", source="prior", level=0):
    return Status(
        "stability", level, f"T0 {t0} s, GM 2.03 m", {"natural_period_s": t0, "period_source": source, "gm_m": "2.03"}
    )


def _resonance(level, message, te="11.187", alert=None):
    values = {"encounter_period_s": te, "natural_period_s": "22.46"}
    if alert is not None:
        values.update(alert_values(AlertKind.PARAMETRIC_ONSET, 2, alert))
    return Status("resonance", level, message, values)


def _advisory(level, heading="5", speed="8"):
    return Status(
        "advisory",
        level,
        "recommend ...",
        {
            "current_heading_deg": "300",
            "current_speed_kn": "8",
            "recommended_heading_deg": heading,
            "recommended_speed_kn": speed,
        },
    )


def test_view_prints_level_changes_and_new_events_once_not_the_stream():
    view = ConsoleView()
    first = view.update(
        0.0,
        [
            _stability(),
            _resonance(2, "parametric ERROR: Te 11.19 s"),
            _advisory(2),
            Status("roll", 0, "no roll cycle yet", {"roll_amplitude_deg": "n/a"}),
        ],
    )
    assert [line.split()[3:5] for line in first[:4]] == [
        ["OK", "stability"],
        ["ERROR", "resonance"],
        ["ERROR", "advisory"],
        ["OK", "roll"],
    ]
    # The key numbers: Te/T0 = 11.187 / 22.46 = 0.498 -> "0.50" (principal parametric zone).
    assert first[4].split() == [
        "T0",
        "22.46",
        "s",
        "(prior)",
        "GM",
        "2.03",
        "m",
        "Te",
        "11.19",
        "s",
        "Te/T0",
        "0.50",
        "roll",
        "n/a",
        "advice:",
        "heading",
        "005",
        "deg",
        "at",
        "8.0",
        "kn",
    ]
    # Same levels, new digits in the messages: nothing to say.
    assert view.update(1.0, [_stability("22.47"), _resonance(2, "parametric ERROR: Te 11.20 s")]) == []
    onset = "parametric ERROR: Te 11.19 s; parametric_onset: amplitude 1.1 deg growing x1.19 per cycle"
    lines = view.update(83.0, [_resonance(2, onset, alert="amplitude 1.1 deg growing x1.19 per cycle")])
    assert lines[0] == "t=   83.0 s  ERROR  resonance  parametric_onset: amplitude 1.1 deg growing x1.19 per cycle"
    assert view.update(84.0, [_resonance(2, onset, alert="amplitude 1.1 deg growing x1.19 per cycle")]) == []  # held
    assert view.update(85.0, [_stability("22.46", "decay")])[0].endswith("T0 22.46 s, GM 2.03 m")  # T0 now measured
    assert view.update(86.0, [_advisory(2, "0", "6")])[-1].endswith("advice: heading 000 deg at 6.0 kn")
    assert view.update(100.0, [_resonance(0, "parametric OK")])[0].split()[3:5] == ["OK", "resonance"]
    summary = view.summary()
    assert [line.split()[0] for line in summary[1:5]] == ["t=", "t=", "t=", "t="]
    assert "t=   83.0 s  ERROR  resonance  parametric_onset" in summary[3]
    assert not any("OK     resonance" in line for line in summary)  # only WARN/ERROR are warnings


def test_view_heartbeat_every_60_s_of_voyage_when_nothing_changes():
    view = ConsoleView()
    ticks = [view.update(float(t), [_stability()]) for t in range(0, 181)]
    spoken = [t for t, lines in enumerate(ticks) if lines]
    assert spoken == [0, 60, 120, 180]
    assert "(no change)" in ticks[60][0]


def test_events_in_reads_the_alert_keys_not_the_message_text():
    values = {
        "natural_period_s": "8.01",
        **alert_values(AlertKind.ROLL_LIMIT, WARN, "roll amplitude 15.9 deg"),
        **alert_values(AlertKind.INPUT, WARN, "gap of 1.6 s"),
    }
    message = "synchronous OK, parametric ERROR: Te 11.2 s; roll_limit: roll amplitude 15.9 deg; input: gap of 1.6 s"
    assert demo.events_in(Status("roll", WARN, message, values)) == [
        "roll_limit: roll amplitude 15.9 deg",
        "input: gap of 1.6 s",
    ]
    assert demo.events_in(Status("roll", OK, "low_gm: looks like an alert but is only text", {})) == []


def test_advice_text():
    assert demo.advice(None) == "n/a"
    assert demo.advice(_advisory(0, "300", "8")) == "hold heading and speed"
    no_heading = Status("advisory", 2, "no heading...", {"current_heading_deg": "300"})
    assert demo.advice(no_heading) == "none within the limits"


def test_missing_params_file_is_a_clear_argument_error(tmp_path, capsys):
    bag_file = tmp_path / "voyage.mcap"
    bag_file.write_bytes(b"")
    code = demo.main([str(bag_file), "--no-report"])
    assert code == demo.EXIT_BAD_ARGUMENTS
    assert "voyage.params.yaml: no such params file" in capsys.readouterr().err


@pytest.fixture(scope="module")
def harbour_bag(tmp_path_factory):
    """110 s of free decay at 10 Hz (13.7 cycles of the 8.01 s period)."""
    from roll_monitor.sim import simulate

    scenario = simulate.apply_overrides(
        simulate.load_scenario("harbour_decay"), ["duration_s=110.0", "sensors.rate_hz=10.0"]
    )
    path, _, params_path = simulate.write_recording(
        simulate.simulate(scenario), tmp_path_factory.mktemp("demo") / "hd.mcap"
    )
    return path, params_path


def test_live_node_reports_the_natural_period_on_diagnostics(harbour_bag, tmp_path):
    bag_file, params_file = harbour_bag
    lines = []
    result = demo.run_live(bag_file, params_file, rate=10.0, domain_id=DOMAIN, out=lines.append, log_dir=tmp_path)
    assert result.error is None, result.error
    assert result.node_exit == 0  # SIGINT: clean shutdown
    stability = result.view.latest["stability"]
    assert stability.values["period_source"] == "decay"
    assert float(stability.values["natural_period_s"]) == pytest.approx(T0_TRUE_S, rel=0.01)
    assert result.bag_imu == 1101
    assert result.imu_due() >= 1091  # the last status came within 1 s of the bag's end (10 Hz IMU)
    assert result.node_samples >= 0.97 * result.imu_due()  # best-effort queue: a loaded machine may drop a few
    assert result.diagnostics >= 100  # one per simulated second (1 Hz), 110 s played
    assert set(result.latched) == {"risk", "advisory"}  # transient local: a late subscriber gets them
    assert any("stability" in line and "T0 8.0" in line for line in lines)


def test_node_that_fails_to_start_is_reported_with_its_log(harbour_bag, tmp_path):
    bag_file, params_file = harbour_bag
    crash = [sys.executable, "-c", "import sys; print('cannot start: ship.beam_m'); sys.exit(2)"]
    result = demo.run_live(
        bag_file, params_file, rate=10.0, domain_id=DOMAIN, out=lambda _: None, log_dir=tmp_path, command=crash
    )
    assert "failed to start (exited with code 2)" in result.error
    assert "cannot start: ship.beam_m" in result.error
