"""Write a simulated seaway voyage (`roll_monitor.sim.seaway`) as a rosbag2 MCAP bag with its
`.truth.yaml` (every leg's T0, GM, C and D_eq at its roll level) and `.params.yaml`, so that the
same recording can be replayed through the engine or played into the node.

The IMU follows REP-103/145 as in `roll_monitor.sim.simulate`: orientation from the measured roll
and pitch, gyro = body rates from the Euler rates, and the accelerometer = the specific force
(g + z'') along the body image of the vertical, i.e. g (1 + z''/g) (−sin θ, cos θ sin φ, cos θ cos φ)
for heave acceleration z'' (the accelerometer's noise and bias are already in z'').
"""

from __future__ import annotations

import math

import numpy as np

from roll_monitor.sim.seaway import SeawayRecording, Ship
from roll_monitor.sim.simulate import G, Recording, body_rates, gravity_body, quaternion_xyzw, write_recording


def to_recording(
    rec: SeawayRecording,
    ship: Ship,
    name: str,
    heading_deg: float = 0.0,
    speed_kn=0.0,
    start_time_s: float = 1_700_000_000.0,
) -> Recording:
    """The voyage as a `simulate.Recording` (IMU at the voyage's rate, speed and heading at 1 Hz);
    speed_kn is one speed, or one per leg."""
    dt = float(rec.t_s[1] - rec.t_s[0])
    yaw = np.full(rec.t_s.size, math.radians((90.0 - heading_deg + 180.0) % 360.0 - 180.0))
    pitch_rate = np.gradient(rec.pitch_rad, dt)
    gyro = body_rates(rec.roll_rad, rec.pitch_rad, rec.roll_rate_rad_s, pitch_rate, np.zeros(rec.t_s.size))
    heave = np.nan_to_num(rec.heave_accel_m_s2, nan=0.0)
    accel = gravity_body(rec.true_roll_rad, rec.pitch_rad) * (1.0 + heave / G)[:, None]
    if not np.isfinite(rec.heave_accel_m_s2).any():  # no accelerometer: REP-145 "not provided"
        accel[:] = np.nan
    t_in = np.arange(int(rec.t_s[-1]) + 1, dtype=float)
    legs = [{key: value for key, value in leg.items()} for leg in rec.legs]
    speeds_kn = np.broadcast_to(np.asarray(speed_kn, float), (len(legs),))
    leg_of = np.minimum(np.searchsorted([leg["end_s"] for leg in legs], t_in, side="right"), len(legs) - 1)
    truth = {
        "scenario": name,
        "description": f"seaway voyage of {len(legs)} leg(s)",
        "start_time_s": start_time_s,
        "duration_s": float(rec.t_s[-1]),
        "legs": legs,
        "natural_period_s": legs[0]["natural_period_s"],
        "gm_m": legs[0]["gm_m"],
        "damping_equivalent": legs[0]["damping_equivalent"],
    }
    params = {
        "ship.beam_m": ship.beam_m,
        "ship.length_m": ship.length_m,
        "ship.draught_m": ship.draught_m,
        "ship.rolling_coefficient": ship.rolling_coefficient,
        "ship.max_speed_kn": max(float(np.max(speeds_kn)), 1.0),
    }
    empty = np.zeros(0)
    return Recording(
        t=rec.t_s,
        roll=rec.true_roll_rad,
        pitch=rec.pitch_rad,
        yaw=yaw,
        imu_t_s=start_time_s + rec.t_s,
        imu_orientation_xyzw=quaternion_xyzw(rec.roll_rad, rec.pitch_rad, yaw),
        imu_angular_velocity=gyro,
        imu_linear_acceleration=accel,
        imu_has_orientation=True,
        speed_t_s=start_time_s + t_in,
        speed_mps=speeds_kn[leg_of] * 1852.0 / 3600.0,
        heading_t_s=start_time_s + t_in,
        heading_deg=np.full(t_in.size, heading_deg % 360.0),
        wave_t_s=empty,
        wave_period_s=empty,
        wave_from_deg=empty,
        truth=truth,
        params=params,
    )


def write_voyage(rec: SeawayRecording, ship: Ship, path_mcap, name: str = "seaway_voyage", **kwargs):
    """Write the bag and its sidecars; returns the paths written."""
    return write_recording(to_recording(rec, ship, name, **kwargs), path_mcap)
