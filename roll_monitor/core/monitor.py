"""RollMonitor: the engine. Timestamped samples in, snapshots and alerts out.

One code path from a sample to a warning, used identically by the ROS node and by the
offline replay. Time comes only from the samples' stamps. No rclpy here. The orchestrator
only wires the parts: inputs (`inputs.InputGate`: time base, validation, freshness) ->
estimators (attitude, half-cycle detectors, `period.NaturalPeriodEstimator`,
`pitch.PitchEncounter`, the rolling coefficient) -> risk (`encounter_source.EncounterSource`,
resonance, onset, the stability and roll limits, advisory) -> alerts (`alerts.AlertLatches`).

Per sample (O(1)): validate, attitude, the roll and pitch half-cycle detectors, the random
decrement grid. Per completed half cycle (every T/2): the period estimate, GM and the risk
checks. Outputs (`snapshot`, `pop_events`) change nothing: `advance(now_s)` is the clock input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from roll_monitor.core import batch
from roll_monitor.core import config as params_module
from roll_monitor.core.alerts import Alert, AlertKind, AlertLatches
from roll_monitor.core.config import EngineConfig
from roll_monitor.core.estimation.attitude import (
    NORMALISED,
    REJECTED,
    GyroRollFilter,
    gravity_roll_pitch,
    quaternion_to_rpy,
)
from roll_monitor.core.estimation.cycles import CycleDetector, HalfCycle
from roll_monitor.core.estimation.cycles_batch import update_one
from roll_monitor.core.estimation.mounting import GravityCheck, Mounting, mounting_from_deg, turned
from roll_monitor.core.estimation.period import NaturalPeriodEstimator
from roll_monitor.core.estimation.pitch import PitchEncounter
from roll_monitor.core.estimation.seaway_source import SeawaySource, heave_acceleration
from roll_monitor.core.estimation.stability import RollingCoefficient
from roll_monitor.core.inputs import InputGate
from roll_monitor.core.results import OK, WARN, Damping, InputHealth, Snapshot
from roll_monitor.core.risk import advisory, checks, encounter, onset, resonance
from roll_monitor.core.risk.encounter_source import EncounterSource


@dataclass(frozen=True)
class HistoryPoint:
    """The estimates after one roll half cycle (kept only with keep_history, for reports)."""

    half_cycle: HalfCycle
    natural_period_s: float | None
    natural_period_std_s: float | None
    period_source: str
    gm_m: float | None
    gm_std_m: float | None
    encounter_period_s: float | None
    damping: Damping | None


class RollMonitor:
    def __init__(self, parameters: dict | None = None, keep_history: bool = False):
        """`keep_history` records a HistoryPoint per roll half cycle in `history` (offline reports;
        it grows with the recording, so the node leaves it off)."""
        self.history: list[HistoryPoint] | None = [] if keep_history else None
        self.parameters = params_module.validate(parameters or {})
        self.events: list[Alert] = []
        self._alerts = AlertLatches()  # every latched kind's level
        self._inputs = InputGate(self._notice, self._reanchor)
        self._roll: float | None = None
        self._pitch: float | None = None
        self._yaw: float | None = None
        self._gyro_filter = GyroRollFilter()
        self._pitch_te = PitchEncounter()
        self._t0_reference: float | None = None  # first measured T0: the baseline for gm_loss
        self._calibrated_from: tuple[float, float] | None = None  # (T0, σT0) that C was calibrated from
        self._advice_cache: tuple | None = None  # (advisory.State, Advice): the grid runs on a change only
        c = self.config = EngineConfig.from_flat(self.parameters)
        # the IMU's mounting and its start-up gravity check (_apply_config renews both when they change)
        self._mounting, self._gravity = Mounting(), GravityCheck(c.imu.gravity_check_s, c.imu.gravity_tolerance_rad)
        self._period = NaturalPeriodEstimator(c.estimation)
        speed_now = lambda: self._inputs.value("speed", self.config.inputs.timeout_s)  # noqa: E731
        self._seaway = SeawaySource(c.seaway, speed_now)
        self._decay_time_s: float | None = None  # stamp of the latest accepted free decay (the newer source wins)
        self._gm_change: tuple[float, checks.Check] | None = None  # (time, Check) of the latest GM change at sea
        self._encounter_source = EncounterSource(self._inputs, self._pitch_te, c.waves, c.inputs)
        self._roll_detector = CycleDetector(c.estimation.max_gap_s)
        self._pitch_detector = CycleDetector(c.estimation.max_gap_s)
        self._onset = onset.OnsetDetector(c.onset, self._alerts)
        self._coupling = onset.CouplingWindow(c.onset)
        self._apply_config()

    # --- parameters ------------------------------------------------------------
    def set_parameters(self, changes: dict) -> None:
        """Validate every change, then apply them all (or none); raises ParameterError."""
        self.parameters = params_module.validate(changes, base=self.parameters)
        self.config = EngineConfig.from_flat(self.parameters)
        self._apply_config()

    def _apply_config(self):
        """Hand each component its config; estimates, history and latched levels stay."""
        c = self.config
        self._period.configure(c.estimation)
        self._seaway.configure(c.seaway)
        self._encounter_source.configure(c.waves, c.inputs)
        self._roll_detector.max_gap_s = self._pitch_detector.max_gap_s = c.estimation.max_gap_s
        self._coefficient = RollingCoefficient(c.ship)
        if self._calibrated_from is not None:  # C is calibrated once, from the first measured T0
            self._coefficient.calibrate(*self._calibrated_from)
        self._risk_tracker = resonance.RiskTracker(c.resonance, self._alerts)
        self._onset.configure(c.onset)
        self._coupling.configure(c.onset)
        self._advisory_settings = advisory.Settings(c.advisory, c.resonance, c.ship)
        self._advice_cache = None
        mounting = mounting_from_deg(c.imu.mount_roll_deg, c.imu.mount_pitch_deg, c.imu.mount_yaw_deg)
        check = (c.imu.gravity_check_s, c.imu.gravity_tolerance_rad)
        if mounting != self._mounting or check != (self._gravity.duration_s, self._gravity.tolerance_rad):
            self._mounting, self._gravity = mounting, GravityCheck(*check)  # a new mounting is checked afresh

    @property
    def health(self) -> InputHealth:
        return self._inputs.frozen_health()

    # --- inputs ----------------------------------------------------------------
    def _reanchor(self):
        """The clock was reset: drop what is stamped on the old time line (latch and window
        times); keep the estimates and the latched levels."""
        self._alerts.restart_clock()
        self._coupling.clear()
        self._gyro_filter.reset()
        self._seaway.restart()

    def add_imu(self, t_s, orientation_xyzw=None, angular_velocity=None, linear_acceleration=None) -> bool:
        """One sensor_msgs/Imu sample in the IMU's frame (imu.mount_* turn it into the body frame);
        orientation None = use gyro + gravity. False if rejected."""
        mounting = self._mounting
        if not mounting.aligned:
            if orientation_xyzw is not None and len(orientation_xyzw) == 4:
                orientation_xyzw = turned(mounting.orientation_to_body, orientation_xyzw)
            angular_velocity = turned(mounting.vectors_to_body, angular_velocity)
            linear_acceleration = turned(mounting.vectors_to_body, linear_acceleration)
        accepted = self._add_imu_body(t_s, orientation_xyzw, angular_velocity, linear_acceleration)
        if accepted and not self._gravity.done and linear_acceleration is not None:
            self._check_gravity(t_s, linear_acceleration)
        return accepted

    def _check_gravity(self, t_s, linear_acceleration) -> None:
        """Feed the start-up gravity check; once it concludes, latch mounting_check (WARN: the mean
        specific force is further than imu.gravity_tolerance_deg from the body's up axis)."""
        if self._gravity_sample(t_s, linear_acceleration):
            self._gravity_concluded(t_s)

    def _gravity_sample(self, t_s, linear_acceleration) -> bool:
        """One sample into the gravity check; True when it concluded the check."""
        try:
            return self._gravity.add(t_s, linear_acceleration)
        except (TypeError, ValueError):  # not numbers: the sample was rejected anyway
            return False

    def _gravity_concluded(self, t_s) -> None:
        if self._gravity.misalignment_rad is None:
            self._notice(
                t_s,
                f"IMU mounting not checked: the mean accelerometer reading over the first "
                f"{self.config.imu.gravity_check_s:g} s shows no gravity (below 1 m/s²; REP-145 marks an "
                "absent linear_acceleration with covariance -1)",
            )
            return
        self._latch(
            t_s, checks.mounting_check(self._gravity.misalignment_rad, self._gravity.disagrees, self.config.imu)
        )

    def _add_imu_body(self, t_s, orientation_xyzw=None, angular_velocity=None, linear_acceleration=None) -> bool:
        """`add_imu` in the body frame."""
        gate = self._inputs
        if orientation_xyzw is not None:
            status, rpy = quaternion_to_rpy(*orientation_xyzw)
            if status == REJECTED or rpy is None:  # no angles from a rejected quaternion
                gate.reject("rejected_bad_quaternion", "NaN/infinite/zero quaternion(s) rejected")
                return False
            if status == NORMALISED:
                gate.count(normalised_quaternion=1)
            heave = heave_acceleration(*rpy[:2], linear_acceleration)
            return self.add_attitude(t_s, *rpy, heave_accel_m_s2=heave)
        values = tuple(angular_velocity or ()) + tuple(linear_acceleration or ())
        if len(values) != 6:
            gate.reject("rejected_no_attitude", "IMU sample(s) with neither orientation nor gyro + accelerometer")
            return False
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in values):
            gate.reject_nonfinite()
            return False
        if not gate.accept_time(t_s):
            return False
        roll_acc, pitch_acc = gravity_roll_pitch(*values[3:])
        roll = self._gyro_filter.update(t_s, values[0], roll_acc)
        # no yaw from gyro + gravity: keep the last one, if any
        return self._add(t_s, roll, pitch_acc, self._yaw, heave_acceleration(roll, pitch_acc, values[3:]))

    def add_imu_batch(
        self,
        t_s,
        orientation_xyzw,
        has_orientation,
        angular_velocity,
        linear_acceleration,
        has_angular_velocity=None,
        has_linear_acceleration=None,
        attitude=None,
        inputs=(),
    ) -> int:
        """Many Imu samples at once (offline replay): the quaternions convert with numpy, runs of
        clean samples go through the engine in bulk (`core.batch`, bit for bit what `add_imu` gives
        sample by sample), every other sample takes `add_imu`'s path; a False in has_angular_velocity or
        has_linear_acceleration is add_imu's None. `attitude`, if given, is
        `quaternions_to_rpy(orientation_xyzw)` already computed (a caller converting a longer
        span at once, row by row the same numbers; ignored with an IMU mounting, which turns q).
        `inputs`: (index, name, t_s, value) of the slow inputs that came between the samples, each
        fed (`core.inputs.feed_input`) just before sample `index` (len(t_s): after the last).
        Returns the number accepted."""
        return batch.add_imu_batch(
            self,
            t_s,
            orientation_xyzw,
            has_orientation,
            angular_velocity,
            linear_acceleration,
            has_angular_velocity,
            has_linear_acceleration,
            attitude,
            inputs,
        )

    def add_attitude(self, t_s, roll_rad, pitch_rad, yaw_rad, heave_accel_m_s2: float = math.nan) -> bool:
        """One attitude sample (rad, REP-103), with the heave acceleration (m/s², NaN if not known:
        the seaway estimator then works from roll and pitch). False if rejected."""
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (roll_rad, pitch_rad, yaw_rad)):
            self._inputs.reject_nonfinite()
            return False
        if not self._inputs.accept_time(t_s):
            return False
        return self._add(t_s, roll_rad, pitch_rad, yaw_rad, heave_accel_m_s2)

    def _add(self, t, roll, pitch, yaw, heave=math.nan) -> bool:
        gate = self._inputs
        inputs_changed = gate.changed  # a roll half cycle's check below runs at its earlier crossing
        sequence = self._roll_detector.sequence
        hc = update_one(self._roll_detector, t, roll)
        if self._roll_detector.sequence != sequence:  # a gap, or a clock re-anchored
            self._restart_cycles(t)
        gate.sample(t)
        if self._seaway.add(t, roll, pitch, heave):
            self._on_seaway_estimate(t)
        self._roll, self._pitch, self._yaw = roll, pitch, yaw
        self._encounter_source.yaw_rad = yaw
        level = self._roll_detector.level
        if level is not None:
            self._period.add(t, roll - level)
            self._coupling.add(t, roll - level, pitch)
        if hc is not None:
            self._on_roll_half_cycle(hc)
        pitch_hc = update_one(self._pitch_detector, t, pitch)
        if pitch_hc is not None:
            self._pitch_te.add(pitch_hc, self.config.estimation.outlier_sigma)
        if pitch_hc is not None or inputs_changed:
            self._evaluate(t)
        return True

    def _restart_cycles(self, t) -> None:
        """The roll detector restarted its cycle sequence at sample t (a gap, or the clock re-anchored)."""
        self._period.restart()
        gate = self._inputs
        if gate.last_t is not None:
            gate.count(gaps=1)
            self._notice(t, f"gap of {t - gate.last_t:.3f} s in the IMU samples: cycle sequence restarted")

    def set_speed(self, t_s, speed_mps):
        if self._inputs.valid(t_s, speed_mps, "speed", 0.0, 50.0, "m/s"):
            self._inputs.store("speed", t_s, speed_mps, last_speed_time_s=t_s)

    def set_heading(self, t_s, heading_rad):
        if self._inputs.valid(t_s, heading_rad, "heading", -4 * math.pi, 4 * math.pi, "deg"):
            self._inputs.store("heading", t_s, heading_rad % (2 * math.pi), last_heading_time_s=t_s)

    def set_wave_period(self, t_s, period_s):
        if self._inputs.valid(t_s, period_s, "wave period", 1e-3, 100.0, "s"):
            self._inputs.store("wave_period", t_s, period_s, last_wave_time_s=t_s)

    def set_wave_direction(self, t_s, from_rad):
        if self._inputs.valid(t_s, from_rad, "wave direction", -4 * math.pi, 4 * math.pi, "deg"):
            self._inputs.store("wave_from", t_s, from_rad % (2 * math.pi))

    def advance(self, now_s: float | None = None) -> None:
        """The clock input: `now_s` (the node's clock) lets inputs go stale without samples; a
        pending speed/heading/wave change is checked now (its alerts go to `pop_events`)."""
        self._inputs.advance(now_s)
        if self._inputs.changed:
            self._evaluate(self._inputs.evaluation_time)

    # --- estimation ------------------------------------------------------------
    def _on_roll_half_cycle(self, hc: HalfCycle):
        self._check_encounter()
        result = self._period.decay_half_cycle(hc, self._wave_locking_te)
        if result is not None:
            self._decay_time_s = hc.t_end
            self._set_estimate(result.natural_period_s, result.natural_period_std_s, hc.t_end)
        te, te_source, _ = self._encounter_source.encounter()
        coupling = self._coupling.coupling_at(te) if self._pitch_te.cycles else None  # needs a pitch signal
        alert = self._onset.update(
            hc.t_end,
            hc.amplitude,
            hc.duration,
            te,
            te_source,
            pitch_amplitude_rad=self._pitch_te.last_amplitude_rad,
            coupling=coupling,
        )
        if alert is not None:
            self.events.append(alert)
        result = self._period.random_decrement_half_cycle(self._pitch_te.period_s, self._wave_locking_te)
        if result is not None:
            self._set_estimate(result.natural_period_s, result.natural_period_std_s, hc.t_end)
        self._evaluate(hc.t_end)
        if self.history is not None:
            t0, t0_std, source = self._natural_period()
            stability = self._stability()
            self.history.append(
                HistoryPoint(hc, t0, t0_std, source, stability.gm_m, stability.gm_std_m, te, self._damping(source))
            )

    def damping_points(self):
        """(φm, D) of every half-cycle pair in the current estimate's window (for the report)."""
        return self._period.damping_points()

    def _wave_locking_te(self) -> float | None:
        """Te that roll locked to regular waves would repeat (None: irregular or unknown waves,
        which lock nothing; there the spectral mode already skips the encounter peak)."""
        te, source, _ = self._encounter_source.encounter()
        if te is None or not math.isfinite(te) or (source == "pitch" and not self._pitch_te.is_regular()):
            return None
        return te

    def _on_seaway_estimate(self, t: float):
        """A new seaway window estimate: C calibration and the gm_loss baseline as for any measured
        T0, and each GM change found raises gm_change (WARN for one window length)."""
        estimate = self._seaway.latest
        if estimate is not None and estimate.natural_period_s is not None and estimate.natural_period_std_s is not None:
            self._set_estimate(estimate.natural_period_s, estimate.natural_period_std_s, t)
        for change in self._seaway.changes:
            self._gm_change = checks.gm_change(change, self._coefficient, self.config.ship.beam_m)
        self._seaway.changes.clear()
        self._evaluate(t)

    def _set_estimate(self, natural_period_s: float, natural_period_std_s: float, t: float):
        if self._coefficient.calibrate(natural_period_s, natural_period_std_s):
            self._calibrated_from = (natural_period_s, natural_period_std_s)
            value, gm_ref = self._coefficient.value, self.config.ship.gm_reference_m
            message = f"rolling coefficient C calibrated to {value:.3f} from GM_ref {gm_ref:.2f} m"
            self.events.append(Alert(float(t), AlertKind.INPUT, OK, message, {}))
        if self._t0_reference is None:
            self._t0_reference = natural_period_s

    def _check_encounter(self, from_waves=None):
        """Latch encounter_check: Te from the wave input (`from_waves`, if already known) against Te from pitch."""
        te, _ = from_waves or self._encounter_source.from_waves()
        te_pitch = self._pitch_te.period_s
        if te is None or te_pitch is None:
            return
        self._latch(self._inputs.last_t or 0.0, checks.encounter_check(te, te_pitch, self.config.resonance))

    def _assess(self, natural_period=None, from_waves=None):
        """The resonance risk; `natural_period` and `from_waves` if the caller has them already."""
        t0, _, source = natural_period or self._natural_period()
        te, te_source, mu = self._encounter_source.encounter(from_waves)
        period, _ = self._encounter_source.waves()
        damping_of_source = self._damping(source)
        damping = damping_of_source.D if damping_of_source is not None else None
        wavelength = encounter.wavelength(period) if period is not None else None
        return resonance.assess(
            t0,
            te,
            self.config.resonance,
            ship_length_m=self.config.ship.length_m,
            damping=damping,
            mu_rad=mu,
            wavelength_m=wavelength,
            natural_period_source=source,
            encounter_source=te_source,
        )

    def _advice(self, risk):
        period, waves_from = self._encounter_source.waves()
        heading = self._encounter_source.heading_deg()
        speed = self._encounter_source.value("speed")
        t0 = risk.natural_period_s
        if t0 is None or period is None or waves_from is None or heading is None or speed is None:
            return None
        state = advisory.State(t0, speed, heading, period, waves_from, risk.damping, risk.natural_period_source)
        if self._advice_cache is None or self._advice_cache[0] != state:
            self._advice_cache = (state, advisory.advise(state, self._advisory_settings))
        return self._advice_cache[1]

    # --- alerts ----------------------------------------------------------------
    def _notice(self, t, message, inputs=None):
        """A one-off input notice (rejected samples, gaps, clock steps)."""
        self.events.append(
            Alert(float(t) if t is not None and math.isfinite(t) else 0.0, AlertKind.INPUT, WARN, message, inputs or {})
        )

    def _latch(self, t, check: checks.Check):
        """Raise an alert when the latched level of the check's kind changes (no hold: it follows)."""
        alert = self._alerts.update(check.kind, float(t), check.level, lambda _: (check.message, check.inputs))
        if alert is not None:
            self.events.append(alert)

    def _evaluate(self, t):
        """Checks that run on every roll and pitch half cycle and after input changes."""
        self._inputs.changed = False
        from_waves, natural_period = self._encounter_source.from_waves(), self._natural_period()
        self._check_encounter(from_waves)
        self.events.extend(self._risk_tracker.update(float(t), self._assess(natural_period, from_waves)))
        t0, _, source = natural_period
        for check in (
            checks.low_gm(self._stability(natural_period).gm_m, self.config.ship.gm_minimum_m, t0),
            checks.gm_loss(t0, self._t0_reference, source),
            checks.gm_change_level(self._gm_change, float(t), self.config.seaway.window_s),
            checks.roll_limit(self._period.last_amplitude_rad, self.config.limits),
        ):
            if check is not None:
                self._latch(t, check)

    def _stability(self, natural_period=None):
        """GM from the measured T0; none from the prior T0, which would only echo ship.gm_reference_m."""
        t0, t0_std, source = natural_period or self._natural_period()
        return self._coefficient.stability(None if source == "prior" else t0, t0_std)

    def _natural_period(self):
        """T0, σT0 and its source: the newer of the latest free decay and the latest seaway window
        estimate, else the random decrement, else the prior from ship.gm_reference_m."""
        estimate, seaway = self._period.estimate, self._seaway.accepted
        decay_s = self._decay_time_s if estimate is not None and self._period.source == "decay" else None
        seaway_s = seaway.window_end_s if seaway is not None else None
        if seaway is not None and (decay_s is None or (seaway_s is not None and seaway_s > decay_s)):
            return seaway.natural_period_s, seaway.natural_period_std_s, "seaway"
        if estimate is not None:
            return estimate.natural_period_s, estimate.natural_period_std_s, self._period.source
        prior = self._coefficient.prior_period()
        if prior is not None:
            return prior, None, "prior"
        return None, None, "none"

    # --- outputs ---------------------------------------------------------------
    def pop_events(self) -> list[Alert]:
        """The alerts raised since the last call (a pending input change is checked first)."""
        self.advance()
        events, self.events = self.events, []
        return events

    def _damping(self, source: str) -> Damping | None:
        """D of the source that gave T0."""
        if source == "seaway":
            return self._seaway.damping()
        estimate = self._period.estimate
        return estimate.damping if estimate is not None and source in ("decay", "random_decrement") else None

    def snapshot(self) -> Snapshot:
        """The current estimates, with no side effect (`advance` is the clock input; a pending
        input change is already in the instantaneous risk, and in the latched levels once checked)."""
        t0, t0_std, source = self._natural_period()
        estimate = self._period.estimate if source in ("decay", "random_decrement") else None
        te, te_source, _ = self._encounter_source.encounter()
        risk = self._assess()
        return Snapshot(
            time_s=self._inputs.last_t,
            roll_rad=self._roll,
            pitch_rad=self._pitch,
            mean_roll_rad=self._roll_detector.level,
            roll_amplitude_rad=self._period.last_amplitude_rad,
            natural_period_s=t0,
            natural_period_std_s=t0_std,
            damped_period_s=estimate.damped_period_s if estimate else None,
            period_source=source,
            cycles_used=int(estimate.cycles_used) if estimate else 0,
            damping=self._damping(source),
            no_estimate_reason=self._seaway.no_estimate_reason() if source in ("prior", "none") else None,
            seaway=self._seaway.latest,
            stability=self._stability(),
            encounter_period_s=te,
            encounter_source=te_source,
            wave_periods_from_pitch_s=self._encounter_source.wave_periods_from_pitch(),
            risk=risk,
            alert_levels=self._alerts.levels,
            advisory=self._advice(risk),
            health=self.health,
        )
