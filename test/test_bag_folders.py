"""Recordings as ROS writes them: split MCAP files (one voyage, in recording order), rosbag2
folders with metadata.yaml, sqlite3 storage; replayed, they give the same result as the whole bag."""

from pathlib import Path

import numpy as np
import pytest
from raw_mcap import write_raw

from roll_monitor.core import config as params
from roll_monitor.io import mcap_reader

REPO = Path(__file__).resolve().parent.parent

HARBOUR = REPO / "bags/harbour_decay.mcap"


def _replayed(files):
    from roll_monitor.io import replay

    parameters = params.load_yaml(HARBOUR.with_suffix(".params.yaml"))
    return replay.to_json(replay.replay(files, parameters))


@pytest.fixture(scope="module")
def harbour_result():
    return _replayed([HARBOUR])


@pytest.fixture(scope="module")
def split_voyage(tmp_path_factory):
    """harbour_decay.mcap cut into voyage_0 ... voyage_11.mcap, as `ros2 bag record
    --max-bag-duration` names them (no metadata.yaml: the order comes from the stamps)."""
    folder = tmp_path_factory.mktemp("split") / "voyage"
    folder.mkdir()
    messages = list(mcap_reader.read_raw(HARBOUR))
    for number, indices in enumerate(np.array_split(np.arange(len(messages)), 12)):
        write_raw(folder / f"voyage_{number}.mcap", [messages[i] for i in indices])
    return folder


def test_split_bags_replay_in_recording_order_not_name_order(split_voyage, harbour_result):
    from roll_monitor.io import bag_files

    files = bag_files.recording_files(split_voyage)
    assert [p.name for p in files] == [f"voyage_{i}.mcap" for i in range(12)]  # name order: 0, 1, 10, 11, 2, ...
    merged = _replayed(files)
    assert merged == harbour_result  # the same voyage: the same T0, D, GM and events
    assert _replayed(sorted(files)) != harbour_result  # what name order did


def test_metadata_yaml_file_list_decides_the_order(split_voyage, tmp_path):
    from roll_monitor.io import bag_files

    listed = [f"voyage_{i}.mcap" for i in (1, 0, *range(2, 12))]  # not the stamps' order: the list wins
    (split_voyage / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n  relative_file_paths:\n"
        + "".join(f"    - {name}\n" for name in listed)
    )
    try:
        assert [p.name for p in bag_files.recording_files(split_voyage)] == listed
        (split_voyage / "metadata.yaml").write_text(
            "rosbag2_bagfile_information:\n  relative_file_paths:\n    - voyage_0.mcap\n    - gone.mcap\n"
        )
        with pytest.raises(FileNotFoundError, match="gone.mcap"):
            bag_files.recording_files(split_voyage)
    finally:
        (split_voyage / "metadata.yaml").unlink()


@pytest.fixture(scope="module")
def db3_folder(tmp_path_factory):
    """harbour_decay.mcap's messages copied into a rosbag2 sqlite3 bag by `rosbags` (an
    independent writer of the format), as a folder with metadata.yaml and harbour.db3."""
    rosbag2 = pytest.importorskip("rosbags.rosbag2")
    from rosbags.typesys import Stores, get_typestore

    typestore = get_typestore(Stores.ROS2_JAZZY)
    folder = tmp_path_factory.mktemp("db3") / "harbour"
    with rosbag2.Writer(folder, version=9, storage_plugin=rosbag2.StoragePlugin.SQLITE3) as writer:
        connections = {}
        for m in mcap_reader.read_raw(HARBOUR):
            if m.topic not in connections:
                connections[m.topic] = writer.add_connection(m.topic, m.type_name, typestore=typestore)
            writer.write(connections[m.topic], m.log_time_ns, m.data)
    return folder


def test_sqlite3_bag_reads_as_its_mcap_twin(db3_folder, harbour_result):
    from roll_monitor.io import bag_files

    files = bag_files.recording_files(db3_folder)
    assert [p.suffix for p in files] == [".db3"]
    assert list(mcap_reader.read_bag(files[0])) == list(mcap_reader.read_bag(HARBOUR))
    assert mcap_reader.summary_counts(files[0]) == (mcap_reader.summary_counts(HARBOUR)[0], 0)
    assert _replayed(files) == harbour_result


def test_analyze_names_the_imu_topics_a_bag_has(capsys, tmp_path):
    from roll_monitor.cli import main

    with pytest.raises(SystemExit) as stop:
        main(["analyze", str(HARBOUR), "--imu-topic", "/imu/other", "--quiet"])
    assert stop.value.code == 1
    assert (
        "no usable IMU samples on /imu/other (its sensor_msgs/msg/Imu topics: /imu/data; choose one with "
        "--imu-topic)" in capsys.readouterr().err
    )
