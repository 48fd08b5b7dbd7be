"""`roll-monitor fleet`: a small generated fleet on a real local Dask cluster against a sequential run
and against the simulator's truth.

The fleet (made once per module in a temporary folder by roll_monitor.sim.simulate): three ships
with three voyages each,
- coaster: the harbour rolling-period test at three loading conditions (GM 1.27, 1.10, 1.45 m),
  its second voyage split over two bags in a folder;
- cargo: synchronous beam seas; the ship's params.yaml gives a loading-computer GM of 0.8 m,
  the third voyage brings its own params file (GM_ref 1.0 m, the simulator's);
- boxship: parametric head seas; the third voyage's bag is cut at 60 % of its bytes.
Truth is the simulator's `.truth.yaml`; tolerances are those of test_bags_truth (T0 0.5 %, D 10 %
of the truth line at the reported amplitude, GM 2 % with the simulator's C).
"""

from __future__ import annotations

import dataclasses
import math
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
import yaml

from roll_monitor.cli import fleet as fleet_cli
from roll_monitor.cli import main
from roll_monitor.fleet import discover, report, run, table, tasks
from roll_monitor.sim import simulate as sim

COASTER_GM = (1.27, 1.10, 1.45)
CARGO_SHIP_GM_REFERENCE = 0.8
VOYAGE_SPACING_S = 86400.0
TRUNCATED_FRACTION = 0.6


def _scenario(name, duration_s, index, *overrides):
    return sim.apply_overrides(
        sim.load_scenario(name),
        [
            f"duration_s={duration_s}",
            f"seed={index + 11}",
            f"start_time_s={1.7e9 + index * VOYAGE_SPACING_S}",
            *overrides,
        ],
    )


def _split(rec: sim.Recording, at_s: float) -> list[sim.Recording]:
    """The recording as two consecutive recordings cut at epoch time `at_s` (a split rosbag2 voyage)."""
    parts = []
    for keep in (lambda stamps: stamps < at_s, lambda stamps: stamps >= at_s):
        imu = keep(rec.imu_t_s)
        fields = {
            name: getattr(rec, name)[imu]
            for name in ("imu_t_s", "imu_orientation_xyzw", "imu_angular_velocity", "imu_linear_acceleration")
        }
        for stamps, values in (
            ("speed_t_s", ("speed_mps",)),
            ("heading_t_s", ("heading_deg",)),
            ("wave_t_s", ("wave_period_s", "wave_from_deg")),
        ):
            pick = keep(getattr(rec, stamps))
            fields[stamps] = getattr(rec, stamps)[pick]
            fields.update({name: getattr(rec, name)[pick] for name in values})
        parts.append(dataclasses.replace(rec, **fields))
    return parts


def _move_params(bag: Path, target: Path):
    """The simulator's params sidecar of `bag` becomes `target` (a ship's or a voyage's params file)."""
    bag.with_name(bag.stem + ".params.yaml").replace(target)


def _truth(bag: Path) -> dict:
    return yaml.safe_load(bag.with_name(bag.stem + ".truth.yaml").read_text())


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    """(ROOT, {ship/voyage: truth}) of the generated fleet."""
    root = tmp_path_factory.mktemp("fleet") / "ships"
    truth = {}
    for i, gm in enumerate(COASTER_GM):
        rec = sim.simulate(_scenario("harbour_decay", 100.0, i, f"ship.gm_m={gm}"))
        if i == 1:
            folder = root / "coaster" / "v1"
            cut = rec.imu_t_s[len(rec.imu_t_s) // 2]
            for part, piece in enumerate(_split(rec, cut)):
                sim.write_recording(piece, folder / f"v1_{part}.mcap")
                (folder / f"v1_{part}.params.yaml").unlink()
            truth["coaster/v1"] = _truth(folder / "v1_0.mcap")
        else:
            bag = root / "coaster" / f"v{i}.mcap"
            sim.write_recording(rec, bag)
            truth[f"coaster/v{i}"] = _truth(bag)
            if i == 0:
                _move_params(bag, root / "coaster" / discover.SHIP_PARAMS)
            else:
                bag.with_name(bag.stem + ".params.yaml").unlink()
    for i in range(3):
        bag = root / "cargo" / f"v{i}.mcap"
        sim.write_recording(sim.simulate(_scenario("beam_sea_synchronous", 160.0, i, "sensors.rate_hz=10")), bag)
        truth[f"cargo/v{i}"] = _truth(bag)
        if i == 0:
            ship = yaml.safe_load(bag.with_name("v0.params.yaml").read_text())
            ship["/**"]["ros__parameters"]["ship"]["gm_reference_m"] = CARGO_SHIP_GM_REFERENCE
            (root / "cargo" / discover.SHIP_PARAMS).write_text(yaml.safe_dump(ship))
        if i < 2:
            bag.with_name(bag.stem + ".params.yaml").unlink()
    for i in range(3):
        bag = root / "boxship" / f"v{i}.mcap"
        sim.write_recording(sim.simulate(_scenario("head_sea_parametric", 160.0, i)), bag)
        truth[f"boxship/v{i}"] = _truth(bag)
        if i == 0:
            _move_params(bag, root / "boxship" / discover.SHIP_PARAMS)
        else:
            bag.with_name(bag.stem + ".params.yaml").unlink()
    damaged = root / "boxship" / "v2.mcap"
    data = damaged.read_bytes()
    damaged.write_bytes(data[: int(len(data) * TRUNCATED_FRACTION)])
    return root, truth


@pytest.fixture(scope="module")
def client():
    """A real local dask.distributed cluster: 2 single-threaded worker processes on 127.0.0.1."""
    with fleet_cli.cluster_client(None, 2) as dask_client:
        yield dask_client


def _tables(out) -> dict[str, pa.Table]:
    return {name: table.read(out, name) for name in table.SCHEMAS}


@pytest.fixture(scope="module")
def sequential_run(fleet, tmp_path_factory):
    out = tmp_path_factory.mktemp("sequential")
    summary = run.run_fleet(fleet[0], out, run.sequential, log=lambda line: None)
    return summary, _tables(out)


@pytest.fixture(scope="module")
def dask_run(fleet, client, tmp_path_factory):
    out = tmp_path_factory.mktemp("dask")
    lines = []
    summary = run.run_fleet(fleet[0], out, run.on_dask(client), log=lines.append)
    return summary, _tables(out), lines, out


def _rows(tables, name="voyages") -> dict[str, dict]:
    return {f"{row['ship']}/{row['voyage']}": row for row in tables[name].to_pylist()}


def test_dask_gives_exactly_the_rows_of_a_sequential_run(sequential_run, dask_run, client):
    assert len(client.scheduler_info()["workers"]) == 2
    sequential_tables, dask_tables = sequential_run[1], dask_run[1]
    for name in table.SCHEMAS:
        assert dask_tables[name].num_rows > 0, name
        assert dask_tables[name].equals(sequential_tables[name]), name
    assert sorted(_rows(dask_tables)) == [f"{ship}/v{i}" for ship in ("boxship", "cargo", "coaster") for i in range(3)]


def test_the_damaged_voyage_is_reported_and_the_others_complete(dask_run):
    summary, tables, lines, _ = dask_run
    rows = _rows(tables)
    damaged = rows["boxship/v2"]
    # what survives a cut depends on the reader (chunk layout): some data (partial) or none (no_data)
    assert damaged["status"] in (tasks.PARTIAL, tasks.NO_DATA) and "truncated" in damaged["problems"]
    assert summary.analysed == {tasks.OK: 8, damaged["status"]: 1} and not summary.clean
    assert [line for line in lines if line.startswith("boxship/v2: read with problems")]
    assert all(row["status"] == tasks.OK for key, row in rows.items() if key != "boxship/v2")
    assert damaged["imu_messages"] < rows["boxship/v1"]["imu_messages"]


def test_decay_voyages_match_the_simulators_truth(fleet, dask_run):
    _, truth = fleet
    rows = _rows(dask_run[1])
    for i, gm in enumerate(COASTER_GM):
        row, true = rows[f"coaster/v{i}"], truth[f"coaster/v{i}"]
        assert true["gm_m"] == pytest.approx(gm)
        assert row["period_source"] == "decay"
        assert row["natural_period_s"] == pytest.approx(true["natural_period_s"], rel=0.005)
        line = true["damping_D1"] + true["damping_D2_per_rad"] * math.radians(row["D_at_amplitude_deg"])
        assert row["D"] == pytest.approx(line, rel=0.10)
        assert row["rolling_coefficient"] == pytest.approx(true["rolling_coefficient"], rel=1e-4)
        assert row["gm_m"] == pytest.approx(gm, rel=0.02)
        assert row["gm_reference_m"] is None and not row["synchronous_warning"] and not row["parametric_warning"]
        assert row["duration_s"] == pytest.approx(true["duration_s"], abs=0.1)
        assert row["imu_messages"] == true["imu_samples"]
    assert rows["coaster/v1"]["bag_count"] == 2


def test_loading_computer_gm_and_warnings(fleet, dask_run):
    _, truth = fleet
    rows = _rows(dask_run[1])
    for i in range(3):
        row, true = rows[f"cargo/v{i}"], truth[f"cargo/v{i}"]
        gm_reference = CARGO_SHIP_GM_REFERENCE if i < 2 else true["gm_m"]  # the ship's file, then the voyage's own
        assert row["gm_reference_m"] == pytest.approx(gm_reference)
        # T0 = 2 C B / sqrt(GM): the reference period scales as 1/sqrt(GM_ref) from the true T0 at the true GM
        reference_period_s = true["natural_period_s"] * math.sqrt(true["gm_m"] / gm_reference)
        assert row["reference_period_s"] == pytest.approx(reference_period_s, rel=1e-4)
        assert row["synchronous_warning"] and not row["parametric_warning"]
    for i in range(2):  # v2 is the damaged one
        row = rows[f"boxship/v{i}"]
        assert row["parametric_warning"] and not row["synchronous_warning"]
        assert row["reference_period_s"] == pytest.approx(truth[f"boxship/v{i}"]["natural_period_s"], rel=1e-4)


def test_event_and_window_rows(fleet, dask_run):
    _, truth = fleet
    _, tables, _, _ = dask_run
    voyages, events, windows = _rows(tables), tables["events"].to_pylist(), tables["windows"].to_pylist()
    for key, row in voyages.items():
        mine = [e for e in events if f"{e['ship']}/{e['voyage']}" == key]
        assert len(mine) == row["events"]
        assert sum(e["level"] in tasks.WARNING_LEVELS for e in mine) == row["warnings"]
        for event in mine:
            assert row["start_utc"] <= event["time_utc"] <= row["end_utc"]
            if event["roll_amplitude_deg"] is not None:  # never more than the simulator's largest roll
                assert event["roll_amplitude_deg"] <= truth[key]["max_abs_roll_deg"] * 1.05 + 0.2
        blocks = [w for w in windows if f"{w['ship']}/{w['voyage']}" == key]
        if row["status"] == tasks.NO_DATA:
            assert blocks == []
            continue
        assert [w["window"] for w in blocks] == list(range(len(blocks))) and blocks
        assert all(row["start_utc"] <= w["start_utc"] < w["end_utc"] <= row["end_utc"] for w in blocks)
        assert blocks[-1]["natural_period_s"] == pytest.approx(row["natural_period_s"], rel=1e-6)
        assert max(w["max_roll_amplitude_deg"] for w in blocks) == pytest.approx(row["max_roll_amplitude_deg"])
    onsets = [e for e in events if e["kind"] == "parametric_onset"]
    assert onsets and all(f"{e['roll_amplitude_deg']:.1f} deg" in e["message"] for e in onsets)


def _counting(executor):
    seen = []

    def execute(voyages):
        seen.extend(f"{v.ship}/{v.voyage}" for v in voyages)
        return executor(voyages)

    return execute, seen


def test_rerun_skips_done_voyages_and_adds_new_ones(fleet, dask_run, tmp_path):
    root = tmp_path / "ships"
    shutil.copytree(fleet[0], root)  # copy2: same bytes, same modification times
    out = tmp_path / "out"
    shutil.copytree(dask_run[3], out)
    before = _tables(out)
    execute, seen = _counting(run.sequential)
    summary = run.run_fleet(root, out, execute, log=lambda line: None)
    assert (summary.found, summary.skipped, seen) == (9, 9, [])
    shutil.copy(root / "coaster" / "v0.mcap", root / "coaster" / "v0_copy.mcap")  # same content, new name
    sim.write_recording(
        sim.simulate(_scenario("harbour_decay", 100.0, 5, "ship.gm_m=1.2")), root / "coaster" / "v9.mcap"
    )
    (root / "coaster" / "v9.params.yaml").unlink()
    summary = run.run_fleet(root, out, execute, log=lambda line: None)
    assert seen == ["coaster/v9"] and summary.skipped == 10
    after = _tables(out)
    rows = _rows(after)
    assert sorted(rows) == sorted([*_rows(before), "coaster/v9"])
    assert after["voyages"].filter(table.pc.not_equal(after["voyages"]["voyage"], "v9")).equals(before["voyages"])
    true_period_s = _truth(root / "coaster" / "v9.mcap")["natural_period_s"]
    assert rows["coaster/v9"]["natural_period_s"] == pytest.approx(true_period_s, rel=0.005)


def test_cli_on_an_existing_cluster_records_failures_and_exit_codes(fleet, client, tmp_path, capsys):
    root = tmp_path / "ships"
    shutil.copytree(fleet[0] / "coaster", root / "coaster")
    (root / "wreck").mkdir()
    (root / "wreck" / "junk.mcap").write_bytes(b"this is not a bag at all")
    (root / "bent").mkdir()
    shutil.copy(root / "coaster" / "v0.mcap", root / "bent" / "v0.mcap")
    (root / "bent" / discover.SHIP_PARAMS).write_text("/**:\n  ros__parameters:\n    ship:\n      beam_m: -3.0\n")
    out = tmp_path / "out"
    arguments = ["fleet", str(root), "--out", str(out), "--scheduler", client.scheduler.address]
    with pytest.raises(SystemExit) as stop:
        main(arguments + ["--quiet"])
    assert stop.value.code == fleet_cli.EXIT_VOYAGE_PROBLEMS
    err = [line for line in capsys.readouterr().err.splitlines() if line]
    assert all(line.startswith(fleet_cli.PREFIX) for line in err), err
    assert [line for line in err if "wreck/junk: failed" in line and "not an MCAP file" in line]
    assert [line for line in err if "bent/v0: failed" in line and "beam_m" in line]
    rows = _rows(_tables(out))
    assert {key: row["status"] for key, row in rows.items()} == {
        "bent/v0": tasks.FAILED,
        "wreck/junk": tasks.FAILED,
        **{f"coaster/v{i}": tasks.OK for i in range(3)},
    }
    assert (out / "fleet_report.png").stat().st_size > 10_000
    for name in table.SCHEMAS:
        assert (out / f"{name}.csv").read_text().count("\n") == _tables(out)[name].num_rows + 1
    (root / "bent" / discover.SHIP_PARAMS).write_text("/**:\n  ros__parameters:\n    ship:\n      beam_m: 11.0\n")
    with pytest.raises(SystemExit) as stop:  # the fixed params make a new content hash; the junk is tried again
        main(arguments + ["--no-report"])
    assert stop.value.code == fleet_cli.EXIT_VOYAGE_PROBLEMS
    printed = capsys.readouterr()
    assert "5 voyages found: 3 already in the tables, analysed now: 1 failed, 1 ok" in printed.out
    assert _rows(_tables(out))["bent/v0"]["status"] == tasks.OK


def test_cli_bad_arguments_exit_2(tmp_path, capsys, monkeypatch):
    root = tmp_path / "ships"
    root.mkdir()

    def exit_code(*arguments):
        with pytest.raises(SystemExit) as stop:
            main(["fleet", *map(str, arguments), "--quiet"])
        return stop.value.code, capsys.readouterr().err.strip().splitlines()

    code, err = exit_code(tmp_path / "missing", "--out", tmp_path / "out")
    assert code == 2 and err == [f"{fleet_cli.PREFIX}{tmp_path / 'missing'}: no such folder"]
    code, err = exit_code(root, "--out", tmp_path / "empty", "--no-report")
    expected = f"{fleet_cli.PREFIX}{root}: no voyages found (expected ROOT/SHIP/*.mcap or ROOT/SHIP/VOYAGE/*.mcap)"
    assert code == 1 and err == [expected]
    assert exit_code(root, "--out", tmp_path / "o", "--workers", "0")[0] == 2
    assert exit_code(root, "--out", tmp_path / "o", "--workers", "1", "--scheduler", "tcp://127.0.0.1:1")[0] == 2
    (root / "ship").mkdir()
    (root / "ship" / "v.mcap").write_bytes(b"x")
    (root / "ship" / discover.SHIP_PARAMS).write_text("/**:\n  ros__parameters: {}\n")
    monkeypatch.setattr(fleet_cli, "CONNECT_TIMEOUT_S", 1)
    code, err = exit_code(root, "--out", tmp_path / "o", "--scheduler", "tcp://127.0.0.1:1")
    assert code == 2 and len(err) == 1 and "scheduler tcp://127.0.0.1:1: cannot start or connect" in err[0]
    code, err = exit_code(root, "--out", tmp_path / "o", "--scheduler", "no-port")
    assert code == 2 and len(err) == 1 and "missing port" in err[0]
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "voyages.parquet").write_bytes(b"not parquet")
    code, err = exit_code(root, "--out", broken)
    assert code == 2 and "voyages.parquet: cannot be read" in err[-1]
    assert (broken / "voyages.parquet").read_bytes() == b"not parquet"


def test_discover_orders_split_bags_and_names_what_it_skips(tmp_path):
    ship = tmp_path / "ship"
    (ship / "natural").mkdir(parents=True)
    for name in ("v_10.mcap", "v_2.mcap", "v_1.mcap"):
        (ship / "natural" / name).write_bytes(b"x")
    (ship / "listed").mkdir()
    for name in ("b.mcap", "a.mcap"):
        (ship / "listed" / name).write_bytes(b"y")
    (ship / "listed" / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  relative_file_paths: [b.mcap, a.mcap, gone.mcap]\n"
    )
    (ship / "empty").mkdir()
    (ship / "natural.mcap").write_bytes(b"x")  # the same voyage name as the folder
    (tmp_path / "loose.mcap").write_bytes(b"z")
    voyages, notes = discover.discover(tmp_path)
    order = {v.voyage: [Path(b.path).name for b in v.bags] for v in voyages}
    assert order == {"natural": ["v_1.mcap", "v_2.mcap", "v_10.mcap"], "listed": ["b.mcap", "a.mcap"]}
    assert any("gone.mcap" in note for note in notes) and any("empty" in note for note in notes)
    assert any("loose.mcap" in note for note in notes) and any("no params.yaml" in note for note in notes)
    assert any("natural.mcap: a second voyage named 'natural'" in note for note in notes)
    hashed = [discover.fingerprint(v) for v in voyages]
    assert hashed[0].content_hash != hashed[1].content_hash
    (ship / "listed" / "a.mcap").write_bytes(b"Y")  # one byte changed: a new content hash
    assert discover.fingerprint(discover.discover(tmp_path)[0][0]).content_hash != hashed[0].content_hash


def test_report_lists_the_warned_voyages_and_draws(dask_run, tmp_path):
    _, tables, _, _ = dask_run
    ships = {series.ship: series for series in report.prepare(tables["voyages"])}
    damaged = _rows(tables)["boxship/v2"]["status"]
    assert ships["boxship"].warned == [f"v{i}: parametric" for i in range(3 if damaged == tasks.PARTIAL else 2)]
    assert ships["cargo"].warned == [f"v{i}: synchronous" for i in range(3)]
    assert ships["coaster"].warned == [] and ships["coaster"].not_plotted == []
    assert ships["boxship"].not_plotted == ([] if damaged == tasks.PARTIAL else ["v2: no data"])
    assert np.allclose(ships["coaster"].gm_m, COASTER_GM, rtol=0.02)
    starts_s = [1.7e9 + i * VOYAGE_SPACING_S for i in range(3)]
    assert [t.timestamp() for t in ships["coaster"].start] == pytest.approx(starts_s, abs=1.0)
    [page] = report.write(tables["voyages"], tmp_path / "fleet.png")
    import matplotlib.image

    height, width = matplotlib.image.imread(page).shape[:2]
    assert width == 15 * 90 and height == int((2.6 * 3 + 0.8) * 90)
