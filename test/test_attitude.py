"""Quaternions, the gyro + gravity fallback, and bad samples."""

import math

import numpy as np
import pytest

from rollsim import linear_decay
from roll_monitor.core.estimation.attitude import (
    GyroRollFilter,
    gravity_roll_pitch,
    quaternion_to_rpy,
    rpy_to_quaternion,
)
from roll_monitor.core.monitor import RollMonitor


def test_quaternion_round_trip_rep103():
    for rpy in [(0.3, -0.2, 1.0), (-0.5, 0.1, -2.5), (0.0, 0.0, 0.0)]:
        status, back = quaternion_to_rpy(*rpy_to_quaternion(*rpy))
        assert status == "ok"
        assert back == pytest.approx(rpy, abs=1e-12)
    # roll positive = right-hand rotation about x (forward): starboard down
    x, y, z, w = math.sin(0.05), 0.0, 0.0, math.cos(0.05)
    assert quaternion_to_rpy(x, y, z, w)[1][0] == pytest.approx(0.1)


def test_bad_quaternions():
    assert quaternion_to_rpy(float("nan"), 0, 0, 1) == ("rejected", None)
    assert quaternion_to_rpy(0, 0, 0, 0) == ("rejected", None)
    assert quaternion_to_rpy(math.inf, 0, 0, 1) == ("rejected", None)
    status, rpy = quaternion_to_rpy(*(2 * v for v in rpy_to_quaternion(0.2, 0.1, 0.3)))
    assert status == "normalised" and rpy == pytest.approx((0.2, 0.1, 0.3))


def test_gravity_roll_pitch():
    g = 9.80665
    roll, pitch = 0.2, -0.1
    f = (-g * math.sin(pitch), g * math.cos(pitch) * math.sin(roll), g * math.cos(pitch) * math.cos(roll))
    assert gravity_roll_pitch(*f) == pytest.approx((roll, pitch))


def test_gyro_fallback_beats_accelerometer_roll():
    """With no orientation, the Kalman filter (gyro + gravity) tracks roll through the ship's own
    lateral acceleration, which corrupts the accelerometer's roll, and a gyro bias."""
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 300.0, 0.05)
    roll = linear_decay(t, 12.0, 0.01, math.radians(10))
    rate = np.gradient(roll, t) + 0.002 + rng.normal(0, 0.002, len(t))  # bias 0.1 deg/s
    lateral = 0.8 * np.gradient(np.gradient(roll, t), t) * 15.0  # IMU 15 m above the roll axis
    g = 9.80665
    ay, az = g * np.sin(roll) + lateral, g * np.cos(roll)
    accel_roll = np.arctan2(ay, az)
    kf = GyroRollFilter()
    fused = np.array([kf.update(ti, p, a) for ti, p, a in zip(t, rate, accel_roll, strict=True)])
    settled = t > 60
    error_fused = np.sqrt(np.mean((fused - roll)[settled] ** 2))
    error_accel = np.sqrt(np.mean((accel_roll - roll)[settled] ** 2))
    assert error_fused < 0.25 * error_accel
    engine = RollMonitor()
    for ti, p, y, z in zip(t, rate, ay, az, strict=True):
        engine.add_imu(ti, None, (p, 0.0, 0.0), (0.0, y, z))
    assert engine.snapshot().natural_period_s == pytest.approx(12.0, rel=0.01)


BAD = [float("nan"), float("inf"), -float("inf"), 1e300, -1e300, 0.0]


def test_bad_samples_never_raise_nor_corrupt():
    """NaN, inf, huge values, zero and non-unit quaternions, time going backwards, duplicates."""
    t = np.arange(0.0, 120.0, 0.02)
    roll = linear_decay(t, 4.0, 0.03, math.radians(8))
    engine = RollMonitor({"ship.beam_m": 20.0, "ship.rolling_coefficient": 0.4})
    rng = np.random.default_rng(5)
    for i, (ti, r) in enumerate(zip(t, roll, strict=True)):
        engine.add_imu(ti, rpy_to_quaternion(r, 0.0, 0.0))
        if i % 7 == 0:
            bad = BAD[rng.integers(len(BAD))]
            engine.add_imu(ti + 0.001, (bad, 0.0, 0.0, bad))
            engine.add_imu(ti - 1.0, rpy_to_quaternion(0.5, 0, 0))  # time backwards
            engine.add_imu(ti, rpy_to_quaternion(0.5, 0, 0))  # duplicate stamp
            engine.add_attitude(bad, bad, 0.0, 0.0)
            engine.add_imu(bad, rpy_to_quaternion(r, 0, 0))
            engine.set_speed(ti, bad)
            engine.set_heading(ti, bad)
            engine.set_wave_period(ti, -bad)
        if i % 11 == 0:
            engine.add_imu(ti + 0.005, tuple(3 * v for v in rpy_to_quaternion(r, 0.0, 0.0)))  # non-unit
    snap = engine.snapshot()
    h = snap.health
    assert h.rejected_time_backwards > 800 and h.rejected_duplicate > 800 and h.rejected_bad_quaternion > 0
    assert h.rejected_time_jump > 0 and h.samples == len(t) + h.normalised_quaternion
    assert h.normalised_quaternion > 0 and h.rejected_nonfinite > 0
    assert snap.natural_period_s == pytest.approx(4.0, rel=0.005)
    for value in (
        snap.natural_period_s,
        snap.natural_period_std_s,
        snap.damping.D,
        snap.damping.D_std,
        snap.stability.gm_m,
        snap.stability.gm_std_m,
    ):
        assert math.isfinite(value)


def test_imu_without_orientation_or_rates_is_counted():
    engine = RollMonitor()
    assert not engine.add_imu(1.0, None, None, (0.0, 0.0, 9.8))
    assert not engine.add_imu(2.0, None, (0.0, 0.0, 0.0), (math.nan, 0.0, 9.8))
    assert engine.add_imu(3.0, None, (0.0, 0.0, 0.0), (0.0, 0.0, 9.8))
    h = engine.snapshot().health
    assert (h.rejected_no_attitude, h.rejected_nonfinite, h.samples) == (1, 1, 1)
