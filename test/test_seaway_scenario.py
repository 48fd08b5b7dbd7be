"""`roll-monitor simulate` on seaway voyage scenarios (legs of sea state, speed and T0/GM): the
bag and truth it writes against the scenario, GM from T0 by IMO A.749, and the errors it says."""

import math

import pytest
import yaml

from roll_monitor import cli
from roll_monitor.io.mcap_reader import read_bag
from roll_monitor.io.records import SpeedRecord
from roll_monitor.sim import seaway_scenario


def main(argv) -> int:
    """`roll-monitor ARGV`'s exit code."""
    with pytest.raises(SystemExit) as stop:
        cli.main(argv)
    return stop.value.code


VOYAGE = {
    "description": "two 10-min legs, GM down and speed up in the second",
    "seed": 3,
    "heading_deg": 45.0,
    "ship": {"beam_m": 16.0, "length_m": 90.0, "rolling_coefficient": 0.39},
    "sensors": {"heave": True},
    "legs": [
        {
            "duration_s": 600.0,
            "gm_m": 1.5,
            "speed_kn": 4.0,
            "roll_deg": 1.5,
            "waves": [{"hs_m": 1.0, "tp_s": 11.0, "gamma": 3.3, "mu_deg": 120.0, "spreading_s": 2.0}],
        },
        {
            "duration_s": 600.0,
            "gm_m": 1.35,
            "speed_kn": 8.0,
            "waves": [
                {"hs_m": 1.0, "tp_s": 12.0, "gamma": 5.0, "mu_deg": 120.0},
                {"hs_m": 0.6, "tp_s": 6.0, "mu_deg": 60.0},
            ],
        },
    ],
}


def test_a_voyage_scenario_writes_each_legs_truth_and_speed(tmp_path, capsys):
    path = tmp_path / "voyage.yaml"
    path.write_text(yaml.safe_dump(VOYAGE))
    assert main(["simulate", str(path), "--out", str(tmp_path / "v.mcap")]) == 0
    truth = yaml.safe_load((tmp_path / "v.truth.yaml").read_text())
    legs = truth["legs"]
    for leg, given in zip(legs, VOYAGE["legs"], strict=True):
        # T0 = 2 C B / √GM (IMO A.749(18)) and back
        assert leg["natural_period_s"] == pytest.approx(2 * 0.39 * 16.0 / math.sqrt(given["gm_m"]), rel=1e-12)
        assert leg["gm_m"] == pytest.approx(given["gm_m"], rel=1e-9)
    assert legs[1]["start_s"] == pytest.approx(600.0)
    speeds = [(r.t_s, r.speed_mps) for r in read_bag(tmp_path / "v.mcap") if isinstance(r, SpeedRecord)]
    start = truth["start_time_s"]
    knot = 1852.0 / 3600.0
    assert {round(v / knot, 9) for t, v in speeds if t - start < 599.0} == {4.0}
    assert {round(v / knot, 9) for t, v in speeds if t - start > 601.0} == {8.0}
    assert "leg 2" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("change", "said"),
    [
        ({"legs": []}, "non-empty list of legs"),
        ({"tide": 1}, "tide: unknown voyage scenario key"),
        ({"legs": [{**VOYAGE["legs"][0], "natural_period_s": 10.0}]}, "natural_period_s or gm_m"),
        ({"legs": [{**VOYAGE["legs"][0], "duration_s": -5}]}, "duration_s: a number > 0"),
        ({"legs": [{**VOYAGE["legs"][0], "waves": [{"hs_m": 1.0, "tp_s": 0.0}]}]}, "tp_s > 0"),
        ({"ship": {"beam": 16.0}}, "ship.beam: unknown key"),
        ({"sensors": {"heave": 1.0}}, "sensors.heave: expected a true/false"),
    ],
)
def test_a_bad_voyage_scenario_is_said_in_one_line_with_exit_2(tmp_path, capsys, change, said):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({**VOYAGE, **change}))
    assert main(["simulate", str(path), "--out", str(tmp_path / "bad.mcap")]) == 2
    err = capsys.readouterr().err
    assert said in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "bad.mcap").exists()


def test_the_bundled_voyage_is_listed_and_its_truth_is_a_10_percent_gm_drop(capsys):
    assert "seaway_gm_drop" in seaway_scenario.bundled()
    legs, ship, _ = seaway_scenario.build(seaway_scenario.load("seaway_gm_drop"))
    gm = [(2 * ship.rolling_coefficient * ship.beam_m / leg.natural_period_s) ** 2 for leg in legs]
    assert gm[1] / gm[0] == pytest.approx(0.9, abs=1e-4)
    assert main(["simulate", "--list"]) == 0
    assert "seaway_gm_drop" in capsys.readouterr().out


def test_set_is_refused_for_a_voyage(tmp_path, capsys):
    assert main(["simulate", "seaway_gm_drop", "--out", str(tmp_path / "x.mcap"), "--set", "seed=1"]) == 2
    assert "changed in its YAML file" in capsys.readouterr().err
