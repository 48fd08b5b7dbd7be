"""IMU mounting: a sensor turned on the ship reads the ship's roll back once the mounting is given."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from roll_monitor.core.estimation.attitude import quaternion_to_rpy, rpy_to_quaternion
from roll_monitor.core.estimation.mounting import Mounting, gravity_misalignment_rad, mounting_from_deg

G = 9.80665
MOUNTS_DEG = [(0.0, 0.0, 90.0), (180.0, 0.0, 0.0), (0.0, 0.0, -90.0), (3.0, -2.0, 45.0), (10.0, 20.0, 30.0)]


@pytest.mark.parametrize("mount_deg", MOUNTS_DEG)
def test_the_matrix_is_the_rep103_zyx_rotation(mount_deg):
    roll, pitch, yaw = np.radians(mount_deg)
    expected = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()  # intrinsic yaw, pitch, roll
    mounting = Mounting(roll, pitch, yaw)
    assert np.allclose(mounting.matrix(), expected, atol=1e-12)
    assert np.allclose(Rotation.from_quat(mounting.quaternion_xyzw()).as_matrix(), expected, atol=1e-12)


@pytest.mark.parametrize("mount_deg", MOUNTS_DEG)
def test_a_rolling_ship_reads_back_its_roll_through_any_mounting(mount_deg):
    mounting = mounting_from_deg(*mount_deg)
    r_bs = Rotation.from_quat(mounting.quaternion_xyzw())
    roll, pitch, yaw = math.radians(12.0), math.radians(-3.0), math.radians(200.0)
    q_wb = Rotation.from_quat(rpy_to_quaternion(roll, pitch, yaw))
    q_ws = q_wb * r_bs  # what the turned sensor reports
    status, rpy = quaternion_to_rpy(*mounting.orientation_to_body(q_ws.as_quat()))
    assert np.allclose(rpy, (roll, pitch, yaw - 2 * math.pi), atol=1e-9)
    # a roll rate about the ship's x axis and gravity, as the sensor measures them
    rate_b = np.array([0.1, 0.0, 0.0])
    gravity_b = q_wb.inv().apply([0.0, 0.0, G])  # specific force at rest: +g up (REP-145)
    rate_s, gravity_s = r_bs.inv().apply(rate_b), r_bs.inv().apply(gravity_b)
    assert np.allclose(mounting.vectors_to_body(rate_s), rate_b, atol=1e-12)
    assert np.allclose(mounting.vectors_to_body(np.vstack([gravity_s, gravity_s])), [gravity_b, gravity_b])


def test_without_the_mounting_a_sensor_turned_90_degrees_reads_roll_as_pitch():
    r_bs = Rotation.from_quat(mounting_from_deg(0.0, 0.0, 90.0).quaternion_xyzw())
    q_ws = Rotation.from_quat(rpy_to_quaternion(math.radians(10.0), 0.0, 0.0)) * r_bs
    _, (roll, pitch, _) = quaternion_to_rpy(*q_ws.as_quat())
    assert abs(roll) < 1e-9 and pitch == pytest.approx(math.radians(-10.0))


def test_gravity_tells_a_wrong_mounting():
    heeled = np.array([0.0, G * math.sin(math.radians(2.0)), G * math.cos(math.radians(2.0))])
    assert gravity_misalignment_rad(heeled) == pytest.approx(math.radians(2.0))
    sideways = np.array([0.0, G, 0.0])  # the IMU's z axis points to port
    assert gravity_misalignment_rad(sideways) == pytest.approx(math.pi / 2)
    assert gravity_misalignment_rad(np.array([np.nan, np.nan, np.nan])) is None
    assert gravity_misalignment_rad(np.zeros(3)) is None


def test_an_aligned_mounting_returns_the_input_unchanged():
    q = np.array([[0.1, 0.2, 0.3, 0.927]])
    assert Mounting().orientation_to_body(q) is not None and np.array_equal(Mounting().orientation_to_body(q), q)
