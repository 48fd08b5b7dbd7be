"""`roll-monitor` command line: one subcommand per module in this package."""

import argparse
import importlib
import os
import sys

SUBCOMMANDS = ("analyze", "advise", "simulate", "play", "demo", "display", "fleet")


def positive_float(text: str) -> float:
    """argparse type: a number > 0 (rates, frequencies)."""
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def build_parser():
    parser = argparse.ArgumentParser(
        prog="roll-monitor",
        description="Ship roll monitor: natural roll period T0, damping D and GM from roll, "
        "synchronous/parametric roll risk and speed/heading advice.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in SUBCOMMANDS:
        importlib.import_module(f"roll_monitor.cli.{name}").add_parser(sub)
    return parser


def run_subcommand(name: str, argv=None) -> int:
    """`python -m roll_monitor.cli.<name> ARGS` runs as `roll-monitor <name> ARGS` (child
    processes: the demo starts the player so), importing only that subcommand."""
    parser = argparse.ArgumentParser(prog="roll-monitor")
    importlib.import_module(f"roll_monitor.cli.{name}").add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args([name, *(sys.argv[1:] if argv is None else argv)])
    return args.run(args)


EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell shows for a reader that went away


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        code = args.run(args)
        sys.stdout.flush()
    except BrokenPipeError:  # `roll-monitor analyze ... | head`: the reader closed stdout
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit
        code = EXIT_BROKEN_PIPE
    sys.exit(code)
