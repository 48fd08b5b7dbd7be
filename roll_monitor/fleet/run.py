"""A fleet run: discover the voyages, skip those already in the tables, analyse the rest, write.

The analysis goes through an *executor*: a function that takes the voyages to analyse and
yields each one's `tasks.analyse` result as it is ready. `sequential` runs them here, one after
the other; `on_dask(client)` submits one Dask task per voyage to a `dask.distributed` cluster and
yields the results as they finish (`as_completed`). Both yield the same results, and the tables
are sorted, so the rows do not depend on the executor or on the order in which voyages finish.

Re-running skips every voyage whose content hash (`discover.fingerprint`) is in the voyages
table with an outcome fixed by its content (ok, partial, no_data); failed voyages are tried
again. A bag whose path, size and modification time match the table's record is not read again
to hash it, so a nightly run reads only the new recordings.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

from roll_monitor.fleet import discover, table, tasks

Executor = Callable[[list[discover.Voyage]], Iterator[dict]]
CHECKPOINT_S = 300.0  # tables written at least this often during a long run


@dataclass
class Summary:
    found: int = 0
    skipped: int = 0
    analysed: dict = field(default_factory=dict)  # status -> count, this run
    notes: list[str] = field(default_factory=list)  # discovery: what was left out and why

    @property
    def clean(self) -> bool:
        """Every voyage of this run analysed without a problem (and at least one voyage found)."""
        return self.found > 0 and set(self.analysed) <= {tasks.OK}


def sequential(voyages: list[discover.Voyage]) -> Iterator[dict]:
    for voyage in voyages:
        yield tasks.analyse(voyage)


def on_dask(client) -> Executor:
    """One task per voyage on `client`'s cluster, results yielded as they finish. A task lost
    with its worker (the scheduler gives up after its retries) becomes a failed row."""
    from dask.distributed import as_completed

    def execute(voyages: list[discover.Voyage]) -> Iterator[dict]:
        futures = {
            client.submit(
                tasks.analyse,
                voyage,
                pure=False,
                key=f"roll-monitor-fleet-{voyage.ship}/{voyage.voyage}-{voyage.content_hash[:12]}",
            ): voyage
            for voyage in voyages
        }
        for future in as_completed(futures):
            voyage = futures.pop(future)
            try:
                result = future.result()
            except Exception as error:  # noqa: BLE001 - KilledWorker, CancelledError, a lost connection
                result = tasks.failed(voyage, f"task lost on the cluster: {type(error).__name__}: {error}")
            future.release()
            yield result

    return execute


def _known_hashes(voyages_table) -> dict:
    """(path, size, mtime_ns) -> SHA-256 of every bag recorded in the voyages table."""
    known = {}
    if voyages_table is None:
        return known
    for text in voyages_table["bags"].to_pylist():
        for bag in json.loads(text or "[]"):
            if bag.get("sha256"):
                known[(bag["path"], bag["bytes"], bag["mtime_ns"])] = bag["sha256"]
    return known


def _done_hashes(voyages_table) -> set[str]:
    if voyages_table is None:
        return set()
    rows = voyages_table.select(["content_hash", "status"]).to_pylist()
    return {row["content_hash"] for row in rows if row["status"] in tasks.DONE}


class _Tables:
    """The tables of earlier runs plus this run's results (as Arrow tables, one per voyage and
    table, so a long run holds columns, not millions of dicts), written on demand."""

    def __init__(self, out):
        self.out = out
        self.old = {name: table.read(out, name) for name in table.SCHEMAS}
        self.new: dict[str, list] = {name: [] for name in table.SCHEMAS}
        self.keys: set[str] = set()

    def add(self, result: dict):
        self.keys.add(f"{result['voyage']['ship']}/{result['voyage']['voyage']}")
        for name, rows in (
            ("voyages", [result["voyage"]]),
            ("windows", result["windows"]),
            ("events", result["events"]),
        ):
            self.new[name].append(table.from_rows(name, rows))

    def write(self):
        for name in table.SCHEMAS:
            old = self.old[name]
            kept = [] if old is None else [table.without(old, self.keys)]
            table.write(self.out, name, table.combine(name, kept + self.new[name] or [table.from_rows(name, [])]))


def _fingerprints(voyages, known) -> Iterable[discover.Voyage | dict]:
    """Each voyage fingerprinted, or its failed result when a file cannot be read."""
    for voyage in voyages:
        try:
            yield discover.fingerprint(voyage, known)
        except OSError as error:
            yield tasks.failed(voyage, f"{voyage.ship}/{voyage.voyage}: cannot read: {error.strerror or error}")


@dataclass
class Plan:
    """What a run will do: the tables so far, the voyages to analyse, and the summary so far."""

    tables: _Tables
    todo: list[discover.Voyage]
    summary: Summary


def plan(root, out, force: bool = False, log=None) -> Plan:
    """Discover the voyages under `root` and pick those not yet in the tables in `out`.

    `log(line)` gets one line per discovery note and per voyage that cannot be read to hash it.
    Raises table.TableError if an existing table is unreadable (nothing is overwritten then)
    and OSError if ROOT cannot be listed."""
    log = log or _stderr
    summary = Summary()
    voyages, summary.notes = discover.discover(root)
    for note in summary.notes:
        log(note)
    summary.found = len(voyages)
    tables = _Tables(out)
    known, done = _known_hashes(tables.old["voyages"]), set() if force else _done_hashes(tables.old["voyages"])
    todo = []
    for item in _fingerprints(voyages, known):
        if isinstance(item, dict):
            _record(item, tables, summary, log)
        elif item.content_hash in done:
            summary.skipped += 1
        else:
            todo.append(item)
    return Plan(tables, todo, summary)


def complete(work: Plan, execute: Executor, log=None, progress=None, checkpoint_s: float = CHECKPOINT_S) -> Summary:
    """Analyse the plan's voyages through `execute` and write the tables (at the end, and every
    `checkpoint_s` on the way). `progress(total)` returns a callable advanced once per voyage
    finished (a tqdm bar's update), or is None. Raises OSError if the tables cannot be written."""
    log = log or _stderr
    step = progress(len(work.todo)) if progress is not None and work.todo else None
    last_write = time.monotonic()
    for result in execute(work.todo) if work.todo else ():
        _record(result, work.tables, work.summary, log)
        if step is not None:
            step(1)
        if time.monotonic() - last_write > checkpoint_s:
            work.tables.write()
            last_write = time.monotonic()
    work.tables.write()
    return work.summary


def run_fleet(root, out, execute: Executor, force: bool = False, log=None, progress=None) -> Summary:
    """plan + complete: analyse the fleet under `root` into the tables in `out`."""
    return complete(plan(root, out, force, log), execute, log, progress)


def _stderr(line: str) -> None:
    print(line, file=sys.stderr)


def _record(result: dict, tables: _Tables, summary: Summary, log) -> None:
    row = result["voyage"]
    tables.add(result)
    summary.analysed[row["status"]] = summary.analysed.get(row["status"], 0) + 1
    name = f"{row['ship']}/{row['voyage']}"
    if row["status"] == tasks.FAILED:
        log(f"{name}: failed: {row['error']}")
    elif row["status"] == tasks.NO_DATA:
        log(f"{name}: no usable IMU samples")
    if row.get("problems"):
        log(f"{name}: read with problems: " + "; ".join(json.loads(row["problems"])))


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1
