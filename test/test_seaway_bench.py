"""The seaway bench's own case runner (bench/seaway_bench.py), on one grid case: the shipped rows
and every raw method read the estimator's window as the bench tables do."""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "bench"))
import seaway_bench  # noqa: E402

from roll_monitor.core.estimation.seaway import SeawayConfig  # noqa: E402


def test_a_bench_case_gives_t0_within_2_percent_and_every_raw_method_a_row():
    """Grid 2026, case 10: an 8 s ship in a JONSWAP sea at Tp/T0 0.83 from 150°, at rest, heave in
    the IMU, 20 min. With the speed known the heave response gives T0 within 2 % of the truth, and
    the raw heave fits, which read heave and pitch from the window by name, land near it too."""
    result = seaway_bench.run_case(10, SeawayConfig(), 2026)
    t0 = result["t0"]
    estimate, std, reason = result["rows"]["shipped_speed"]
    assert reason is None and abs(estimate / t0 - 1) < 0.02 and abs(estimate - t0) < 2 * std
    for method in ("frf_heave", "ratio_heave", "frf_pitch", "ratio_pitch", "roll_spectrum"):
        assert method in result["rows"]
    assert abs(result["rows"]["frf_heave"][0] / t0 - 1) < 0.05
