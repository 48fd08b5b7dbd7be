"""Seaway voyage scenarios for `roll-monitor simulate`: a YAML file of legs for `sim.seaway`.

A voyage scenario is told from the roll scenarios (`sim.scenario`) by its `legs` key::

    description: two hours at 5 kn, GM 10 % down after the first
    seed: 21
    heading_deg: 30.0            # true course (the bag's /heading)
    ship: {beam_m: 16.0, length_m: 90.0, zeta: 0.03, b2_per_rad: 0.1}
    sensors: {rate_hz: 5.0, heave: true, accel_noise_m_s2: 0.02, accel_bias_m_s2: 0.05}
    legs:
      - duration_s: 3600.0
        natural_period_s: 10.0   # or gm_m: T0 = 2 C B / √GM (IMO A.749)
        speed_kn: 5.0
        roll_deg: 2.0            # optional: the seas scaled to this roll σ (stochastic linearisation)
        waves:                   # any number of systems: JONSWAP (gamma 1 = Pierson–Moskowitz)
          - {hs_m: 1.0, tp_s: 11.0, gamma: 3.3, mu_deg: 110.0, spreading_s: 2.0}

Keys of ship, sensors and each wave system are the fields of `Ship`, `Sensors` and `WaveSystem`;
angles in degrees and speeds in knots, as named. The truth file lists every leg's T0, GM and
equivalent damping at its roll level.
"""

from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

import yaml

from roll_monitor.sim.scenario import ScenarioError
from roll_monitor.sim.seaway import Leg, Sensors, Ship, WaveSystem, scale_to_roll, simulate_voyage

VOYAGE_DIR = Path(__file__).with_name("voyages")
LEG_KEYS = ("duration_s", "natural_period_s", "gm_m", "speed_kn", "roll_deg", "waves")
TOP_KEYS = ("name", "description", "seed", "heading_deg", "ship", "sensors", "legs")


def bundled() -> list[str]:
    """Names of the voyage scenarios shipped in roll_monitor/sim/voyages."""
    return sorted(path.stem for path in VOYAGE_DIR.glob("*.yaml"))


def is_voyage(name_or_path) -> bool:
    """True when the scenario (a bundled voyage's name, or a file) is a seaway voyage (has `legs`)."""
    path = _path(name_or_path)
    try:
        data = yaml.safe_load(path.read_text()) if path.is_file() else None
    except (OSError, yaml.YAMLError):
        return False
    return isinstance(data, dict) and "legs" in data


def _path(name_or_path) -> Path:
    path = Path(name_or_path)
    return VOYAGE_DIR / f"{name_or_path}.yaml" if not path.suffix and not path.exists() else path


def load(name_or_path) -> dict:
    """The voyage scenario as a mapping, checked (ScenarioError says what is wrong)."""
    path = _path(name_or_path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ScenarioError(f"{path}: cannot read scenario: {error}") from None
    if not isinstance(data, dict) or not isinstance(data.get("legs"), list) or not data["legs"]:
        raise ScenarioError(f"{path}: a voyage scenario has a non-empty list of legs")
    for key in data:
        if key not in TOP_KEYS:
            raise ScenarioError(f"{key}: unknown voyage scenario key (known: {', '.join(TOP_KEYS)})")
    data.setdefault("name", path.stem)
    build(data)  # every value checked before anything is simulated
    return data


def _dataclass(cls, values, where):
    if values is None:
        return cls()
    if not isinstance(values, dict):
        raise ScenarioError(f"{where}: a mapping of {', '.join(f.name for f in fields(cls))}")
    known = {f.name: f for f in fields(cls)}
    for key, value in values.items():
        if key not in known:
            raise ScenarioError(f"{where}.{key}: unknown key (known: {', '.join(known)})")
        if isinstance(value, bool) != (known[key].type in ("bool", bool)) or not isinstance(value, (int, float)):
            raise ScenarioError(f"{where}.{key}: expected a {'true/false' if known[key].type == 'bool' else 'number'}")
    try:
        return cls(**values)
    except TypeError as error:
        raise ScenarioError(f"{where}: {error}") from None


def build(data: dict) -> tuple[list[Leg], Ship, Sensors]:
    """(legs, ship, sensors) from a voyage scenario mapping."""
    ship = _dataclass(Ship, data.get("ship"), "ship")
    sensors = _dataclass(Sensors, data.get("sensors"), "sensors")
    if ship.beam_m <= 0 or ship.length_m <= 0 or not 0 <= ship.zeta < 1 or sensors.rate_hz <= 0:
        raise ScenarioError("ship.beam_m, ship.length_m and sensors.rate_hz must be > 0, ship.zeta in [0, 1)")
    legs = []
    for k, raw in enumerate(data["legs"]):
        where = f"legs[{k}]"
        if not isinstance(raw, dict):
            raise ScenarioError(f"{where}: a mapping of {', '.join(LEG_KEYS)}")
        for key in raw:
            if key not in LEG_KEYS:
                raise ScenarioError(f"{where}.{key}: unknown key (known: {', '.join(LEG_KEYS)})")
        waves = raw.get("waves")
        if not isinstance(waves, list) or not waves:
            raise ScenarioError(f"{where}.waves: a non-empty list of wave systems")
        systems = tuple(_dataclass(WaveSystem, w, f"{where}.waves[{j}]") for j, w in enumerate(waves))
        if any(s.hs_m < 0 or s.tp_s <= 0 or s.gamma < 1 or s.components < 1 for s in systems):
            raise ScenarioError(f"{where}.waves: hs_m >= 0, tp_s > 0, gamma >= 1 and components >= 1")
        t0 = _natural_period(raw, ship, where)
        duration, speed = _positive(raw, "duration_s", where), float(raw.get("speed_kn", 0.0))
        if speed < 0:
            raise ScenarioError(f"{where}.speed_kn: must be >= 0")
        leg = Leg(duration, t0, systems, speed)
        if "roll_deg" in raw:
            leg = scale_to_roll(leg, ship, math.radians(_positive(raw, "roll_deg", where)))
        legs.append(leg)
    return legs, ship, sensors


def _positive(raw, key, where) -> float:
    value = raw.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise ScenarioError(f"{where}.{key}: a number > 0")
    return float(value)


def _natural_period(raw, ship: Ship, where) -> float:
    """T0 as given, or from GM by IMO A.749: T0 = 2 C B / √GM."""
    if ("natural_period_s" in raw) == ("gm_m" in raw):
        raise ScenarioError(f"{where}: give natural_period_s or gm_m (one of them)")
    if "gm_m" in raw:
        return 2 * ship.rolling_coefficient * ship.beam_m / math.sqrt(_positive(raw, "gm_m", where))
    return _positive(raw, "natural_period_s", where)


def simulate(data: dict, seed: int | None = None):
    """Simulate the voyage: (SeawayRecording, Ship)."""
    legs, ship, sensors = build(data)
    return simulate_voyage(legs, ship, sensors, seed=int(data.get("seed", 0) if seed is None else seed)), ship
