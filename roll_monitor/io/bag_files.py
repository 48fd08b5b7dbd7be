"""Which files make a recording, and in which order: bags as `ros2 bag record` writes them.

A rosbag2 recording is a folder: `metadata.yaml` and the storage files, split by
`--max-bag-size` / `--max-bag-duration` into `NAME_0.mcap`, `NAME_1.mcap`, ... `NAME_11.mcap`
(or `.db3` with the sqlite3 storage). Name order is wrong past 10 files (`_10` sorts before
`_2`), so the order is the one `metadata.yaml` lists (`rosbag2_bagfile_information:
relative_file_paths`, the order rosbag2 wrote them) where it exists, else each file's first
message time.
"""

from __future__ import annotations

from pathlib import Path

from roll_monitor.core import params_file
from roll_monitor.io import mcap_reader

BAG_SUFFIXES = (".mcap", ".db3")


def _listed(folder: Path) -> list[Path] | None:
    """The files metadata.yaml lists, in its order; None without a usable metadata.yaml."""
    metadata = folder / "metadata.yaml"
    if not metadata.is_file():
        return None
    try:
        document = params_file.read_document(metadata)
        names = document["rosbag2_bagfile_information"]["relative_file_paths"]
    except (OSError, params_file.ParamsFileError, KeyError, TypeError):
        return None
    if not isinstance(names, list) or not all(isinstance(name, str) for name in names):
        return None
    files = [folder / name for name in names]
    missing = [str(path) for path in files if not path.is_file()]
    if missing:
        raise FileNotFoundError(f"{folder}: metadata.yaml lists files that are not there: {', '.join(missing)}")
    return files


def in_time_order(files: list[Path]) -> list[Path]:
    """`files` sorted by their first message's time; files without one keep their place at the end."""

    def first(path: Path) -> tuple:
        try:
            stamp = mcap_reader.first_stamp_ns(path)
        except mcap_reader.BagError:
            stamp = None
        return (stamp is None, stamp or 0)

    return sorted(files, key=first)


def recording_files(folder) -> list[Path]:
    """The bag files of a recording folder, in recording order (FileNotFoundError if none)."""
    folder = Path(folder)
    listed = _listed(folder)
    if listed is not None:
        return listed
    found = sorted(path for path in folder.iterdir() if path.suffix in BAG_SUFFIXES and path.is_file())
    if not found:
        raise FileNotFoundError(f"{folder}: no .mcap or .db3 files in this folder")
    return in_time_order(found)


def expand(arguments) -> list[Path]:
    """Files as given, folders as `recording_files`; FileNotFoundError for a missing one."""
    files: list[Path] = []
    for name in arguments:
        path = Path(name)
        if path.is_dir():
            files.extend(recording_files(path))
        elif path.is_file():
            files.append(path)
        else:
            raise FileNotFoundError(f"{path}: no such bag")
    return files


def imu_topics_note(files, topic: str) -> str:
    """Why no IMU sample came from `topic`, when the bag has its Imu on other topics:
    ' (its sensor_msgs/msg/Imu topics: /imu/raw; give --imu-topic)', else ''."""
    found: set[str] = set()
    for path in files:
        try:
            found.update(mcap_reader.topics_of_type(path, mcap_reader.IMU_TYPE))
        except mcap_reader.BagError:
            continue
    others = sorted(found - {topic})
    if not others:
        return f" (the bag has no {mcap_reader.IMU_TYPE} topic)" if not found else ""
    return f" (its {mcap_reader.IMU_TYPE} topics: {', '.join(others)}; choose one with --imu-topic)"
