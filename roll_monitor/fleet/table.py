"""The fleet tables on disk: Parquet (through pyarrow) and the same rows as CSV.

Three tables in the output folder, each as NAME.parquet and NAME.csv:

- voyages: one row per voyage (its key: ship, voyage);
- windows: one row per estimation window of a voyage (key: ship, voyage, window);
- events:  one row per event of a voyage.

Every row carries ship, voyage and content_hash. Times `*_s` that are instants are written as
UTC timestamps (`start_utc`, `end_utc`, `time_utc`); durations and periods stay in seconds. The
schemas are fixed here, so an empty table, a column that is null in every row and a table
written by an earlier run all read back with the same types. Files are replaced atomically
(written beside, then renamed): a run stopped half-way leaves the previous tables intact.
"""

from __future__ import annotations

import os
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from roll_monitor.fleet.tasks import REJECTED

UTC = pa.timestamp("us", tz="UTC")
_KEY = [("ship", pa.string()), ("voyage", pa.string()), ("content_hash", pa.string())]
_F, _I, _S, _B = pa.float64(), pa.int64(), pa.string(), pa.bool_()

SCHEMAS = {
    "voyages": pa.schema(
        _KEY
        + [
            ("status", _S),
            ("error", _S),
            ("problems", _S),
            ("start_utc", UTC),
            ("end_utc", UTC),
            ("duration_s", _F),
            ("imu_messages", _I),
            ("samples_used", _I),
            ("natural_period_s", _F),
            ("natural_period_std_s", _F),
            ("period_source", _S),
            ("damped_period_s", _F),
            ("cycles_used", _I),
            ("reference_period_s", _F),
            ("gm_m", _F),
            ("gm_std_m", _F),
            ("gm_reference_m", _F),
            ("gm_minus_reference_m", _F),
            ("beam_m", _F),
            ("rolling_coefficient", _F),
            ("rolling_coefficient_source", _S),
            ("D", _F),
            ("D_std", _F),
            ("D1", _F),
            ("D2_per_rad", _F),
            ("D_at_amplitude_deg", _F),
            ("encounter_period_s", _F),
            ("encounter_source", _S),
            ("mean_roll_deg", _F),
            ("max_roll_amplitude_deg", _F),
            ("events", _I),
            ("warnings", _I),
            ("synchronous_warning", _B),
            ("parametric_warning", _B),
            *[(f"rejected_{name}", _I) for name in REJECTED],
            ("bags", _S),
            ("bag_count", _I),
            ("bytes", _I),
            ("params_file", _S),
            ("engine_version", _S),
        ]
    ),
    "windows": pa.schema(
        _KEY
        + [
            ("window", _I),
            ("start_utc", UTC),
            ("end_utc", UTC),
            ("half_cycles", _I),
            ("natural_period_s", _F),
            ("natural_period_std_s", _F),
            ("period_source", _S),
            ("gm_m", _F),
            ("gm_std_m", _F),
            ("D", _F),
            ("encounter_period_s", _F),
            ("max_roll_amplitude_deg", _F),
            ("mean_roll_amplitude_deg", _F),
        ]
    ),
    "events": pa.schema(
        _KEY
        + [
            ("time_utc", UTC),
            ("time_from_start_s", _F),
            ("kind", _S),
            ("level", _S),
            ("message", _S),
            ("roll_amplitude_deg", _F),
            ("inputs", _S),
        ]
    ),
}
SORT = {
    "voyages": ["ship", "voyage"],
    "windows": ["ship", "voyage", "window"],
    "events": ["ship", "voyage", "time_utc", "kind"],
}
_INSTANTS = {"start_utc": "start_s", "end_utc": "end_s", "time_utc": "time_s"}  # column <- row key (epoch s)


class TableError(Exception):
    """An existing table that cannot be read or does not fit its schema (the message says which)."""


def _value(row: dict, name: str):
    if name in _INSTANTS:
        seconds = row.get(_INSTANTS[name])
        return None if seconds is None else round(seconds * 1e6)
    return row.get(name)


def from_rows(name: str, rows: list[dict]) -> pa.Table:
    """Rows of `tasks` (missing keys are null) as a table of the fixed schema."""
    schema = SCHEMAS[name]
    columns = []
    for field in schema:
        values = [_value(row, field.name) for row in rows]
        array = pa.array(values, type=pa.int64()) if field.type == UTC else pa.array(values, type=field.type)
        columns.append(array.cast(field.type))
    return pa.Table.from_arrays(columns, schema=schema)


def key(table: pa.Table) -> pa.Array:
    """ship/voyage of each row (neither can hold '/': both are file names)."""
    return pc.binary_join_element_wise(table["ship"], table["voyage"], "/")


def without(table: pa.Table, keys: set[str]) -> pa.Table:
    """The rows whose ship/voyage is not in `keys`."""
    if not keys or table.num_rows == 0:
        return table
    return table.filter(pc.invert(pc.is_in(key(table), value_set=pa.array(sorted(keys), pa.string()))))


def combine(name: str, parts: list[pa.Table]) -> pa.Table:
    """The tables `parts` (at least one) as one table, sorted by the table's key."""
    return pa.concat_tables(parts).sort_by([(column, "ascending") for column in SORT[name]])


def path(folder, name: str, suffix: str = ".parquet") -> Path:
    return Path(folder) / f"{name}{suffix}"


def read(folder, name: str) -> pa.Table | None:
    """The table written by an earlier run (None if there is none), in today's schema: a column
    it lacks is null, one it has in excess is dropped."""
    file = path(folder, name)
    if not file.exists():
        return None
    schema = SCHEMAS[name]
    try:
        table = pq.read_table(file)
        columns = [
            table[f.name].cast(f.type) if f.name in table.column_names else pa.nulls(table.num_rows, f.type)
            for f in schema
        ]
    except (OSError, pa.ArrowException) as error:
        raise TableError(f"{file}: cannot be read as the {name} table: {error}") from None
    for required in ("ship", "voyage", "content_hash"):
        if required not in table.column_names:
            raise TableError(f"{file}: no column {required!r}: not a roll-monitor fleet table")
    return pa.Table.from_arrays(columns, schema=schema)


def _replace(target: Path, write) -> None:
    temporary = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    try:
        write(temporary)
        os.replace(temporary, target)
    finally:
        if temporary.exists():
            temporary.unlink()


def write(folder, name: str, table: pa.Table) -> None:
    """NAME.parquet and NAME.csv in `folder` (created if missing), each replaced atomically."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    _replace(path(folder, name), lambda target: pq.write_table(table, target))
    _replace(path(folder, name, ".csv"), lambda target: pacsv.write_csv(table, target))
