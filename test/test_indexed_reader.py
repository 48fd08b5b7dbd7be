"""The indexed MCAP read (io/mcap_index.py) gives exactly what the tolerant scan gives.

The scan (McapScan, record by record) is the reference. On every bundled bag the indexed
path must be the one taken and give the same arrays, records and problem lines bit for bit;
on a bag whose message index is damaged, whose chunk fails its CRC, that has no summary, or
that holds IMU payloads outside the plain layout, it must hand over to the scan and still give
the scan's answer.
"""

import math
import struct
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from roll_monitor.io import bag_writer, mcap_reader, records
from roll_monitor.io.mcap_index import IndexedReader, NotIndexed
from roll_monitor.io.mcap_scan import McapScan

REPO = Path(__file__).resolve().parent.parent
BAGS = sorted((REPO / "bags").glob("*.mcap"))
T0 = 1_700_000_000.0


def _read(path, indexed: bool, monkeypatch):
    """(read_imu_arrays, its problems, read_batches as comparable items, their problems)."""
    with monkeypatch.context() as patch:
        if not indexed:
            patch.setattr(mcap_reader, "_indexed", lambda *args: None)
        array_problems, batch_problems = [], []
        arrays = mcap_reader.read_imu_arrays(path, problems=array_problems)
        items = list(mcap_reader.read_batches(path, problems=batch_problems))
    return arrays, array_problems, _comparable(items), batch_problems


def _comparable(items):
    """The IMU rows concatenated (bytes) and the other records with the number of IMU rows before each."""
    batches = [item for item in items if isinstance(item, records.ImuBatch)]
    rows = (
        {
            name: np.concatenate([getattr(b, name) for b in batches]).tobytes()
            for name in asdict(batches[0])
            if name != "attitude"
        }
        if batches
        else {}
    )
    others, seen = [], 0
    for item in items:
        if isinstance(item, records.ImuBatch):
            seen += len(item.t_s)
        else:
            others.append((seen, item))
    return rows, others


def assert_same_as_scan(path, monkeypatch):
    indexed, scanned = _read(path, True, monkeypatch), _read(path, False, monkeypatch)
    assert indexed[0].keys() == scanned[0].keys()
    for name in indexed[0]:
        assert indexed[0][name].dtype == scanned[0][name].dtype
        assert indexed[0][name].tobytes() == scanned[0][name].tobytes(), name
    assert indexed[1:] == scanned[1:]
    return indexed


def _indexed_reader(path, only=None):
    scan = McapScan(path, [])
    return IndexedReader(path, scan, mcap_reader._Decoding(scan, None, only=only))


@pytest.mark.parametrize("path", BAGS, ids=[p.stem for p in BAGS])
def test_bundled_bag_reads_through_its_index_as_the_scan_reads_it(path, monkeypatch):
    reader = _indexed_reader(path)
    chunks = list(reader.chunks())
    assert reader.resume_at is None and len(chunks) == len(reader.scan.chunk_indexes)  # the index was used
    arrays = assert_same_as_scan(path, monkeypatch)[0]
    assert sum(len(chunk.imu["t_s"]) for chunk in chunks) == len(arrays["t_s"]) > 1000


def _summary(path):
    with open(path, "rb") as file:
        return make_reader(file).get_summary()


def _imu_channel(summary) -> int:
    return next(c.id for c in summary.channels.values() if c.topic == records.DEFAULT_TOPICS["imu"])


def test_a_damaged_message_index_hands_over_to_the_scan(tmp_path, monkeypatch):
    source = REPO / "bags/irregular_seaway.mcap"
    summary = _summary(source)
    second = summary.chunk_indexes[1]
    at = second.message_index_offsets[_imu_channel(summary)] + 1 + 8 + 2 + 4  # the first (log_time, offset)
    data = bytearray(source.read_bytes())
    (offset,) = struct.unpack_from("<Q", data, at + 8)
    struct.pack_into("<Q", data, at + 8, offset + 3)  # points into its message, not at it
    damaged = tmp_path / "bad_index.mcap"
    damaged.write_bytes(bytes(data))
    reader = _indexed_reader(damaged)
    assert len(list(reader.chunks())) == 1 and reader.resume_at == second.chunk_start_offset
    indexed = assert_same_as_scan(damaged, monkeypatch)
    pristine = _read(source, False, monkeypatch)
    assert indexed[0]["t_s"].tobytes() == pristine[0]["t_s"].tobytes() and indexed[1] == []  # nothing lost


def test_a_chunk_failing_its_crc_is_the_scans_problem_line(tmp_path, monkeypatch):
    source = REPO / "bags/beam_sea_synchronous.mcap"
    second = _summary(source).chunk_indexes[1]
    data = bytearray(source.read_bytes())
    data[second.chunk_start_offset + second.chunk_length - 100] ^= 0xFF  # inside its compressed records
    damaged = tmp_path / "bad_chunk.mcap"
    damaged.write_bytes(bytes(data))
    indexed = assert_same_as_scan(damaged, monkeypatch)
    assert any("corrupt chunk" in line for line in indexed[1]) and len(indexed[0]["t_s"]) > 1000


def test_without_a_summary_the_scan_reads_it(tmp_path, monkeypatch):
    source = REPO / "bags/harbour_decay.mcap"
    data = bytearray(source.read_bytes())
    footer = len(data) - 8 - 20  # footer body: summary_start, summary_offset_start, summary_crc
    struct.pack_into("<QQI", data, footer, 0, 0, 0)
    bare = tmp_path / "no_summary.mcap"
    bare.write_bytes(bytes(data))
    with pytest.raises(NotIndexed):
        _indexed_reader(bare)
    indexed = assert_same_as_scan(bare, monkeypatch)
    assert indexed[0]["t_s"].tobytes() == _read(source, False, monkeypatch)[0]["t_s"].tobytes()


def _big_endian_imu(t_s, roll):
    sec, nsec = bag_writer.split_stamp(t_s)
    head = b"\x00\x00\x00\x00" + struct.pack(">iII", sec, nsec, 4) + b"imu\x00"
    return head + struct.pack(">37d", math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2), *[0.0] * 33)


def test_mixed_layouts_and_skipped_chunks(tmp_path, monkeypatch):
    """Speed alone (10 Hz) for the first minute (chunks without an IMU message), then IMU with a longer
    frame_id from 60 s, a big-endian payload at 80 s and an undecodable one at 90 s."""
    path = tmp_path / "mixed.mcap"
    with bag_writer.BagWriter(path, chunk_size=8 * 1024) as writer:
        for tenth in range(600):
            writer.write_speed(T0 + tenth / 10, 5.0)
        imu = writer._channel(records.DEFAULT_TOPICS["imu"], records.IMU_TYPE)
        for i in range(60 * 20, 120 * 20):
            t, roll = T0 + i / 20, 0.1 * math.cos(2 * math.pi * i / 20 / 8.0)
            if i % 20 == 0:
                writer.write_speed(t, 5.0)
            if i in (80 * 20, 90 * 20):
                data = _big_endian_imu(t, roll) if i == 80 * 20 else b"\x00\x01\x00\x00garbage"
                writer._writer.add_message(
                    channel_id=imu, log_time=round(t * 1e9), publish_time=round(t * 1e9), data=data
                )
            else:
                writer.write_imu(
                    t,
                    (math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2)),
                    frame_id="imu_link" if i >= 70 * 20 else "imu",
                )
    reader = _indexed_reader(path, only={"imu"})
    imu = _imu_channel(_summary(path))
    assert sum(imu not in index.message_index_offsets for index in reader.scan.chunk_indexes) >= 2
    read = list(reader.chunks())
    assert reader.resume_at is not None and 0 < len(read)  # the big-endian chunk goes to the scan
    assert all(len(chunk.imu["t_s"]) for chunk in read)  # the speed-only chunks were skipped
    indexed = assert_same_as_scan(path, monkeypatch)
    assert len(indexed[0]["t_s"]) == 60 * 20 - 1 and any("undecodable" in line for line in indexed[1])
