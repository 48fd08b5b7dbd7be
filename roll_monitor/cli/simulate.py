"""`roll-monitor simulate`: write a simulated roll bag with its truth and params files."""

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path

EPILOG = """\
A scenario is a YAML file of the keys below (nested: `ship: {zeta: 0.03}` is ship.zeta);
the bundled ones are listed by --list. Three files are written next to each other:
  FILE.mcap         rosbag2 MCAP: /imu/data, /speed, /heading (1 Hz), /wave/* (if published)
  FILE.truth.yaml   what the simulation really was (T0, D line, GM, C, Te, onset times)
  FILE.params.yaml  the ship's ROS parameters for `roll-monitor analyze --params`

examples:
  roll-monitor simulate --list
  roll-monitor simulate head_sea_parametric --out /tmp/hs.mcap
  roll-monitor simulate harbour_decay --out /tmp/hd.mcap --set ship.zeta=0.05 --set initial.roll_deg=3
  roll-monitor simulate my_ship.yaml --out /tmp/mine.mcap --seed 7
  roll-monitor simulate seaway_gm_drop --out /tmp/gm.mcap   # a seaway voyage of legs

A seaway voyage (a YAML with `legs`: roll_monitor/sim/voyages/, docs/seaway.md) gives each leg
its duration, T0 or GM, speed, target roll and wave systems (JONSWAP/PM, any number: swell + wind
sea), and the ship's and the IMU's particulars (heave in the accelerometer, its noise and bias).

scenario keys (default):
"""


def _keys_help() -> str:
    from roll_monitor.sim.simulate import KEYS

    return "\n".join(f"  {name} ({default!r}): {text}" for name, (default, text) in KEYS.items())


def seed(text: str) -> int:
    """argparse type: a random seed, an integer >= 0 (numpy's generators take no negative seed)."""
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text}")
    return value


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "simulate",
        help="simulate ship roll (decay, synchronous, parametric, irregular seas) into a bag",
        description="Simulate 1-DOF nonlinear ship roll (linear + quadratic damping, cubic GZ, GM varying in "
        "waves, beam-sea moment from regular or JONSWAP waves) and an IMU, and write a rosbag2 MCAP bag.",
        epilog=EPILOG + _keys_help(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("scenario", nargs="?", help="bundled scenario name or path to a scenario YAML")
    parser.add_argument("--out", type=Path, help="output bag FILE.mcap")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario key, e.g. --set waves.mu_deg=150 (repeatable)",
    )
    parser.add_argument("--seed", type=seed, help="random seed, an integer >= 0 (default: the scenario's)")
    parser.add_argument("--list", action="store_true", help="list the bundled scenarios and exit")
    parser.set_defaults(run=run)


def _fail(message: str) -> int:
    print(f"roll-monitor simulate: error: {message}", file=sys.stderr)
    return 2


def run(args) -> int:
    from roll_monitor.sim import seaway_scenario, simulate

    if args.list:
        for name in simulate.bundled():
            print(f"{name:28s} {simulate.load_scenario(name).get('description', '')}")
        for name in seaway_scenario.bundled():
            print(f"{name:28s} (seaway voyage) {seaway_scenario.load(name).get('description', '')}")
        return 0
    if not args.scenario:
        return _fail("give a SCENARIO (see --list)")
    if args.out is None or args.out.suffix != ".mcap":
        return _fail("give --out FILE.mcap")
    _ros_environment()
    if seaway_scenario.is_voyage(args.scenario):
        return _voyage(args, seaway_scenario)
    try:
        scenario = simulate.apply_overrides(simulate.load_scenario(args.scenario), args.overrides)
        recording = simulate.simulate(scenario, seed=args.seed)
    except simulate.ScenarioError as error:
        return _fail(str(error))
    written = _write(lambda: simulate.write_recording(recording, args.out), args.out)
    if isinstance(written, int):
        return written
    truth = recording.truth
    print(
        f"{truth['scenario'] or args.scenario}: T0 {truth['natural_period_s']:.2f} s, D {truth['zeta']:.3f}, "
        f"GM {truth['gm_m']:.2f} m, max roll {truth['max_abs_roll_deg']:.1f} deg, "
        f"{truth['imu_samples']} IMU samples"
    )
    for path in written:
        print(f"wrote {path}")
    return 0


def _ros_environment() -> None:
    for name, value in (
        ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"),
        ("AMENT_PREFIX_PATH", sys.prefix),
        ("ROS_LOG_DIR", os.path.join(tempfile.gettempdir(), "roslog")),
    ):
        os.environ.setdefault(name, value)


def _write(write, out):
    """The paths written, or the exit code of a failure (said on stderr)."""
    try:
        return write()
    except ImportError as error:
        return _fail(f"writing a bag needs the ROS 2 message wheels (pip install '.[ros]'): {error}")
    except OSError as error:
        return _fail(f"cannot write {out}: {error}")


def _voyage(args, seaway_scenario) -> int:
    """A seaway voyage scenario (legs of sea state, speed, T0/GM: roll_monitor.sim.seaway_scenario)."""
    from roll_monitor.sim.seaway_bag import write_voyage

    if args.overrides:
        return _fail("--set applies to roll scenarios; a seaway voyage is changed in its YAML file")
    try:
        data = seaway_scenario.load(args.scenario)
        legs, _, _ = seaway_scenario.build(data)
        rec, ship = seaway_scenario.simulate(data, seed=args.seed)
    except seaway_scenario.ScenarioError as error:
        return _fail(str(error))
    speeds = [leg.speed_kn for leg in legs]
    written = _write(
        lambda: write_voyage(
            rec, ship, args.out, data["name"], heading_deg=float(data.get("heading_deg", 0.0)), speed_kn=speeds
        ),
        args.out,
    )
    if isinstance(written, int):
        return written
    for k, leg in enumerate(rec.legs):
        print(
            f"{data['name']} leg {k + 1}: {leg['start_s']:.0f}-{leg['end_s']:.0f} s, "
            f"T0 {leg['natural_period_s']:.2f} s, GM {leg['gm_m']:.2f} m, D_eq {leg['damping_equivalent']:.3f}, "
            f"roll σ {math.degrees(leg['roll_std_rad']):.1f} deg"
        )
    for path in written:
        print(f"wrote {path}")
    return 0
