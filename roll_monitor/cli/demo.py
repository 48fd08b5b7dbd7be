"""`roll-monitor demo [BAG]`: play a recorded voyage into the live node and show what it says.

Starts the real node (`python -m roll_monitor.ros.node --ros-args --params-file P -p
use_sim_time:=true`) and `roll-monitor play BAG --clock --rate R` as subprocesses on a private
ROS_DOMAIN_ID, localhost discovery only; listens in-process to /diagnostics and prints one
console line per change of a status level or per new event (not the 1 Hz stream); at the end
reads the latched ~/risk and ~/advisory as a late subscriber would, prints a summary, stops
both processes (SIGINT, then kill) and writes the offline report of the same bag with
`roll-monitor analyze --report` (the same engine).
"""

from __future__ import annotations

import argparse
import bisect
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from roll_monitor.io import mcap_reader as bag
from roll_monitor.core import config as params
from roll_monitor.ros.node_config import NODE_SPECS
from roll_monitor.core.results import LEVEL_NAMES as LEVELS
from roll_monitor.cli import positive_float, run_subcommand
from roll_monitor.cli.console import Status as Status
from roll_monitor.cli.console import events_in as events_in
from roll_monitor.cli.console import _number
from roll_monitor.cli.console import key_numbers as key_numbers
from roll_monitor.cli.console import advice as advice
from roll_monitor.cli.console import format_line as format_line
from roll_monitor.cli.console import ConsoleView as ConsoleView


REPO = Path(__file__).resolve().parents[2]
DEFAULT_BAG = REPO / "bags" / "head_sea_parametric.mcap"
# 15x: the 600 s head-sea voyage plays in 40 s. IMU samples lost per run (of ~5992 due), measured
# on 2 vCPUs: 15x 0, 0; 30x 0, 0; 60x 0; 100x 0. Samples would go in bursts, when the node is
# paused longer than its best-effort IMU queue lasts (node.imu_queue_depth, default 100).
DEFAULT_RATE = 15.0
PREFIX = "roll_monitor: "
START_TIMEOUT_S = 20.0
STOP_TIMEOUT_S = 10.0
EXIT_OK, EXIT_FAILED, EXIT_BAD_ARGUMENTS, EXIT_INTERRUPTED = 0, 1, 2, 130


# -- the live run (ROS, subprocesses) ---------------------------------------------------------
def ros_environment(domain_id: int) -> dict:
    """Environment for the demo's ROS processes: a private domain, localhost discovery only."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    env.setdefault("ROS_LOG_DIR", os.path.join(tempfile.gettempdir(), "roll_monitor_ros_log"))
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


def private_domain() -> int:
    """A ROS_DOMAIN_ID from the pid, 1..100 (valid on Linux with the default ports); never the
    ambient one (the shell's ROS_DOMAIN_ID, 0 when unset), so the demo cannot talk to a node on
    the ship's own domain."""
    domain = 1 + os.getpid() % 100
    ambient = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if ambient.isdigit() and int(ambient) == domain:
        domain = 1 + domain % 100  # the next one, still 1..100
    return domain


def domain_id(text: str) -> int:
    """argparse type: a ROS_DOMAIN_ID, 0..232 (above 232 Fast DDS's port numbers overflow)."""
    value = int(text)
    if not 0 <= value <= 232:
        raise argparse.ArgumentTypeError(f"must be 0 to 232, got {text}")
    return value


def node_command(params_file: Path) -> list[str]:
    return [
        sys.executable,
        "-m",
        "roll_monitor.ros.node",
        "--ros-args",
        "--params-file",
        str(params_file),
        "-p",
        "use_sim_time:=true",
    ]


def play_command(bag_file: Path, rate: float) -> list[str]:
    return [
        sys.executable,
        "-m",
        "roll_monitor.cli.play",
        str(bag_file),
        "--rate",
        f"{rate:g}",
        "--clock",
        "--wait-for-subscribers",
    ]


def stop(process: subprocess.Popen | None, timeout_s: float = STOP_TIMEOUT_S) -> int | None:
    """SIGINT, wait, then kill: the node and the player shut down ROS cleanly on SIGINT."""
    if process is None:
        return None
    stop_all([process], timeout_s)
    return process.returncode


def stop_all(processes, timeout_s: float = STOP_TIMEOUT_S) -> None:
    """`stop` for several processes at once: SIGINT to all, then one shared wait, then kill."""
    running = [p for p in processes if p is not None and p.poll() is None]
    for process in running:
        process.send_signal(signal.SIGINT)
    deadline = time.monotonic() + timeout_s
    for process in running:
        try:
            process.wait(max(deadline - time.monotonic(), 0.0))
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


@dataclass
class LiveResult:
    """What a live run produced."""

    view: ConsoleView
    imu_times_ns: list  # log times of the bag's IMU messages, sorted
    node_samples: int | None = None  # "samples" of the last inputs status
    last_status_ns: int | None = None  # its stamp (simulated time)
    latched: dict = field(default_factory=dict)  # "risk"/"advisory" -> Status
    diagnostics: int = 0  # DiagnosticArrays received
    error: str | None = None  # why the run failed, or None
    interrupted: bool = False  # Ctrl-C: the result so far
    node_exit: int | None = None
    wall_s: float = 0.0

    @property
    def bag_imu(self) -> int:
        return len(self.imu_times_ns)

    def imu_due(self) -> int | None:
        """IMU messages of the bag stamped up to the last status: what the node should have counted."""
        if self.last_status_ns is None:
            return None
        return bisect.bisect_right(self.imu_times_ns, self.last_status_ns)


def _tail(path: Path, lines: int = 15) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return ""


def _status(msg) -> Status:
    level = msg.level[0] if isinstance(msg.level, bytes) else int(msg.level)  # a byte in rclpy
    return Status(msg.name.removeprefix(PREFIX), level, msg.message, {kv.key: kv.value for kv in msg.values})


def bag_facts(bag_file: Path, imu_topic: str) -> tuple[int, list]:
    """(first log time, sorted log times of the IMU messages) of a bag, in ns."""
    start, imu = None, []
    for message in bag.read_raw(bag_file):
        start = message.log_time_ns if start is None else start
        if message.topic == imu_topic:
            imu.append(message.log_time_ns)
    if start is None:
        raise bag.BagError(f"{bag_file}: no messages")
    return start, sorted(imu)


def read_latched(listener, executor, into: dict, timeout_s: float = 3.0) -> None:
    """Subscribe now, as a bridge display started late would, to the latched ~/risk and
    ~/advisory (transient local): the node's current statuses arrive without a new tick."""
    from diagnostic_msgs.msg import DiagnosticStatus
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    for name in ("risk", "advisory"):
        listener.create_subscription(
            DiagnosticStatus,
            f"/{params.NODE_NAME}/{name}",
            lambda msg, name=name: into.__setitem__(name, _status(msg)),
            qos,
        )
    deadline = time.monotonic() + timeout_s
    while len(into) < 2 and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)


def run_live(
    bag_file: Path,
    params_file: Path,
    rate: float,
    domain_id: int,
    out=print,
    log_dir: Path | None = None,
    command: list[str] | None = None,
) -> LiveResult:
    """Play `bag_file` into a node started with `params_file`; feed the view; return the result.

    `command` replaces the node's command line (tests). Printing goes through `out`. The
    ROS variables of ros_environment() are also set in this process, for the listener.
    """
    node_settings = params.load_file(params_file, NODE_SPECS)[1]
    imu_topic = bag.resolve_topics({"imu": node_settings["topics.imu"]})["imu"]
    start_ns, imu_times_ns = bag_facts(bag_file, imu_topic)
    result = LiveResult(ConsoleView(), imu_times_ns)
    env = ros_environment(domain_id)
    os.environ.update(
        {k: env[k] for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "RMW_IMPLEMENTATION", "AMENT_PREFIX_PATH", "ROS_LOG_DIR")}
    )
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    log_dir = Path(log_dir or tempfile.mkdtemp(prefix="roll_monitor_demo_"))
    log_dir.mkdir(parents=True, exist_ok=True)
    node_log, play_log = log_dir / "node.log", log_dir / "play.log"
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    listener = rclpy.create_node("roll_monitor_demo", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(listener)

    def on_diagnostics(msg):
        result.diagnostics += 1
        stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        t_s = (stamp_ns - start_ns) * 1e-9
        statuses = [_status(s) for s in msg.status if s.name.startswith(PREFIX)]
        for status in statuses:
            if status.name == "inputs":
                result.node_samples = int(_number(status.values, "samples") or 0)
                result.last_status_ns = stamp_ns
        for line in result.view.update(t_s, statuses):
            out(line)

    listener.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 100)
    node = player = None
    started = time.monotonic()
    try:
        with node_log.open("w") as log:
            node = subprocess.Popen(command or node_command(params_file), env=env, stdout=log, stderr=subprocess.STDOUT)
        # The player starts once the node is up: its subscriptions exist a moment before it spins,
        # and whatever arrives in between overflows the IMU queue. The player's own start-up
        # (about 1 s) is the margin; it then waits for the subscriptions (--wait-for-subscribers).
        deadline = time.monotonic() + START_TIMEOUT_S
        while listener.count_publishers("/diagnostics") == 0:
            if node.poll() is not None or time.monotonic() > deadline:
                why = (
                    f"exited with code {node.returncode}"
                    if node.poll() is not None
                    else f"not on /diagnostics within {START_TIMEOUT_S:.0f} s"
                )
                result.error = (
                    f"the roll_monitor node failed to start ({why}); its log ({node_log}):\n{_tail(node_log)}"
                )
                return result
            executor.spin_once(timeout_sec=0.05)
        out(f"node up (ROS_DOMAIN_ID {domain_id}); playing {bag_file.name} at {rate:g}x with /clock ...")
        with play_log.open("w") as log:
            player = subprocess.Popen(play_command(bag_file, rate), env=env, stdout=log, stderr=subprocess.STDOUT)
        while player.poll() is None:
            executor.spin_once(timeout_sec=0.05)
            if node.poll() is not None:
                result.error = (
                    f"the roll_monitor node stopped during the playback (code {node.returncode}); "
                    f"its log ({node_log}):\n{_tail(node_log)}"
                )
                return result
        if player.returncode != 0:
            result.error = f"roll-monitor play failed (code {player.returncode}):\n{_tail(play_log)}"
            return result
        linger = time.monotonic() + 1.0  # the node's last tick after the last /clock
        while time.monotonic() < linger:
            executor.spin_once(timeout_sec=0.05)
        read_latched(listener, executor, result.latched)
        return result
    except KeyboardInterrupt:
        result.interrupted = True
        return result
    finally:
        stop(player)
        result.node_exit = stop(node)
        result.wall_s = time.monotonic() - started
        executor.shutdown()
        listener.destroy_node()
        rclpy.try_shutdown(context=context)


# -- the command --------------------------------------------------------------------------------
def add_parser(subparsers):
    parser = subparsers.add_parser(
        "demo",
        help="play a recorded voyage into the live node and print its warnings and advice",
        description=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Exit codes: 0 ok, 1 the node or the player failed, 2 bad arguments, 130 interrupted.",
    )
    parser.add_argument(
        "bag", nargs="?", default=str(DEFAULT_BAG), help=f"MCAP bag (default {DEFAULT_BAG.relative_to(REPO)})"
    )
    parser.add_argument("--params", metavar="FILE", help="params YAML (default: the bag's <name>.params.yaml)")
    parser.add_argument(
        "--rate",
        type=positive_float,
        default=DEFAULT_RATE,
        help=f"playback speed factor in simulated time (default {DEFAULT_RATE:g})",
    )
    parser.add_argument("--report", metavar="OUT.png", help="report PNG (default out/<bag name>.png)")
    parser.add_argument("--no-report", action="store_true", help="skip the report PNG")
    parser.add_argument(
        "--domain-id",
        type=domain_id,
        help="ROS_DOMAIN_ID, 0 to 232 (default: a private one from the pid, not the shell's)",
    )
    parser.set_defaults(run=run)
    return parser


def write_report(bag_file: Path, params_file: Path, report: Path) -> int:
    """`roll-monitor analyze BAG --params P --report OUT.png --json OUT.json` in this process
    (the same engine, offline): prints its summary, writes the PNG and the analyze JSON."""
    print("Offline replay of the same bag through the same engine (roll-monitor analyze):")
    code = run_subcommand(
        "analyze",
        [
            str(bag_file),
            "--params",
            str(params_file),
            "--report",
            str(report),
            "--json",
            str(report.with_suffix(".json")),
        ],
    )
    if code == EXIT_OK:
        print(f"report written: {report} (and {report.with_suffix('.json').name})")
    return code


def run(args) -> int:
    bag_file = Path(args.bag)
    params_file = Path(args.params) if args.params else bag_file.with_name(bag_file.stem + ".params.yaml")
    if not bag_file.is_file():
        print(f"roll-monitor demo: {bag_file}: no such bag", file=sys.stderr)
        return EXIT_BAD_ARGUMENTS
    report = Path(args.report or Path("out") / f"{bag_file.stem}.png")
    domain_id = private_domain() if args.domain_id is None else args.domain_id
    print(f"roll-monitor demo: {bag_file} with {params_file}")
    try:
        result = run_live(bag_file, params_file, args.rate, domain_id, log_dir=report.parent / "demo_logs")
    except (params.ParameterError, bag.BagError) as error:
        print(f"roll-monitor demo: {error}", file=sys.stderr)
        return EXIT_BAD_ARGUMENTS
    if result.error:
        print(f"roll-monitor demo: {result.error}", file=sys.stderr)
        return EXIT_FAILED
    print()
    for line in result.view.summary():
        print(line)
    for name, status in sorted(result.latched.items()):
        print(f"  ~/{name} (latched, read by a late subscriber): {LEVELS.get(status.level, '?')} {status.message}")
    due = result.imu_due()
    if due is not None and result.node_samples is not None:
        print(
            f"  IMU samples: the node used {result.node_samples} of the {due} stamped up to its last status"
            f" ({due - result.node_samples} lost; the bag has {result.bag_imu})"
        )
    print(
        f"  {result.diagnostics} /diagnostics messages in {result.wall_s:.1f} s wall clock;"
        f" node exit code {result.node_exit}"
    )
    print()
    if result.interrupted:
        print("roll-monitor demo: interrupted; node and player stopped", file=sys.stderr)
        return EXIT_INTERRUPTED
    if args.no_report:
        return EXIT_OK
    return write_report(bag_file, params_file, report)


def main(argv=None) -> int:
    return run_subcommand("demo", argv)


if __name__ == "__main__":
    sys.exit(main())
