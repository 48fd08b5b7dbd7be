"""Attitude from sensor_msgs/Imu: roll, pitch, yaw in the REP-103 FLU body frame.

Roll is positive starboard down (right-hand rotation about the forward x axis), pitch
positive bow down, yaw counter-clockwise from east (ENU). Compass heading = 90° − yaw.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

UNIT_TOLERANCE = 1e-6  # |‖q‖ − 1| above this is normalised and counted
ZERO_NORM = 1e-9  # ‖q‖ below this carries no attitude: rejected

OK, NORMALISED, REJECTED = "ok", "normalised", "rejected"


def quaternion_to_rpy(x: float, y: float, z: float, w: float) -> tuple[str, tuple[float, float, float] | None]:
    """Intrinsic Z-Y-X (yaw, pitch, roll) angles of the quaternion (x, y, z, w).

    roll  = atan2(2(wx + yz), 1 − 2(x² + y²))
    pitch = asin(2(wy − zx))            (clamped to ±90°)
    yaw   = atan2(2(wz + xy), 1 − 2(y² + z²))

    Returns (status, angles): NaN/inf or zero-norm quaternions are REJECTED (angles None),
    non-unit ones are NORMALISED first.
    """
    if not all(map(math.isfinite, (x, y, z, w))):
        return REJECTED, None
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(norm) or norm < ZERO_NORM:
        return REJECTED, None
    status = OK
    if abs(norm - 1.0) > UNIT_TOLERANCE:
        x, y, z, w = x / norm, y / norm, z / norm, w / norm
        status = NORMALISED
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return status, (roll, pitch, yaw)


def quaternions_to_rpy(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`quaternion_to_rpy` over an (N, 4) array: (N, 3) angles and a status per row
    (0 unit, 1 non-unit, 2 rejected). Only unit rows are converted here; the others go
    through `quaternion_to_rpy` one by one, so the checks live in one place."""
    x, y, z, w = q.T
    norm = np.sqrt(np.sum(q * q, axis=1))
    status = np.where(np.isfinite(norm) & (norm >= ZERO_NORM), np.where(np.abs(norm - 1.0) > UNIT_TOLERANCE, 1, 0), 2)
    status[~np.all(np.isfinite(q), axis=1)] = 2
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.column_stack([roll, pitch, yaw]), status


def rpy_to_quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """Inverse of `quaternion_to_rpy`: (x, y, z, w) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def gravity_roll_pitch(ax: float, ay: float, az: float) -> tuple[float, float]:
    """Roll and pitch from the specific force of gravity in the body frame (at rest).

    f_body = Rᵀ (0, 0, g) = g (−sin θ, cos θ sin φ, cos θ cos φ), so
    φ = atan2(f_y, f_z), θ = atan2(−f_x, √(f_y² + f_z²)).
    """
    return math.atan2(ay, az), math.atan2(-ax, math.hypot(ay, az))


class GyroRollFilter:
    """Roll when the IMU gives no orientation (orientation_covariance[0] == −1).

    A two-state Kalman filter (filterpy), state [φ, b] (roll, gyro roll-rate bias):
    predict φ ← φ + (p − b)·dt with the gyro roll rate p (Euler rate φ' ≈ p for small
    pitch), update with the gravity roll atan2(f_y, f_z). The accelerometer roll is
    disturbed by the ship's own lateral accelerations, so it is trusted only slowly; the
    gyro carries the motion. Noises are spectral densities (per second), Q = q·dt and
    R = r/dt, so the filter behaves the same at any sample rate; the accelerometer takes
    over only on time scales beyond τ ≈ √(r/q) ≈ 25 s with the defaults.
    """

    def __init__(
        self,
        gyro_density_rad2_s: float = 4e-6,
        bias_density_rad2_s3: float = 1e-10,
        accel_roll_density_rad2s: float = 2.5e-3,
    ):
        self._kf: Any = None  # made at the first update: filterpy (and scipy under it) load only if it runs
        self.q_gyro = gyro_density_rad2_s
        self.q_bias = bias_density_rad2_s3
        self.r_accel = accel_roll_density_rad2s
        self.last_t: float | None = None

    @property
    def kf(self):
        if self._kf is None:
            from filterpy.kalman import KalmanFilter

            self._kf = KalmanFilter(dim_x=2, dim_z=1)
            self._kf.H = np.array([[1.0, 0.0]])
        return self._kf

    def reset(self):
        """Start again from the next accelerometer roll (a clock reset: old times are meaningless)."""
        self.last_t = None

    def update(self, t: float, roll_rate: float, accel_roll: float) -> float:
        if self.last_t is None:
            self.kf.x = np.array([[accel_roll], [0.0]])
            self.kf.P = np.diag([self.r_accel, 1e-4])
        else:
            dt = max(t - self.last_t, 1e-6)
            self.kf.F = np.array([[1.0, -dt], [0.0, 1.0]])
            self.kf.B = np.array([[dt], [0.0]])
            self.kf.Q = np.diag([self.q_gyro * dt, self.q_bias * dt])
            self.kf.R = np.array([[self.r_accel / dt]])
            self.kf.predict(u=np.array([[roll_rate]]))
            self.kf.update(np.array([[accel_roll]]))
        self.last_t = t
        return float(self.kf.x[0, 0])
