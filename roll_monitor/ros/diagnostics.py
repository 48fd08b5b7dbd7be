"""Conversions between ROS messages and the engine: samples in, diagnostics out.

In: `sensor_msgs/Imu` -> engine.add_imu arguments (REP-145: a covariance[0] of -1 means
"this field is not provided", so orientation/rate/acceleration become None);
`geometry_msgs/TwistStamped` -> speed |(linear.x, linear.y)| m/s. Times are header stamps.

Out: a `Snapshot` -> `diagnostic_msgs/DiagnosticStatus` per part ("roll_monitor: <part>"),
KeyValue keys carry their unit (`natural_period_s`, `gm_m`, `roll_amplitude_deg`); a value
the engine does not have is "n/a", never a made-up number. Angles shown to people are in
degrees (keys `_deg`); the typed topics stay SI.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from roll_monitor.core.alerts import AlertKind, alert_values
from roll_monitor.core.inputs import provided, rejection_summary, speed_from_twist
from roll_monitor.core.risk.encounter import KNOT
from roll_monitor.core.risk.resonance import risk_inputs
from roll_monitor.core.results import ERROR, LEVEL_NAMES, OK, STALE, WARN, InputHealth

PREFIX = "roll_monitor: "
LEVEL_BYTES = {
    OK: DiagnosticStatus.OK,
    WARN: DiagnosticStatus.WARN,
    ERROR: DiagnosticStatus.ERROR,
    STALE: DiagnosticStatus.STALE,
}

# Snapshot.alert_levels: the resonance status shows the risk kinds itself; the other latched
# levels raise the status named here.
RISK_KINDS = (AlertKind.SYNCHRONOUS_RISK, AlertKind.PARAMETRIC_RISK)
LEVEL_PARTS = {
    AlertKind.PARAMETRIC_ONSET: "resonance",
    AlertKind.LOW_GM: "stability",
    AlertKind.GM_LOSS: "stability",
    AlertKind.GM_CHANGE: "stability",
    AlertKind.ROLL_LIMIT: "roll",
    AlertKind.ENCOUNTER_CHECK: "inputs",
}


def stamp_s(stamp) -> float:
    """builtin_interfaces/Time -> float seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def imu_sample(msg) -> dict:
    """Keyword arguments of RollMonitor.add_imu from a sensor_msgs/Imu."""

    def given(covariance, vector):
        return vector if provided(covariance[0]) else None

    q, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
    return {
        "t_s": stamp_s(msg.header.stamp),
        "orientation_xyzw": given(msg.orientation_covariance, (q.x, q.y, q.z, q.w)),
        "angular_velocity": given(msg.angular_velocity_covariance, (w.x, w.y, w.z)),
        "linear_acceleration": given(msg.linear_acceleration_covariance, (a.x, a.y, a.z)),
    }


def speed_mps(msg) -> float:
    """Speed over the ground from a TwistStamped: |(linear.x, linear.y)| (body or ENU twist)."""
    return speed_from_twist(msg.twist.linear.x, msg.twist.linear.y)


@dataclass
class Part:
    """One status being assembled: level (0..3), message, ordered key values."""

    name: str
    level: int
    message: str
    values: dict

    def raise_to(self, level: int, message: str) -> None:
        """Keep the worst level and every reason: a higher level's reason goes first, the
        lower ones' follow (an OK message, which only says all is well, goes)."""
        if message in self.message and level <= self.level:
            return
        if level > self.level:
            self.message = message if self.level == OK else f"{message}; {self.message}"
            self.level = level
        elif level > OK:
            self.message += "; " + message


def text(value) -> str:
    """KeyValue text: 6 significant digits, 'n/a' for no estimate (inf stays 'inf': Te riding with the waves)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def to_msg(part: Part, hardware_id: str) -> DiagnosticStatus:
    return DiagnosticStatus(
        level=LEVEL_BYTES[max(OK, min(STALE, int(part.level)))],
        name=PREFIX + part.name,
        message=part.message,
        hardware_id=hardware_id,
        values=[KeyValue(key=k, value=text(v)) for k, v in part.values.items()],
    )


def deg(rad):
    return None if rad is None else math.degrees(rad)


def gm_text(s) -> str:
    """'GM 1.27 ± 0.32 m' and, for a calibrated C, what it is: the reference carried forward."""
    shown = f"GM {s.gm_m:.2f}" + (f" ± {s.gm_std_m:.2f} m" if s.gm_std_m is not None else " m (± n/a)")
    if s.gm_basis == "calibrated_reference":
        shown += (
            f" (calibrated reference, not a measurement: GM_ref {s.reference_gm_m:.2f} m "
            f"at T0 {s.reference_period_s:.2f} s)"
        )
    return shown


def stability_part(snap) -> Part:
    """T0, D, GM and their uncertainties (GM = (2CB/T0)^2, IMO A.749(18); σGM from σT0 and σC).
    WARN when the ship's particulars allow no GM at all (ship.beam_m 0, no C)."""
    d, s = snap.damping, snap.stability
    values = {
        "natural_period_s": snap.natural_period_s,
        "natural_period_std_s": snap.natural_period_std_s,
        "damped_period_s": snap.damped_period_s,
        "period_source": snap.period_source,
        "cycles_used": snap.cycles_used,
        "damping_D": d.D if d else None,
        "damping_D_std": d.D_std if d else None,
        "damping_D1": d.D1 if d else None,
        "damping_D2_per_rad": d.D2_per_rad if d else None,
        "damping_at_amplitude_deg": deg(d.at_amplitude_rad) if d else None,
        "gm_m": s.gm_m,
        "gm_std_m": s.gm_std_m,
        "gm_basis": s.gm_basis,
        "gm_reference_m": s.reference_gm_m,
        "gm_reference_period_s": s.reference_period_s,
        "rolling_coefficient": s.rolling_coefficient,
        "rolling_coefficient_relative_std": s.rolling_coefficient_relative_std,
        "rolling_coefficient_source": s.rolling_coefficient_source,
        "no_estimate_reason": snap.no_estimate_reason,
        "seaway_natural_period_s": snap.seaway.natural_period_s if snap.seaway else None,
        "seaway_natural_period_std_s": snap.seaway.natural_period_std_s if snap.seaway else None,
        "seaway_method": snap.seaway.method if snap.seaway else None,
        "seaway_no_estimate_reason": snap.seaway.no_estimate_reason if snap.seaway else None,
        "no_gm_reason": s.no_gm_reason,
    }
    if snap.natural_period_s is None:
        message = (
            f"no T0: {snap.no_estimate_reason}"
            if snap.no_estimate_reason
            else f"collecting roll cycles ({snap.cycles_used} used so far)"
        )
    else:
        message = f"T0 {snap.natural_period_s:.2f} s"
        if snap.period_source == "seaway":
            message += f" ± {snap.natural_period_std_s:.2f} s (seaway, {snap.seaway.method})"
        if d:
            message += f", D {d.D:.3f} at {math.degrees(d.at_amplitude_rad):.1f} deg"
        if s.gm_m is not None:
            message += ", " + gm_text(s)
        elif snap.period_source == "prior":
            message += " (prior from ship.gm_reference_m), GM n/a until T0 is measured"
        else:
            message += f", GM n/a ({s.no_gm_reason})"
    if s.particulars_missing:
        return Part(
            "stability", WARN, f"{message}; {s.no_gm_reason}" if snap.natural_period_s is None else message, values
        )
    return Part("stability", OK, message, values)


def roll_part(snap) -> Part:
    values = {
        "roll_deg": deg(snap.roll_rad),
        "pitch_deg": deg(snap.pitch_rad),
        "roll_amplitude_deg": deg(snap.roll_amplitude_rad),
        "mean_roll_deg": deg(snap.mean_roll_rad),
    }
    if snap.roll_amplitude_rad is None:
        return Part("roll", OK, "no roll cycle yet", values)
    message = f"roll amplitude {math.degrees(snap.roll_amplitude_rad):.1f} deg"
    if snap.mean_roll_rad is not None:
        message += f", heel {math.degrees(snap.mean_roll_rad):.1f} deg"
    return Part("roll", OK, message, values)


def resonance_part(snap) -> Part:
    """Encounter period Te, tuning T0/Te (~1 synchronous, ~2 parametric) and the engine's
    latched synchronous/parametric levels (snap.alert_levels; hysteresis applied there)."""
    risk = snap.risk
    tuning = None
    if snap.natural_period_s and snap.encounter_period_s:
        tuning = snap.natural_period_s / snap.encounter_period_s  # 0 when Te is infinite
    latched = snap.alert_levels or {}
    levels = {kind: int(latched.get(kind, OK)) for kind in RISK_KINDS}
    values = {
        "encounter_period_s": snap.encounter_period_s,
        "encounter_source": snap.encounter_source,
        "natural_period_s": snap.natural_period_s,
        "tuning_ratio": tuning,
        "wave_periods_from_pitch_s": " ".join(f"{tw:.2f}" for tw in snap.wave_periods_from_pitch_s) or None,
    }
    values.update(
        {f"{kind}_level": LEVEL_NAMES[int(latched.get(kind, OK))] for kind in (*RISK_KINDS, AlertKind.PARAMETRIC_ONSET)}
    )
    if risk is None:
        return Part("resonance", STALE, "no risk assessment", values)
    values.update({"magnification": risk.magnification, **risk_inputs(risk)})
    level = max(levels.values())
    notes = "".join(f"; {note}" for note in risk.notes)
    if risk.tuning is None:
        return Part(
            "resonance",
            level if level > OK else STALE,
            "no assessment: needs T0 and the encounter period (speed, heading and waves, or pitch)" + notes,
            values,
        )
    named = ", ".join(f"{kind.split('_')[0]} {LEVEL_NAMES[lv]}" for kind, lv in levels.items())
    message = (
        f"{named}: Te {snap.encounter_period_s:.2f} s ({snap.encounter_source}), "
        f"T0 {snap.natural_period_s:.2f} s, T0/Te {tuning:.2f}{notes}"
    )
    return Part("resonance", level, message, values)


def option_values(prefix: str, option) -> dict:
    return {
        f"{prefix}_heading_deg": option.heading_deg,
        f"{prefix}_speed_kn": option.speed_kn,
        f"{prefix}_encounter_period_s": option.encounter_period_s,
        f"{prefix}_level": LEVEL_NAMES[option.level],
        f"{prefix}_surf_riding": option.surf_riding,
    }


def advisory_part(snap) -> Part:
    """advisory.Advice: the present heading/speed assessed and the least-cost safe one."""
    advice = snap.advisory
    if advice is None:
        return Part("advisory", STALE, "no advice: needs T0, speed, heading and the waves", {})
    current, best = advice.current, advice.recommendation
    values = option_values("current", current)
    notes = "".join(f"; {note}" for note in advice.notes)
    if best is None:
        return Part(
            "advisory",
            max(current.level, WARN),
            "no heading or speed within the search limits leaves every band" + notes,
            values,
        )
    values.update(option_values("recommended", best))
    values["recommended_path_level"] = LEVEL_NAMES[best.path_level]
    if best == current:
        return Part("advisory", OK, "present heading and speed are clear of every band" + notes, values)
    return Part(
        "advisory",
        current.level,
        f"recommend heading {best.heading_deg:03.0f} deg at {best.speed_kn:.1f} kn "
        f"(now {current.heading_deg:03.0f} deg at {current.speed_kn:.1f} kn): "
        f"Te {best.encounter_period_s:.1f} s" + notes,
        values,
    )


@dataclass
class InputState:
    """What the node knows of one input topic: receipt time (node clock), count, last value."""

    count: int = 0
    last_rx_s: float | None = None
    value: float | None = None
    rate_hz: float | None = None

    def age(self, now_s: float) -> float | None:
        return None if self.last_rx_s is None else now_s - self.last_rx_s


REJECT_COUNTERS = tuple(f.name for f in dataclasses.fields(InputHealth) if f.name.startswith("rejected_"))


REJECT_LABELS = {
    "rejected_nonfinite": "IMU samples with NaN/infinite values",
    "rejected_bad_quaternion": "IMU samples with a zero or NaN quaternion",
    "rejected_time_backwards": "IMU stamps going backwards",
    "rejected_duplicate": "duplicate IMU stamps",
    "rejected_time_jump": "IMU stamps far ahead",
    "rejected_no_attitude": "IMU samples with neither orientation nor gyro",
    "rejected_input_values": "speed/heading/wave values out of range",
}


def rejected_counts(health) -> dict[str, int]:
    """Every rejected_* counter of an InputHealth."""
    return {counter: getattr(health, counter) for counter in REJECT_COUNTERS}


def inputs_part(
    health,
    inputs: dict,
    now_s: float,
    started_s: float,
    imu_timeout_s: float,
    stale_after_s: float,
    before: dict,
    node_counts: dict,
    imu_stamp_lag_s: float | None,
    mismatched: list[str] = (),
    imu_used_age_s: float | None = None,
) -> Part:
    """Input rates, ages and rejected-sample counts.

    ERROR: no IMU message for more than imu_timeout_s (or none since start), or messages that
    arrive but none used by the engine for that long (`imu_used_age_s`, node clock: the
    receive clock referees the time base; the message names how many were rejected and
    why, `core.inputs.rejection_summary`). `imu_rate_hz` is the rate of the stamps used
    over the last second (`core.inputs.InputGate.sample`) while samples are used, else the
    rate of messages received over the last status period. WARN: samples
    rejected, callbacks failed or the IMU queue found full since the last status (`node_counts`:
    callback_errors, imu_queue_full; `before`: those and the rejected_* counters at the last
    status; the message names what was rejected), or a speed/heading/wave input that was received
    went silent for more than stale_after_s (inputs.timeout_s, after which the engine stops using
    the value too; absent inputs are normal: the engine falls back to IMU yaw / pitch), or IMU stamps that lead the
    node clock by more than stale_after_s (the engine ages the other inputs against them), or a
    publisher on an input topic whose type or QoS cannot reach the node (`mismatched`, one line each).
    """
    imu = inputs["imu"]
    used = imu_used_age_s is None or imu_used_age_s <= imu_timeout_s
    imu_rate = health.imu_rate_hz if health.imu_rate_hz is not None and used else imu.rate_hz
    values = {
        "imu_rate_hz": imu_rate,
        "imu_age_s": imu.age(now_s),
        "imu_used_age_s": imu_used_age_s,
        "imu_stamp_lag_s": imu_stamp_lag_s,
        "samples": health.samples,
        "time_offset_s": health.time_offset_s,
        "clock_steps": health.reanchors,
    }
    for counter in (*REJECT_COUNTERS, "normalised_quaternion", "gaps"):
        values[counter] = getattr(health, counter)
    values.update(node_counts)
    scale = {"speed": 1.0 / KNOT, "heading": 1.0, "wave_period": 1.0, "wave_direction": 1.0}
    unit = {"speed": "kn", "heading": "deg", "wave_period": "s", "wave_direction": "from_deg"}
    for name, factor in scale.items():
        state = inputs[name]
        values[f"{name}_rate_hz"] = state.rate_hz
        values[f"{name}_age_s"] = state.age(now_s)
        values[f"{name}_{unit[name]}"] = None if state.value is None else state.value * factor

    part = Part("inputs", OK, "all inputs fresh", values)
    stale = [name for name in scale if (inputs[name].age(now_s) or 0.0) > stale_after_s]
    if stale:
        part.raise_to(
            WARN,
            "stale: " + ", ".join(f"{name} {inputs[name].age(now_s):.0f} s" for name in stale) + " (estimate degraded)",
        )
    if imu_stamp_lag_s is not None and -imu_stamp_lag_s > stale_after_s:
        part.raise_to(
            WARN,
            f"IMU stamps {-imu_stamp_lag_s:.0f} s ahead of the node clock: "
            "the engine takes speed, heading and waves as stale",
        )
    new = {
        counter: n - before.get(counter, 0)
        for counter, n in rejected_counts(health).items()
        if n > before.get(counter, 0)
    }
    if new:
        part.raise_to(
            WARN,
            "rejected since the last status: "
            + ", ".join(f"{n} {REJECT_LABELS.get(counter, counter)}" for counter, n in new.items()),
        )
    failed = node_counts["callback_errors"] - before.get("callback_errors", 0)
    if failed > 0:
        part.raise_to(WARN, f"{failed} messages could not be processed (see the log)")
    full = node_counts["imu_queue_full"] - before.get("imu_queue_full", 0)
    if full > 0:
        part.raise_to(
            WARN,
            f"IMU queue found full {full} times: samples may have been lost "
            "(raise node.imu_queue_depth or shorten node.imu_poll_period_s)",
        )
    if mismatched:
        part.raise_to(WARN, "; ".join(mismatched))
    if imu.last_rx_s is None:
        waited = now_s - started_s
        part.raise_to(ERROR if waited > imu_timeout_s else WARN, f"no IMU data since start ({waited:.1f} s)")
    elif imu.age(now_s) > imu_timeout_s:
        part.raise_to(ERROR, f"no IMU data for {imu.age(now_s):.1f} s")
    elif not used:
        since = "since start" if health.samples == 0 else "for"
        cause = rejection_summary(health, run=True) or "none accepted"
        part.raise_to(ERROR, f"no IMU sample used {since} {imu_used_age_s:.1f} s: {cause}")
    return part


ESTIMATE_PARTS = ("stability", "roll", "resonance", "advisory")


def mark_stale(parts: dict[str, Part], imu_used_age_s: float) -> None:
    """The estimates of an engine that has used no IMU sample for `imu_used_age_s`: STALE,
    the last estimate and reasons kept in the message and key values."""
    for name in ESTIMATE_PARTS:
        part = parts.get(name)
        if part is not None:
            part.level = STALE
            part.message = f"stale: no IMU sample used for {imu_used_age_s:.1f} s; last: {part.message}"


def _raise_alert(part: Part, kind: AlertKind, level: int, message: str) -> None:
    part.raise_to(level, f"{kind.value}: {message}")
    part.values.update(alert_values(kind, level, message))


def apply_levels(parts: dict[str, Part], levels: dict, messages: dict) -> None:
    """Raise each status to the engine's latched levels (snap.alert_levels) other than the risk
    kinds; `messages` holds the latest alert message per kind, which says why."""
    for kind, level in (levels or {}).items():
        part = parts.get(LEVEL_PARTS.get(kind, "inputs")) if kind not in RISK_KINDS else None
        if part is not None and level > OK:
            _raise_alert(part, AlertKind(kind), int(level), messages.get(kind, LEVEL_NAMES[int(level)]))


def apply_notices(part: Part, notices: dict, now_s: float, hold_s: float) -> None:
    """One-off engine notices (kind -> (receipt time, latest Alert)) count for `hold_s`."""
    for kind, (received_s, alert) in notices.items():
        if now_s - received_s <= hold_s:
            _raise_alert(part, AlertKind(kind), int(alert.level), alert.message)


# --- what the node was never given (start-up and after inputs.timeout_s) ---------------------
NO_PARAMETERS = "no parameters given"


def startup_warnings(values: dict, overrides) -> list[str]:
    """Log lines for a node that runs on silent defaults: no engine parameter given at all (no
    params file, no -p), and ship.beam_m 0 (no GM possible). `values` are the effective flat
    parameters, `overrides` the names given to the node."""
    warnings = []
    if not any(name.split(".", 1)[0] not in ("node", "topics") and name in values for name in overrides):
        warnings.append(
            f"{NO_PARAMETERS} (no --ros-args --params-file FILE): every parameter is its default, "
            "the ship's particulars are unknown"
        )
    if values.get("ship.beam_m", 0.0) <= 0:
        warnings.append("ship.beam_m is 0 (unknown): no GM possible; set the ship's particulars")
    return warnings


def never_received(
    inputs: dict, names, now_s: float, started_s: float | None, after_s: float, topics: dict
) -> dict[str, str]:
    """name -> message for each input in `names` not received once in the `after_s`
    (inputs.timeout_s) since the node started."""
    if started_s is None or now_s - started_s <= after_s:
        return {}
    consequence = {
        "speed": "the advisory and Te from the waves need it",
        "heading": "the IMU yaw stands in for it (the advisory needs a true heading)",
    }
    return {
        name: f"no {name} received on {topics.get(name, name)} since start ({now_s - started_s:.0f} s): "
        f"{consequence.get(name, 'not used')}"
        for name in names
        if inputs[name].count == 0
    }
