#!/usr/bin/env python3
"""Make bags/kvlcc2_decay_21337.mcap from the SSPA KVLCC2 roll-decay model test, run 21337.

Data: KVLCC2 tanker model, scale 1:68, free roll decay at 0 kn, 100 Hz (SSPA, 2018), from
martinlarsalbert/Prediction-of-roll-motion-using-fully-nonlinear-potential-flow-and-Ikedas-method,
MIT licence, copyright 2020 Martin Alexandersson; also Mendeley Data "KVLCC2 roll decay",
Alexandersson & Kjellberg (2021), DOI 10.17632/2stvkyngj9.1. See bags/KVLCC2_LICENSE.

The CSV has time, x, y, z (m) and phi, theta, psi (rad). We take them as ship-dynamics
(ITTC/SNAME) angles: body axes forward-starboard-down, earth axes north-east-down, psi the
heading (about 2 pi = north here). REP-103 wants forward-left-up body axes in an ENU frame:

    roll = phi          (positive starboard down in both conventions)
    pitch = -theta      (FRD positive is bow up, FLU positive is bow down)
    yaw = pi/2 - psi    (so compass heading = 90 deg - ENU yaw gives psi back)

Each CSV row becomes one sensor_msgs/Imu on /imu/data stamped 1_700_000_000 s + time:
orientation = the ZYX (yaw, pitch, roll) quaternion; angular_velocity = the body rates from
central differences of the Euler angles, p = roll' - yaw' sin(pitch),
q = pitch' cos(roll) + yaw' sin(roll) cos(pitch), r = -pitch' sin(roll) + yaw' cos(roll) cos(pitch);
linear_acceleration = gravity alone, g (-sin pitch, sin roll cos pitch, cos roll cos pitch)
(the data holds no accelerometer). /speed carries the test's speed, 0 m/s, once a second.

Deterministic: the same CSV gives the same bytes (with the same mcap/zstandard versions).
Usage: python bags/make_kvlcc2.py [CSV] [--out BAG]
"""

import argparse
import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from roll_monitor.io.bag_writer import BagWriter  # noqa: E402

DEFAULT_CSV = REPO / "data/kvlcc2/model_test_21337.csv"
DEFAULT_OUT = REPO / "bags/kvlcc2_decay_21337.mcap"
EPOCH_S = 1_700_000_000.0
COLUMNS = ["time", "x", "y", "z", "phi", "theta", "psi"]
G = 9.80665


def load_csv(path) -> dict:
    """The CSV's columns as float arrays; raises ValueError if the header differs."""
    with open(path) as file:
        header = file.readline().strip().split(",")
    if header != COLUMNS:
        raise ValueError(f"{path}: columns {header}, expected {COLUMNS}")
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return dict(zip(COLUMNS, table.T, strict=True))


def rep103_angles(phi, theta, psi):
    """Ship-dynamics (FRD body, NED earth) Euler angles -> REP-103 (FLU body, ENU) roll, pitch, yaw."""
    yaw = np.angle(np.exp(1j * (math.pi / 2 - psi)))  # wrapped to (-pi, pi]
    return phi, -theta, yaw


def quaternion_xyzw(roll, pitch, yaw):
    """ZYX intrinsic (yaw, then pitch, then roll) Euler angles -> unit quaternion (x, y, z, w)."""
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ],
        axis=-1,
    )


def body_rates(t, roll, pitch, yaw):
    """Body angular velocity (p, q, r) from the Euler angle rates (central differences)."""
    droll, dpitch, dyaw = (np.gradient(a, t) for a in (roll, pitch, np.unwrap(yaw)))
    return np.stack(
        [
            droll - dyaw * np.sin(pitch),
            dpitch * np.cos(roll) + dyaw * np.sin(roll) * np.cos(pitch),
            -dpitch * np.sin(roll) + dyaw * np.cos(roll) * np.cos(pitch),
        ],
        axis=-1,
    )


def gravity(roll, pitch):
    """Specific force of a body at rest in FLU axes: R^T (0, 0, g)."""
    return G * np.stack([-np.sin(pitch), np.sin(roll) * np.cos(pitch), np.cos(roll) * np.cos(pitch)], axis=-1)


def make(csv_path, out_path) -> int:
    data = load_csv(csv_path)
    t = data["time"]
    roll, pitch, yaw = rep103_angles(data["phi"], data["theta"], data["psi"])
    quaternions = quaternion_xyzw(roll, pitch, yaw)
    rates = body_rates(t, roll, pitch, yaw)
    accelerations = gravity(roll, pitch)
    next_speed_s = 0.0
    with BagWriter(out_path) as bag:
        for i, time_s in enumerate(t):
            if time_s >= next_speed_s:
                bag.write_speed(EPOCH_S + time_s, 0.0)
                next_speed_s += 1.0
            bag.write_imu(EPOCH_S + time_s, quaternions[i], rates[i], accelerations[i])
    return len(t)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("csv", nargs="?", default=str(DEFAULT_CSV), help="model_test_21337.csv (default: %(default)s)")
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="bag to write (default: %(default)s)")
    args = parser.parse_args(argv)
    count = make(args.csv, args.out)
    print(f"{args.out}: {count} IMU messages")


if __name__ == "__main__":
    main()
