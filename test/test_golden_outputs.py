"""The analyze JSON of every bundled bag equals the one recorded in test/golden/.

The golden files were written by `roll-monitor analyze BAG --params BAG.params.yaml --json` before
the package was split into its layers; a refactor must not change a result. A deliberate change
of a result or a field name updates the golden file in the same commit and says why; `RENAMED`
maps a key of the golden files as first written to its new spelling, `REMOVED` lists keys
dropped since, so a golden file from before the layers still compares.

Numbers compare within 1e-6 relative, text and structure exactly: the dependencies are not pinned,
and another numpy or BLAS moves an iterated fit in its ninth digit (seen here: a pitch encounter
period 10.182559981 s against 10.182559932 s), far below any figure the monitor reports.
"""

import json
from pathlib import Path

import pytest
from compare import assert_same

from roll_monitor.cli import main

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "test" / "golden"
# damping.D2 carries its unit in its name, as /diagnostics damping_D2_per_rad does; D2_unit is then redundant.
RENAMED: dict[str, str] = {"D2": "D2_per_rad"}
REMOVED = {"D2_unit"}
BAGS = sorted(path.stem for path in GOLDEN.glob("*.json"))


def renamed(value):
    if isinstance(value, dict):
        return {RENAMED.get(key, key): renamed(item) for key, item in value.items() if key not in REMOVED}
    if isinstance(value, list):
        return [renamed(item) for item in value]
    return value


@pytest.mark.parametrize("name", BAGS)
def test_analyze_json_equals_the_golden_file(name, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)  # the JSON names the bag by the path it was given
    out = tmp_path / f"{name}.json"
    with pytest.raises(SystemExit) as stop:
        main(["analyze", f"bags/{name}.mcap", "--params", f"bags/{name}.params.yaml", "--json", str(out), "--quiet"])
    assert stop.value.code == 0, capsys.readouterr().err
    assert_same(json.loads(out.read_text()), renamed(json.loads((GOLDEN / f"{name}.json").read_text())), name, 1e-6)
