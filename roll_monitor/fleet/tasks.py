"""One voyage in, its table rows out: the work of one Dask task, with no Dask in it.

`analyse(voyage)` never raises: a voyage that cannot be read becomes one row with status
`failed` and the error, so the other voyages of the fleet go on. Rows are plain dicts of
Python values (times as epoch seconds; `table` gives them their Arrow types):

- the voyage row: the final estimates of the analyze JSON (T0 ± σ and its source, GM ± σ,
  D at its amplitude, the loading computer's GM, the rejected-sample counts) and the status;
- window rows: the engine's estimate at the end of each block of `estimation.window_cycles`
  roll cycles (2 × window_cycles half cycles), the roll amplitudes within the block, and the
  block's first and last half-cycle times. The engine estimates over a sliding window of its
  latest `estimation.window_cycles` cycles, so these blocks are its successive, non-overlapping
  estimation windows, and a voyage shorter than one block gives one row for what it has;
- event rows: every event with its time and the roll amplitude then (the event's own
  roll_amplitude_deg where it carries one, else that of the last half cycle completed by then).
"""

from __future__ import annotations

import json
import math

import numpy as np

from roll_monitor import __version__
from roll_monitor.fleet.discover import Voyage
from roll_monitor.fleet.engine import EngineOutput, VoyageError, replay_voyage

OK, PARTIAL, NO_DATA, FAILED = "ok", "partial", "no_data", "failed"
DONE = (OK, PARTIAL, NO_DATA)  # outcomes fixed by the content: a re-run skips them
WARNING_LEVELS = ("WARN", "ERROR")
SYNCHRONOUS_KINDS = ("synchronous_risk",)
PARAMETRIC_KINDS = ("parametric_risk", "parametric_onset")
REJECTED = (
    "nonfinite",
    "bad_quaternion",
    "normalised_quaternion",
    "time_backwards",
    "duplicate_stamp",
    "time_jump",
    "no_attitude",
    "input_values",
    "gaps",
)
EVENT_TIME_RESOLUTION_S = 1e-3  # the analyze JSON rounds event times to the millisecond


def identity(voyage: Voyage) -> dict:
    """The columns that name a voyage and its content, in every row of it."""
    return {"ship": voyage.ship, "voyage": voyage.voyage, "content_hash": voyage.content_hash}


def _voyage_base(voyage: Voyage) -> dict:
    bags = [{"path": b.path, "bytes": b.size, "mtime_ns": b.mtime_ns, "sha256": b.sha256} for b in voyage.bags]
    return {
        **identity(voyage),
        "bags": json.dumps(bags),
        "bag_count": len(bags),
        "bytes": sum(b.size for b in voyage.bags),
        "params_file": voyage.params_path,
        "engine_version": __version__,
    }


def failed(voyage: Voyage, error: str) -> dict:
    """The rows of a voyage that could not be analysed: one voyage row saying why."""
    return {"voyage": {**_voyage_base(voyage), "status": FAILED, "error": error}, "windows": [], "events": []}


def analyse(voyage: Voyage) -> dict:
    """{"voyage": row, "windows": [rows], "events": [rows]} of one voyage."""
    paths = [voyage.absolute(b.path) for b in voyage.bags]
    params = voyage.absolute(voyage.params_path) if voyage.params_path else None
    try:
        output = replay_voyage(paths, params)
    except VoyageError as error:
        return failed(voyage, str(error))
    except Exception as error:  # noqa: BLE001 - an engine bug on one voyage must not stop the fleet
        return failed(voyage, f"{type(error).__name__}: {error}")
    return {
        "voyage": voyage_row(voyage, output),
        "windows": window_rows(voyage, output),
        "events": event_rows(voyage, output),
    }


def _finite(value):
    return None if value is None or not math.isfinite(value) else float(value)


def voyage_row(voyage: Voyage, output: EngineOutput) -> dict:
    result, parameters = output.result, output.parameters
    damping = result["damping"] or {}
    warnings = [e for e in result["events"] if e["level"] in WARNING_LEVELS]
    gm_reference = parameters["ship.gm_reference_m"] or None  # 0 = the loading computer's GM not given
    gm = result["gm_m"]
    duration = result["duration_s"]
    start = output.start_s
    status = NO_DATA if result["samples_used"] == 0 else PARTIAL if result["problems"] else OK
    amplitudes = output.history["amplitude_rad"]
    return {
        **_voyage_base(voyage),
        "status": status,
        "error": None,
        "problems": json.dumps(result["problems"]) if result["problems"] else None,
        "start_s": start,
        "end_s": None if start is None or duration is None else start + duration,
        "duration_s": duration,
        "imu_messages": result["imu_messages"],
        "samples_used": result["samples_used"],
        "natural_period_s": result["natural_period_s"],
        "natural_period_std_s": result["natural_period_std_s"],
        "period_source": result["period_source"],
        "damped_period_s": result["damped_period_s"],
        "cycles_used": result["cycles_used"],
        "reference_period_s": _finite(output.reference_period_s),
        "gm_m": gm,
        "gm_std_m": result["gm_std_m"],
        "gm_reference_m": gm_reference,
        "gm_minus_reference_m": None if gm is None or gm_reference is None else gm - gm_reference,
        "beam_m": parameters["ship.beam_m"] or None,
        "rolling_coefficient": result["rolling_coefficient"],
        "rolling_coefficient_source": result["rolling_coefficient_source"],
        "D": damping.get("D"),
        "D_std": damping.get("D_std"),
        "D1": damping.get("D1"),
        "D2_per_rad": damping.get("D2"),
        "D_at_amplitude_deg": damping.get("at_amplitude_deg"),
        "encounter_period_s": result["encounter_period_s"],
        "encounter_source": result["encounter_source"],
        "mean_roll_deg": result["mean_roll_deg"],
        "max_roll_amplitude_deg": float(np.degrees(amplitudes.max())) if len(amplitudes) else None,
        "events": len(result["events"]),
        "warnings": len(warnings),
        "synchronous_warning": any(e["kind"] in SYNCHRONOUS_KINDS for e in warnings),
        "parametric_warning": any(e["kind"] in PARAMETRIC_KINDS for e in warnings),
        **{f"rejected_{name}": result["rejected"][name] for name in REJECTED},
    }


def _blocks(count: int, size: int) -> list[tuple[int, int]]:
    """[first, last] half-cycle indices of successive blocks of `size`; the last may be shorter."""
    return [(first, min(first + size, count) - 1) for first in range(0, count, size)]


def window_rows(voyage: Voyage, output: EngineOutput) -> list[dict]:
    history = output.history
    size = 2 * int(output.parameters["estimation.window_cycles"])
    rows = []
    for index, (first, last) in enumerate(_blocks(len(history["t_end_s"]), size)):
        amplitudes = np.degrees(history["amplitude_rad"][first : last + 1])
        rows.append(
            {
                **identity(voyage),
                "window": index,
                "start_s": float(history["t_start_s"][first]),
                "end_s": float(history["t_end_s"][last]),
                "half_cycles": last - first + 1,
                "natural_period_s": _finite(history["natural_period_s"][last]),
                "natural_period_std_s": _finite(history["natural_period_std_s"][last]),
                "period_source": history["period_source"][last],
                "gm_m": _finite(history["gm_m"][last]),
                "gm_std_m": _finite(history["gm_std_m"][last]),
                "D": _finite(history["D"][last]),
                "encounter_period_s": _finite(history["encounter_period_s"][last]),
                "max_roll_amplitude_deg": float(amplitudes.max()),
                "mean_roll_amplitude_deg": float(amplitudes.mean()),
            }
        )
    return rows


def event_rows(voyage: Voyage, output: EngineOutput) -> list[dict]:
    start = output.start_s or 0.0
    ends = output.history["t_end_s"]
    rows = []
    for event in output.result["events"]:
        amplitude = (event["inputs"] or {}).get("roll_amplitude_deg")
        if amplitude is None:
            before = int(np.searchsorted(ends, start + event["time_s"] + EVENT_TIME_RESOLUTION_S, side="right")) - 1
            amplitude = float(np.degrees(output.history["amplitude_rad"][before])) if before >= 0 else None
        rows.append(
            {
                **identity(voyage),
                "time_s": start + event["time_s"],
                "time_from_start_s": event["time_s"],
                "kind": event["kind"],
                "level": event["level"],
                "message": event["message"],
                "roll_amplitude_deg": _finite(amplitude),
                "inputs": json.dumps(event["inputs"], sort_keys=True),
            }
        )
    return rows
