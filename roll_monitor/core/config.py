"""Parameters: one table of names, defaults, ranges and descriptions.

The same table declares the ROS node's parameters (with descriptors) and validates
the params YAML given to `roll-monitor analyze --params`, so the node and the offline
replay can never disagree on a name, a default or a limit.

The YAML is a ROS 2 parameters file; its top key `/**` applies it to the node in any
namespace (`roll_monitor:` and `/roll_monitor:` are read too)::

    /**:
      ros__parameters:
        ship:
          beam_m: 58.0

Nested keys flatten with dots (`ship.beam_m`), as ROS does.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import yaml

NODE_NAME = "roll_monitor"
ANY_NODE = "/**"  # params-file key matching the node under any name and namespace


class ParameterError(ValueError):
    """A parameter value or file that cannot be used; the message says why."""


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: `default` fixes its type (float, int, bool or str)."""

    name: str
    default: float | int | bool | str
    description: str
    minimum: float | None = None
    maximum: float | None = None
    read_only: bool = False

    def check(self, value):
        """Return `value` converted to this parameter's type, or raise ParameterError."""
        kind = type(self.default)
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            try:
                value = float(value)
            except OverflowError:
                raise ParameterError(f"{self.name}: {str(value)[:12]}… is too large") from None
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            raise ParameterError(
                f"{self.name}: expected {kind.__name__}, got {type(value).__name__} {value!r}")
        if kind in (float, int):
            if not math.isfinite(value):
                raise ParameterError(f"{self.name}: must be a finite number, got {value!r}")
            if self.minimum is not None and value < self.minimum:
                raise ParameterError(f"{self.name}: {value} is below the minimum {self.minimum}")
            if self.maximum is not None and value > self.maximum:
                raise ParameterError(f"{self.name}: {value} is above the maximum {self.maximum}")
        return value


def _specs(*rows) -> dict[str, ParamSpec]:
    return {row[0]: ParamSpec(*row) for row in rows}


# Ship particulars. 0 means "not known" where the description says so.
SHIP = _specs(
    ("ship.beam_m", 0.0, "Moulded beam B at the waterline, m (0 = unknown: no GM estimate).", 0.0, 200.0),
    ("ship.length_m", 0.0, "Waterline length L, m (0 = unknown).", 0.0, 600.0),
    ("ship.draught_m", 0.0, "Mean draught d, m (0 = unknown).", 0.0, 40.0),
    ("ship.rolling_coefficient", 0.0,
     "IMO rolling coefficient C in T0 = 2CB/sqrt(GM) (0 = IMO A.749 formula from B, d, L).", 0.0, 2.0),
    ("ship.gm_reference_m", 0.0,
     "GM from the loading computer, m; calibrates C once and gives the prior T0 (0 = none).", 0.0, 100.0),
    ("ship.gm_minimum_m", 0.15, "GM below which low_gm is raised, m (IS Code minimum 0.15 m).", 0.0, 100.0),
    ("ship.max_speed_kn", 20.0, "Service speed limit for the advisory, kn.", 0.0, 60.0),
)

# Cycle detection and estimation. No default assumes a scale: times are relative to the
# measured period or to the sample interval.
ESTIMATION = _specs(
    ("estimation.min_cycles", 5, "Cycles needed before T0 is reported (IMO: at least 5).", 2, 100),
    ("estimation.window_cycles", 30, "Most recent cycles used for T0 and D.", 3, 200),
    ("estimation.max_gap_s", 0.0,
     "A gap in the samples longer than this restarts the cycle sequence, s "
     "(0 = auto: a tenth of the measured half period, at least 10 sample intervals).", 0.0, 3600.0),
    ("estimation.outlier_sigma", 3.0, "Half periods further than this many robust sigmas are rejected.", 1.0, 10.0),
    ("estimation.reference_amplitude_deg", 5.0, "Roll amplitude at which D is reported, deg.", 0.1, 45.0),
    ("estimation.random_decrement", True, "Use the random decrement signature when roll is forced.", None, None),
)

LIMITS = _specs(
    ("limits.roll_warn_deg", 15.0, "Roll amplitude that raises roll_limit WARN, deg.", 0.5, 90.0),
    ("limits.roll_alarm_deg", 25.0, "Roll amplitude that raises roll_limit ERROR, deg.", 0.5, 90.0),
)

# Waves from a forecast or the officer's estimate (topics override them while fresh).
WAVES = _specs(
    ("waves.period_s", 0.0, "Wave period Tw, s (0 = unknown: the encounter period comes from pitch).", 0.0, 60.0),
    ("waves.from_deg", 0.0, "Direction the waves come from, deg true (used when waves.period_s > 0).", 0.0, 360.0),
)

# Freshness of the slow inputs and the node's own settings (the node declares them all).
INPUTS = _specs(
    ("inputs.timeout_s", 30.0,
     "Speed, heading or wave values older than this are stale and no longer used "
     "(waves: the encounter period then comes from pitch), s.", 0.1, 86400.0),
)
NODE = _specs(
    ("node.imu_timeout_s", 2.0, "No IMU message for longer than this makes the inputs status ERROR, s.",
     0.01, 3600.0),
    ("node.imu_queue_depth", 100, "IMU subscription depth (best effort); deeper rides out bursts and pauses.",
     1, 10000, True),
    ("node.imu_poll_period_s", 0.02, "The node takes the queued IMU messages this often, s "
     "(node.imu_queue_depth must hold a period's worth).", 0.001, 1.0, True),
    ("node.publish_period_s", 1.0, "Period of /diagnostics and the estimate topics, s (1.0 = 1 Hz).",
     0.05, 60.0, True),
    ("node.event_hold_s", 60.0, "A one-off input warning keeps the inputs status at WARN this long, s.",
     0.0, 86400.0),
    ("node.hardware_id", "", "hardware_id of the /diagnostics statuses (empty = the IMU's header.frame_id).",
     None, None),
)

# Input topics (also remappable with ROS remapping; the bag reader uses the same names).
TOPICS = _specs(
    ("topics.imu", "imu/data", "sensor_msgs/Imu input (REP-103 FLU body frame).", None, None, True),
    ("topics.speed", "speed", "geometry_msgs/TwistStamped: speed = |(linear.x, linear.y)|, m/s.", None, None, True),
    ("topics.heading", "heading", "std_msgs/Float64 ship heading, deg true (absent: IMU yaw).", None, None, True),
    ("topics.wave_period", "wave/period", "std_msgs/Float64 wave period, s.", None, None, True),
    ("topics.wave_direction", "wave/direction", "std_msgs/Float64 direction waves come from, deg true.",
     None, None, True),
)

SPECS: dict[str, ParamSpec] = {**SHIP, **ESTIMATION, **LIMITS, **WAVES, **INPUTS, **NODE, **TOPICS}


def register(specs: dict[str, ParamSpec]) -> None:
    """Add a module's parameters (e.g. risk bands) to the one table; names must be new."""
    clash = SPECS.keys() & specs.keys()
    if clash:
        raise ValueError(f"parameters declared twice: {sorted(clash)}")
    SPECS.update(specs)


def defaults() -> dict:
    return {name: spec.default for name, spec in SPECS.items()}


def validate(values: dict, base: dict | None = None) -> dict:
    """Check `values` (flat names) against the table; return `base` (or the defaults) updated.

    Unknown names are an error: a misspelt `ship.beem_m` must not silently fall back to 0.
    """
    result = dict(base if base is not None else defaults())
    for name, value in values.items():
        spec = SPECS.get(name)
        if spec is None:
            raise ParameterError(f"{name}: unknown parameter")
        result[name] = spec.check(value)
    for low, high in (("limits.roll_warn_deg", "limits.roll_alarm_deg"),
                      ("estimation.min_cycles", "estimation.window_cycles")):
        if result[high] < result[low]:
            raise ParameterError(f"{high}: {result[high]:g} is below {low} ({result[low]:g})")
    return result


def flatten(tree: dict, prefix: str = "") -> dict:
    flat = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten(value, name + "."))
        else:
            flat[name] = value
    return flat


def load_yaml(path: str | Path, node_name: str = NODE_NAME) -> dict:
    """Read a ROS 2 params YAML and return validated flat parameters (defaults filled in)."""
    from roll_monitor.io.params_file import read_document as read_params_document
    path = Path(path)
    try:
        document = read_params_document(path)  # bounded, no aliases: roll_monitor.io.params_file
    except FileNotFoundError:
        raise ParameterError(f"{path}: no such params file") from None
    except (OSError, yaml.YAMLError) as error:
        raise ParameterError(f"{path}: cannot read params file: {error}") from None
    if not isinstance(document, dict):
        raise ParameterError(f"{path}: not a ROS parameters file (expected '{ANY_NODE}: ros__parameters:')")
    section = document.get(ANY_NODE, document.get(node_name, document.get(f"/{node_name}")))
    if not isinstance(section, dict) or not isinstance(section.get("ros__parameters"), dict):
        raise ParameterError(f"{path}: no '{ANY_NODE}:' (or '{node_name}:') section with 'ros__parameters:'")
    flat = flatten(section["ros__parameters"])
    flat.pop("use_sim_time", None)  # a ROS built-in, meaningful only to the node
    try:
        return validate(flat)
    except ParameterError as error:
        raise ParameterError(f"{path}: {error}") from None
