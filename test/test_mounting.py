"""IMU mounting: a sensor turned on the ship reads the ship's roll back once the mounting is given."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from roll_monitor.core.estimation.attitude import quaternion_to_rpy, rpy_to_quaternion
from roll_monitor.core.estimation.mounting import GravityCheck, Mounting, gravity_misalignment_rad, mounting_from_deg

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


# --- the engine: imu.mount_* applied to every sample, and the start-up gravity check -------------
from roll_monitor.core.alerts import AlertKind  # noqa: E402
from roll_monitor.core.monitor import RollMonitor  # noqa: E402
from roll_monitor.core.results import OK, WARN  # noqa: E402

T0, D, RATE_HZ, AMPLITUDE = 2.0, 0.03, 50.0, math.radians(8.0)
W0 = 2 * math.pi / T0
WD = W0 * math.sqrt(1 - D**2)


def turned_imu(sensor_mount_deg, duration_s=30.0):
    """A free decay φ(t) = φa e^(−D ω0 t) cos(ωd t) seen by an IMU mounted at `sensor_mount_deg`
    (its frame's roll, pitch, yaw in the body frame): (t, q_ws, ω_s, f_s) per sample."""
    r_bs = Rotation.from_quat(mounting_from_deg(*sensor_mount_deg).quaternion_xyzw())
    t = np.arange(0.0, duration_s, 1.0 / RATE_HZ)
    envelope = AMPLITUDE * np.exp(-D * W0 * t)
    roll = envelope * np.cos(WD * t)
    rate = envelope * (-D * W0 * np.cos(WD * t) - WD * np.sin(WD * t))
    q_wb = Rotation.from_euler("x", roll[:, None])
    q_ws = (q_wb * r_bs).as_quat()
    omega_s = r_bs.inv().apply(np.column_stack([rate, 0 * rate, 0 * rate]))
    f_s = (q_wb * r_bs).inv().apply([0.0, 0.0, G])  # at rest in the world: +g up (REP-145)
    return t, q_ws, omega_s, f_s, roll


def engine(mount_deg=(0.0, 0.0, 0.0), **extra):
    roll, pitch, yaw = mount_deg
    return RollMonitor(
        {
            "imu.mount_roll_deg": roll,
            "imu.mount_pitch_deg": pitch,
            "imu.mount_yaw_deg": yaw,
            "imu.gravity_check_s": 10.0,
            **extra,
        }
    )


def mounting_alerts(monitor):
    return [e for e in monitor.pop_events() if e.kind is AlertKind.MOUNTING_CHECK]


@pytest.mark.parametrize("mount_deg", [(0.0, 0.0, 90.0), (90.0, 0.0, 0.0), (180.0, 0.0, 0.0), (3.0, -2.0, 45.0)])
@pytest.mark.parametrize("path", ["per_sample", "batch", "gyro_and_gravity"])
def test_a_mounted_imu_gives_the_ships_roll_period_through_either_path(mount_deg, path):
    """T0 = 2.0 s from the decay whatever the mounting, once imu.mount_* says how the IMU sits;
    the last roll is the ship's roll, the gravity check agrees."""
    t, q, omega, f, roll = turned_imu(mount_deg)
    monitor = engine(mount_deg)
    if path == "per_sample":
        for i in range(len(t)):
            assert monitor.add_imu(float(t[i]), tuple(q[i]), tuple(omega[i]), tuple(f[i]))
    elif path == "batch":
        assert monitor.add_imu_batch(t, q, np.ones(len(t), bool), omega, f) == len(t)
    else:  # no orientation: the gyro roll rate and gravity, both rotated into the body frame
        assert monitor.add_imu_batch(t, np.zeros((len(t), 4)), np.zeros(len(t), bool), omega, f) == len(t)
    snap = monitor.snapshot()
    assert snap.natural_period_s == pytest.approx(T0, rel=0.01)
    tolerance = 1e-6 if path != "gyro_and_gravity" else math.radians(0.5)
    assert snap.roll_rad == pytest.approx(roll[-1], abs=tolerance)
    assert abs(snap.pitch_rad) < tolerance
    [check] = mounting_alerts(monitor) or [None]
    assert check is None or check.level == OK  # agreement raises no level change
    assert monitor.snapshot().alert_levels[AlertKind.MOUNTING_CHECK] == OK


def test_without_the_mounting_an_imu_on_its_side_is_named_on_the_inputs_status():
    """Mounted on its side (its frame rolled 90 deg) with imu.mount_* left at 0: gravity lies along the
    IMU's y axis, 90 deg from the body's up axis: mounting_check WARN with the angle, at once after
    imu.gravity_check_s; the same IMU with its mounting given agrees."""
    t, q, omega, f, _ = turned_imu((90.0, 0.0, 0.0))
    monitor = engine()
    monitor.add_imu_batch(t, q, np.ones(len(t), bool), omega, f)
    [alert] = mounting_alerts(monitor)
    assert alert.level == WARN and alert.time_s == pytest.approx(10.0 + 1 / RATE_HZ, abs=1e-9)
    assert alert.inputs["gravity_misalignment_deg"] == pytest.approx(90.0, abs=0.5)
    assert "IMU mounting disagrees with gravity" in alert.message and "90 deg" in alert.message
    assert monitor.snapshot().alert_levels[AlertKind.MOUNTING_CHECK] == WARN


def test_a_permanent_list_within_the_tolerance_agrees():
    """A 5 deg list (a heeled ship, IMU aligned): the mean gravity is 5 deg off the up axis, within 15 deg."""
    t = np.arange(0.0, 12.0, 1.0 / RATE_HZ)
    heel = math.radians(5.0)
    monitor = engine()
    for ti in t:
        monitor.add_imu(float(ti), None, (0.0, 0.0, 0.0), (0.0, G * math.sin(heel), G * math.cos(heel)))
    assert monitor.snapshot().alert_levels[AlertKind.MOUNTING_CHECK] == OK
    assert monitor._gravity.done and monitor._gravity.misalignment_rad == pytest.approx(heel, abs=1e-9)


def test_the_gravity_check_averages_only_its_window_and_skips_bad_samples():
    check = GravityCheck(duration_s=1.0, tolerance_rad=math.radians(15.0))
    assert not check.add([0.0, 0.5], [[0.0, 0.0, G], [np.nan, 0.0, G]])
    assert check.add([1.0, 2.0], [[0.0, G, 0.0], [0.0, G, 0.0]])  # the 2.0 s sample closes it, outside
    assert check.misalignment_rad == pytest.approx(math.acos(1 / math.sqrt(2)))  # mean of (0,0,g), (0,g,0): 45 deg
    assert not check.add([3.0], [[0.0, 0.0, G]])  # once only


def test_an_accelerometer_that_reads_no_gravity_is_said_not_to_check_the_mounting():
    """Zeros in linear_acceleration (not marked absent, REP-145): the check cannot tell; a one-off
    input notice says the mounting was not checked, and mounting_check stays OK."""
    monitor = engine()
    for ti in np.arange(0.0, 11.0, 1.0 / RATE_HZ):
        monitor.add_imu(float(ti), (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    notices = [e for e in monitor.pop_events() if e.kind is AlertKind.INPUT]
    assert len(notices) == 1 and "IMU mounting not checked" in notices[0].message and notices[0].level == WARN
    assert monitor.snapshot().alert_levels[AlertKind.MOUNTING_CHECK] == OK
