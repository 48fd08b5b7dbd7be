"""`roll-monitor display`: the bridge page, live from the node or replaying a bag.

Live: listens to the running node (/diagnostics, the latched ~/risk and ~/advisory) on the
shell's ROS_DOMAIN_ID and serves the page on http://127.0.0.1:PORT/ (another interface only
with --bind, e.g. the bridge network's address). With --bag it starts the node and the player
as child processes on a private ROS_DOMAIN_ID, localhost discovery only, exactly as `roll-monitor
demo` does (its node_command, play_command and ros_environment), and keeps the page up after
the playback has ended (the page then shows STALE) until Ctrl-C.
The page is read-only: the display subscribes and serves GETs, nothing else.
"""

from __future__ import annotations

import argparse
import ipaddress
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from roll_monitor.cli import demo, positive_float

DEFAULT_PORT = 8080
DEFAULT_STALE_S = 5.0  # five missed 1 Hz statuses
EXIT_OK, EXIT_FAILED, EXIT_BAD_ARGUMENTS = 0, 1, 2


def address(text: str) -> str:
    """argparse type: an IP address to bind to."""
    try:
        return str(ipaddress.ip_address(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an IP address: {text}") from None


def port(text: str) -> int:
    value = int(text)
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"must be 0 to 65535, got {text}")
    return value


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "display",
        help="serve the bridge page (live from the node, or replaying a bag)",
        description=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Exit codes: 0 stopped by Ctrl-C or SIGTERM, 1 the node or the port failed, 2 bad arguments.",
    )
    parser.add_argument(
        "--port", type=port, default=DEFAULT_PORT, help=f"HTTP port (default {DEFAULT_PORT}; 0: any free)"
    )
    parser.add_argument(
        "--bind", type=address, default="127.0.0.1", help="address to serve on (default 127.0.0.1, this computer only)"
    )
    parser.add_argument("--bag", metavar="MCAP", help="replay this bag into a node started here")
    parser.add_argument(
        "--params", metavar="FILE", help="params YAML for --bag (default: the bag's <name>.params.yaml)"
    )
    parser.add_argument(
        "--rate",
        type=positive_float,
        default=demo.DEFAULT_RATE,
        help=f"--bag playback speed factor (default {demo.DEFAULT_RATE:g})",
    )
    parser.add_argument(
        "--domain-id", type=demo.domain_id, help="ROS_DOMAIN_ID (default: the shell's live; a private one with --bag)"
    )
    parser.add_argument(
        "--stale-after",
        type=positive_float,
        default=DEFAULT_STALE_S,
        metavar="S",
        help=f"show a status STALE when the node has said nothing for S s (default {DEFAULT_STALE_S:g})",
    )
    parser.set_defaults(run=run)
    return parser


class Replay:
    """The node and the player of `--bag`, as child processes (their logs in log_dir)."""

    def __init__(self, bag_file: Path, params_file: Path, rate: float, env: dict, log_dir: Path):
        self.bag_file, self.params_file, self.rate, self.env, self.log_dir = bag_file, params_file, rate, env, log_dir
        self.node = self.player = None

    def start_node(self) -> None:
        with (self.log_dir / "node.log").open("w") as log:
            self.node = subprocess.Popen(
                demo.node_command(self.params_file), env=self.env, stdout=log, stderr=subprocess.STDOUT
            )

    def start_player(self) -> None:
        with (self.log_dir / "play.log").open("w") as log:
            self.player = subprocess.Popen(
                demo.play_command(self.bag_file, self.rate), env=self.env, stdout=log, stderr=subprocess.STDOUT
            )

    def stop(self) -> None:
        demo.stop_all([self.player, self.node])


def wait_for_node(listener, node: subprocess.Popen) -> str | None:
    """Wait until the node publishes /diagnostics; the reason if it never does."""
    deadline = time.monotonic() + demo.START_TIMEOUT_S
    while listener.publishers_of_diagnostics() == 0:
        if node.poll() is not None:
            return f"the roll_monitor node exited with code {node.returncode}"
        if time.monotonic() > deadline:
            return f"the roll_monitor node was not on /diagnostics within {demo.START_TIMEOUT_S:.0f} s"
        time.sleep(0.05)
    return None


def run(args) -> int:
    replay = None
    if args.bag:
        bag_file = Path(args.bag)
        params_file = Path(args.params) if args.params else bag_file.with_name(bag_file.stem + ".params.yaml")
        for path, what in ((bag_file, "bag"), (params_file, "params file")):
            if not path.is_file():
                print(f"roll-monitor display: {path}: no such {what}", file=sys.stderr)
                return EXIT_BAD_ARGUMENTS
        domain = demo.private_domain() if args.domain_id is None else args.domain_id
        env = demo.ros_environment(domain)
        log_dir = Path(tempfile.mkdtemp(prefix="roll_monitor_display_"))
        replay = Replay(bag_file, params_file, args.rate, env, log_dir)
        source = f"replay {bag_file.name} at {args.rate:g}x"
        # This process's own ROS settings (the listener), as demo.run_live sets them.
        os.environ.update({k: v for k, v in env.items() if k.startswith(("ROS_", "RMW_", "AMENT_"))})
    else:  # live: the shell's ROS environment, as the node's (discovery range included)
        domain = args.domain_id
        source = "live"

    from roll_monitor.display.server import serve
    from roll_monitor.display.state import BridgeState
    from roll_monitor.display.subscriber import Listener

    state = BridgeState(stale_after_s=args.stale_after, source=source)
    try:
        server = serve(state, args.bind, args.port)
    except OSError as error:
        print(f"roll-monitor display: cannot serve on {args.bind}:{args.port}: {error}", file=sys.stderr)
        return EXIT_FAILED
    threading.Thread(target=server.serve_forever, name="http", daemon=True).start()
    host, bound_port = server.server_address[:2]
    listener = Listener(state, domain_id=domain)
    signal.signal(signal.SIGTERM, _stop_on_sigterm)  # after rclpy.init, which installs its own
    shown_domain = domain if domain is not None else os.environ.get("ROS_DOMAIN_ID", "0")
    print(f"roll-monitor display: http://{host}:{bound_port}/ ({source}, ROS_DOMAIN_ID {shown_domain})", flush=True)
    try:
        if replay is not None:
            return run_replay(replay, listener)
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        return EXIT_OK
    finally:
        if replay is not None:
            replay.stop()
        listener.close()
        server.close()


def _stop_on_sigterm(signum, frame):
    """SIGTERM (a service manager stopping the display) ends it as Ctrl-C does: children stopped."""
    raise KeyboardInterrupt


def run_replay(replay: Replay, listener) -> int:
    """Node, then player; the page stays up after the playback (Ctrl-C ends it)."""
    replay.start_node()
    why = wait_for_node(listener, replay.node)
    if why:
        print(f"roll-monitor display: {why}; its log: {replay.log_dir / 'node.log'}", file=sys.stderr)
        return EXIT_FAILED
    replay.start_player()
    print(f"node up; playing {replay.bag_file.name} at {replay.rate:g}x (logs in {replay.log_dir})", flush=True)
    while replay.player.poll() is None:
        if replay.node.poll() is not None:
            print(
                f"roll-monitor display: the node stopped (code {replay.node.returncode}); "
                f"its log: {replay.log_dir / 'node.log'}",
                file=sys.stderr,
            )
            return EXIT_FAILED
        time.sleep(0.2)
    print(
        f"playback finished (player exit code {replay.player.returncode}); the page stays up, Ctrl-C to stop",
        flush=True,
    )
    while replay.node.poll() is None:
        time.sleep(0.5)
    print(f"roll-monitor display: the node stopped (code {replay.node.returncode})", file=sys.stderr)
    return EXIT_FAILED


def main(argv=None) -> int:
    from roll_monitor.cli import run_subcommand

    return run_subcommand("display", argv)


if __name__ == "__main__":
    sys.exit(main())
