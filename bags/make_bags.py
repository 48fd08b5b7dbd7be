"""Regenerate every simulated bag in bags/ from the bundled scenarios, bit for bit.

    .venv/bin/python bags/make_bags.py            # write bags/<scenario>.mcap + .truth.yaml + .params.yaml
    .venv/bin/python bags/make_bags.py --check    # regenerate in a temp dir, compare sha256 with bags/

Each scenario file fixes its seed, the integrator is a fixed-step RK4 and the MCAP writer is
deterministic, so the same code gives the same bytes; `--check` exits 1 on any difference.
"""

import argparse
import hashlib
import os
import sys
import tempfile
from pathlib import Path

for name, value in (
    ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"),
    ("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp"),
    ("AMENT_PREFIX_PATH", sys.prefix),
    ("ROS_LOG_DIR", os.path.join(tempfile.gettempdir(), "roslog")),
):
    os.environ.setdefault(name, value)

from roll_monitor.sim import simulate  # noqa: E402

HERE = Path(__file__).resolve().parent


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def make(out_dir: Path) -> list[Path]:
    written = []
    for name in simulate.bundled():
        rec = simulate.simulate(simulate.load_scenario(name))
        written += simulate.write_recording(rec, out_dir / f"{name}.mcap")
    return written


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare a fresh run with the files in bags/")
    args = parser.parse_args(argv)
    if not args.check:
        for path in make(HERE):
            size = path.stat().st_size
            print(
                f"{sha256(path)}  {path.name}  ({size / 1e6:.2f} MB)"
                if path.suffix == ".mcap"
                else f"{sha256(path)}  {path.name}"
            )
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        differ = [
            p.name for p in make(Path(tmp)) if not (HERE / p.name).is_file() or sha256(p) != sha256(HERE / p.name)
        ]
    print("identical" if not differ else "differ: " + ", ".join(differ))
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
