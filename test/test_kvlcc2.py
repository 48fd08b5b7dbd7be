"""KVLCC2 run 21337 (SSPA, 1:68): the real decay test through the bag and `roll-monitor analyze`."""

import json
import math
from pathlib import Path

import pytest

from roll_monitor.cli import main
from roll_monitor.core.config import SPECS

BAGS = Path(__file__).resolve().parents[1] / "bags"
BAG, PARAMS = BAGS / "kvlcc2_decay_21337.mcap", BAGS / "kvlcc2_decay_21337.params.yaml"


def analyze(tmp_path, *extra):
    out = tmp_path / "out.json"
    with pytest.raises(SystemExit) as exit_info:
        main(["analyze", *extra, "--json", str(out)])
    return exit_info.value.code, (json.loads(out.read_text()) if out.exists() else None)


def test_kvlcc2_natural_period_damping_and_gm(tmp_path):
    """T0 = 2.54 s within 0.5 %; D at 5° within 20 % of 0.0050; GM with C = 0.433 = 5.73/68 m within 2 %."""
    code, result = analyze(tmp_path, str(BAG), "--params", str(PARAMS))
    assert code == 0
    assert result["natural_period_s"] == pytest.approx(2.54, rel=0.005)
    assert result["damping"]["at_amplitude_deg"] == pytest.approx(5.0)
    assert result["damping"]["D"] == pytest.approx(0.0050, rel=0.20)
    assert result["rolling_coefficient"] == 0.433
    assert result["gm_m"] == pytest.approx(5.73 / 68, rel=0.02)
    assert result["cycles_used"] >= 5
    assert result["gm_std_m"] > 0 and result["natural_period_std_s"] > 0
    # Froude scaling: full-scale period = model period × √68 ≈ 20.9 s (data README)
    assert result["natural_period_s"] * math.sqrt(68) == pytest.approx(20.9, rel=0.01)
    assert [e for e in result["events"] if e["level"] != "OK"] == []


def test_formula_coefficient_without_given_c(tmp_path):
    """Without C the A.749 formula is used and says so. Its L/100 term is dimensional (L in m,
    full scale): at model scale it vanishes, so the formula is for ships, not models."""
    params = tmp_path / "p.yaml"
    params.write_text(PARAMS.read_text().replace("rolling_coefficient: 0.433", "rolling_coefficient: 0.0"))
    code, result = analyze(tmp_path, str(BAG), "--params", str(params))
    assert code == 0 and result["rolling_coefficient_source"] == "formula"
    assert result["rolling_coefficient"] == pytest.approx(0.373 + 0.023 * 58 / 20.8 - 0.043 * 320 / 68 / 100, abs=1e-5)
    formula_std = SPECS["ship.formula_coefficient_relative_std"].default
    assert result["gm_std_m"] / result["gm_m"] == pytest.approx(2 * formula_std, rel=0.01)  # 2 σC/C


def test_bad_arguments_exit_2(tmp_path, capsys):
    params = tmp_path / "bad.yaml"
    params.write_text("roll_monitor:\n  ros__parameters:\n    ship:\n      beam_m: -3.0\n")
    assert analyze(tmp_path, str(BAG), "--params", str(params))[0] == 2
    assert "ship.beam_m" in capsys.readouterr().err
    assert analyze(tmp_path, str(tmp_path / "missing.mcap"))[0] == 2
    assert analyze(tmp_path, str(BAG), "--params", str(tmp_path / "none.yaml"))[0] == 2


def test_truncated_bag_analyses_what_is_readable(tmp_path, capsys):
    cut = tmp_path / "cut.mcap"
    data = BAG.read_bytes()
    cut.write_bytes(data[: int(len(data) * 0.7)])
    code, result = analyze(tmp_path, str(cut), "--params", str(PARAMS))
    assert code == 0
    assert capsys.readouterr().err.strip() != ""
    assert 0 < result["imu_messages"] < 9166
    assert result["natural_period_s"] == pytest.approx(2.54, rel=0.01)


def test_nothing_usable_exit_1(tmp_path):
    empty = tmp_path / "not_a_bag.mcap"
    empty.write_bytes(b"this is not an MCAP file")
    assert analyze(tmp_path, str(empty))[0] == 1
