"""`roll-monitor advise`: resonance risk now, the smallest safe change, and a what-if check."""

from __future__ import annotations

import argparse
import json
import math
import sys

from roll_monitor.core import config as params
from roll_monitor.core.config import EngineConfig
from roll_monitor.core.estimation.stability import prior_natural_period
from roll_monitor.core.risk.advisory import Advice, Option, Settings, State, advise
from roll_monitor.core.risk.encounter import KNOT
from roll_monitor.core.results import LEVEL_NAMES as LEVELS, OK

# Bounds of the numeric options: beyond them the input is a typo, and Tw = 1e300 or 1e-300
# overflows the encounter arithmetic (Tw**2, (2 pi / Tw)**2).
MIN_PERIOD_S = 0.1  # T0 and Tw: below any roll or wave that matters, model basins (1:68, T0 2.7 s) included
MAX_PERIOD_S = 120.0  # the largest ships roll at about 40 s; ocean waves are shorter than 30 s
MAX_SPEED_KN = 60.0
NEED_DIRECTION = "--wave-from-deg is needed with --wave-period: the direction the waves come from, deg true"


def add_parser(subparsers) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "advise",
        help="resonance risk for a heading and speed, and the smallest change that leaves it",
        description="Synchronous/parametric roll and surf-riding risk (MSC.1/Circ.1228) for the given state; "
        "recommends the least heading/speed change that leaves every band with margin.",
    )
    parser.add_argument("--params", metavar="FILE", help="ROS 2 params YAML (ship particulars, bands)")
    parser.add_argument(
        "--natural-period",
        type=float,
        metavar="S",
        help=f"natural roll period T0, s, {MIN_PERIOD_S:g} to {MAX_PERIOD_S:g} (the largest ships roll "
        "at about 40 s) (default: prior from ship.gm_reference_m)",
    )
    parser.add_argument("--damping", type=float, metavar="D", help="non-dimensional roll damping D, in [0, 1)")
    parser.add_argument("--speed-kn", type=float, required=True, help=f"ship speed, kn, 0 to {MAX_SPEED_KN:g}")
    parser.add_argument("--heading-deg", type=float, required=True, help="ship heading, deg true (taken mod 360)")
    parser.add_argument(
        "--wave-period",
        type=float,
        metavar="S",
        help=f"wave period Tw, s, {MIN_PERIOD_S:g} to {MAX_PERIOD_S:g} (ocean waves are shorter "
        "than 30 s) (default waves.period_s)",
    )
    parser.add_argument(
        "--wave-from-deg",
        type=float,
        metavar="DEG",
        help="direction the waves come from, deg true (taken mod 360); needed unless --params "
        "gives waves.period_s > 0 (then its waves.from_deg is used)",
    )
    parser.add_argument(
        "--propose-heading-deg",
        type=float,
        metavar="DEG",
        help="proposed heading to check, deg true (default: the current heading)",
    )
    parser.add_argument(
        "--propose-speed-kn",
        type=float,
        metavar="KN",
        help=f"proposed speed to check, kn, 0 to {MAX_SPEED_KN:g} (default: the current speed)",
    )
    parser.add_argument("--json", metavar="OUT", help="write the result as JSON")
    parser.add_argument("--plot", metavar="FILE.png", help="write a polar risk diagram")
    parser.set_defaults(run=run)
    return parser


def _fail(message: str) -> int:
    print(f"roll-monitor advise: error: {message}", file=sys.stderr)
    return 2


def _out_of_range(args) -> str | None:
    """The first numeric option outside its bounds, as a message; None when all are usable."""
    for name, value in (("--natural-period", args.natural_period), ("--wave-period", args.wave_period)):
        if value is not None and not MIN_PERIOD_S <= value <= MAX_PERIOD_S:
            return f"{name} must be {MIN_PERIOD_S:g} to {MAX_PERIOD_S:g} s, got {value:g}"
    for name, value in (("--speed-kn", args.speed_kn), ("--propose-speed-kn", args.propose_speed_kn)):
        if value is not None and not 0.0 <= value <= MAX_SPEED_KN:
            return f"{name} must be 0 to {MAX_SPEED_KN:g} kn, got {value:g}"
    for name, value in (
        ("--heading-deg", args.heading_deg),
        ("--wave-from-deg", args.wave_from_deg),
        ("--propose-heading-deg", args.propose_heading_deg),
    ):
        if value is not None and not math.isfinite(value):
            return f"{name} must be a finite number, got {value:g}"
    if args.damping is not None and not 0.0 <= args.damping < 1.0:
        return f"--damping must be in [0, 1), got {args.damping:g}"
    return None


def _state(args, config: EngineConfig) -> State | str:
    problem = _out_of_range(args)
    if problem:
        return problem
    source = "given"
    t0 = args.natural_period
    if t0 is None:
        t0, source = prior_natural_period(config.ship), "prior"
        if t0 is None:
            return (
                "give --natural-period, or ship.gm_reference_m with ship.beam_m (and C or draught, length) in --params"
            )
    tw = args.wave_period if args.wave_period is not None else config.waves.period_s
    if not tw > 0:
        return "give a positive --wave-period (or waves.period_s in --params)"
    beta = args.wave_from_deg
    if beta is None:  # as in the engine: waves.from_deg belongs to the file's waves.period_s
        if not config.waves.period_s > 0:
            return NEED_DIRECTION
        beta = config.waves.from_deg
    return State(t0, args.speed_kn * KNOT, args.heading_deg % 360.0, tw, beta % 360.0, args.damping, source)


def run(args) -> int:
    try:
        config = EngineConfig.from_flat(params.load_yaml(args.params) if args.params else params.defaults())
    except params.ParameterError as error:
        return _fail(str(error))
    state = _state(args, config)
    if isinstance(state, str):
        return _fail(state)
    if args.propose_heading_deg is None and args.propose_speed_kn is None:
        proposal = None
    else:  # what is not proposed stays as it is
        heading = args.propose_heading_deg if args.propose_heading_deg is not None else args.heading_deg
        proposal = (heading % 360.0, args.propose_speed_kn if args.propose_speed_kn is not None else args.speed_kn)
    settings = Settings(config.advisory, config.resonance, config.ship)
    advice = advise(state, settings, proposal)
    print(summary(state, advice))
    if args.json:
        try:
            with open(args.json, "w") as out:
                json.dump(to_json(state, advice), out, indent=2)
        except OSError as error:
            return _fail(f"cannot write {args.json}: {error}")
    if args.plot:
        from roll_monitor.report import polar_plot

        try:
            polar_plot.plot(args.plot, state, advice, settings)
        except OSError as error:
            return _fail(f"cannot write {args.plot}: {error}")
    return 0


def _describe(option: Option) -> str:
    te = (
        "infinite (riding with the waves)"
        if math.isinf(option.encounter_period_s)
        else f"{option.encounter_period_s:.1f} s"
    )
    parts = [
        f"{option.heading_deg:05.1f}° {option.speed_kn:.1f} kn: Te {te}",
        f"synchronous {LEVELS[option.synchronous_level]}",
        f"parametric {LEVELS[option.parametric_level]}",
    ]
    if option.level == OK and not option.safe:
        parts.append("inside the safety margin of a band")
    if option.surf_riding:
        parts.append("SURF-RIDING/BROACHING zone (Circ.1228)")
    if option.path_level > option.level:
        parts.append(f"turn passes through {LEVELS[option.path_level]}")
    return ", ".join(parts)


def summary(state: State, advice: Advice) -> str:
    source = " (prior from GM_ref)" if state.natural_period_source == "prior" else ""
    lines = [
        f"T0 {state.natural_period_s:.1f} s{source}, waves {state.wave_period_s:.1f} s from "
        f"{state.waves_from_deg:03.0f}°",
        f"Now       {LEVELS[advice.current.level]:5s} {_describe(advice.current)}",
    ]
    rec = advice.recommendation
    if rec is None:
        lines.append("Advice    no heading/speed within the limits leaves every band")
    elif rec is advice.current:
        lines.append("Advice    keep heading and speed (outside every band with margin)")
    else:
        lines.append(f"Advice    {_describe(rec)}")
    if advice.proposal is not None:
        verdict = (
            "SAFE"
            if advice.proposal.safe and advice.proposal.path_level == OK
            else ("SAFE once steady, but the turn crosses a band" if advice.proposal.safe else "NOT SAFE")
        )
        lines.append(f"Proposal  {verdict}: {_describe(advice.proposal)}")
    lines += [f"Note      {note}" for note in advice.notes]
    return "\n".join(lines)


def _option_json(option: Option | None) -> dict | None:
    if option is None:
        return None
    return {
        "heading_deg": option.heading_deg,
        "speed_kn": option.speed_kn,
        "encounter_period_s": None if math.isinf(option.encounter_period_s) else option.encounter_period_s,
        "level": option.level,
        "synchronous_level": option.synchronous_level,
        "parametric_level": option.parametric_level,
        "surf_riding": option.surf_riding,
        "safe": option.safe,
        "cost": option.cost,
        "path_level": option.path_level,
    }


def to_json(state: State, advice: Advice) -> dict:
    return {
        "natural_period_s": state.natural_period_s,
        "natural_period_source": state.natural_period_source,
        "damping": state.damping,
        "wave_period_s": state.wave_period_s,
        "waves_from_deg": state.waves_from_deg,
        "current": _option_json(advice.current),
        "recommendation": _option_json(advice.recommendation),
        "proposal": _option_json(advice.proposal),
        "notes": list(advice.notes),
    }
