"""Advisory: the recommendation really leaves every band (re-evaluated from scratch), Circ.1228
surf-riding limit, what-if proposals, and the `advise` command line."""

import argparse
import json
import math

import pytest

from roll_monitor.core.config import ShipConfig
from roll_monitor.core.risk.advisory import Settings, State, advise, evaluate, surf_riding
from roll_monitor.cli import advise as advise_cli
from roll_monitor.core.risk.encounter import KNOT, encounter, mu_from_compass, mu_from_circ1228
from roll_monitor.core.risk.resonance import assess
from roll_monitor.core.results import ERROR, OK

VALUES = Settings(ship=ShipConfig(length_m=300.0, max_speed_kn=22.0))


def _independent_level(state, heading_deg, speed_kn, margin):
    mu = mu_from_compass(heading_deg, state.waves_from_deg)
    enc = encounter(state.wave_period_s, speed_kn * KNOT, mu)
    return assess(
        state.natural_period_s,
        enc.period_s,
        VALUES.resonance,
        ship_length_m=VALUES.ship.length_m,
        damping=state.damping,
        mu_rad=mu,
        wavelength_m=enc.wavelength_m,
        margin=margin,
    ).level


@pytest.mark.parametrize(
    "state",
    [
        State(25.0, 18.0 * KNOT, 200.0, 12.0, 20.0, 0.03),  # following seas, synchronous (Te 23.7 s)
        State(24.0, 15.0 * KNOT, 0.0, 14.0, 0.0, 0.03),  # head seas, near the principal parametric zone
        State(12.0, 10.0 * KNOT, 90.0, 12.0, 0.0, 0.05),  # beam seas, Te = T0
    ],
)
def test_recommendation_leaves_every_band_with_margin(state):
    advice = advise(state, VALUES)
    assert advice.current.level > OK
    rec = advice.recommendation
    assert rec is not None and rec.safe
    assert _independent_level(state, rec.heading_deg, rec.speed_kn, VALUES.advisory.margin) == OK
    assert VALUES.advisory.min_speed_kn <= rec.speed_kn <= VALUES.ship.max_speed_kn
    # Smallest change: every cheaper cell of the search grid is unsafe.
    step_h, step_v = VALUES.advisory.heading_step_deg, VALUES.advisory.speed_step_kn
    v_now = state.speed_m_s / KNOT
    for k in range(-18, 19):
        for j in range(-30, 30):
            heading, speed = state.heading_deg + k * step_h, v_now + j * step_v
            if not VALUES.advisory.min_speed_kn <= speed <= VALUES.ship.max_speed_kn:
                continue
            cost = abs(k) * step_h / VALUES.advisory.heading_cost_deg + abs(j) * step_v / VALUES.advisory.speed_cost_kn
            if cost < rec.cost - 1e-9:
                assert _independent_level(state, heading, speed, VALUES.advisory.margin) > OK


def test_safe_state_is_left_alone():
    state = State(25.0, 15.0 * KNOT, 90.0, 8.0, 0.0, 0.05)  # beam seas, Te = 8 s << T0
    advice = advise(state, VALUES)
    assert advice.current.safe and advice.recommendation is advice.current


def test_surf_riding_limit_circ1228():
    # V > 1.8 sqrt(L) / cos(180 - alpha), 135 < alpha < 225: L = 100 m -> 18 kn dead astern, 25.46 kn at 135
    assert surf_riding(18.1, mu_from_circ1228(180.0), 100.0, 1.8)
    assert not surf_riding(17.9, mu_from_circ1228(180.0), 100.0, 1.8)
    assert surf_riding(25.5, mu_from_circ1228(140.0), 100.0, 1.8) == (25.5 > 18.0 / math.cos(math.radians(40.0)))
    assert not surf_riding(40.0, mu_from_circ1228(130.0), 100.0, 1.8)  # outside the sector
    assert not surf_riding(40.0, mu_from_circ1228(0.0), 100.0, 1.8)  # head seas


def test_surf_riding_cells_are_never_recommended():
    values = Settings(ship=ShipConfig(length_m=100.0, max_speed_kn=25.0))
    state = State(20.0, 22.0 * KNOT, 180.0, 9.0, 0.0, 0.05)  # waves from astern, 22 kn > 18 kn
    current = evaluate(state, 180.0, 22.0, values)
    assert current.surf_riding and current.level == ERROR and not current.safe
    rec = advise(state, values).recommendation
    assert rec is not None and not rec.surf_riding and rec.safe


def test_what_if_course_change_into_parametric_zone():
    # Head seas Tw 14 s, T0 24 s: at 15 kn on 060 deg it is safe; turning to 020 deg puts
    # Te near T0/2 (parametric) — the proposal is rejected before it is taken.
    state = State(24.0, 15.0 * KNOT, 70.0, 14.0, 0.0, 0.03)
    assert advise(state, VALUES).current.safe
    proposal = advise(state, VALUES, proposal=(20.0, 10.0)).proposal
    assert not proposal.safe and proposal.parametric_level == ERROR
    assert 2 * proposal.encounter_period_s / 24.0 == pytest.approx(1.0, abs=0.1)


def _cli(argv):
    parser = argparse.ArgumentParser()
    advise_cli.add_parser(parser.add_subparsers())
    args = parser.parse_args(["advise", *argv])
    return args.run(args)


def test_cli_json_and_plot(tmp_path, capsys):
    out, png = tmp_path / "advice.json", tmp_path / "polar.png"
    rc = _cli(
        [
            "--natural-period",
            "25",
            "--damping",
            "0.03",
            "--speed-kn",
            "18",
            "--heading-deg",
            "200",
            "--wave-period",
            "12",
            "--wave-from-deg",
            "20",
            "--propose-heading-deg",
            "230",
            "--propose-speed-kn",
            "18",
            "--json",
            str(out),
            "--plot",
            str(png),
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    assert "Now       ERROR" in text and "Proposal  NOT SAFE" in text
    data = json.loads(out.read_text())
    assert data["current"]["synchronous_level"] == ERROR and data["recommendation"]["safe"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20000


def test_cli_prior_natural_period_from_params(tmp_path, capsys):
    yaml_file = tmp_path / "ship.yaml"
    yaml_file.write_text(
        "roll_monitor:\n  ros__parameters:\n    ship:\n      beam_m: 48.0\n"
        "      gm_reference_m: 2.0\n      rolling_coefficient: 0.4\n      length_m: 300.0\n"
    )
    assert (
        _cli(
            [
                "--params",
                str(yaml_file),
                "--speed-kn",
                "15",
                "--heading-deg",
                "0",
                "--wave-period",
                "14",
                "--wave-from-deg",
                "0",
            ]
        )
        == 0
    )
    assert "T0 27.2 s (prior from GM_ref)" in capsys.readouterr().out  # 2 * 0.4 * 48 / sqrt(2)


@pytest.mark.parametrize(
    "argv",
    [
        ["--speed-kn", "15", "--heading-deg", "0", "--wave-period", "14"],  # no T0 and no GM
        ["--natural-period", "-3", "--speed-kn", "15", "--heading-deg", "0", "--wave-period", "14"],
        ["--natural-period", "20", "--speed-kn", "15", "--heading-deg", "0"],  # no wave period
        ["--natural-period", "nan", "--speed-kn", "15", "--heading-deg", "0", "--wave-period", "14"],
        [
            "--natural-period",
            "20",
            "--speed-kn",
            "15",
            "--heading-deg",
            "0",
            "--wave-period",
            "14",
            "--params",
            "/nonexistent.yaml",
        ],
    ],
)
def test_cli_bad_arguments_exit_2(argv, capsys):
    assert _cli(argv) == 2
    assert "error:" in capsys.readouterr().err


def test_cli_unparsable_number_exits_2():
    with pytest.raises(SystemExit) as exit_info:
        _cli(["--natural-period", "abc", "--speed-kn", "1", "--heading-deg", "0"])
    assert exit_info.value.code == 2
