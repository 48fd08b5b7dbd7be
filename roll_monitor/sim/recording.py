"""A simulated recording (`roll_monitor.sim.simulate.Recording`) and how it is written: the
rosbag2 MCAP bag (roll_monitor.io.bag_writer) with its `.truth.yaml` and `.params.yaml`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from roll_monitor.core import config as rm_params
from roll_monitor.sim.scenario import _nest


@dataclass
class Recording:
    """A simulated run: true motion at every sample, the sensor and input streams, truth.

    Times `t` are seconds from the first sample; stamps `*_t_s` are epoch seconds as written.
    Angles are rad except where the name ends in `_deg`.
    """

    t: np.ndarray
    roll: np.ndarray  # dynamic roll about the list, rad
    pitch: np.ndarray
    yaw: np.ndarray  # ENU yaw, rad
    imu_t_s: np.ndarray
    imu_orientation_xyzw: np.ndarray  # (n, 4); zeros when has_orientation is False
    imu_angular_velocity: np.ndarray  # (n, 3), rad/s
    imu_linear_acceleration: np.ndarray  # (n, 3), m/s²
    imu_has_orientation: bool
    speed_t_s: np.ndarray
    speed_mps: np.ndarray
    heading_t_s: np.ndarray
    heading_deg: np.ndarray
    wave_t_s: np.ndarray
    wave_period_s: np.ndarray
    wave_from_deg: np.ndarray
    truth: dict
    params: dict  # flat ROS parameters (names from roll_monitor.core.config)
    scenario: dict = field(default_factory=dict)


# ---------------------------------------------------------------- output


def _sidecar(path_mcap, kind: str) -> Path:
    path = Path(path_mcap)
    return path.with_name(f"{path.stem}.{kind}.yaml")


def params_document(flat_params: dict) -> dict:
    """Flat ROS parameters as a `/**: ros__parameters:` tree (floats stay floats); `/**` so
    that the file also applies to a node started in a namespace."""
    return {rm_params.ANY_NODE: {"ros__parameters": _nest(flat_params)}}


def write_recording(rec: Recording, path_mcap) -> list[Path]:
    """Write the bag (roll_monitor.io.bag_writer.BagWriter) and its `.truth.yaml` and `.params.yaml`."""
    from roll_monitor.io.bag_writer import BagWriter

    path_mcap = Path(path_mcap)
    path_mcap.parent.mkdir(parents=True, exist_ok=True)
    events = []  # (stamp, order, kind, index): one time-ordered stream
    events += [(s, 0, "imu", i) for i, s in enumerate(rec.imu_t_s.tolist())]
    events += [(s, 1, "speed", i) for i, s in enumerate(rec.speed_t_s.tolist())]
    events += [(s, 2, "heading", i) for i, s in enumerate(rec.heading_t_s.tolist())]
    events += [(s, 3, "wave", i) for i, s in enumerate(rec.wave_t_s.tolist())]
    events.sort()
    quat = rec.imu_orientation_xyzw.tolist()
    gyro = rec.imu_angular_velocity.tolist()
    accel = rec.imu_linear_acceleration.tolist()
    with BagWriter(path_mcap) as writer:
        for stamp, _, kind, i in events:
            if kind == "imu":
                writer.write_imu(
                    stamp,
                    tuple(quat[i]),
                    tuple(gyro[i]),
                    tuple(accel[i]) if math.isfinite(accel[i][0]) else None,  # NaN: not provided
                    has_orientation=rec.imu_has_orientation,
                )
            elif kind == "speed":
                writer.write_speed(stamp, float(rec.speed_mps[i]))
            elif kind == "heading":
                writer.write_heading(stamp, float(rec.heading_deg[i]))
            else:
                writer.write_wave(stamp, float(rec.wave_period_s[i]), float(rec.wave_from_deg[i]))
    truth_path, params_path = _sidecar(path_mcap, "truth"), _sidecar(path_mcap, "params")
    header = (
        f"# Ground truth of {path_mcap.name}, simulated by roll_monitor.sim.simulate "
        f"(scenario {rec.truth['scenario']}).\n"
    )
    truth_path.write_text(header + yaml.safe_dump(rec.truth, sort_keys=False, allow_unicode=True, width=1000))
    params_path.write_text(
        f"# Ship parameters for {path_mcap.name} (what the bridge knows).\n"
        + yaml.safe_dump(params_document(rec.params), sort_keys=False)
    )
    return [path_mcap, truth_path, params_path]
