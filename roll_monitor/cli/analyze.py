"""`roll-monitor analyze`: replay recorded MCAP bags through the engine and report.

With `--report FILE.png` it also draws the one-page report of `roll_monitor.report.report`; a progress
bar runs on stderr when it is a terminal (not with --quiet).

Exit codes: 0 = estimates written, 1 = nothing usable in the bag(s), 2 = bad arguments
(missing file, bad parameters, a JSON or report that cannot be written), 141 = stdout closed
by its reader (`| head`). Hostile files: docs/robustness.md.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from roll_monitor.core import config as params
from roll_monitor.io import bag_files
from roll_monitor.io.mcap_reader import BagError, read_imu_arrays, resolve_topics
from roll_monitor.ros.node_config import NODE_SPECS, TopicsConfig
from roll_monitor.core.monitor import RollMonitor
from roll_monitor.io.replay import replay, to_json

EXIT_OK, EXIT_NOTHING_USABLE, EXIT_BAD_ARGUMENTS = 0, 1, 2


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "analyze",
        help="replay MCAP bags: T0, damping, GM and the warnings that would have been raised",
        description="Replay rosbag2 MCAP recordings (sensor_msgs/Imu, and optionally speed, heading and waves) "
        "through the same engine the ROS node runs, print a summary and write the analyze JSON.",
        epilog="Exit codes: 0 ok, 1 nothing usable was read, 2 bad arguments or parameters.",
    )
    parser.add_argument("bags", nargs="+", metavar="BAG", help="MCAP file(s) or folder(s) of them")
    parser.add_argument(
        "--params",
        metavar="FILE",
        help="ROS 2 params YAML (roll_monitor: ros__parameters:) "
        "with the ship's particulars; the node's own config/roll_monitor.yaml works "
        "(default: <bag>.params.yaml beside each bag, when there is one)",
    )
    parser.add_argument(
        "--json", metavar="OUT", help="write the result as JSON (one file; with several bags and no --merge, a list)"
    )
    parser.add_argument("--merge", action="store_true", help="treat the bags as one voyage split over files")
    for key, spec in TopicsConfig.specs().items():
        name = key.split(".", 1)[1].replace("_", "-")
        parser.add_argument(
            f"--{name}-topic",
            dest=f"topic_{key.split('.', 1)[1]}",
            metavar="TOPIC",
            help=f"{spec.description} (default {spec.default}, or the params file's {key})",
        )
    parser.add_argument(
        "--report",
        metavar="FILE.png",
        help="write a one-page PNG report (roll, decrement fit, "
        "T0 and GM over time, Te/T0 against the risk bands, events); with several bags and no "
        "--merge, one PNG per bag named FILE-<bag>.png",
    )
    parser.add_argument("--quiet", action="store_true", help="no summary on stdout, no progress bar")
    parser.set_defaults(run=run)
    return parser


def _bag_files(arguments) -> list[Path]:
    return bag_files.expand(arguments)  # a rosbag2 folder in recording order (io/bag_files.py)


def _fmt(value, unit, digits=3, scale=1.0):
    return "n/a" if value is None else f"{value * scale:.{digits}f} {unit}"


def summary(name: str, result: dict) -> str:
    damping = result["damping"]
    lines = [
        f"{name}: {result['imu_messages']} IMU messages over {_fmt(result['duration_s'], 's', 1)}",
        f"  natural roll period T0  {_fmt(result['natural_period_s'], 's')}"
        f" ± {_fmt(result['natural_period_std_s'], 's')}"
        f"  ({result['period_source']}, {result['cycles_used']} cycles)",
        "  damping D               "
        + (
            "n/a"
            if damping is None
            else f"{damping['D']:.4f} ± {damping['D_std']:.4f}"
            f" at {damping['at_amplitude_deg']:.1f} deg"
            f"  (D(phi) = {damping['D1']:.4f} + {damping['D2_per_rad']:.4f}·phi[rad])"
        ),
        (
            "  GM                      n/a  (T0 is the prior from ship.gm_reference_m: no measured GM)"
            if result["gm_m"] is None and result["period_source"] == "prior"
            else f"  GM                      {_fmt(result['gm_m'], 'm')} ± {_fmt(result['gm_std_m'], 'm')}"
            f"  (C = {_fmt(result['rolling_coefficient'], '', 3).strip()}, {result['rolling_coefficient_source']}"
            + (
                "; a calibrated reference, not a measurement)"
                if result.get("gm_basis") == "calibrated_reference"
                else ")"
            )
        ),
        f"  encounter period Te     {_fmt(result['encounter_period_s'], 's')}  ({result['encounter_source']})",
    ]
    warnings = [e for e in result["events"] if e["level"] != "OK"]
    lines.append(f"  warnings                {len(warnings)}")
    for event in warnings[:20]:
        lines.append(f"    t={event['time_s']:9.1f} s  {event['level']:5s} {event['kind']}: {event['message']}")
    if len(warnings) > 20:
        lines.append(f"    … {len(warnings) - 20} more in the JSON")
    return "\n".join(lines)


def report_path(report: str, voyage: list[Path], several: bool) -> Path:
    """FILE.png for one voyage; FILE-<bag stem>.png for each bag of several."""
    path = Path(report)
    suffix = path.suffix or ".png"
    return path.with_name(f"{path.stem}-{voyage[0].stem}{suffix}") if several else path.with_suffix(suffix)


class _Progress:
    """A tqdm bar over the messages of one voyage, fed by replay's `progress_records(done, total)`
    chunk by chunk and `progress(path)` after each file; none (and no tqdm import) with --quiet or
    when stderr is not a terminal."""

    def __init__(self, name: str, quiet: bool):
        self.bar = None
        if not quiet and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(desc=name, unit=" msg", unit_scale=True, leave=False, dynamic_ncols=True, file=sys.stderr)
        self._done = self._total = 0  # files finished so far
        self._last = (0, None)

    def records(self, done: int, total: int | None):
        self._last = (done, total)
        if self.bar is not None:
            self.bar.total = None if total is None else self._total + total
            self.bar.n = self._done + done
            self.bar.refresh()

    def file_done(self, path):
        done, total = self._last
        self._done += done
        self._total += done if total is None else total
        self._last = (0, None)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _replay(voyage, parameters, topics, progress: _Progress, want_report: bool):
    """Replay one voyage; with a report, through an engine that keeps its history. Returns
    (outcome, engine or None, recorder or None)."""
    engine = recorder = None
    if want_report:
        from roll_monitor.report.report import Recorder  # the report modules load only when a report is asked for

        engine, recorder = RollMonitor(parameters, keep_history=True), Recorder()
    outcome = replay(
        voyage,
        parameters,
        topics,
        progress=progress.file_done,
        progress_records=progress.records,
        engine=engine,
        on_record=recorder,
    )
    return outcome, engine, recorder


def _write_report(path: Path, name: str, voyage, outcome, result, engine, recorder, parameters, topics):
    from roll_monitor.report import figure, report

    problems: list[str] = []  # already reported by the replay
    parts = [read_imu_arrays(p, topics["imu"], problems) for p in voyage]
    imu = {key: np.concatenate([part[key] for part in parts]) for key in parts[0]}
    data = report.prepare(name, outcome, result, engine.history, recorder.damping_points, imu, parameters)
    figure.draw(data, path)


REJECTED_WARNING_FRACTION = 0.01  # more rejected IMU samples than this is a sensor or clock fault worth a line


def _timeline_warning(result: dict) -> str | None:
    """One line when more than 1 % of the IMU samples were rejected, or the IMU clock stepped."""
    fraction, steps = result["rejected_fraction"], result["clock_steps"]
    parts = []
    if fraction is not None and fraction > REJECTED_WARNING_FRACTION:
        parts.append(f"{fraction:.1%} of {result['imu_messages']:,} IMU samples unused ({result['rejected_reason']})")
    if steps:
        parts.append(
            f"the IMU clock stepped {steps} time{'s' if steps > 1 else ''} (timeline re-anchored; "
            "times are on the accepted timeline)"
        )
    return "; ".join(parts) or None


def _unwritable(path: str) -> str | None:
    """Why a file cannot be written at `path`, or None. Checked before the replay, which can take
    minutes, by creating (and at once removing) a file in its folder; missing folders are created
    first, as the write would, but never one at the root of the file system (a typo must not make
    /nonexistent/). A write test, not permission bits: root passes those even on /proc."""
    if Path(path).is_dir():
        return "it is a folder"
    folder = Path(path).parent
    missing = [p for p in (folder.absolute(), *folder.absolute().parents) if not p.exists()]
    if missing and missing[-1].parent == missing[-1].parent.parent:  # never a new folder at the root
        return f"no folder {missing[-1]} (folders are not created at the root of the file system)"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        return f"cannot write in {folder}: {error.strerror or error}"
    return None


def _topics(node_settings: dict, args) -> dict:
    """Input topics: the params file's topics.*, then the --*-topic options."""
    topics = resolve_topics({key.split(".", 1)[1]: node_settings[key] for key in TopicsConfig.specs()})
    topics.update({k[len("topic_") :]: v for k, v in vars(args).items() if k.startswith("topic_") and v})
    return topics


def _params_beside_the_bag(bag: Path, args):
    """Without --params: (parameters, topics) from <bag>.params.yaml beside the bag, when there is one
    (as `demo` does), else the defaults; says which on stderr. Raises ParameterError for a bad file."""
    beside = bag.with_name(bag.stem + ".params.yaml")
    if beside.is_file():
        print(f"roll-monitor analyze: {bag.name}: no --params: using {beside} beside the bag", file=sys.stderr)
        parameters, node_settings = params.load_file(beside, NODE_SPECS)
    else:
        print(
            f"roll-monitor analyze: {bag.name}: no --params and no {beside.name} beside the bag: GM needs the "
            "ship's particulars (ship.beam_m, and ship.rolling_coefficient or B, d, L); running on the defaults",
            file=sys.stderr,
        )
        parameters, node_settings = params.defaults(), params.validate({}, specs=NODE_SPECS)
    return parameters, _topics(node_settings, args)


def run(args) -> int:
    try:
        parameters, node_settings = (
            params.load_file(args.params, NODE_SPECS)
            if args.params
            else (params.defaults(), params.validate({}, specs=NODE_SPECS))
        )
        files = _bag_files(args.bags)
    except (params.ParameterError, FileNotFoundError) as error:
        print(f"roll-monitor analyze: {error}", file=sys.stderr)
        return EXIT_BAD_ARGUMENTS
    for what, path in (("JSON", args.json), ("report", args.report)):
        problem = _unwritable(path) if path else None
        if problem:
            print(f"roll-monitor analyze: {what} not written: {path}: {problem}", file=sys.stderr)
            return EXIT_BAD_ARGUMENTS
    topics = _topics(node_settings, args)
    voyages = [files if len(args.bags) == 1 else bag_files.in_time_order(files)] if args.merge else [[f] for f in files]
    results, usable, report_failed = [], False, False
    for voyage in voyages:
        name = " + ".join(p.name for p in voyage)
        if not args.params:
            try:
                parameters, topics = _params_beside_the_bag(voyage[0], args)
            except params.ParameterError as error:
                print(f"roll-monitor analyze: {error}", file=sys.stderr)
                return EXIT_BAD_ARGUMENTS
        progress = _Progress(name, args.quiet)
        try:
            outcome, engine, recorder = _replay(voyage, parameters, topics, progress, bool(args.report))
        except BagError as error:
            print(f"roll-monitor analyze: {error}", file=sys.stderr)
            continue
        finally:
            progress.close()
        result = {"bag": [str(p) for p in voyage] if args.merge else str(voyage[0]), **to_json(outcome)}
        for problem in outcome.problems:
            print(f"roll-monitor analyze: {name}: {problem}", file=sys.stderr)
        timeline_warning = _timeline_warning(result)
        if timeline_warning:
            print(f"roll-monitor analyze: {name}: warning: {timeline_warning}", file=sys.stderr)
        if outcome.snapshot.health.samples == 0:
            print(
                f"roll-monitor analyze: {name}: no usable IMU samples on {topics['imu']}"
                f"{bag_files.imu_topics_note(voyage, topics['imu'])}",
                file=sys.stderr,
            )
        else:
            usable = True
        results.append(result)
        if not args.quiet:
            print(summary(name, result))
        if args.report and outcome.snapshot.health.samples > 0:
            path = report_path(args.report, voyage, len(voyages) > 1)
            try:
                _write_report(path, name, voyage, outcome, result, engine, recorder, parameters, topics)
            except (OSError, BagError, ValueError) as error:  # the JSON and the other bags still follow
                print(f"roll-monitor analyze: {name}: report not written: {error}", file=sys.stderr)
                report_failed = True
            else:
                if not args.quiet:
                    print(f"  report                  {path}")
    if args.json and results:
        text = json.dumps(results[0] if len(results) == 1 else results, indent=2, allow_nan=False) + "\n"
        try:
            Path(args.json).write_text(text)
        except OSError as error:  # the folder was writable before the replay
            print(f"roll-monitor analyze: JSON not written: {args.json}: {error.strerror or error}", file=sys.stderr)
            return EXIT_BAD_ARGUMENTS
    if report_failed:
        return EXIT_BAD_ARGUMENTS
    return EXIT_OK if usable else EXIT_NOTHING_USABLE
