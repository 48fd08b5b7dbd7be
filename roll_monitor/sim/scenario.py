"""Scenarios of the roll simulator (`roll_monitor.sim.simulate`): the table of keys with their
defaults and meaning, the bundled scenario files, and their validation and overrides."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import yaml

from roll_monitor.core import config as rm_params

SCENARIO_DIR = Path(__file__).with_name("scenarios")


class ScenarioError(ValueError):
    """A scenario that cannot be simulated; the message says which key and why."""


# name: (default, description). The default fixes the type (a float also accepts an int).
KEYS: dict[str, tuple] = {
    "name": ("", "Scenario name (the file stem when loaded by name)."),
    "description": ("", "What the scenario shows."),
    "duration_s": (300.0, "Simulated time, s."),
    "start_time_s": (1_700_000_000.0, "Epoch time of the first sample, s."),
    "seed": (1, "Random seed for noise, dropped samples and wave phases."),
    "ship.length_m": (100.0, "Waterline length L, m."),
    "ship.beam_m": (16.0, "Beam B, m."),
    "ship.draught_m": (6.0, "Mean draught d, m."),
    "ship.gm_m": (1.5, "True metacentric height GM, m (ignored if ship.natural_period_s > 0)."),
    "ship.natural_period_s": (0.0, "True undamped T0, s (0 = 2CB/sqrt(GM)); sets GM = (2CB/T0)^2."),
    "ship.rolling_coefficient": (0.0, "True IMO C in T0 = 2CB/sqrt(GM) (0 = the A.749 formula)."),
    "ship.zeta": (0.03, "Linear damping ratio D1 = zeta."),
    "ship.b2_per_rad": (0.0, "Quadratic damping b2 (term b2*phi'|phi'| per unit inertia), 1/rad."),
    "ship.c3_per_rad2": (0.0, "Cubic restoring: GZ = GM (phi + c3 phi^3), 1/rad^2."),
    "ship.max_speed_kn": (20.0, "Service speed written to the params file, kn."),
    "voyage.speed_kn": (0.0, "Speed through the water, kn."),
    "voyage.heading_deg": (0.0, "Compass heading, deg true."),
    "waves.kind": ("none", "none, regular or irregular (JONSWAP)."),
    "waves.mu_deg": (90.0, "Encounter angle mu: 0 following, 90 beam, 180 head (ITTC convention)."),
    "waves.period_s": (10.0, "Wave period Tw (regular) or peak period Tp (irregular), s."),
    "waves.height_m": (2.0, "Wave height H (regular) or significant height Hs (irregular), m."),
    "waves.gamma": (3.3, "JONSWAP peak enhancement factor."),
    "waves.components": (200, "Number of JONSWAP components (random frequencies in equal bins)."),
    "waves.slope_coefficient": (1.0, "Effective wave slope coefficient r of the roll moment."),
    "waves.parametric_h": (0.0, "GM variation fraction h (regular: amplitude; irregular: at eta = Hs/2)."),
    "waves.parametric_phase_deg": (0.0, "Phase eps of the GM variation and of the regular wave, deg."),
    "waves.pitch_gain": (1.0, "Pitch amplitude per unit wave slope along the ship."),
    "initial.roll_deg": (0.0, "Initial heel (decay tests), deg."),
    "initial.roll_rate_deg_s": (0.0, "Initial roll rate, deg/s."),
    "sensors.rate_hz": (20.0, "IMU sample rate, Hz."),
    "sensors.roll_noise_deg": (0.0, "White noise on the measured roll and pitch, deg (std)."),
    "sensors.list_deg": (0.0, "Static list: the ship rolls about this heel, deg."),
    "sensors.gyro_bias_deg_s": (0.0, "Gyro bias on the roll rate (x), deg/s."),
    "sensors.gyro_noise_deg_s": (0.0, "White noise on each gyro axis, deg/s (std)."),
    "sensors.dropped_fraction": (0.0, "Fraction of IMU samples dropped (exact count, random places)."),
    "sensors.jitter_s": (0.0, "IMU stamp jitter, s (std, clipped to 0.45 sample intervals)."),
    "sensors.orientation": (True, "Publish the orientation (false: covariance[0] = -1, gyro + gravity only)."),
    "sensors.speed": (True, "Publish speed at 1 Hz."),
    "sensors.heading": (True, "Publish heading at 1 Hz."),
    "sensors.waves": (False, "Publish wave period and direction at 1 Hz."),
    "sensors.speed_noise_kn": (0.0, "White noise on the published speed, kn."),
    "sensors.heading_noise_deg": (0.0, "White noise on the published heading, deg."),
    "params.rolling_coefficient": (False, "Write the true C to the params (else 0: A.749 formula)."),
    "params.gm_reference": (False, "Write the true GM as ship.gm_reference_m."),
    "params.waves": (False, "Write waves.period_s and waves.from_deg to the params."),
}
WAVE_KINDS = ("none", "regular", "irregular")


# ---------------------------------------------------------------- scenarios


def _nest(flat: dict) -> dict:
    tree: dict = {}
    for name, value in flat.items():
        node = tree
        *parents, leaf = name.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return tree


def _check_value(name: str, value):
    default = KEYS[name][0]
    kind = type(default)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise ScenarioError(f"{name}: expected {kind.__name__}, got {value!r}")
    if kind is float and not math.isfinite(value):
        raise ScenarioError(f"{name}: must be finite, got {value!r}")
    return value


def resolve(scenario: dict) -> dict:
    """Return the flat, typed, defaults-filled scenario, or raise ScenarioError."""
    if not isinstance(scenario, dict):
        raise ScenarioError("a scenario is a mapping of keys (see simulate.KEYS)")
    flat = {name: spec[0] for name, spec in KEYS.items()}
    for name, value in rm_params.flatten(scenario).items():
        if name not in KEYS:
            raise ScenarioError(f"{name}: unknown scenario key")
        flat[name] = _check_value(name, value)
    positive = ("duration_s", "ship.length_m", "ship.beam_m", "ship.draught_m", "sensors.rate_hz")
    for name in positive:
        if flat[name] <= 0:
            raise ScenarioError(f"{name}: must be > 0, got {flat[name]}")
    if flat["ship.natural_period_s"] <= 0 and flat["ship.gm_m"] <= 0:
        raise ScenarioError("ship.gm_m: must be > 0 (or give ship.natural_period_s)")
    if not 0 <= flat["ship.zeta"] < 1:
        raise ScenarioError(f"ship.zeta: must be in [0, 1), got {flat['ship.zeta']}")
    if flat["waves.kind"] not in WAVE_KINDS:
        raise ScenarioError(f"waves.kind: must be one of {WAVE_KINDS}, got {flat['waves.kind']!r}")
    if flat["waves.kind"] != "none" and (flat["waves.period_s"] <= 0 or flat["waves.height_m"] < 0):
        raise ScenarioError("waves.period_s must be > 0 and waves.height_m >= 0")
    if not 0 <= flat["sensors.dropped_fraction"] < 1:
        raise ScenarioError("sensors.dropped_fraction: must be in [0, 1)")
    if flat["waves.components"] < 1:
        raise ScenarioError("waves.components: must be >= 1")
    for name in (
        "ship.b2_per_rad",
        "sensors.roll_noise_deg",
        "sensors.gyro_noise_deg_s",
        "sensors.jitter_s",
        "sensors.speed_noise_kn",
        "sensors.heading_noise_deg",
        "voyage.speed_kn",
    ):
        if flat[name] < 0:
            raise ScenarioError(f"{name}: must be >= 0, got {flat[name]}")
    return flat


def bundled() -> list[str]:
    """Names of the scenarios shipped in roll_monitor/scenarios."""
    return sorted(path.stem for path in SCENARIO_DIR.glob("*.yaml"))


def load_scenario(name_or_path) -> dict:
    """Load a bundled scenario by name, or a scenario YAML by path; checked, defaults not filled."""
    path = Path(name_or_path)
    if not path.suffix and not path.exists():
        path = SCENARIO_DIR / f"{name_or_path}.yaml"
    if not path.is_file():
        raise ScenarioError(f"{name_or_path}: no such scenario (bundled: {', '.join(bundled())})")
    try:
        scenario = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ScenarioError(f"{path}: cannot read scenario: {error}") from None
    if not isinstance(scenario, dict):
        raise ScenarioError(f"{path}: a scenario file is a mapping of keys")
    scenario.setdefault("name", path.stem)
    resolve(scenario)
    return scenario


def apply_overrides(scenario: dict, assignments) -> dict:
    """Return a copy of `scenario` with each "key.sub=value" applied (value parsed as YAML)."""
    flat = rm_params.flatten(copy.deepcopy(scenario))
    for item in assignments:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ScenarioError(f"{item!r}: expected key=value")
        if name not in KEYS:
            raise ScenarioError(f"{name}: unknown scenario key")
        try:
            value = yaml.safe_load(text) if text.strip() else ""
        except yaml.YAMLError:
            value = text
        if isinstance(KEYS[name][0], str) and not isinstance(value, str):
            value = text.strip()
        flat[name] = _check_value(name, value)
    result = _nest(flat)
    resolve(result)
    return result
