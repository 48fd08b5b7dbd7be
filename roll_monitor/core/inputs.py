"""Inputs to the engine: the facts about the incoming messages that the node and the replay share.

REP-145 (ROS Enhancement Proposal 145, "Conventions for IMU Sensor Drivers"): a sensor_msgs/Imu
field the sensor does not provide has element 0 of its covariance matrix set to -1.

Speed over ground from a geometry_msgs/TwistStamped: the magnitude of the horizontal velocity,
V = sqrt(vx^2 + vy^2), m/s (REP-103 body frame: x forward, y to port).
"""
from __future__ import annotations

import math

import numpy as np

# The engine's inputs and the ROS topic each comes on by default (relative: in the node's
# namespace), shared by the node's topics.* parameters and the bag reader.
TOPIC_DEFAULTS = {
    "imu": "imu/data",  # sensor_msgs/Imu, REP-103 FLU body frame
    "speed": "speed",  # geometry_msgs/TwistStamped
    "heading": "heading",  # std_msgs/Float64, deg true
    "wave_period": "wave/period",  # std_msgs/Float64, s
    "wave_direction": "wave/direction",  # std_msgs/Float64, deg true (waves come from)
}

NOT_PROVIDED = -1.0  # REP-145: covariance[0] of a field the sensor does not provide


def provided(covariance0: float) -> bool:
    """True unless covariance[0] marks the field as not provided (REP-145: -1)."""
    return covariance0 != NOT_PROVIDED


def provided_array(covariance0: np.ndarray) -> np.ndarray:
    """`provided` for many messages at once: a bool array, True where covariance[0] != -1."""
    return np.asarray(covariance0, float) != NOT_PROVIDED


def speed_from_twist(linear_x: float, linear_y: float) -> float:
    """Speed, m/s, from a twist's linear velocity: |(x, y)| (the vertical part is not speed)."""
    return math.hypot(linear_x, linear_y)
