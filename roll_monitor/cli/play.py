"""`roll-monitor play BAG`: publish a bag's messages on their topics at the recorded pace.

A small stand-in for `ros2 bag play` (no rosbag2 wheels exist): each message's raw CDR bytes
are re-published unchanged with the type named by its schema, at its log time scaled by
--rate. Damaged bags play what is readable (see roll_monitor.io.mcap_reader); a rosbag2 folder
plays its files in recording order (roll_monitor.io.bag_files).

Exit codes: 0 played (or stopped by Ctrl-C or SIGTERM), 1 nothing to publish, 2 bad arguments
(a missing file or one that is not a bag, a bad option value).
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import time

from roll_monitor.io import bag_files
from roll_monitor.io import mcap_reader as bag
from roll_monitor.cli import positive_float, run_subcommand

DESCRIPTION = """\
Publish the messages of a bag (an MCAP or rosbag2 sqlite3 .db3 file, or a rosbag2 folder of
split files, played in recording order) on their topics, at the recorded timing scaled by
--rate, then exit (or start again with --loop). Ctrl-C (SIGINT) or SIGTERM stops cleanly.

QoS: every topic is published RELIABLE, VOLATILE, keep-last 1000. DDS matches a publisher
with a subscriber when what is offered is at least what is requested, and RELIABLE is more
than BEST_EFFORT: so both reliable subscribers and best-effort ones (qos_profile_sensor_data,
usual for IMUs) receive the data. A BEST_EFFORT player would be invisible to reliable
subscribers. VOLATILE: subscribers that request TRANSIENT_LOCAL (latched) do not match; none
of roll_monitor's inputs are latched.

--clock publishes rosgraph_msgs/Clock on /clock with the bag time; run the nodes with
use_sim_time:=true to follow it. Times come from each message's log time (= header stamp in
bags written by roll_monitor)."""

QUEUE_DEPTH = 1000
EXIT_OK, EXIT_NOTHING_TO_PUBLISH, EXIT_BAD_ARGUMENTS = 0, 1, 2


def seconds(text: str) -> float:
    """argparse type: a time offset, a finite number >= 0 (inf or nan cannot be rounded to ns)."""
    value = float(text)
    if not 0.0 <= value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text}")
    return value


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "play",
        help="publish a bag's messages on their ROS topics",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Exit codes: 0 ok (or stopped by Ctrl-C / SIGTERM), 1 nothing to publish, 2 bad arguments "
        "(missing or not a bag).",
    )
    parser.add_argument("bag", help="MCAP or .db3 file, or a rosbag2 folder")
    parser.add_argument("--rate", type=positive_float, default=1.0, help="playback speed factor (default 1.0)")
    parser.add_argument(
        "--clock",
        nargs="?",
        type=positive_float,
        const=40.0,
        default=None,
        metavar="HZ",
        help="publish /clock at HZ wall-clock rate (default 40 Hz when given)",
    )
    parser.add_argument("--loop", action="store_true", help="start again at the end, until Ctrl-C")
    parser.add_argument("--topics", nargs="+", metavar="TOPIC", help="play only these topics")
    parser.add_argument(
        "--start-offset", type=seconds, default=0.0, metavar="S", help="skip the first S seconds of the bag (default 0)"
    )
    parser.add_argument(
        "--wait-for-subscribers", action="store_true", help="start only when every topic has at least one subscriber"
    )
    parser.set_defaults(run=run)
    return parser


def selected(messages, topics, start_offset_s: float):
    """The messages to play: on `topics` (all if None), from first log time + start_offset_s."""
    start_ns = None
    for message in messages:
        if start_ns is None:
            start_ns = message.log_time_ns + round(start_offset_s * 1e9)
        if message.log_time_ns >= start_ns and (topics is None or message.topic in topics):
            yield message


def message_class(type_name: str):
    """`pkg/msg/Type` -> the installed Python message class (ImportError/AttributeError if absent)."""
    package, interface, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{interface}"), name)


class Player:
    """Publishers for the bag's topics and the paced publishing loop."""

    def __init__(self, node, args, files):
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        self.node, self.args, self.files = node, args, files
        self.qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=QUEUE_DEPTH,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.VOLATILE,
        )
        self.publishers = {}
        self.clock = None
        if args.clock:
            from rosgraph_msgs.msg import Clock

            self.clock = node.create_publisher(Clock, "/clock", self.qos)

    def add_topics(self, problems) -> None:
        """One publisher per topic of the bag (after --topics), typed from its schema."""
        for message in self._messages(problems):
            if message.topic in self.publishers or (self.args.topics and message.topic not in self.args.topics):
                continue
            try:
                if message.message_encoding != "cdr":
                    raise TypeError(f"encoding {message.message_encoding!r} is not cdr")
                cls = message_class(message.type_name)
            except (ValueError, ImportError, AttributeError, TypeError) as error:
                self.node.get_logger().warning(f"{message.topic}: cannot publish {message.type_name!r} ({error})")
                self.publishers[message.topic] = None
                continue
            self.publishers[message.topic] = self.node.create_publisher(cls, message.topic, self.qos)

    def _messages(self, problems):
        """Every message of the recording's files, one file after the other."""
        for path in self.files:
            yield from bag.read_raw(path, problems)

    def wait_for_subscribers(self) -> None:
        while any(p is not None and p.get_subscription_count() == 0 for p in self.publishers.values()):
            time.sleep(0.05)

    def play_once(self, problems) -> int:
        """Publish the bag once at its pace; return the number of messages published."""
        count, wall_start, bag_start, last_tick = 0, None, None, None
        topics = set(self.args.topics) if self.args.topics else None
        for message in selected(self._messages(problems), topics, self.args.start_offset):
            publisher = self.publishers.get(message.topic)
            if publisher is None:
                continue
            if wall_start is None:
                wall_start, bag_start = time.monotonic(), message.log_time_ns
            due = wall_start + (message.log_time_ns - bag_start) * 1e-9 / self.args.rate
            last_tick = self._wait(due, message.log_time_ns, wall_start, bag_start, last_tick)
            publisher.publish(message.data)
            count += 1
        return count

    def _wait(self, due: float, due_ns: int, wall_start: float, bag_start: int, last_tick):
        """Sleep until `due` (monotonic s), ticking /clock at --clock Hz meanwhile with the
        bag time reached, never past the next message's (so /clock never runs backwards)."""
        while True:
            now = time.monotonic()
            if self.clock is not None and (last_tick is None or now - last_tick >= 1.0 / self.args.clock):
                self._publish_clock(min(bag_start + round((now - wall_start) * self.args.rate * 1e9), due_ns))
                last_tick = now
            if now >= due:
                return last_tick
            pause = due - now
            if self.clock is not None:
                pause = min(pause, last_tick + 1.0 / self.args.clock - now)
            time.sleep(max(pause, 0.0))

    def _publish_clock(self, t_ns: int):
        from rosgraph_msgs.msg import Clock

        message = Clock()
        message.clock.sec, message.clock.nanosec = divmod(t_ns, 1_000_000_000)
        self.clock.publish(message)

    def wait_for_acknowledgements(self, timeout_s: float = 5.0) -> None:
        """Let reliable subscribers receive the last messages before the publishers go."""
        from rclpy.duration import Duration

        for publisher in [*self.publishers.values(), self.clock]:
            if publisher is not None:
                publisher.wait_for_all_acked(Duration(seconds=timeout_s))


def _stop(signum, frame):
    raise KeyboardInterrupt  # SIGTERM ends the player as Ctrl-C does: publishers destroyed, exit 0


def run(args) -> int:
    problems: list[str] = []
    try:
        files = bag_files.expand([args.bag])
        for path in files:
            bag.read_raw(path)  # BagError now, before ROS starts, if a file is not a bag
    except (bag.BagError, FileNotFoundError) as error:  # missing or not a bag: a bad argument
        print(f"roll-monitor play: {error}", file=sys.stderr)
        return EXIT_BAD_ARGUMENTS

    import rclpy
    from rclpy.signals import SignalHandlerOptions

    # Python's own SIGINT handling (KeyboardInterrupt at the next bytecode) instead of rclpy's,
    # which shuts the context down at once, so that a publish() in flight would raise instead.
    signal.signal(signal.SIGTERM, _stop)
    node = None
    try:
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        node = rclpy.create_node("roll_monitor_play")
        player = Player(node, args, files)
        player.add_topics(problems)
        if not any(player.publishers.values()):
            print(f"roll-monitor play: {args.bag}: nothing to publish", file=sys.stderr)
            return EXIT_NOTHING_TO_PUBLISH
        if args.wait_for_subscribers:
            player.wait_for_subscribers()
        node.get_logger().info(f"playing {args.bag}: {sum(p is not None for p in player.publishers.values())} topics")
        while True:
            count = player.play_once(problems)
            for problem in dict.fromkeys(problems):
                node.get_logger().warning(problem)
            problems.clear()
            if not args.loop or count == 0:
                break
        player.wait_for_acknowledgements()
        node.get_logger().info(f"played {args.bag}: {count} messages")
        return EXIT_OK
    except KeyboardInterrupt:
        return EXIT_OK
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


def main(argv=None) -> int:
    return run_subcommand("play", argv)


if __name__ == "__main__":
    sys.exit(main())
