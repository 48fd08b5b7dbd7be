"""The repository stands alone: no tracked file reads or cites a path outside it.

A user has only the clone; a test, a script or a docstring that points at the developers' shared
folder beside the repository, or at a design note not in it, works (or reads) only on their machines.
"""

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
OUTSIDE = (
    "../" + "shared",
    "shared" + "/data",
    "DESIGN" + ".md",
    "DESIGN" + "'s",
    "seed" + " lecture",
    "seed" + " notes",
    "seed" + " convention",
    "seed" + "-convention",
    "seed" + " worked",
    "not in this" + " repository",
)


def tracked_files() -> list[Path]:
    try:
        listing = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout: the tracked files are unknown")
    return [ROOT / name for name in listing.decode().split("\0") if name]


def test_no_tracked_file_refers_outside_the_repository():
    offenders = []
    for path in tracked_files():
        if path.suffix in (".mcap", ".csv", ".png") or not path.is_file():
            continue
        text = path.read_text(errors="replace")
        offenders += [f"{path.relative_to(ROOT)}: {needle}" for needle in OUTSIDE if needle.lower() in text.lower()]
    assert not offenders, "files that refer outside the repository:\n" + "\n".join(offenders)


def test_the_kvlcc2_data_ships_with_its_licence():
    data = ROOT / "data" / "kvlcc2"
    assert (data / "model_test_21337.csv").stat().st_size > 1_000_000
    assert "MIT License" in (data / "LICENSE").read_text()
    assert "10.17632/2stvkyngj9.1" in (data / "README.md").read_text()
