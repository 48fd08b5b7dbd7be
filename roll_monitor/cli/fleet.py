"""`roll-monitor fleet`: analyse every voyage of a fleet's recordings on Dask, into tables and a report.

With no cluster named it starts a local `dask.distributed` cluster of this machine's cores (one
single-threaded worker process per core, all bound to 127.0.0.1); `--scheduler tcp://host:8786`
uses a running cluster instead, whose workers must see ROOT at the same path and have
roll_monitor installed. A progress bar runs on stderr when it is a terminal (not with --quiet).

Exit codes: 0 = every voyage of this run analysed cleanly (or skipped: already in the tables);
1 = some voyage failed, had no usable IMU data or was read with problems (each is in the tables
and named on stderr), or ROOT holds no voyage; 2 = bad arguments (no ROOT, an OUT that cannot be
written, an existing table that cannot be read, a scheduler that cannot be reached) or a report
that cannot be drawn.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import sys
import tempfile
from pathlib import Path

EXIT_OK, EXIT_VOYAGE_PROBLEMS, EXIT_BAD_ARGUMENTS = 0, 1, 2
CONNECT_TIMEOUT_S = 10
REPORT_NAME = "fleet_report.png"
PREFIX = "roll-monitor fleet: "


def _worker_count(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return value


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "fleet",
        help="analyse every voyage under a folder of ships on Dask: Parquet/CSV tables and a fleet report",
        description="Walk ROOT (one folder per ship with its params.yaml; a voyage is one .mcap or a folder of "
        "split .mcap files), replay every voyage through the engine as one Dask task, and write the tables "
        "voyages, windows and events (Parquet and CSV) and fleet_report.png into OUT. Voyages already in "
        "the tables (same content hash of bags and params) are skipped.",
        epilog="Exit codes: 0 ok, 1 a voyage failed, had no usable data or was read with problems (or none "
        "found), 2 bad arguments, unreachable scheduler, unreadable table or report not drawn.",
    )
    parser.add_argument("root", metavar="ROOT", help="folder with one sub-folder per ship")
    parser.add_argument("--out", required=True, metavar="DIR", help="folder of the tables and the report")
    cluster = parser.add_mutually_exclusive_group()
    cluster.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of a running Dask scheduler, e.g. tcp://host:8786 (default: start a local cluster)",
    )
    cluster.add_argument(
        "--workers",
        type=_worker_count,
        metavar="N",
        help="worker processes of the local cluster (default: this machine's cores)",
    )
    parser.add_argument("--force", action="store_true", help="analyse every voyage again, even those in the tables")
    parser.add_argument("--no-report", action="store_true", help="write the tables only")
    parser.add_argument("--quiet", action="store_true", help="no summary on stdout, no progress bar")
    parser.set_defaults(run=run)
    return parser


def _unwritable(folder: Path) -> str | None:
    """Why nothing can be written in `folder` (created if missing), or None: a write test."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        return error.strerror or str(error)
    return None


@contextlib.contextmanager
def cluster_client(scheduler: str | None, workers: int | None):
    """A dask.distributed Client: of the cluster at `scheduler`, or of a local cluster of `workers`
    single-threaded processes on 127.0.0.1 (dashboard on 127.0.0.1 too, on a free port)."""
    from dask.distributed import Client, LocalCluster

    from roll_monitor.fleet.run import default_workers

    if scheduler:
        with Client(scheduler, timeout=CONNECT_TIMEOUT_S) as client:
            yield client
        return
    with (
        LocalCluster(
            n_workers=workers or default_workers(),
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


class _ProgressBar:
    """A tqdm bar over the voyages on stderr (when it is a terminal); `start(total)` for
    `run.complete`, `write(line)` for messages that must not break the bar."""

    def __init__(self, quiet: bool):
        self.quiet = quiet
        self.bar = None

    def start(self, total: int):
        from tqdm import tqdm

        self.bar = tqdm(
            total=total,
            desc="voyages",
            unit=" voyage",
            dynamic_ncols=True,
            file=sys.stderr,
            disable=self.quiet or not sys.stderr.isatty(),
        )
        return self.bar.update

    def write(self, line: str) -> None:
        if self.bar is None:
            print(line, file=sys.stderr)
        else:
            self.bar.write(line, file=sys.stderr)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def run(args) -> int:
    from roll_monitor.fleet import report, table
    from roll_monitor.fleet import run as fleet

    root, out = Path(args.root), Path(args.out)
    if not root.is_dir():
        print(f"{PREFIX}{root}: no such folder", file=sys.stderr)
        return EXIT_BAD_ARGUMENTS
    problem = _unwritable(out)
    if problem:
        print(f"{PREFIX}{out}: cannot write there: {problem}", file=sys.stderr)
        return EXIT_BAD_ARGUMENTS
    bar = _ProgressBar(args.quiet)

    def log(line: str) -> None:
        bar.write(PREFIX + line)

    try:
        work = fleet.plan(root, out, force=args.force, log=log)
    except table.TableError as error:
        print(f"{PREFIX}{error} (move it away to start a new table)", file=sys.stderr)
        return EXIT_BAD_ARGUMENTS
    except OSError as error:  # ROOT or a ship folder unreadable
        print(f"{PREFIX}{error.filename or root}: {error.strerror or error}", file=sys.stderr)
        return EXIT_BAD_ARGUMENTS
    stack = contextlib.ExitStack()
    execute = fleet.sequential  # never called without voyages to analyse
    if work.todo:
        try:
            execute = fleet.on_dask(stack.enter_context(cluster_client(args.scheduler, args.workers)))
        except (OSError, TimeoutError, ValueError) as error:  # unreachable, a malformed address, no free port
            where = f"scheduler {args.scheduler}" if args.scheduler else "local cluster"
            print(f"{PREFIX}{where}: cannot start or connect: {type(error).__name__}: {error}", file=sys.stderr)
            return EXIT_BAD_ARGUMENTS
    with stack:
        try:
            summary = fleet.complete(work, execute, log=log, progress=bar.start)
        except OSError as error:  # OUT full or gone
            print(f"{PREFIX}tables not written: {error.filename or out}: {error.strerror or error}", file=sys.stderr)
            return EXIT_BAD_ARGUMENTS
        finally:
            bar.close()
    if not args.quiet:
        done = ", ".join(f"{count} {status}" for status, count in sorted(summary.analysed.items())) or "none"
        print(
            f"{summary.found} voyages found: {summary.skipped} already in the tables, analysed now: {done}; "
            f"tables in {out}"
        )
    if summary.found == 0:
        log(f"{root}: no voyages found (expected ROOT/SHIP/*.mcap or ROOT/SHIP/VOYAGE/*.mcap)")
    if not args.no_report:
        try:
            pages = report.write(table.read(out, "voyages"), out / REPORT_NAME)
        except (OSError, ValueError) as error:
            print(f"{PREFIX}report not written: {error}", file=sys.stderr)
            return EXIT_BAD_ARGUMENTS
        if not args.quiet:
            print("report " + ", ".join(str(p) for p in pages))
    return EXIT_OK if summary.clean else EXIT_VOYAGE_PROBLEMS
