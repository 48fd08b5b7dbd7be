"""The one table from the node's /diagnostics key values to the bridge page's fields.

Each page field reads one KeyValue of one status ("roll_monitor: <part>") and is shown with a
fixed number of decimals (None: text, shown as sent). Renaming a key in roll_monitor.ros.diagnostics
means changing it here only; the page and its test read the page field names.
"""

from __future__ import annotations

from typing import NamedTuple


class Field(NamedTuple):
    part: str  # status name without the "roll_monitor: " prefix
    key: str  # KeyValue key in that status
    decimals: int | None  # fixed decimals on the page; None: text


FIELDS: dict[str, Field] = {
    # stability: T0 (a free decay, a seaway window, the random decrement, or the prior), D, GM
    "t0_s": Field("stability", "natural_period_s", 2),
    "t0_std_s": Field("stability", "natural_period_std_s", 2),
    "t0_source": Field("stability", "period_source", None),
    "cycles_used": Field("stability", "cycles_used", 0),
    "damping": Field("stability", "damping_D", 3),
    "gm_m": Field("stability", "gm_m", 2),
    "gm_std_m": Field("stability", "gm_std_m", 2),
    "coefficient_source": Field("stability", "rolling_coefficient_source", None),
    "gm_basis": Field("stability", "gm_basis", None),
    # roll
    "roll_deg": Field("roll", "roll_deg", 1),
    "roll_amplitude_deg": Field("roll", "roll_amplitude_deg", 1),
    "heel_deg": Field("roll", "mean_roll_deg", 1),
    # resonance: encounter period, tuning and the latched risk levels
    "te_s": Field("resonance", "encounter_period_s", 2),
    "te_source": Field("resonance", "encounter_source", None),
    "te_over_t0": Field("resonance", "tuning_te_over_t0", 2),
    "principal_alarm_half_width": Field("resonance", "principal_alarm_half_width", 3),
    "synchronous_level": Field("resonance", "synchronous_risk_level", None),
    "parametric_level": Field("resonance", "parametric_risk_level", None),
    "onset_level": Field("resonance", "parametric_onset_level", None),
    "encounter_angle_deg": Field("resonance", "mu_deg", 0),
    # advisory: own heading and speed, and the least-cost safe change
    "heading_deg": Field("advisory", "current_heading_deg", 0),
    "speed_kn": Field("advisory", "current_speed_kn", 1),
    "current_level": Field("advisory", "current_level", None),
    "recommended_heading_deg": Field("advisory", "recommended_heading_deg", 0),
    "recommended_speed_kn": Field("advisory", "recommended_speed_kn", 1),
    "recommended_te_s": Field("advisory", "recommended_encounter_period_s", 1),
    "recommended_level": Field("advisory", "recommended_level", None),
    "recommended_path_level": Field("advisory", "recommended_path_level", None),
    # inputs: values and ages (node clock) of every input
    "input_heading_deg": Field("inputs", "heading_deg", 0),
    "input_speed_kn": Field("inputs", "speed_kn", 1),
    "wave_period_s": Field("inputs", "wave_period_s", 1),
    "wave_from_deg": Field("inputs", "wave_direction_from_deg", 0),
    "imu_rate_hz": Field("inputs", "imu_rate_hz", 0),
    "imu_age_s": Field("inputs", "imu_age_s", 1),
    "speed_age_s": Field("inputs", "speed_age_s", 1),
    "heading_age_s": Field("inputs", "heading_age_s", 1),
    "wave_period_age_s": Field("inputs", "wave_period_age_s", 1),
    "wave_direction_age_s": Field("inputs", "wave_direction_age_s", 1),
}

# Input boxes: page field of the age, and the age beyond which the input is shown STALE (s).
# IMU: node.imu_timeout_s (default 2 s), after which the node's inputs status is ERROR; the
# others: inputs.timeout_s (default 30 s), after which the engine no longer uses the value.
INPUT_AGES: dict[str, tuple[str, float]] = {
    "IMU": ("imu_age_s", 2.0),
    "speed": ("speed_age_s", 30.0),
    "heading": ("heading_age_s", 30.0),
    "wave period": ("wave_period_age_s", 30.0),
    "wave direction": ("wave_direction_age_s", 30.0),
}

# The statuses shown, in the order of the level row.
PARTS = ("stability", "roll", "resonance", "advisory", "inputs")
