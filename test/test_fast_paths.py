"""The engine's shortcuts give the numbers of the plain computations they replace, bit for bit.

Each shortcut is compared with `==` against the computation it stands for (written out here as
it was before, numpy calls on the whole arrays, or the per-message path): the half-period fit
with its medians taken in Python (`decay.fit_half_period`, `decay.robust_sigma`), the roll^2-pitch
coupling computed only when the onset decision needs it (`onset.CouplingWindow.coupling_at`), the
speed, heading and wave messages of an indexed chunk decoded as numpy tables and the chunk fed
whole (`mcap_reader.read_batches(..., spans=True)`, against `read_bag` and the per-record
replay), the Imu table of one layout, the input rate's window over a run of stamps
(`InputGate.sample_many`), the seaway window's bins filled in pieces of any length and the sample
at which its next estimate falls due (`SeawayEstimator.add`, `first_due`).
"""

import itertools
import math
import random
import struct
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from roll_monitor.core import config as params
from roll_monitor.core.estimation import decay
from roll_monitor.core.estimation.cycles import HalfCycle
from roll_monitor.core.inputs import InputGate
from roll_monitor.core.risk.onset import CouplingWindow, OnsetDetector
from roll_monitor.io import bag_writer, cdr, mcap_reader, records, replay
from test_onset import V, W0, half_cycles, mathieu

T0 = 1_700_000_000.0
REPO = Path(__file__).resolve().parent.parent


def numpy_robust_sigma(values):
    return 1.4826 * float(np.median(np.abs(values - np.median(values))))


def numpy_fit_half_period(half_cycles, outlier_sigma=3.0):
    """The least-squares fit of t_k = k Td/2 + δ s_k + c_run on numpy arrays throughout."""
    times, index, run, direction = (np.asarray(column) for column in decay._crossings(half_cycles))
    index = index.astype(float)
    A = np.column_stack([index, direction] + [(run == r).astype(float) for r in np.unique(run)])
    keep = np.ones(len(times), bool)
    for _ in range(6):
        columns = np.any(A[keep] != 0, axis=0)
        used = A[keep][:, columns]
        if keep.sum() < used.shape[1] + 2:
            return None
        coef, *_ = np.linalg.lstsq(used, times[keep], rcond=None)
        residual = times - A[:, columns] @ coef
        scale = max(numpy_robust_sigma(residual[keep]), 1e-4 * abs(coef[0]))
        new_keep = keep & (np.abs(residual) <= outlier_sigma * scale)
        if np.array_equal(new_keep, keep):
            break
        keep = new_keep
    else:
        return None
    dof = keep.sum() - used.shape[1]
    if dof < 1 or coef[0] <= 0:
        return None
    rss = float(np.sum((times[keep] - used @ coef) ** 2))
    cov = np.linalg.pinv(used.T @ used) * rss / dof
    return float(coef[0]), float(math.sqrt(max(cov[0, 0], 0.0))), int(keep.sum())


def windows(count, seed=5):
    """Windows of 3 to 40 half cycles of a 7 s oscillation: jittered, some with outlying
    durations, gaps (with and without a new sequence), same-sign extremes, stamps near 1e9 s."""
    rng = random.Random(seed)
    for trial in range(count):
        t = rng.uniform(0, 1e9) if trial % 3 == 0 else 0.0
        sequence, window = 0, []
        for i in range(rng.randint(3, 40)):
            duration = rng.uniform(2, 8) if trial % 5 == 0 else 3.5 + rng.gauss(0, 0.3)
            if rng.random() < 0.05:
                duration *= 3
            if rng.random() < 0.08:
                sequence += rng.randint(0, 1)
                t += rng.uniform(0, 5)
            extreme = (-1) ** i * rng.uniform(0.001, 0.1) * (1 if rng.random() > 0.05 else -1)
            window.append(HalfCycle(t, t + duration, t + duration / 2, extreme, rng.gauss(0, 0.01), sequence))
            t += duration
        yield window


@pytest.mark.parametrize("outlier_sigma", [3.0, 2.0])
def test_fit_half_period_is_the_numpy_fit_bit_for_bit(outlier_sigma):
    fitted = 0
    for window in windows(3000):
        expected = numpy_fit_half_period(window, outlier_sigma)
        assert decay.fit_half_period(window, outlier_sigma) == expected
        without_std = decay.fit_half_period(window, outlier_sigma, with_std=False)
        assert without_std == (None if expected is None else (expected[0], None, expected[2]))
        fitted += expected is not None
    assert fitted > 2000  # most windows give a fit: the comparison is not between Nones


def test_fit_half_period_recovers_the_half_period_and_the_crossing_offset():
    # crossings of a 9 s oscillation whose up-crossings come 0.05 s late (a level error)
    window = [
        HalfCycle(4.5 * k + 0.05 * (k % 2), 4.5 * (k + 1) + 0.05 * ((k + 1) % 2), 0, (-1) ** k, 0, 0) for k in range(12)
    ]
    half, std, used = decay.fit_half_period(window)
    assert half == pytest.approx(4.5, abs=1e-12) and std < 1e-9 and used == 13


def test_robust_sigma_is_numpys_median_bit_for_bit():
    rng = np.random.default_rng(3)
    for n in range(1, 60):
        values = rng.normal(0.0, rng.uniform(1e-6, 10.0), n)
        assert decay.robust_sigma(values) == numpy_robust_sigma(values)
    assert decay.robust_sigma(rng.normal(0.0, 2.0, 100_001)) == pytest.approx(2.0, rel=0.01)  # σ of normal data


def detector_events(t, roll, pitch, te, lazy: bool):
    """The onset detector per roll half cycle, with the coupling as a value or as a function."""
    detector, window = OnsetDetector(V), CouplingWindow(V)
    events, asked, i = [], [0], 0
    for time_s, amplitude, half in half_cycles(t, roll):
        while i < t.size and t[i] <= time_s:
            window.add(t[i], roll[i], pitch[i])
            i += 1
        if lazy:
            measure = window.coupling_at(te)

            def coupling(measure=measure):
                asked[0] += 1
                return measure()
        else:
            coupling = window.value(te)
        event = detector.update(time_s, amplitude, half, te, "pitch", coupling=coupling)
        if event is not None:
            events.append(event)
    return events, asked[0]


@pytest.mark.parametrize("coupled", [True, False])
def test_coupling_asked_for_only_at_a_candidate_onset_gives_the_same_alerts(coupled):
    t, phi = mathieu(0.3, 2 * W0)  # parametric roll growing at 2 Te
    rng = np.random.default_rng(1)
    pitch = math.radians(2.0) * (np.cos(2 * W0 * t + 0.7) if coupled else rng.normal(0, 1, t.size))
    eager, _ = detector_events(t, phi, pitch, math.pi / W0, lazy=False)
    lazy, asked = detector_events(t, phi, pitch, math.pi / W0, lazy=True)
    assert lazy == eager
    assert (eager[0].inputs["roll_pitch_coupling"] > 0.9) if coupled else eager == []
    assert 0 < asked < len(half_cycles(t, phi))  # asked only once the other conditions held


# --- the slow inputs of an indexed chunk, decoded as numpy tables ---------------------------
def _twist(t_s, frame_id: bytes, vx, vy, order="<"):
    """A TwistStamped payload in XCDR1, little- or big-endian (`order`)."""
    sec, nsec = bag_writer.split_stamp(t_s)
    kind = b"\x00\x01" if order == "<" else b"\x00\x00"
    head = kind + b"\x00\x00" + struct.pack(f"{order}iII", sec, nsec, len(frame_id) + 1) + frame_id + b"\x00"
    head += b"\x00" * ((-(len(head) - 4)) % 8)
    return head + struct.pack(f"{order}6d", vx, vy, 0.0, 0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def mixed_inputs_bag(tmp_path_factory):
    """60 s of 20 Hz roll; speed with frame_ids of several lengths, some big-endian, one cut short;
    heading and wave messages plain, big-endian, empty or garbage; in small chunks."""
    path = tmp_path_factory.mktemp("inputs") / "mixed_inputs.mcap"
    with bag_writer.BagWriter(path, chunk_size=8 * 1024) as writer:
        speed = writer._channel(records.DEFAULT_TOPICS["speed"], records.SPEED_TYPE)
        heading = writer._channel(records.DEFAULT_TOPICS["heading"], records.FLOAT_TYPE)

        def raw(channel, t, data):
            ns = round(t * 1e9)
            writer._writer.add_message(channel_id=channel, log_time=ns, publish_time=ns, data=data)

        for i in range(60 * 20):
            t = T0 + i / 20
            roll = 0.1 * math.exp(-0.02 * i / 20) * math.cos(2 * math.pi * i / 20 / 8.0)
            writer.write_imu(t, (math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2)))
            if i % 20 == 3:
                second = i // 20
                frame = b"base_link"[: 1 + second % 9]
                big_endian = second % 7 == 0  # decoded by the fallback decoder
                data = _twist(t, frame, 3.0 + 0.1 * second, -0.4 * (second % 3), ">" if big_endian else "<")
                if second % 11 == 5:
                    data = data[:30]
                raw(speed, t, data)
                value = 90.0 + second
                heading_data = {
                    2: b"\x00\x00\x00\x00" + struct.pack(">d", value),  # big-endian: the fallback decoder
                    4: b"\x00\x01\x00\x00",  # no room for the float
                    6: b"garbage",
                }.get(second % 13, b"\x00\x01\x00\x00" + struct.pack("<d", value))
                raw(heading, t, heading_data)
            if i % 100 == 50:
                writer.write_wave(t, 9.0 + i / 1000, 210.0)
    return path


def test_slow_inputs_of_an_indexed_chunk_are_the_records_read_one_by_one(mixed_inputs_bag):
    bulk_problems, one_by_one_problems = [], []
    spans = list(mcap_reader.read_batches(mixed_inputs_bag, None, bulk_problems, spans=True))
    assert spans and all(isinstance(span, records.ImuSpan) for span in spans)  # indexed: whole chunks
    bulk, rows = [], 0
    for span in spans:
        bulk += [(rows + before, key, t, value) for before, key, t, value in span.inputs]
        rows += len(span.batch.t_s)
    expected, rows = [], 0
    names = {value[0]: (key, value[1]) for key, value in mcap_reader._SLOW_RECORDS.items()}
    for record in mcap_reader.read_bag(mixed_inputs_bag, None, one_by_one_problems):
        if isinstance(record, records.ImuRecord):
            rows += 1
        else:
            key, field = names[type(record)]
            expected.append((rows, key, record.t_s, getattr(record, field)))
    assert bulk == expected and bulk_problems == one_by_one_problems
    assert any("undecodable" in p for p in bulk_problems)
    speeds = [value for _, key, _, value in bulk if key == "speed"]
    assert speeds[0] == pytest.approx(3.0) and speeds[2] == pytest.approx(math.hypot(3.2, 0.8))  # |(vx, vy)|
    assert len(speeds) == 60 - len(range(5, 60, 11))  # the ones cut short are left out  # |(vx, vy)|
    assert {key for _, key, _, _ in bulk} == {"speed", "heading", "wave_period", "wave_direction"}


# --- the input rate over runs of samples -------------------------------------------------
def _gate():
    return InputGate(lambda *args: None, lambda: None)


@pytest.mark.parametrize("rate_hz", [50.0, 0.7, 10_000.0])  # the window: about 50 stamps, 1 or 2, full (4096)
def test_sample_many_is_sample_one_by_one(rate_hz):
    rng = np.random.default_rng(int(rate_hz))
    stamps = (T0 + np.cumsum(rng.uniform(0.5, 1.5, 30_000) / rate_hz)).tolist()
    one_by_one, bulk = _gate(), _gate()
    cuts = sorted(set(rng.integers(1, len(stamps), 40).tolist()))
    for start, stop in itertools.pairwise([0, *cuts, len(stamps)]):
        for t in stamps[start:stop]:
            one_by_one.sample(t)
        bulk.sample_many(stamps, start, stop)
        assert list(bulk._window) == list(one_by_one._window) and bulk.health == one_by_one.health
    if rate_hz > 1:  # below 1 Hz the one-second window holds one or two stamps: no rate to compare
        assert one_by_one.health["imu_rate_hz"] == pytest.approx(rate_hz, rel=0.05)


def _imu_payload(t_s, frame_id: bytes, words):
    sec, nsec = bag_writer.split_stamp(t_s)
    head = b"\x00\x01\x00\x00" + struct.pack("<iII", sec, nsec, len(frame_id) + 1) + frame_id + b"\x00"
    return head + b"\x00" * ((-(len(head) - 4)) % 8) + struct.pack("<37d", *words)


@pytest.mark.parametrize("frames", [[b"imu"], [b"imu", b"imu_link_0"]])  # one layout (the shortcut), or two
def test_imu_table_decodes_as_each_message_alone(frames):
    rng = np.random.default_rng(len(frames))
    payloads = [_imu_payload(T0 + i * 0.02, frames[i % len(frames)], rng.normal(0, 1, 37).tolist()) for i in range(200)]
    length = max(len(p) for p in payloads)
    padded = [p + b"\x00" * (length - len(p)) for p in payloads]  # one table: rows of one length
    t_s, values, ok = cdr.imu_fixed_layout(np.frombuffer(b"".join(padded), np.uint8).reshape(len(padded), length))
    assert ok.all()
    for i, payload in enumerate(payloads):
        sec, nsec, string_length = struct.unpack_from("<iII", payload, 4)
        start = 4 + (12 + string_length + 7) // 8 * 8
        assert t_s[i] == records.stamp_s(sec, nsec)
        assert values[i].tolist() == list(struct.unpack_from("<37d", payload, start))


@pytest.fixture(scope="module")
def inputs_first_bag(tmp_path_factory):
    """Speed, heading and waves alone for the first 40 s (chunks with no Imu in them), then 20 Hz
    roll with the inputs at 1 Hz; the speed rises so that the risk follows the inputs."""
    path = tmp_path_factory.mktemp("inputs_first") / "inputs_first.mcap"
    with bag_writer.BagWriter(path, chunk_size=2 * 1024) as writer:
        for i in range(240 * 20):
            t = T0 + i / 20
            if i % 20 == 0:
                writer.write_speed(t, 2.0 + i / 800)
                writer.write_heading(t, 90.0)
                writer.write_wave(t, 12.0, 180.0)
            if i >= 40 * 20:
                roll = 0.1 * math.exp(-0.02 * i / 20) * math.cos(2 * math.pi * i / 20 / 8.0)
                writer.write_imu(t, (math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2)))
    return path


def test_replay_of_chunks_without_imu_is_the_per_record_replay(inputs_first_bag):
    parameters = params.load_yaml(REPO / "bags" / "beam_sea_synchronous.params.yaml")
    spans = list(mcap_reader.read_batches(inputs_first_bag, None, [], spans=True))
    assert any(len(span.batch.t_s) == 0 and span.inputs for span in spans)  # some chunks hold inputs only
    batched = replay.replay([inputs_first_bag], parameters)
    per_record = replay.replay([inputs_first_bag], parameters, on_record=lambda engine, record: None)
    assert (batched.start_s, batched.end_s, batched.imu_messages) == (
        per_record.start_s,
        per_record.end_s,
        per_record.imu_messages,
    )
    assert batched.start_s == pytest.approx(T0 + 40.0)  # the accepted timeline: the first IMU sample
    assert [asdict(e) for e in batched.events] == [asdict(e) for e in per_record.events]
    assert asdict(batched.snapshot) == asdict(per_record.snapshot)
    assert batched.snapshot.natural_period_s == pytest.approx(8.0, rel=0.01)  # the free decay's period


def test_voyage_span_of_an_input_only_recording_is_its_records_span(tmp_path):
    path = tmp_path / "inputs_only.mcap"
    with bag_writer.BagWriter(path, chunk_size=1024) as writer:
        for i in range(120):
            writer.write_speed(T0 + i, 3.0)
            writer.write_heading(T0 + i + 0.5, 90.0)
    parameters = params.defaults()
    batched = replay.replay([path], parameters)
    per_record = replay.replay([path], parameters, on_record=lambda engine, record: None)
    assert (batched.start_s, batched.end_s) == (per_record.start_s, per_record.end_s) == (T0, T0 + 119.5)
    assert [asdict(e) for e in batched.events] == [asdict(e) for e in per_record.events]


def seaway_stream(seconds=900.0, rate_hz=50.0, seed=5):
    """Roll, pitch and heave at rate_hz with jitter, a few NaN channels and stamps out of order."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, seconds, 1.0 / rate_hz) + rng.uniform(0, 0.004, int(seconds * rate_hz))
    t[rng.integers(0, t.size, 20)] -= 0.6  # out of order: dropped, and counted
    roll = 0.05 * np.sin(2 * np.pi * t / 11.0) + 0.01 * rng.standard_normal(t.size)
    heave = 0.3 * np.sin(2 * np.pi * t / 8.0)
    heave[rng.integers(0, t.size, 200)] = np.nan
    return t, roll, 0.01 * np.cos(t), heave


def test_seaway_bins_do_not_depend_on_how_the_samples_are_cut():
    """`SeawayEstimator.add` in random pieces (the node's hand-overs of 256, a replay's whole
    stretches between estimates) fills its window with the same bin means as one call."""
    from roll_monitor.core.estimation.seaway import SeawayConfig, SeawayEstimator

    stream = seaway_stream()
    whole, cut = SeawayEstimator(SeawayConfig(window_s=600.0)), SeawayEstimator(SeawayConfig(window_s=600.0))
    whole.add(*stream)
    rng = np.random.default_rng(2)
    start = 0
    while start < stream[0].size:
        stop = start + int(rng.integers(1, 700))
        cut.add(*(column[start:stop] for column in stream))
        start = stop
    (t_whole, v_whole), (t_cut, v_cut) = whole._window(), cut._window()
    assert np.array_equal(t_whole, t_cut) and np.array_equal(v_whole, v_cut, equal_nan=True)
    assert whole.dropped_out_of_order == cut.dropped_out_of_order > 0


def test_first_due_is_the_first_sample_after_which_an_estimate_is_due():
    from roll_monitor.core.estimation.seaway import SeawayConfig, SeawayEstimator

    t, *channels = seaway_stream(seconds=400.0, rate_hz=10.0)
    estimator = SeawayEstimator(SeawayConfig(window_s=600.0, update_period_s=60.0))
    estimator.add(t[:700], *(c[:700] for c in channels))
    estimator._last_estimate_bin = estimator._open_bin  # as estimate() leaves it
    predicted = estimator.first_due(t[700:])
    for i in range(700, t.size):
        estimator.add(t[i], *(c[i] for c in channels))
        if estimator.due():
            break
    assert predicted == i - 700
