"""roll_monitor.io (bag_writer, mcap_reader, cdr): rosbag2 MCAP writer and the tolerant pure-Python reader.

Independent checks: rosbags (its own MCAP reader and CDR decoder) and rclpy's
deserialize_message read what we write; the KVLCC2 bag reproduces the CSV's angles.
"""

import math
import struct
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from roll_monitor.io import bag_writer, mcap_reader, records
from roll_monitor.core import config as params

REPO = Path(__file__).resolve().parent.parent
KVLCC2_BAG = REPO / "bags/kvlcc2_decay_21337.mcap"
KVLCC2_PARAMS = REPO / "bags/kvlcc2_decay_21337.params.yaml"
KVLCC2_CSV = REPO / "data/kvlcc2/model_test_21337.csv"
T0 = 1_700_000_000.0
N_IMU = 3000


def _quaternion(roll):
    return (math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2))


def _expected():
    """What the sample bag holds, as the reader's records."""
    expected = []
    for i in range(N_IMU):
        t = T0 + i * 0.01
        roll = 0.1 * math.sin(2 * math.pi * t / 8.0)
        has = i % 100 != 50
        expected.append(
            records.ImuRecord(t, _quaternion(roll) if has else None, (0.01 * i, -0.5, 0.25), (0.1, 0.2, 9.8 + i * 1e-4))
        )
        if i % 100 == 0:
            expected.append(records.SpeedRecord(t, math.hypot(6.0, 0.5)))
            expected.append(records.HeadingRecord(t, 123.5))
            expected.append(records.WavePeriodRecord(t, 9.5))
            expected.append(records.WaveDirectionRecord(t, 270.0))
    return expected


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    """A bag with all five topics over several 64 KiB chunks (about 30 s at 100 Hz)."""
    path = tmp_path_factory.mktemp("bags") / "sample.mcap"
    with bag_writer.BagWriter(path, chunk_size=64 * 1024) as writer:
        for record in _expected():
            if isinstance(record, records.ImuRecord):
                i = round((record.t_s - T0) / 0.01)
                writer.write_imu(
                    record.t_s,
                    record.orientation_xyzw or (0.0, 0.0, 0.0, 1.0),
                    record.angular_velocity,
                    record.linear_acceleration,
                    frame_id="imu_link" if i % 7 else "imu",
                    has_orientation=record.orientation_xyzw is not None,
                )
            elif isinstance(record, records.SpeedRecord):
                writer.write_speed(record.t_s, 6.0, 0.5)
            elif isinstance(record, records.HeadingRecord):
                writer.write_heading(record.t_s, record.heading_deg)
            elif isinstance(record, records.WavePeriodRecord):
                writer.write_wave(record.t_s, 9.5, 270.0)
    return path


def _assert_same(got, want):
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        assert type(g) is type(w)
        assert g.t_s == pytest.approx(w.t_s, abs=1e-6)
        for field in type(w).__dataclass_fields__:
            if field != "t_s":
                assert (
                    getattr(g, field) == pytest.approx(getattr(w, field), rel=1e-15, abs=1e-15)
                    if getattr(w, field) is not None
                    else getattr(g, field) is None
                )


def test_round_trip_values(sample):
    problems = []
    got = list(mcap_reader.read_bag(sample, problems=problems))
    _assert_same(got, _expected())
    assert problems == []
    # Stamps survive exactly at the 1.7e9 s epoch: float seconds -> (sec, nanosec) -> float.
    assert [r.t_s for r in got if isinstance(r, records.ImuRecord)][:3] == [T0, T0 + 0.01, T0 + 0.02]


def test_rosbag2_layout(sample):
    with open(sample, "rb") as file:
        reader = make_reader(file)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert len(summary.chunk_indexes) > 3 and {c.compression for c in summary.chunk_indexes} == {"zstd"}
        schemas = {s.name: s for s in summary.schemas.values()}
        imu = schemas["sensor_msgs/msg/Imu"]
        assert imu.encoding == "ros2msg"
        text = imu.data.decode()
        share = Path(sys.prefix, "share")
        assert text.startswith((share / "sensor_msgs/msg/Imu.msg").read_text())
        assert [line for line in text.splitlines() if line.startswith("MSG: ")] == [
            "MSG: geometry_msgs/Quaternion",
            "MSG: geometry_msgs/Vector3",
            "MSG: std_msgs/Header",
            "MSG: builtin_interfaces/Time",
        ]
        assert "\n" + "=" * 80 + "\nMSG: std_msgs/Header\n" + (share / "std_msgs/msg/Header.msg").read_text() in text
        twist = schemas["geometry_msgs/msg/TwistStamped"].data.decode()
        assert [line for line in twist.splitlines() if line.startswith("MSG: ")] == [
            "MSG: geometry_msgs/Twist",
            "MSG: geometry_msgs/Vector3",
            "MSG: std_msgs/Header",
            "MSG: builtin_interfaces/Time",
        ]
        assert "MSG:" not in schemas["std_msgs/msg/Float64"].data.decode()
        for channel in summary.channels.values():
            assert channel.message_encoding == "cdr"
            assert channel.metadata["offered_qos_profiles"] == bag_writer.OFFERED_QOS_PROFILES
            assert channel.metadata["topic_type_hash"].startswith("RIHS01_")
        for _, _, message in reader.iter_messages():
            assert message.log_time == message.publish_time
    # mcap_ros2 builds its decoders from our schema texts alone (a check of their dependencies).
    from mcap_ros2.reader import read_ros2_messages

    decoded = [m for m in read_ros2_messages(str(sample)) if m.channel.topic == "/speed"]
    assert [(m.ros_msg.twist.linear.x, m.ros_msg.twist.linear.y) for m in decoded] == [(6.0, 0.5)] * (N_IMU // 100)


def test_rosbags_reads_our_bag(sample):
    from rosbags.highlevel import AnyReader

    want = _expected()
    imu = [r for r in want if isinstance(r, records.ImuRecord)]
    with AnyReader([sample]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == {
            "/imu/data": N_IMU,
            "/speed": N_IMU // 100,
            "/heading": N_IMU // 100,
            "/wave/period": N_IMU // 100,
            "/wave/direction": N_IMU // 100,
        }
        assert {c.topic: c.msgtype for c in reader.connections}["/imu/data"] == "sensor_msgs/msg/Imu"
        qos = reader.connections[0].ext.offered_qos_profiles[0]
        assert qos.reliability.name == "RELIABLE" and qos.durability.name == "VOLATILE"
        got = {}
        for connection, timestamp, raw in reader.messages():
            got.setdefault(connection.topic, []).append((timestamp, reader.deserialize(raw, connection.msgtype)))
    for (timestamp, m), w in zip(got["/imu/data"], imu, strict=True):
        assert m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 == pytest.approx(w.t_s, abs=1e-6)
        assert timestamp == m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
        if w.orientation_xyzw is None:
            assert m.orientation_covariance[0] == -1.0
        else:
            assert (m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w) == w.orientation_xyzw
        assert (m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z) == w.angular_velocity
        assert (m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z) == w.linear_acceleration
    assert all(m.twist.linear.x == 6.0 and m.twist.linear.y == 0.5 for _, m in got["/speed"])
    assert [m.data for _, m in got["/heading"]] == [123.5] * (N_IMU // 100)
    assert got["/wave/period"][0][1].data == 9.5 and got["/wave/direction"][0][1].data == 270.0


def test_rclpy_deserializes_raw_payloads(sample):
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import Imu
    from std_msgs.msg import Float64

    imu = [r for r in _expected() if isinstance(r, records.ImuRecord)]
    with open(sample, "rb") as file:
        messages = list(make_reader(file).iter_messages(topics=["/imu/data", "/heading"]))
    raw_imu = [m for _, c, m in messages if c.topic == "/imu/data"]
    assert len(raw_imu) == N_IMU
    for message, w in zip(raw_imu, imu, strict=True):
        m = deserialize_message(message.data, Imu)
        assert m.header.frame_id in ("imu_link", "imu")
        assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == message.log_time
        assert tuple(m.angular_velocity.__getattribute__(a) for a in "xyz") == w.angular_velocity
        assert (m.orientation_covariance[0] == -1.0) == (w.orientation_xyzw is None)
    heading = [deserialize_message(m.data, Float64).data for _, c, m in messages if c.topic == "/heading"]
    assert heading == [123.5] * (N_IMU // 100)


def _assert_arrays_match_records(arrays, read):
    imu = [r for r in read if isinstance(r, records.ImuRecord)]
    assert len(arrays["t_s"]) == len(imu)
    np.testing.assert_array_equal(arrays["t_s"], [r.t_s for r in imu])
    np.testing.assert_array_equal(arrays["has_orientation"], [r.orientation_xyzw is not None for r in imu])
    np.testing.assert_array_equal(
        arrays["orientation"], np.reshape([r.orientation_xyzw or (np.nan,) * 4 for r in imu], (-1, 4))
    )
    np.testing.assert_array_equal(arrays["angular_velocity"], np.reshape([r.angular_velocity for r in imu], (-1, 3)))
    np.testing.assert_array_equal(
        arrays["linear_acceleration"], np.reshape([r.linear_acceleration for r in imu], (-1, 3))
    )


def test_imu_arrays_equal_read_bag(sample):
    # Two frame_id lengths ("imu", "imu_link") exercise two fixed layouts.
    _assert_arrays_match_records(mcap_reader.read_imu_arrays(sample), list(mcap_reader.read_bag(sample)))


def test_kvlcc2_imu_arrays_equal_read_bag():
    _assert_arrays_match_records(mcap_reader.read_imu_arrays(KVLCC2_BAG), list(mcap_reader.read_bag(KVLCC2_BAG)))


def _imu_times(read):
    return [r.t_s for r in read if isinstance(r, records.ImuRecord)]


def test_truncated_bag_keeps_what_precedes_the_cut(sample, tmp_path):
    full = list(mcap_reader.read_bag(sample))
    data = sample.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    problems = []
    got = list(mcap_reader.read_bag(cut, problems=problems))
    assert 0.5 * len(full) < len(got) < 0.65 * len(full)  # the summary is the file's last few %
    assert got == full[: len(got)]
    assert len(problems) == 1 and "truncated" in problems[0]
    arrays_problems = []
    arrays = mcap_reader.read_imu_arrays(cut, problems=arrays_problems)
    assert arrays_problems == problems
    _assert_arrays_match_records(arrays, got)


def _ns(t_s):
    sec, nsec = bag_writer.split_stamp(t_s)
    return sec * 10**9 + nsec


def _chunk(path, number):
    with open(path, "rb") as file:
        return make_reader(file).get_summary().chunk_indexes[number]


@pytest.mark.parametrize("number", [0, 2])  # chunk 0 also holds the schemas and channels
def test_corrupt_chunk_is_skipped_and_the_rest_read(sample, tmp_path, number):
    full = list(mcap_reader.read_bag(sample))
    chunk = _chunk(sample, number)
    data = bytearray(sample.read_bytes())
    middle = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[middle : middle + 64] = bytes(64)
    broken = tmp_path / "corrupt.mcap"
    broken.write_bytes(data)
    problems = []
    got = list(mcap_reader.read_bag(broken, problems=problems))
    lost = [r for r in full if chunk.message_start_time <= _ns(r.t_s) <= chunk.message_end_time]
    assert 100 < len(lost) < len(full) / 3
    assert got == [r for r in full if r not in lost]
    assert _imu_times(got)[-1] == _imu_times(full)[-1]  # data after the damage is kept
    assert len(problems) == 1 and "corrupt chunk" in problems[0]


def test_corrupt_record_length_resumes_at_next_chunk(sample, tmp_path):
    full = list(mcap_reader.read_bag(sample))
    chunk = _chunk(sample, 1)
    data = bytearray(sample.read_bytes())
    data[chunk.chunk_start_offset + 1 : chunk.chunk_start_offset + 9] = struct.pack("<Q", 2**62)
    broken = tmp_path / "length.mcap"
    broken.write_bytes(data)
    problems = []
    got = list(mcap_reader.read_bag(broken, problems=problems))
    assert got == [r for r in full if not chunk.message_start_time <= _ns(r.t_s) <= chunk.message_end_time]
    assert len(got) < len(full) and len(problems) == 1 and "resuming" in problems[0]


@pytest.mark.parametrize("content", [b"", b"MCAP", b"time,x,y\n0,1,2\n" * 10])
def test_not_mcap_raises_bag_error(tmp_path, content):
    path = tmp_path / "not.mcap"
    path.write_bytes(content)
    with pytest.raises(records.BagError, match="not an MCAP file"):
        mcap_reader.read_bag(path)
    with pytest.raises(records.BagError):
        mcap_reader.read_imu_arrays(path)


def test_missing_file_raises_bag_error(tmp_path):
    with pytest.raises(records.BagError, match="cannot open"):
        mcap_reader.read_bag(tmp_path / "absent.mcap")


def test_wrong_schema_on_imu_topic_is_a_problem(tmp_path):
    path = tmp_path / "wrong.mcap"
    with bag_writer.BagWriter(path, topics={"heading": "/imu/data"}) as writer:
        for i in range(10):
            writer.write_heading(T0 + i, 42.0)
            writer.write_speed(T0 + i, 3.0)
    problems = []
    got = list(mcap_reader.read_bag(path, problems=problems))
    assert got == [records.SpeedRecord(T0 + i, 3.0) for i in range(10)]
    assert problems == [
        "/imu/data has type std_msgs/msg/Float64 (cdr), expected sensor_msgs/msg/Imu (cdr): its messages are skipped"
    ]
    assert len(mcap_reader.read_imu_arrays(path)["t_s"]) == 0


def _raw_imu_bag(path, payloads):
    """A bag with hand-made /imu/data payloads (no rclpy involved)."""
    with open(path, "wb") as file:
        writer = Writer(file)
        writer.start(profile="ros2")
        schema = writer.register_schema(
            "sensor_msgs/msg/Imu", "ros2msg", bag_writer.message_definition("sensor_msgs/msg/Imu").encode()
        )
        channel = writer.register_channel("/imu/data", "cdr", schema, {"offered_qos_profiles": ""})
        for i, payload in enumerate(payloads):
            writer.add_message(channel, log_time=int(T0 * 1e9) + i, publish_time=0, data=payload)
        writer.finish()


def _big_endian_imu(sec, nsec, roll):
    head = b"\x00\x00\x00\x00" + struct.pack(">iII", sec, nsec, 4) + b"imu\x00"  # 4 + 16 bytes: 8-aligned
    values = [*_quaternion(roll)] + [0.0] * 9 + [1.0, 2.0, 3.0] + [0.0] * 9 + [0.0, 0.0, 9.81] + [0.0] * 9
    return head + struct.pack(">37d", *values)


def test_fallback_decoder_and_undecodable_messages(tmp_path):
    path = tmp_path / "raw.mcap"
    _raw_imu_bag(
        path,
        [_big_endian_imu(1_700_000_000, 5, 0.2), b"\x00\x01\x00\x00garbage", _big_endian_imu(1_700_000_001, 0, -0.1)],
    )
    problems = []
    got = list(mcap_reader.read_bag(path, problems=problems))
    assert [r.t_s for r in got] == [pytest.approx(T0 + 5e-9, abs=1e-7), T0 + 1]
    assert got[0].orientation_xyzw == pytest.approx(_quaternion(0.2))
    assert got[1].angular_velocity == (1.0, 2.0, 3.0) and got[1].linear_acceleration == (0.0, 0.0, 9.81)
    assert len(problems) == 1 and "/imu/data: undecodable message" in problems[0]
    arrays_problems = []
    _assert_arrays_match_records(mcap_reader.read_imu_arrays(path, problems=arrays_problems), got)
    assert arrays_problems == problems


def test_many_undecodable_messages_are_counted_not_listed(tmp_path):
    path = tmp_path / "bad.mcap"
    _raw_imu_bag(path, [b"\x00\x01\x00\x00bad"] * 50)
    problems = []
    assert list(mcap_reader.read_bag(path, problems=problems)) == []
    assert len(problems) == 6 and problems[-1] == "/imu/data: 50 undecodable messages in all, skipped"


# --- the KVLCC2 bag -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def kvlcc2():
    table = np.loadtxt(KVLCC2_CSV, delimiter=",", skiprows=1)
    columns = dict(zip(["time", "x", "y", "z", "phi", "theta", "psi"], table.T, strict=True))
    return columns, mcap_reader.read_imu_arrays(KVLCC2_BAG)


def test_kvlcc2_bag_reproduces_the_csv_angles(kvlcc2):
    csv, imu = kvlcc2
    assert KVLCC2_BAG.stat().st_size < 2_000_000
    assert len(imu["t_s"]) == len(csv["time"]) == 9166
    np.testing.assert_allclose(imu["t_s"], T0 + csv["time"], rtol=0, atol=1e-6)
    x, y, z, w = imu["orientation"].T
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1, 1))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    np.testing.assert_allclose(roll, csv["phi"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(pitch, -csv["theta"], rtol=0, atol=1e-9)  # FRD bow-up -> FLU bow-down
    heading = np.mod(math.pi / 2 - yaw, 2 * math.pi)  # compass = 90 deg - ENU yaw
    np.testing.assert_allclose(np.angle(np.exp(1j * (heading - csv["psi"]))), 0.0, atol=1e-9)
    # The README's numbers: released from about 9.5 deg, decaying to about 3 deg.
    assert 9.0 < np.degrees(np.abs(roll)).max() < 10.0
    assert 2.0 < np.degrees(np.abs(roll[csv["time"] > 85])).max() < 4.0


def test_kvlcc2_gyro_and_gravity_agree_with_the_roll_angle(kvlcc2):
    csv, imu = kvlcc2
    # Integrating the body roll rate gives the roll angle back (pitch and yaw are tiny).
    p = imu["angular_velocity"][:, 0]
    integrated = np.concatenate([[0.0], np.cumsum(np.diff(csv["time"]) * (p[1:] + p[:-1]) / 2)])
    assert np.abs(integrated - (csv["phi"] - csv["phi"][0])).max() < np.radians(0.05)
    # The gravity vector alone gives roll (the no-orientation fallback) and has magnitude g.
    a = imu["linear_acceleration"]
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), 9.80665, rtol=1e-12)
    np.testing.assert_allclose(np.arctan2(a[:, 1], a[:, 2]), csv["phi"], atol=1e-9)


def test_kvlcc2_bag_regenerates_bit_for_bit(tmp_path):
    sys.path.insert(0, str(REPO / "bags"))
    try:
        import make_kvlcc2
    finally:
        sys.path.remove(str(REPO / "bags"))
    out = tmp_path / "again.mcap"
    assert make_kvlcc2.make(make_kvlcc2.DEFAULT_CSV, out) == 9166
    assert out.read_bytes() == KVLCC2_BAG.read_bytes()


def test_kvlcc2_params_file():
    p = params.load_yaml(KVLCC2_PARAMS)
    assert p["ship.beam_m"] == pytest.approx(58 / 68, rel=1e-5)
    assert p["ship.length_m"] == pytest.approx(320 / 68, rel=1e-5)
    assert p["ship.draught_m"] == pytest.approx(20.8 / 68, rel=1e-5)
    assert p["ship.gm_reference_m"] == 0.0 and isinstance(p["ship.rolling_coefficient"], float)
    # Weiss / IMO A.749: GM = (2 C B / T0)^2 with the README's T0 = 2.54 s gives the true
    # model GM 5.73 m / 68 within 1 %.
    gm = (2 * p["ship.rolling_coefficient"] * p["ship.beam_m"] / 2.54) ** 2
    assert gm == pytest.approx(5.73 / 68, rel=0.01)


def test_random_damage_never_raises_and_never_invents_data(sample, tmp_path):
    """120 seeded corruptions (byte bursts anywhere, random cuts): records read are always a
    subsequence of the intact bag's, and every loss is reported."""
    full = list(mcap_reader.read_bag(sample))
    data = sample.read_bytes()
    rng = np.random.default_rng(21337)
    path = tmp_path / "fuzz.mcap"
    for trial in range(120):
        damaged = bytearray(data)
        if trial % 4 == 3:
            damaged = damaged[: rng.integers(8, len(data))]
        else:
            at = int(rng.integers(8, len(data) - 16))
            damaged[at : at + int(rng.integers(1, 16))] = rng.integers(0, 256, 16, dtype=np.uint8).tobytes()[:16]
            damaged = damaged[: len(data)]
        path.write_bytes(bytes(damaged))
        problems = []
        got = list(mcap_reader.read_bag(path, problems=problems))
        remaining = iter(full)
        assert all(any(record == r for r in remaining) for record in got), trial
        if len(got) < len(full):
            assert problems, trial
        arrays = mcap_reader.read_imu_arrays(path)
        _assert_arrays_match_records(arrays, got)
