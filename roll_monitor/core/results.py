"""Plain-data results of the engine: what the node publishes and analyze writes.

All values SI (rad, s, m, m/s). `None` means "no estimate", never a made-up number.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Damping:
    """Non-dimensional damping D(phi_m) = D1 + D2_per_rad * phi_m (phi_m in rad), reported at one amplitude."""

    D: float
    D_std: float
    D1: float
    D2_per_rad: float
    at_amplitude_rad: float
    points: int


@dataclass(frozen=True)
class Stability:
    """GM by the rolling-period test, GM = (2 C B / T0)^2 (IMO A.749(18)).

    gm_std_m carries the uncertainty of T0 and of C: σGM/GM = √((2σT0/T0)² + (2σC/C)²).
    gm_basis "calibrated_reference": C came from ship.gm_reference_m, so GM is that reference
    carried forward by the measured period, GM_ref (T0_cal/T0)², not a measurement of its own.
    """

    gm_m: float | None
    gm_std_m: float | None
    rolling_coefficient: float | None
    rolling_coefficient_source: str  # "given", "calibrated", "formula" or "none"
    rolling_coefficient_relative_std: float | None = None  # σC/C
    gm_basis: str = "none"  # "measured", "calibrated_reference" or "none"
    no_gm_reason: str | None = None  # why gm_m is None
    particulars_missing: bool = False  # no GM is possible with the ship's particulars as given
    reference_gm_m: float | None = None  # calibrated_reference: GM_ref ...
    reference_period_s: float | None = None  # ... and the measured T0 it was calibrated at


OK, WARN, ERROR, STALE = 0, 1, 2, 3
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}


@dataclass(frozen=True)
class InputHealth:
    """Counts of what the engine received and rejected, and the age of each input."""

    samples: int = 0
    rejected_nonfinite: int = 0
    rejected_bad_quaternion: int = 0
    normalised_quaternion: int = 0
    rejected_time_backwards: int = 0  # stamps behind the timeline (timebase.TimeBase)
    rejected_duplicate: int = 0
    rejected_time_jump: int = 0  # stamps too far ahead of the timeline
    rejected_no_attitude: int = 0  # no orientation and no complete gyro + accelerometer
    rejected_input_values: int = 0  # speed, heading or wave values not finite or out of range
    gaps: int = 0
    reanchors: int = 0  # clock steps followed (a new timeline)
    time_offset_s: float | None = None  # the last stamp rejected off the timeline minus the timeline's last stamp
    time_behind_s: float | None = None  # the same for the last stamp rejected behind the timeline
    time_ahead_s: float | None = None  # and for the last one rejected ahead of it
    timeline_shift_s: float = 0.0  # the voyage's accepted timeline is stamp - timeline_shift_s
    unused_run: int = 0  # IMU samples rejected since the last one used ...
    unused_run_cause: str | None = None  # ... mostly for this rejected_* counter
    first_imu_time_s: float | None = None  # the first accepted stamp (first timeline)
    imu_rate_hz: float | None = None
    last_imu_time_s: float | None = None
    last_speed_time_s: float | None = None
    last_heading_time_s: float | None = None
    last_wave_time_s: float | None = None


@dataclass(frozen=True)
class Snapshot:
    """The engine's current estimates at `time_s` (the latest sample's stamp)."""

    time_s: float | None
    roll_rad: float | None
    pitch_rad: float | None
    mean_roll_rad: float | None  # static list / heel
    roll_amplitude_rad: float | None  # latest half-cycle amplitude about the mean
    natural_period_s: float | None
    natural_period_std_s: float | None
    damped_period_s: float | None
    period_source: str  # "decay", "seaway", "random_decrement", "prior" or "none"
    cycles_used: int
    damping: Damping | None
    stability: Stability
    no_estimate_reason: str | None = None  # why T0 is the prior or none, in plain words
    seaway: object | None = None  # estimation.seaway.SeawayEstimate: the latest window, with its reason
    encounter_period_s: float | None = None
    encounter_source: str = "none"  # "waves", "pitch" or "none"
    wave_periods_from_pitch_s: tuple = ()  # every Tw consistent with the pitch Te, speed and wave direction
    risk: object | None = None  # resonance.RiskAssessment (instantaneous)
    alert_levels: dict = field(default_factory=dict)  # AlertKind -> its latched level (alerts.AlertLatches)
    advisory: object | None = None  # advisory.Advice when speed, heading and waves are known
    health: InputHealth = field(default_factory=InputHealth)
