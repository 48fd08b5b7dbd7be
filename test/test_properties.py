"""Property-based tests (hypothesis): the engine and the IMU decoder under bad input.

Engine: a clean roll signal is damaged at random (NaN/±inf/huge values, zero and non-unit
quaternions, stamps going backwards, duplicates, gaps of any length, clock resets, rate
changes mid-stream, bad speed/heading/wave values). The engine never raises, never reports
a NaN or infinite estimate, counts every rejected IMU sample, and `add_imu_batch` gives the
same result as `add_imu` sample by sample.
Decoder: valid CDR Imu payloads (any float64 bit pattern, any frame_id) decode in bulk to
exactly what rclpy's own deserializer reads; damaged payloads never raise and the bulk and
per-message decoders agree. Files: random damage never raises out of replay and the batched
replay equals the per-record replay.
The parameters' properties are in test_properties_params.py; the example budget
(ROLL_MONITOR_FUZZ_SCALE) in fuzzing.py.
"""

import math
import struct
from dataclasses import asdict

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from compare import assert_same
from fuzzing import any_float, examples, non_finite
from roll_monitor.io import bag_writer, cdr, mcap_reader, mcap_scan
from roll_monitor.core import config as params
from roll_monitor.io import replay
from roll_monitor.core.monitor import RollMonitor  # registers the risk/onset/advisory parameters
from roll_monitor.core.timebase import TimeBaseConfig

T_EPOCH = 1_700_000_000.0
N_SAMPLES = 1200
gap_s = st.floats(1e-4, 1e7).map(lambda x: x)  # "gaps of every length": up to 116 days

fault = st.one_of(
    st.tuples(st.just("quat_value"), st.integers(0, 3), any_float),  # one component NaN/inf/huge/tiny
    st.tuples(st.just("quat_zero"), st.just(0), st.just(0.0)),
    st.tuples(
        st.just("quat_scale"),
        st.just(0),
        st.one_of(st.sampled_from([1e-300, 1e-10, 0.5, 2.0, 1e10, 1e300]), st.floats(1e-6, 1e6)),
    ),
    st.tuples(st.just("stamp"), st.just(0), any_float),  # the stamp itself replaced
    st.tuples(st.just("back"), st.just(0), st.floats(1e-9, 1e9)),  # one sample behind
    st.tuples(st.just("duplicate"), st.just(0), st.just(0.0)),
    st.tuples(st.just("gap"), st.just(0), gap_s),
    st.tuples(st.just("clock_reset"), st.just(0), st.floats(1.0, 1e9)),  # all later stamps shifted back
    st.tuples(st.just("rate"), st.just(0), st.floats(0.05, 20.0)),  # sample interval scaled from here on
    st.tuples(st.just("gyro"), st.integers(0, 5), any_float),  # no orientation: gyro + gravity, one value bad
    st.tuples(st.just("speed"), st.just(0), any_float),
    st.tuples(st.just("heading"), st.just(0), any_float),
    st.tuples(st.just("wave_period"), st.just(0), any_float),
    st.tuples(st.just("wave_direction"), st.just(0), any_float),
)
SLOW = {
    "speed": "set_speed",
    "heading": "set_heading",
    "wave_period": "set_wave_period",
    "wave_direction": "set_wave_direction",
}


@st.composite
def streams(draw):
    """A list of ("imu", t, q or None, gyro, accel) and (slow name, t, value) calls."""
    rate_hz = draw(st.sampled_from([1.0, 10.0, 50.0, 100.0, 1000.0]))
    period_s = N_SAMPLES / rate_hz / draw(st.floats(6.0, 30.0))  # 6..30 cycles: estimates do happen
    amplitude = draw(st.floats(0.001, 1.2))
    damping = draw(st.sampled_from([0.0, 0.02, 0.1]))
    faults = draw(st.dictionaries(st.integers(0, N_SAMPLES - 1), fault, max_size=60))
    calls, t, dt = [], T_EPOCH, 1.0 / rate_hz
    for i in range(N_SAMPLES):
        kind, index, value = faults.get(i, (None, 0, 0.0))
        if kind == "gap":
            t += value
        elif kind == "clock_reset":
            t -= value
        elif kind == "rate":
            dt *= value
        t += dt
        elapsed = t - T_EPOCH
        roll = (
            amplitude
            * math.exp(-damping * 2 * math.pi / period_s * max(elapsed, 0.0))
            * math.cos(2 * math.pi * elapsed / period_s)
        )
        pitch = 0.3 * amplitude * math.sin(4 * math.pi * elapsed / period_s)
        q = [
            math.sin(roll / 2) * math.cos(pitch / 2),
            math.cos(roll / 2) * math.sin(pitch / 2),
            -math.sin(roll / 2) * math.sin(pitch / 2),
            math.cos(roll / 2) * math.cos(pitch / 2),
        ]
        gyro_accel = [0.0, 0.0, 0.0, 0.0, 9.81 * math.sin(roll), 9.81 * math.cos(roll)]
        stamp = t
        if kind == "quat_value":
            q[index] = value
        elif kind == "quat_zero":
            q = [0.0, 0.0, 0.0, 0.0]
        elif kind == "quat_scale":
            q = [c * value for c in q]
        elif kind == "stamp":
            stamp = value
        elif kind == "back":
            stamp = t - value
        elif kind == "duplicate" and calls:
            stamp = next(c[1] for c in reversed(calls) if c[0] == "imu")
        elif kind == "gyro":
            gyro_accel[index] = value
        elif kind in SLOW:
            calls.append((kind, t, value))
        if kind == "gyro":
            calls.append(("imu", stamp, None, tuple(gyro_accel[:3]), tuple(gyro_accel[3:])))
        else:
            calls.append(("imu", stamp, tuple(q), (0.0, 0.0, 0.0), (0.0, 0.0, 9.81)))
    return calls


def run_per_sample(calls):
    engine = RollMonitor({"ship.beam_m": 16.0, "ship.length_m": 100.0, "ship.draught_m": 6.0})
    accepted = imu = slow_rejected = 0
    for call in calls:
        if call[0] == "imu":
            imu += 1
            accepted += engine.add_imu(call[1], call[2], call[3], call[4])
        else:
            before = engine.health.rejected_input_values
            getattr(engine, SLOW[call[0]])(call[1], call[2])
            slow_rejected += engine.health.rejected_input_values - before
    return engine, accepted, imu, slow_rejected


def run_batched(calls):
    """The same calls, IMU runs between slow inputs through add_imu_batch."""
    engine = RollMonitor({"ship.beam_m": 16.0, "ship.length_m": 100.0, "ship.draught_m": 6.0})
    run = []

    def flush():
        if run:
            q = np.array([c[2] if c[2] is not None else (math.nan,) * 4 for c in run], float)
            engine.add_imu_batch(
                np.array([c[1] for c in run], float),
                q,
                np.array([c[2] is not None for c in run]),
                np.array([c[3] for c in run], float),
                np.array([c[4] for c in run], float),
            )
            run.clear()

    for call in calls:
        if call[0] == "imu":
            run.append(call)
        else:
            flush()
            getattr(engine, SLOW[call[0]])(call[1], call[2])
    flush()
    return engine


REJECTIONS = (
    "rejected_nonfinite",
    "rejected_bad_quaternion",
    "rejected_time_backwards",
    "rejected_duplicate",
    "rejected_time_jump",
)


def assert_finite_estimates(engine):
    snapshot = engine.snapshot()
    assert non_finite(snapshot) == []
    assert non_finite(engine.pop_events(), "events") == []
    for value in (
        snapshot.natural_period_s,
        snapshot.damped_period_s,
        snapshot.encounter_period_s,
        snapshot.stability.gm_m,
    ):
        assert value is None or value > 0
    return snapshot


@examples(60)
@given(streams())
def test_engine_never_raises_never_nan_and_counts_rejections(calls):
    engine, accepted, imu, slow_rejected = run_per_sample(calls)
    health = assert_finite_estimates(engine).health
    assert health.samples == accepted
    rejected = sum(getattr(health, name) for name in REJECTIONS)  # IMU samples only
    assert imu - accepted == rejected, asdict(health)
    assert health.rejected_input_values == slow_rejected


def test_clock_reset_counts_each_sample_once():
    """Found by the property test below (the re-anchoring sample was counted twice)."""
    engine = RollMonitor()
    engine.add_attitude(100.0, 0.0, 0.0, 0.0)
    accepted = sum(engine.add_attitude(50.0 + i, 0.0, 0.0, 0.0) for i in range(50))
    health = engine.health
    # 50 calls 1 s apart: the first confirm_samples - 1 are rejected, the next (spanning more
    # than confirm_s) re-anchors and is kept, and the rest follow the new timeline.
    confirm = TimeBaseConfig().confirm_samples
    assert (accepted, health.samples) == (50 - (confirm - 1), 51 - (confirm - 1))
    assert health.rejected_time_backwards == confirm - 1 and health.reanchors == 1


@examples(30)
@given(streams())
def test_batch_equals_per_sample_under_bad_input(calls):
    per_sample = run_per_sample(calls)[0]
    batched = run_batched(calls)
    assert_same(batched.snapshot(), per_sample.snapshot(), "snapshot")
    assert_same(batched.pop_events(), per_sample.pop_events(), "events")
    assert_finite_estimates(per_sample)


# --- the IMU decoder ------------------------------------------------------------------------


def imu_payload(sec, nsec, frame_id: bytes, values) -> bytes:
    """sensor_msgs/Imu in little-endian XCDR1, built by hand from the IDL layout."""
    head = b"\x00\x01\x00\x00" + struct.pack("<iII", sec, nsec, len(frame_id) + 1) + frame_id + b"\x00"
    head += bytes((8 - (len(head) - 4) % 8) % 8)
    return head + struct.pack("<37d", *values)


# gyro and accelerometer marked absent (their covariance[0], words 16 and 28, = -1; REP-145)
NO_GYRO_NO_ACCEL = imu_payload(0, 0, b"", [0.0] * 16 + [-1.0] + [0.0] * 11 + [-1.0] + [0.0] * 8)
float64_bits = st.integers(0, 2**64 - 1).map(lambda bits: struct.unpack("<d", struct.pack("<Q", bits))[0])
payloads = st.builds(
    imu_payload,
    st.integers(-(2**31), 2**31 - 1),
    st.integers(0, 2**32 - 1),
    st.text(max_size=40).map(lambda s: s.replace("\x00", "").encode()),
    st.lists(st.one_of(float64_bits, any_float), min_size=37, max_size=37),
)


@pytest.fixture(scope="module")
def decoding(tmp_path_factory):
    path = tmp_path_factory.mktemp("decoder") / "one.mcap"
    with bag_writer.BagWriter(path) as writer:
        writer.write_imu(T_EPOCH, (0.0, 0.0, 0.0, 1.0))
    scan = mcap_scan.McapScan(path, [])
    channel = next(iter(scan.channels.values()))
    return mcap_reader._Decoding(scan, None), channel


def _equal_nan(a, b):
    return np.array_equal(np.asarray(a, float), np.asarray(b, float), equal_nan=True)


@examples(40)
@given(st.lists(payloads, min_size=1, max_size=20))
@example(batch=[NO_GYRO_NO_ACCEL])  # found at scale 20: the test, not the decoder, ignored REP-145 there
def test_bulk_decoder_reads_what_rclpy_reads(decoding, batch):
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import Imu

    decoder, channel = decoding
    arrays, decoded = cdr.imu_batch([(channel, 0, memoryview(p)) for p in batch], decoder)
    assert len(arrays["t_s"]) == len(batch) and decoded.all()
    for i, payload in enumerate(batch):
        m = deserialize_message(payload, Imu)
        assert arrays["t_s"][i] == m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        q, w, a = m.orientation, m.angular_velocity, m.linear_acceleration
        for name, values, covariance in (
            ("orientation", [q.x, q.y, q.z, q.w], m.orientation_covariance),
            ("angular_velocity", [w.x, w.y, w.z], m.angular_velocity_covariance),
            ("linear_acceleration", [a.x, a.y, a.z], m.linear_acceleration_covariance),
        ):
            has = covariance[0] != -1.0  # REP-145: -1 = not provided, read as NaN
            assert arrays[f"has_{name}"][i] == has
            assert _equal_nan(arrays[name][i], values if has else [math.nan] * len(values))


damage = st.one_of(
    st.tuples(st.just("truncate"), st.integers(0, 400), st.just(b"")),
    st.tuples(st.just("overwrite"), st.integers(0, 400), st.binary(min_size=1, max_size=8)),
    st.tuples(st.just("append"), st.just(0), st.binary(min_size=1, max_size=32)),
)


@examples(40)
@given(
    st.lists(
        st.one_of(st.tuples(payloads, st.lists(damage, max_size=3)), st.tuples(st.binary(max_size=400), st.just([]))),
        min_size=1,
        max_size=12,
    )
)
@example(items=[(NO_GYRO_NO_ACCEL, [])])
def test_damaged_payloads_never_raise_and_both_decoders_agree(decoding, items):
    decoder, channel = decoding
    batch = []
    for payload, changes in items:
        data = bytearray(payload)
        for how, at, extra in changes:
            if how == "truncate":
                data = data[:at]
            elif how == "overwrite":
                data[at : at + len(extra)] = extra
            else:
                data += extra
        batch.append((channel, 0, memoryview(bytes(data))))
    arrays, decoded = cdr.imu_batch(batch, decoder)
    singles = [decoder.decode("imu", channel, 0, data) for _, _, data in batch]
    records = [r for r in singles if r is not None]
    assert len(arrays["t_s"]) == len(records) and decoded.tolist() == [r is not None for r in singles]
    for i, record in enumerate(records):
        assert arrays["t_s"][i] == record.t_s
        for name, vector, width in (
            ("orientation", record.orientation_xyzw, 4),
            ("angular_velocity", record.angular_velocity, 3),
            ("linear_acceleration", record.linear_acceleration, 3),
        ):
            assert arrays[f"has_{name}"][i] == (vector is not None)  # None (REP-145 absent) is NaN in bulk
            assert _equal_nan(arrays[name][i], [math.nan] * width if vector is None else vector)


@pytest.fixture(scope="module")
def small_bag(tmp_path_factory):
    """60 s of 20 Hz roll decay with 1 Hz speed and heading, in 8 KiB chunks."""
    path = tmp_path_factory.mktemp("files") / "small.mcap"
    with bag_writer.BagWriter(path, chunk_size=8 * 1024) as writer:
        for i in range(1200):
            t = T_EPOCH + i / 20
            roll = 0.1 * math.exp(-0.03 * i / 20) * math.cos(2 * math.pi * i / 20 / 6.0)
            if i % 20 == 0:
                writer.write_speed(t, 5.0)
                writer.write_heading(t, 45.0)
            writer.write_imu(t, (math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2)))
    return path


@examples(25)
@given(
    st.lists(st.tuples(st.floats(0.0, 1.0), st.binary(min_size=1, max_size=16)), min_size=1, max_size=6),
    st.floats(0.05, 1.0),
)
# a length of 2**63 (found at scale 10)
@example(hits=[(0.25399408260704665, b"\x00\x00\x00\x00\x00\x00\x00\x80")], keep=1.0)
def test_damaged_files_never_raise_and_batched_equals_per_record(small_bag, tmp_path_factory, hits, keep):
    data = bytearray(small_bag.read_bytes())
    for where, extra in hits:
        at = int(where * (len(data) - 1))
        data[at : at + len(extra)] = extra
    path = tmp_path_factory.mktemp("damaged") / "damaged.mcap"
    path.write_bytes(bytes(data[: max(1, int(len(data) * keep))]))
    try:
        batched = replay.replay([path], params.defaults())
    except mcap_reader.BagError:
        with pytest.raises(mcap_reader.BagError):
            replay.replay([path], params.defaults(), on_record=lambda e, r: None)
        return
    per_record = replay.replay([path], params.defaults(), on_record=lambda e, r: None)
    assert batched.problems == per_record.problems
    assert all("\n" not in p for p in batched.problems)
    assert batched.imu_messages == per_record.imu_messages <= 1200
    assert_same(batched.snapshot, per_record.snapshot, "snapshot")
    assert_same(batched.events, per_record.events, "events")
    assert non_finite(batched.snapshot) == []
