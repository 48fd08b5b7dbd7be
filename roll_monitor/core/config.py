"""Typed configuration: one frozen dataclass per engine component, and the parameter table from them.

Each component (ship, imu, estimation, limits, waves, inputs, resonance, onset, advisory) has a frozen
dataclass whose fields carry their unit in the name (`_m`, `_s`, `_deg`, `_kn`; SI views such as
`reference_amplitude_rad` are properties) and, in the field metadata, the description and range.
The flat parameter table (`SPECS`: names `section.field`, defaults, descriptions, ranges) is
derived from those classes; the ROS node declares its parameters from it (with descriptors) and
`roll-monitor analyze --params` validates the same YAML with it, so the node and the offline
replay never disagree on a name, a default or a limit. The node's own settings (`node.*`,
`topics.*`) live with the node (roll_monitor.ros.node_config); this table only knows their
sections so that one params file serves both.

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
from dataclasses import dataclass, fields
from typing import Any, ClassVar
from pathlib import Path

import yaml

from roll_monitor.core import params_file
from roll_monitor.core.param_table import ParameterError as ParameterError
from roll_monitor.core.param_table import ParamSpec as ParamSpec
from roll_monitor.core.param_table import Section as Section
from roll_monitor.core.param_table import param as param

NODE_NAME = "roll_monitor"
ANY_NODE = "/**"  # params-file key matching the node under any name and namespace


@dataclass(frozen=True)
class ShipConfig(Section):
    """Ship particulars. 0 means "not known" where the description says so."""

    SECTION: ClassVar[str] = "ship"
    beam_m: float = param(0.0, "Moulded beam B at the waterline, m (0 = unknown: no GM estimate).", 0.0, 200.0)
    length_m: float = param(0.0, "Waterline length L, m (0 = unknown).", 0.0, 600.0)
    draught_m: float = param(0.0, "Mean draught d, m (0 = unknown).", 0.0, 40.0)
    rolling_coefficient: float = param(
        0.0, "IMO rolling coefficient C in T0 = 2CB/sqrt(GM) (0 = IMO A.749 formula from B, d, L).", 0.0, 2.0
    )
    rolling_coefficient_relative_std: float = param(
        0.09,
        "1-sigma uncertainty of a given ship.rolling_coefficient, as a fraction of C. 0.09: C ~ k/B "
        "changes with the loading; IMO A.749(18) Annex 3 observes f = 2C of 0.88 (ballast) to 0.73 "
        "(loaded) on the same coasters, +-9 % about their mean (docs/method.md, Uncertainty of GM).",
        0.0,
        1.0,
    )
    formula_coefficient_relative_std: float = param(
        0.25,
        "1-sigma uncertainty of the A.749 formula C (used when ship.rolling_coefficient is 0), as a "
        "fraction of C. 0.25: no scatter is published with the formula; it is -31 % on the KVLCC2 tanker, "
        "-8.5 % on a cruise ship (RMS 0.23, rounded up; docs/method.md).",
        0.0,
        1.0,
    )
    gm_reference_m: float = param(
        0.0, "GM from the loading computer, m; calibrates C once and gives the prior T0 (0 = none).", 0.0, 100.0
    )
    gm_minimum_m: float = param(0.15, "GM below which low_gm is raised, m (IS Code minimum 0.15 m).", 0.0, 100.0)
    max_speed_kn: float = param(20.0, "Service speed limit for the advisory, kn.", 0.0, 60.0)


@dataclass(frozen=True)
class ImuConfig(Section):
    """The IMU's mounting on the ship (roll_monitor.core.estimation.mounting) and its check against
    gravity at start-up."""

    SECTION: ClassVar[str] = "imu"
    mount_roll_deg: float = param(
        0.0,
        "Roll of the IMU frame in the ship's body frame (REP-103 FLU), deg: intrinsic Z-Y-X with "
        "mount_pitch_deg and mount_yaw_deg; 180 = mounted upside down.",
        -180.0,
        180.0,
        True,
    )
    mount_pitch_deg: float = param(0.0, "Pitch of the IMU frame in the ship's body frame, deg.", -90.0, 90.0, True)
    mount_yaw_deg: float = param(
        0.0,
        "Yaw of the IMU frame in the ship's body frame, deg (90 = the IMU's x axis points to port).",
        -180.0,
        180.0,
        True,
    )
    gravity_check_s: float = param(
        60.0,
        "The mean specific force over the first this many seconds of accelerometer data is checked "
        "against the mounting, s (several roll periods: the ship's own accelerations average out).",
        0.1,
        3600.0,
    )
    gravity_tolerance_deg: float = param(
        15.0,
        "Mean gravity further than this from the body's up axis (after the mounting) means the "
        "mounting is wrong: inputs WARN, deg (a permanent heel or trim beyond it too).",
        1.0,
        90.0,
    )

    @property
    def gravity_tolerance_rad(self) -> float:
        return math.radians(self.gravity_tolerance_deg)


@dataclass(frozen=True)
class EstimationConfig(Section):
    """Cycle detection and estimation. No default assumes a scale: times are relative to the
    measured period or to the sample interval."""

    SECTION: ClassVar[str] = "estimation"
    min_cycles: int = param(5, "Cycles needed before T0 is reported (IMO: at least 5).", 2, 100)
    window_cycles: int = param(30, "Most recent cycles used for T0 and D.", 3, 200)
    max_gap_s: float = param(
        0.0,
        "A gap in the samples longer than this restarts the cycle sequence, s "
        "(0 = auto: a tenth of the measured half period, at least 10 sample intervals).",
        0.0,
        3600.0,
    )
    outlier_sigma: float = param(3.0, "Half periods further than this many robust sigmas are rejected.", 1.0, 10.0)
    reference_amplitude_deg: float = param(5.0, "Roll amplitude at which D is reported, deg.", 0.1, 45.0)
    random_decrement: bool = param(
        False,
        "Also use the random decrement signature when roll is forced (off: in a narrow sea near T0 it "
        "repeats the waves' period; the seaway estimator separates the two).",
    )

    @property
    def reference_amplitude_rad(self) -> float:
        return math.radians(self.reference_amplitude_deg)


@dataclass(frozen=True)
class LimitsConfig(Section):
    SECTION: ClassVar[str] = "limits"
    roll_warn_deg: float = param(15.0, "Roll amplitude that raises roll_limit WARN, deg.", 0.5, 90.0)
    roll_alarm_deg: float = param(25.0, "Roll amplitude that raises roll_limit ERROR, deg.", 0.5, 90.0)


@dataclass(frozen=True)
class WavesConfig(Section):
    """Waves from a forecast or the officer's estimate (topics override them while fresh)."""

    SECTION: ClassVar[str] = "waves"
    period_s: float = param(0.0, "Wave period Tw, s (0 = unknown: the encounter period comes from pitch).", 0.0, 60.0)
    from_deg: float = param(0.0, "Direction the waves come from, deg true (used when waves.period_s > 0).", 0.0, 360.0)


@dataclass(frozen=True)
class InputsConfig(Section):
    """Freshness of the slow inputs (speed, heading, waves)."""

    SECTION: ClassVar[str] = "inputs"
    timeout_s: float = param(
        30.0,
        "Speed, heading or wave values older than this are stale and no longer used "
        "(waves: the encounter period then comes from pitch), s.",
        0.1,
        86400.0,
    )


@dataclass(frozen=True)
class ResonanceConfig(Section):
    """Resonance risk bands (roll_monitor.core.risk.resonance). Circ.1228 gives no numerical band
    widths: the defaults are this project's choices, each justified in its description."""

    SECTION: ClassVar[str] = "resonance"
    synchronous_warn_band: float = param(
        0.25,
        "Synchronous WARN half-width on |Te/T0 - 1|. At Te/T0 = 1.25 the undamped "
        "magnification 1/|1 - (T0/Te)^2| is 2.8, at 0.75 it is 1.3 (the magnification factor, "
        "Taylan 2010, Roll Motion of Ships).",
        0.0,
        2.0,
    )
    synchronous_alarm_band: float = param(
        0.10,
        "Synchronous ERROR half-width on |Te/T0 - 1|: undamped magnification >= 4.3 (4.3 at "
        "Te/T0 = 0.9, 5.8 at 1.1), the near-resonant peak of the magnification curve.",
        0.0,
        2.0,
    )
    parametric_warn_band: float = param(
        0.20,
        "Parametric principal zone WARN half-width on |2 Te/T0 - 1| (Te in 0.4..0.6 T0): "
        "twice the common 0.9..1.1 screening band, to warn before the zone is entered.",
        0.0,
        2.0,
    )
    parametric_alarm_band: float = param(
        0.10,
        "Parametric principal zone ERROR half-width on |2 Te/T0 - 1|: the 0.9..1.1 screening "
        "band used with Circ.1228 §4.2.3.2 (widened to the Mathieu band when that is wider).",
        0.0,
        2.0,
    )
    second_zone_warn_band: float = param(
        0.10,
        "Parametric second zone (Te ~ T0) WARN half-width on |Te/T0 - 1|; the second Mathieu "
        "zone is narrower than the first (width ~ h^2 instead of h).",
        0.0,
        2.0,
    )
    second_zone_alarm_band: float = param(0.05, "Parametric second zone ERROR half-width on |Te/T0 - 1|.", 0.0, 2.0)
    gm_variation_fraction: float = param(
        0.3,
        "h: amplitude of the GM variation in waves as a fraction of GM, for the damped-Mathieu "
        "danger band (order 0.2..0.6 for container ships in steep waves of length ~L; set it "
        "per ship from GM on crest and trough).",
        0.0,
        2.0,
    )
    parametric_sector_deg: float = param(
        60.0,
        "Parametric roll is assessed when the waves come within this angle of the bow or of the "
        "stern (Circ.1228 names head, bow, quartering and following seas; 60 deg includes "
        "bow and quartering seas at 45 deg).",
        0.0,
        90.0,
    )
    wavelength_ratio_min: float = param(
        0.8,
        "Below this wave length / ship length the parametric level is capped at WARN "
        "(Circ.1228 §4.2.2.1 uses lambda > 0.8 L; λ ~ L is the worst case).",
        0.0,
        10.0,
    )
    wavelength_ratio_max: float = param(
        2.0,
        "Above this wave length / ship length the parametric level is capped at WARN "
        "(very long waves vary GM little over the hull).",
        0.0,
        10.0,
    )
    hysteresis: float = param(
        0.2, "A level clears only outside half-width * (1 + this): no flapping on a band edge.", 0.0, 5.0
    )
    hold_periods: float = param(
        3.0,
        "A lower level must hold this many natural periods T0 before it is reported (minimum hold time; scale-free).",
        0.0,
        100.0,
    )
    encounter_tolerance: float = param(
        0.3,
        "Te from the wave input and Te from pitch disagree when they differ by more than this "
        "fraction. In irregular seas pitch gives a zero-crossing period, which for a JONSWAP "
        "sea is about 0.75-0.8 of the peak period a forecast gives, hence 0.3.",
        0.0,
        5.0,
    )

    @property
    def parametric_sector_rad(self) -> float:
        return math.radians(self.parametric_sector_deg)


@dataclass(frozen=True)
class OnsetConfig(Section):
    """Parametric roll onset detection (roll_monitor.core.risk.onset); `resonance.*` names."""

    SECTION: ClassVar[str] = "resonance"
    onset_window_half_cycles: int = param(
        6,
        "Roll half-cycles examined for steady growth (6 = three cycles; parametric roll can "
        "grow from 4 to 26 deg in about two cycles, so the window must stay short).",
        4,
        40,
    )
    onset_period_tolerance: float = param(
        0.15,
        "Each roll cycle (two successive half cycles) must be within this fraction of 2 Te; "
        "covers the scatter of zero-crossing periods and of Te from pitch.",
        0.0,
        1.0,
    )
    onset_min_growth_per_cycle: float = param(
        1.10,
        "Minimum amplitude growth factor per roll cycle (1.10: apparent damping D <= -0.015; "
        "Mathieu with h = 0.3, D = 0.03 grows by 1.33 per cycle).",
        1.0,
        10.0,
    )
    onset_min_amplitude_deg: float = param(
        0.5, "Growth below this roll amplitude is ignored as sensor noise, deg.", 0.0, 45.0
    )
    onset_min_coupling: float = param(
        0.9,
        "Minimum roll^2-pitch correlation when pitch is given (damped Mathieu: 0.96..1.0 from the "
        "first cycles; independent irregular roll and pitch: rarely above 0.9 over 8 Te).",
        0.0,
        1.0,
    )
    coupling_window_periods: float = param(
        8.0, "Length of the roll^2-pitch correlation window, in encounter periods Te.", 2.0, 100.0
    )

    @property
    def onset_min_amplitude_rad(self) -> float:
        return math.radians(self.onset_min_amplitude_deg)


@dataclass(frozen=True)
class AdvisoryConfig(Section):
    """Speed and heading advice (roll_monitor.core.risk.advisory)."""

    SECTION: ClassVar[str] = "advisory"
    heading_step_deg: float = param(5.0, "Heading grid step, deg (a helmsman's practical unit).", 0.5, 45.0)
    speed_step_kn: float = param(0.5, "Speed grid step, kn.", 0.05, 10.0)
    min_speed_kn: float = param(
        3.0, "Lowest speed the advisory proposes, kn (keep steerage way; set per ship).", 0.0, 60.0
    )
    max_heading_change_deg: float = param(90.0, "Largest course alteration the advisory proposes, deg.", 0.0, 180.0)
    margin: float = param(
        0.05,
        "Added to every band half-width when judging a recommendation safe (a 5 % error in T0 or "
        "Te, the MSC.363(92) inclinometer period accuracy, must not put it back in a band); also "
        "lowers the surf-riding speed limit by this fraction.",
        0.0,
        1.0,
    )
    heading_cost_deg: float = param(
        10.0,
        "Course alteration that costs as much as advisory.speed_cost_kn of speed change, deg (design choice).",
        0.1,
        360.0,
    )
    speed_cost_kn: float = param(2.0, "Speed change that costs 1, kn (design choice).", 0.01, 60.0)
    surf_riding_factor: float = param(
        1.8, "k in the surf-riding limit V > k sqrt(L) / cos(180 - alpha), kn, m (MSC.1/Circ.1228 §4.2.1).", 0.0, 10.0
    )


@dataclass(frozen=True)
class SeawaySettings(Section):
    """The seaway estimator of T0 and D (docs/seaway.md): whether it runs, its window and how often
    (the estimator's own constants are roll_monitor.core.estimation.seaway.SeawayConfig)."""

    SECTION: ClassVar[str] = "seaway"
    enabled: bool = param(
        True,
        "Estimate T0 and D from roll in a seaway over a sliding window: the frequency response of "
        "roll against heave and pitch, and the ratio of its spectrum to theirs (docs/seaway.md).",
    )
    window_s: float = param(
        1800.0,
        "Roll history the seaway estimator analyses, s (30 min: 60 periods "
        "of a ship of T0 = 30 s; an estimate needs 60 % of it).",
        600.0,
        7200.0,
    )
    update_period_s: float = param(300.0, "A new seaway estimate after this much new roll, s.", 10.0, 3600.0)
    analysis_rate_hz: float = param(
        4.0,
        "Rate of the bins the seaway window averages the IMU into, Hz: at most the IMU's rate (a "
        "slower IMU leaves bins empty), at least 1 (the noise floors are read above 0.75 of the bins' "
        "Nyquist frequency, which must lie above the sea).",
        1.0,
        10.0,
    )


COMPONENTS = (
    ShipConfig,
    ImuConfig,
    EstimationConfig,
    SeawaySettings,
    LimitsConfig,
    WavesConfig,
    InputsConfig,
    ResonanceConfig,
    OnsetConfig,
    AdvisoryConfig,
)
SPECS: dict[str, ParamSpec] = {name: spec for component in COMPONENTS for name, spec in component.specs().items()}
# Params-file sections that belong to the ROS node (roll_monitor.ros.node_config), not to the engine.
NODE_SECTIONS = ("node", "topics")


@dataclass(frozen=True)
class EngineConfig:
    """Every component's config: what RollMonitor runs with."""

    ship: ShipConfig = ShipConfig()
    imu: ImuConfig = ImuConfig()
    estimation: EstimationConfig = EstimationConfig()
    seaway: SeawaySettings = SeawaySettings()
    limits: LimitsConfig = LimitsConfig()
    waves: WavesConfig = WavesConfig()
    inputs: InputsConfig = InputsConfig()
    resonance: ResonanceConfig = ResonanceConfig()
    onset: OnsetConfig = OnsetConfig()
    advisory: AdvisoryConfig = AdvisoryConfig()

    @classmethod
    def from_flat(cls, values: dict) -> EngineConfig:
        """From validated flat parameters (`validate` first: this checks no range)."""
        sections = {}
        for f in fields(cls):
            default = f.default
            if not isinstance(default, Section):
                raise TypeError(f"EngineConfig.{f.name}: not a component config")
            sections[f.name] = type(default).from_flat(values)
        return cls(**sections)


def defaults() -> dict:
    return {name: spec.default for name, spec in SPECS.items()}


def validate(values: dict, base: dict | None = None, specs: dict[str, ParamSpec] | None = None) -> dict:
    """Check `values` (flat names) against the table; return `base` (or the defaults) updated.

    Unknown names are an error: a misspelt `ship.beem_m` must not silently fall back to 0.
    `specs` replaces the engine table (the node validates its own `node.*` and `topics.*` so).
    """
    table = SPECS if specs is None else specs
    result = dict(base if base is not None else {name: spec.default for name, spec in table.items()})
    for name, value in values.items():
        spec = table.get(name)
        if spec is None:
            raise ParameterError(f"{name}: unknown parameter")
        result[name] = spec.check(value)
    for low, high in (
        ("limits.roll_warn_deg", "limits.roll_alarm_deg"),
        ("estimation.min_cycles", "estimation.window_cycles"),
    ):
        if high in result and low in result and result[high] < result[low]:
            raise ParameterError(f"{high}: {result[high]:g} is below {low} ({result[low]:g})")
    return result


def split_node_settings(flat: dict) -> tuple[dict, dict]:
    """(engine names, node names) of flat parameters: `node.*` and `topics.*` go to the node."""
    engine: dict[str, Any] = {}
    node: dict[str, Any] = {}
    for name, value in flat.items():
        (node if name.split(".", 1)[0] in NODE_SECTIONS else engine)[name] = value
    return engine, node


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
    """Read a ROS 2 params YAML and return the validated flat engine parameters (defaults filled in)."""
    return load_file(path, node_name=node_name)[0]


def load_file(
    path: str | Path, node_specs: dict[str, ParamSpec] | None = None, node_name: str = NODE_NAME
) -> tuple[dict, dict]:
    """Read a ROS 2 params YAML: (engine parameters, node settings), validated, defaults filled in.

    The node's own `node.*` and `topics.*` names are checked against `node_specs` when given
    (roll_monitor.ros.node_config.NODE_SPECS: analyze refuses a file the node would refuse);
    without it they are returned unchecked.
    """
    path = Path(path)
    try:
        document = params_file.read_document(path)  # bounded, no aliases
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
    engine, node = split_node_settings(flat)
    try:
        return validate(engine), node if node_specs is None else validate(node, specs=node_specs)
    except ParameterError as error:
        raise ParameterError(f"{path}: {error}") from None
