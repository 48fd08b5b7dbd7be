"""The IMU's mounting: from the sensor's frame to the ship's body frame (REP-103 FLU), and a
check of it against gravity.

The mounting is given as the sensor frame's orientation in the body frame, as the roll, pitch
and yaw offsets (intrinsic Z-Y-X, the REP-103 convention for Euler angles) of a rotation
R_bs: a vector measured in the sensor frame is v_b = R_bs v_s in the body frame. An IMU turned
90° about its vertical (yaw offset +90°) measures the ship's roll about its own y axis: without
the mounting the engine would read pitch as roll.

- angular velocity and specific force (vectors): v_b = R_bs v_s;
- orientation (sensor_msgs/Imu: the sensor frame in the world frame, q_ws):
  q_wb = q_ws ⊗ q_bs* (the body frame in the world frame, Hamilton product, q* the conjugate).

Gravity check: at sea the mean specific force over many roll cycles points along the body's
up axis within the mean heel and trim (a few degrees). `gravity_misalignment_rad` gives the
angle between the mean specific force in the body frame and the body's z axis; the node says
on /diagnostics when it exceeds a tolerance, because then the mounting is wrong (or the IMU is
not REP-145 compliant: accelerometers must report +g upwards at rest).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roll_monitor.core.estimation.attitude import rpy_to_quaternion


@dataclass(frozen=True)
class Mounting:
    """The sensor frame's orientation in the body frame, rad (0, 0, 0: aligned)."""

    roll_rad: float = 0.0
    pitch_rad: float = 0.0
    yaw_rad: float = 0.0

    @property
    def aligned(self) -> bool:
        return self.roll_rad == 0.0 and self.pitch_rad == 0.0 and self.yaw_rad == 0.0

    def matrix(self) -> np.ndarray:
        """R_bs = Rz(yaw) Ry(pitch) Rx(roll)."""
        cr, sr = math.cos(self.roll_rad), math.sin(self.roll_rad)
        cp, sp = math.cos(self.pitch_rad), math.sin(self.pitch_rad)
        cy, sy = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return np.array(
            [
                [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                [-sp, cp * sr, cp * cr],
            ]
        )

    def quaternion_xyzw(self) -> np.ndarray:
        """q_bs, the same rotation as matrix(), as (x, y, z, w)."""
        return np.array(rpy_to_quaternion(self.roll_rad, self.pitch_rad, self.yaw_rad))

    def vectors_to_body(self, vectors: np.ndarray) -> np.ndarray:
        """v_b = R_bs v_s for an (..., 3) array (NaN stays NaN: an absent field stays absent)."""
        vectors = np.asarray(vectors, dtype=float)
        return vectors if self.aligned else vectors @ self.matrix().T

    def orientation_to_body(self, q_ws_xyzw: np.ndarray) -> np.ndarray:
        """q_wb = q_ws ⊗ q_bs* for an (..., 4) array of (x, y, z, w) quaternions."""
        q = np.asarray(q_ws_xyzw, dtype=float)
        if self.aligned:
            return q
        bx, by, bz, bw = self.quaternion_xyzw()
        bx, by, bz = -bx, -by, -bz  # the conjugate
        x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
        return np.stack(
            [
                w * bx + x * bw + y * bz - z * by,
                w * by - x * bz + y * bw + z * bx,
                w * bz + x * by - y * bx + z * bw,
                w * bw - x * bx - y * by - z * bz,
            ],
            axis=-1,
        )


def mounting_from_deg(roll_deg: float, pitch_deg: float, yaw_deg: float) -> Mounting:
    return Mounting(math.radians(roll_deg), math.radians(pitch_deg), math.radians(yaw_deg))


def gravity_misalignment_rad(mean_specific_force_body: np.ndarray) -> float | None:
    """Angle between a mean specific force (body frame, m/s²) and the body's up axis, rad;
    None when the mean is too small to tell a direction (no accelerometer, or free fall)."""
    f = np.asarray(mean_specific_force_body, dtype=float)
    norm = float(np.linalg.norm(f))
    if not math.isfinite(norm) or norm < 1.0:
        return None
    return math.acos(max(-1.0, min(1.0, f[2] / norm)))


class GravityCheck:
    """The start-up check of the mounting: the mean specific force (body frame) over the first
    `duration_s` of accelerometer data, then `gravity_misalignment_rad` of it, once.

    `add` takes one sample or many (t (n,), f (n, 3)); samples that are not finite are left out.
    """

    def __init__(self, duration_s: float, tolerance_rad: float):
        self.duration_s, self.tolerance_rad = duration_s, tolerance_rad
        self.done = False
        self.misalignment_rad: float | None = None
        self._start: float | None = None
        self._sum = np.zeros(3)
        self._count = 0

    def add(self, t_s, specific_force) -> bool:
        """Feed samples; True when this call concluded the check (a sample beyond the window)."""
        if self.done:
            return False
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        f = np.atleast_2d(np.asarray(specific_force, dtype=float))
        finite = np.isfinite(t) & np.all(np.isfinite(f), axis=1)
        if not finite.any():
            return False
        t, f = t[finite], f[finite]
        if self._start is None:
            self._start = float(t[0])
        end = self._start + self.duration_s
        inside = (t >= self._start) & (t <= end)
        self._sum += f[inside].sum(axis=0)
        self._count += int(inside.sum())
        if not (t > end).any():
            return False
        self.done = True
        self.misalignment_rad = gravity_misalignment_rad(self._sum / self._count) if self._count else None
        return True

    @property
    def disagrees(self) -> bool:
        return self.misalignment_rad is not None and self.misalignment_rad > self.tolerance_rad


def turned(rotate, values):
    """`values` (a vector or a quaternion, as a message gives them) through `rotate` (a
    `Mounting` method), as a tuple; what is not numbers stays as it came (and is rejected and
    counted as such by the engine)."""
    if values is None or len(values) not in (3, 4):
        return values
    try:
        return tuple(rotate(np.asarray(values, dtype=float)).tolist())
    except (TypeError, ValueError):
        return values
