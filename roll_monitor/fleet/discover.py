"""Find the voyages in a fleet's tree of recordings, and fingerprint their content.

Layout, as the ships deliver it (docs/fleet.md)::

    ROOT/SHIP/params.yaml                  the ship's particulars (ROS 2 params YAML)
    ROOT/SHIP/VOYAGE.mcap                  a voyage in one bag
    ROOT/SHIP/VOYAGE.params.yaml           optional: this voyage's params (its loading condition)
    ROOT/SHIP/VOYAGE/*.mcap                a voyage split over bags (rosbag2 splits), in order
    ROOT/SHIP/VOYAGE/params.yaml           optional: this voyage's params

A voyage's params file is its own one if present, else the ship's, else none (the engine's
defaults: T0 and D still come, GM needs the beam). The bags of a split voyage are taken in the
order of the folder's rosbag2 `metadata.yaml` (`relative_file_paths`) when it lists them, else in
natural order of their names (`v_2.mcap` before `v_10.mcap`).

The content hash of a voyage is SHA-256 over a format tag, the SHA-256 of each bag's bytes in
replay order, and the SHA-256 of its params file's bytes: the same recordings with the same
particulars give the same hash, wherever the tree lies.
"""

from __future__ import annotations

import hashlib
import os
import re
from dataclasses import dataclass
from pathlib import Path

import yaml

SHIP_PARAMS = "params.yaml"
HASH_FORMAT = b"roll_monitor fleet voyage v1\n"
_READ_BLOCK = 1 << 20


@dataclass(frozen=True)
class BagFile:
    """One bag of a voyage: its path relative to ROOT, and what identifies its bytes."""

    path: str
    size: int
    mtime_ns: int
    sha256: str = ""


@dataclass(frozen=True)
class Voyage:
    ship: str
    voyage: str  # the bag's stem or the folder's name, under the ship folder
    root: str  # absolute ROOT
    bags: tuple[BagFile, ...]
    params_path: str | None  # relative to ROOT
    params_sha256: str = ""
    content_hash: str = ""

    def absolute(self, relative: str) -> str:
        return os.path.join(self.root, relative)


def _natural_key(name: str):
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name)]


def _visible(path: Path) -> bool:
    return not path.name.startswith(".")


def _split_order(folder: Path, problems: list[str], root: Path) -> list[Path]:
    """The bags of a split voyage in recording order."""
    found = sorted(
        (p for p in folder.glob("*.mcap") if p.is_file() and _visible(p)), key=lambda p: _natural_key(p.name)
    )
    metadata = folder / "metadata.yaml"
    if not metadata.is_file():
        return found
    try:
        info = yaml.safe_load(metadata.read_text()) or {}
        listed = list(info["rosbag2_bagfile_information"]["relative_file_paths"])
    except (OSError, yaml.YAMLError, KeyError, TypeError) as error:
        problems.append(
            f"{folder.relative_to(root)}/metadata.yaml: unreadable ({type(error).__name__}), bags taken in name order"
        )
        return found
    ordered = [folder / name for name in listed if (folder / name) in found]
    missing = [name for name in listed if (folder / name) not in found]
    if missing:
        problems.append(
            f"{folder.relative_to(root)}: metadata.yaml lists {len(missing)} bag(s) not found: "
            + ", ".join(missing[:3])
        )
    return ordered + [p for p in found if p not in ordered]


def _bag_file(path: Path, root: Path) -> BagFile:
    stat = path.stat()
    return BagFile(str(path.relative_to(root)), stat.st_size, stat.st_mtime_ns)


def _ship_voyages(ship: Path, root: Path, problems: list[str]) -> list[Voyage]:
    ship_params = ship / SHIP_PARAMS
    found: dict[str, tuple] = {}
    for item in sorted(ship.iterdir(), key=lambda p: _natural_key(p.name)):
        if not _visible(item):
            continue
        if item.is_file() and item.suffix == ".mcap":
            name, bags, own = item.stem, [item], item.with_name(item.stem + ".params.yaml")
        elif item.is_dir():
            name, bags, own = item.name, _split_order(item, problems, root), item / SHIP_PARAMS
            if not bags:
                problems.append(f"{item.relative_to(root)}: no .mcap files in this folder, skipped")
                continue
        else:
            continue
        if name in found:
            problems.append(f"{item.relative_to(root)}: a second voyage named {name!r} in {ship.name}, skipped")
            continue
        found[name] = (bags, own)
    if not found:
        problems.append(f"{ship.name}: no voyages in this ship folder")
        return []
    orphans = [name for name, (_, own) in found.items() if not own.is_file()] if not ship_params.is_file() else []
    if orphans:
        problems.append(
            f"{ship.name}: no {SHIP_PARAMS}: {len(orphans)} voyage(s) without their own params "
            "run on the engine's defaults (no GM without the beam)"
        )
    voyages = []
    for name, (bags, own) in found.items():
        params = own if own.is_file() else ship_params if ship_params.is_file() else None
        voyages.append(
            Voyage(
                ship.name,
                name,
                str(root),
                tuple(_bag_file(b, root) for b in bags),
                None if params is None else str(params.relative_to(root)),
            )
        )
    return voyages


def discover(root: str | os.PathLike) -> tuple[list[Voyage], list[str]]:
    """Every voyage under ROOT (sorted by ship, then voyage) and one line per thing skipped."""
    root = Path(root).resolve()
    problems: list[str] = []
    voyages: list[Voyage] = []
    for entry in sorted(root.iterdir(), key=lambda p: _natural_key(p.name)):
        if not _visible(entry):
            continue
        if entry.is_file():
            if entry.suffix == ".mcap":
                problems.append(f"{entry.name}: a bag outside any ship folder, skipped")
            continue
        try:
            voyages.extend(_ship_voyages(entry, root, problems))
        except OSError as error:  # an unreadable ship folder or bag: that ship is left out, not the fleet
            problems.append(f"{entry.name}: cannot read: {error.strerror or error}, ship skipped")
    return voyages, problems


def file_sha256(path: str) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as file:
        for block in iter(lambda: file.read(_READ_BLOCK), b""):
            digest.update(block)
    return digest.hexdigest()


def fingerprint(voyage: Voyage, known: dict | None = None) -> Voyage:
    """The voyage with every bag's SHA-256, its params file's and the content hash filled in.

    `known` maps (path, size, mtime_ns) to a SHA-256 from an earlier run: a bag whose path, size
    and modification time are unchanged is not read again. Raises OSError if a file cannot be read."""
    known = known or {}
    bags = []
    for bag in voyage.bags:
        sha = known.get((bag.path, bag.size, bag.mtime_ns)) or file_sha256(voyage.absolute(bag.path))
        bags.append(BagFile(bag.path, bag.size, bag.mtime_ns, sha))
    params_sha = (
        file_sha256(voyage.absolute(voyage.params_path)) if voyage.params_path else hashlib.sha256().hexdigest()
    )
    digest = hashlib.sha256(HASH_FORMAT)
    for bag in bags:
        digest.update(bytes.fromhex(bag.sha256))
    digest.update(bytes.fromhex(params_sha))
    return Voyage(
        voyage.ship, voyage.voyage, voyage.root, tuple(bags), voyage.params_path, params_sha, digest.hexdigest()
    )
