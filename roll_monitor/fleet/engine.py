"""The fleet's one door into the engine: `replay_voyage`.

Every name the fleet uses from `roll_monitor.core` and `roll_monitor.io` is imported in this one
function, so a change of those APIs is mended here and nowhere else in `roll_monitor.fleet`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class VoyageError(Exception):
    """A voyage that cannot be analysed at all (a file that is not MCAP, a bad params file); the
    message is one line that names the file and says why."""


@dataclass(frozen=True)
class EngineOutput:
    """What one replay gives the fleet.

    `result` is the analyze JSON (`roll_monitor.io.replay.to_json`); `parameters` the validated flat
    parameters the engine ran with; `start_s` the epoch stamp of the voyage's first message (None if
    no message was read); `history` the estimate after every roll half cycle as equal-length arrays
    (times in epoch s, angles in rad): t_start_s, t_end_s, amplitude_rad, natural_period_s,
    natural_period_std_s, gm_m, gm_std_m, encounter_period_s, D (NaN = no estimate) and
    period_source (str); `reference_period_s` the T0 that the loading computer's GM implies,
    2 C B / √GM_ref (IMO A.749(18)) with the given or A.749 formula C, None without GM_ref or C."""

    result: dict
    parameters: dict
    start_s: float | None
    history: dict
    reference_period_s: float | None


def _nan(value) -> float:
    return np.nan if value is None else float(value)


def replay_voyage(paths: list[str], params_path: str | None) -> EngineOutput:
    """Replay one voyage (its bags in order, one engine) with the ship's params file (None = the
    engine's defaults: no ship particulars, so no GM), on the topics that file names."""
    from roll_monitor.core import config
    from roll_monitor.core.estimation.stability import RollingCoefficient
    from roll_monitor.core.monitor import RollMonitor
    from roll_monitor.io.mcap_reader import BagError, resolve_topics
    from roll_monitor.io.replay import replay, to_json
    from roll_monitor.ros.node_config import NODE_SPECS, TopicsConfig  # ROS-free: the node's topic names

    try:
        parameters, node_settings = (
            config.load_file(params_path, NODE_SPECS)
            if params_path
            else (config.defaults(), config.validate({}, specs=NODE_SPECS))
        )
        topics = resolve_topics({key.split(".", 1)[1]: node_settings[key] for key in TopicsConfig.specs()})
        engine = RollMonitor(parameters, keep_history=True)
        outcome = replay(list(paths), parameters, topics=topics, engine=engine)
    except (config.ParameterError, BagError) as error:
        raise VoyageError(str(error)) from None
    points = engine.history
    history = {
        "t_start_s": np.array([p.half_cycle.t_start for p in points], float),
        "t_end_s": np.array([p.half_cycle.t_end for p in points], float),
        "amplitude_rad": np.array([p.half_cycle.amplitude for p in points], float),
        "natural_period_s": np.array([_nan(p.natural_period_s) for p in points], float),
        "natural_period_std_s": np.array([_nan(p.natural_period_std_s) for p in points], float),
        "gm_m": np.array([_nan(p.gm_m) for p in points], float),
        "gm_std_m": np.array([_nan(p.gm_std_m) for p in points], float),
        "encounter_period_s": np.array([_nan(p.encounter_period_s) for p in points], float),
        "D": np.array([np.nan if p.damping is None else p.damping.D for p in points], float),
        "period_source": [p.period_source for p in points],
    }
    # C before any calibration from a measured T0
    reference = RollingCoefficient(config.EngineConfig.from_flat(parameters).ship).prior_period()
    return EngineOutput(to_json(outcome), parameters, outcome.start_s, history, reference)
