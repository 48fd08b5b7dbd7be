"""Hostile files (bench/make_hostile.py) through `roll-monitor analyze`, each in its own process:
peak RSS (the child's ru_maxrss from wait4), wall time, exit code against the documented one,
and stderr (one line per problem, never a traceback).

    .venv/bin/python bench/hostile_bench.py [--small] [--keep DIR]

Limits (issue 12): no file above 300 MB peak RSS or 10 s. The baseline of the same run is
`analyze` of the bundled harbour_decay bag with its params (a real 10 min recording), so the
ratios say what each hostile file costs against reading a good one.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import make_hostile  # noqa: E402

MAX_RSS_MB, MAX_SECONDS = 300.0, 10.0
TIMEOUT_S = 120.0


# Linux counts the parent's resident pages at fork in a child's ru_maxrss, so a child of a large
# process (a whole test run) would look large: a small interpreter starts the child and writes its
# ru_maxrss (KiB) to the file descriptor given as its first argument.
_MEASURED = (
    "import os, sys\n"
    "fd, command = int(sys.argv[1]), sys.argv[2:]\n"
    "pid = os.spawnv(os.P_NOWAIT, command[0], command)\n"
    "_, status, usage = os.wait4(pid, 0)\n"
    "os.write(fd, str(usage.ru_maxrss).encode())\n"
    "sys.exit(os.waitstatus_to_exitcode(status))\n"
)


def run_analyze(args: list[str]) -> dict:
    """`roll-monitor analyze ARGS --quiet` in a child process: its exit code, peak RSS (MB, the
    child's own ru_maxrss, measured by a small parent), wall time (s) and stderr."""
    read_fd, write_fd = os.pipe()
    command = [
        sys.executable,
        "-c",
        _MEASURED,
        str(write_fd),
        sys.executable,
        "-c",
        "from roll_monitor.cli import main; main()",
        "analyze",
        *args,
        "--quiet",
    ]
    with tempfile.TemporaryFile() as err:
        start = time.perf_counter()
        child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=err, pass_fds=(write_fd,))
        os.close(write_fd)
        try:
            child.wait(timeout=TIMEOUT_S)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
        seconds = time.perf_counter() - start
        with os.fdopen(read_fd, "rb") as report:
            peak_kib = int(report.read() or 0)
        err.seek(0)
        stderr = err.read().decode(errors="replace")
    return {
        "exit": child.returncode,
        "peak_rss_mb": peak_kib / 1024,
        "seconds": seconds,
        "stderr": stderr,
        "stderr_lines": len(stderr.splitlines()),
        "traceback": "Traceback" in stderr,
    }


def run_case(case: make_hostile.Case, folder) -> dict:
    """One case of the corpus in `folder` (run_analyze's result and the exit code expected)."""
    return {**run_analyze([arg.replace("{dir}", str(folder)) for arg in case.args]), "expected_exit": case.exit_code}


def bench(directory: str, small: bool = False) -> dict:
    folder = Path(directory, "hostile")
    cases = make_hostile.generate(folder, small)
    results, failures = {}, []
    bag = make_hostile.GOOD_BAG
    baseline = run_analyze([str(bag), "--params", str(bag.with_suffix(".params.yaml"))])
    print(f"  baseline: analyze {bag.name}: {baseline['peak_rss_mb']:.0f} MB peak RSS, {baseline['seconds']:.1f} s")
    print(
        f"  {'file':28s} {'exit':>4s} {'want':>4s} {'peak RSS':>9s} {'x base':>6s} {'time':>6s} {'x base':>6s}  stderr"
    )
    for case in cases:
        result = results[case.name] = run_case(case, folder)
        ok = (
            result["exit"] == case.exit_code
            and not result["traceback"]
            and result["peak_rss_mb"] <= MAX_RSS_MB
            and result["seconds"] <= MAX_SECONDS
        )
        if not ok:
            failures.append(case.name)
        first = result["stderr"].splitlines()[0] if result["stderr"] else ""
        print(
            f"  {case.name:28s} {result['exit']:4d} {case.exit_code:4d} {result['peak_rss_mb']:6.0f} MB "
            f"{result['peak_rss_mb'] / baseline['peak_rss_mb']:6.2f} {result['seconds']:5.1f}s "
            f"{result['seconds'] / baseline['seconds']:6.2f}  {result['stderr_lines']} line(s)"
            f"{'' if ok else '  FAIL'}: {first[:90]}",
            flush=True,
        )
    worst_rss = max(r["peak_rss_mb"] for r in results.values())
    worst_s = max(r["seconds"] for r in results.values())
    print(
        f"  worst: {worst_rss:.0f} MB peak RSS, {worst_s:.1f} s (limits {MAX_RSS_MB:.0f} MB, {MAX_SECONDS:.0f} s); "
        f"{'all as documented' if not failures else 'FAILED: ' + ', '.join(failures)}"
    )
    return {
        "baseline": baseline,
        "cases": results,
        "failures": failures,
        "worst_peak_rss_mb": worst_rss,
        "worst_seconds": worst_s,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--small", action="store_true", help="only the small cases (the CI set)")
    parser.add_argument("--keep", metavar="DIR", help="write the corpus in DIR and keep it")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="roll_monitor_hostile_") as temp:
        return 1 if bench(args.keep or temp, args.small)["failures"] else 0


if __name__ == "__main__":
    sys.exit(main())
