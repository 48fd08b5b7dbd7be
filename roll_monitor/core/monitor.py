"""RollMonitor: the engine. Timestamped samples in, snapshots and events out.

One code path from a sample to a warning, used identically by the ROS node and by the
offline replay. Time comes only from the samples' stamps. No rclpy here.

Per sample (O(1)): validate, attitude, the roll and pitch half-cycle detectors, the random
decrement grid. Per completed half cycle (every T/2): decay-run bookkeeping, the decrement
analysis over the recent window, GM, and the risk checks.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, dataclass

import numpy as np

from roll_monitor.core.risk import advisory
from roll_monitor.core.risk import encounter
from roll_monitor.core.risk import onset
from roll_monitor.core.risk import resonance
from roll_monitor.core import config as params_module
from roll_monitor.core.config import EngineConfig
from roll_monitor.core.estimation.attitude import NORMALISED, REJECTED, GyroRollFilter, gravity_roll_pitch, quaternion_to_rpy, quaternions_to_rpy
from roll_monitor.core.estimation.cycles import CycleDetector, HalfCycle
from roll_monitor.core.estimation.decay import DecayResult, analyse, decay_points, fit_half_period
from roll_monitor.core.estimation.randomdec import RandomDecrement
from roll_monitor.core.alerts import Alert, AlertKind, AlertLatches
from roll_monitor.core.results import ERROR, OK, WARN, Damping, InputHealth, Snapshot
from roll_monitor.core.estimation.stability import RollingCoefficient

# A half cycle continues a free-decay run when its amplitude has not grown (beyond noise)
# and its duration matches the run's: forced or irregular roll breaks the run.
DECAY_MAX_GROWTH = 1.10  # one noisy step; _is_decaying judges the run as a whole
DECAY_DURATION_TOLERANCE = 0.1
WAVE_LOCK_TOLERANCE = 0.05  # roll period within 5 % of Te or 2 Te in regular waves: forced
MIN_DECAY_DAMPING = 5e-4  # D below this is not told apart from steady forced roll
RANDOM_DECREMENT_EVERY = 20  # half cycles between random-decrement updates
PITCH_WINDOW = 16  # pitch half cycles for the measured encounter period
MAX_FORWARD_JUMP_S = 86400.0  # a stamp a day ahead of the last is corrupt, not a gap
REANCHOR_AFTER = 50  # consecutive backward stamps that mean the clock itself was reset
GM_LOSS_RISE = 0.10  # T0 rising by 10 % over its reference: GM down by about 20 %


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
        self._health = asdict(InputHealth())  # mutable counters; snapshots get a frozen copy
        self.events: list[Alert] = []
        self._alerts = AlertLatches()  # every latched kind's level, shared by the risk checks
        self._last_t = None
        self._backwards = 0  # consecutive samples stamped before the last one
        self._roll = self._pitch = self._yaw = None
        self._gyro_filter = GyroRollFilter()
        self._rd = RandomDecrement()
        self._pitch_cycles = deque(maxlen=PITCH_WINDOW)
        self._pitch_te = None  # encounter period measured from pitch
        self._inputs: dict[str, tuple[float, float]] = {}  # name -> (stamp, value), SI
        self._now = None  # the latest stamp seen on any input
        self._inputs_changed = False  # a speed/heading/wave change not yet evaluated
        self._estimate: DecayResult | None = None
        self._estimate_source = "none"
        self._t0_reference = None  # first measured T0: the baseline for gm_loss
        self._calibrated_from = None  # (T0, σT0) that C was calibrated from
        self._since_rd = 0
        self._apply_parameters()

    # --- parameters ------------------------------------------------------------
    def set_parameters(self, changes: dict) -> None:
        """Validate every change, then apply them all (or none); raises ParameterError."""
        self.parameters = params_module.validate(changes, base=self.parameters)
        self._apply_parameters()

    def _apply_parameters(self):
        c = self.config = EngineConfig.from_flat(self.parameters)
        window = c.estimation.window_cycles
        old = getattr(self, "_roll_cycles", ())
        self._roll_cycles = deque(old, maxlen=2 * window + 3)
        self._decay_run = deque(getattr(self, "_decay_run", ()), maxlen=2 * window + 3)
        if not hasattr(self, "_roll_detector"):
            self._roll_detector = CycleDetector(c.estimation.max_gap_s)
            self._pitch_detector = CycleDetector(c.estimation.max_gap_s)
        self._roll_detector.max_gap_s = self._pitch_detector.max_gap_s = c.estimation.max_gap_s
        self._coefficient = RollingCoefficient(c.ship)
        if self._calibrated_from is not None:  # C is calibrated once, from the first measured T0
            self._coefficient.calibrate(*self._calibrated_from)
        self._risk_tracker = resonance.RiskTracker(c.resonance, self._alerts)  # the latched levels stay
        if hasattr(self, "_onset"):  # new settings, same history
            self._onset.configure(c.onset)
            self._coupling.configure(c.onset)
        else:
            self._onset, self._coupling = onset.OnsetDetector(c.onset, self._alerts), onset.CouplingWindow(c.onset)
        self._advisory_settings = advisory.Settings(c.advisory, c.resonance, c.ship)

    @property
    def health(self) -> InputHealth:
        return InputHealth(**self._health)

    # --- inputs ----------------------------------------------------------------
    def _count(self, **increments):
        for key, value in increments.items():
            self._health[key] += value

    def _accept_time(self, t_s) -> bool:
        if not isinstance(t_s, (int, float)) or not math.isfinite(t_s):
            self._reject("rejected_nonfinite", "sample(s) with a non-finite stamp or value rejected")
            return False
        if self._last_t is not None and t_s - self._last_t > MAX_FORWARD_JUMP_S:
            self._reject("rejected_time_jump", f"sample(s) stamped more than {MAX_FORWARD_JUMP_S:.0f} s ahead rejected")
            return False
        if self._last_t is not None and t_s <= self._last_t:
            if t_s == self._last_t:
                self._count(rejected_duplicate=1)
                return False
            self._backwards += 1
            if self._backwards < REANCHOR_AFTER:
                self._count(rejected_time_backwards=1)
                if self._backwards == 1:
                    self._input_event(self._last_t, f"time went backwards by {self._last_t - t_s:.3g} s; sample rejected")
                return False
            # a clock reset (or one absurd stamp before): follow the new time line from this sample
            self._input_event(t_s, f"{REANCHOR_AFTER} samples in a row behind the last stamp: clock re-anchored")
            self._reanchor()
        self._backwards = 0
        return True

    def _reanchor(self):
        """Drop what is stamped on the old time line (inputs, latch and window times); keep the
        estimates and the latched levels."""
        self._last_t = self._now = None
        self._inputs.clear()
        self._alerts.restart_clock()
        self._coupling.clear()
        self._gyro_filter.reset()

    def add_imu(self, t_s, orientation_xyzw=None, angular_velocity=None, linear_acceleration=None) -> bool:
        """One sensor_msgs/Imu sample; orientation None = use gyro + gravity. False if rejected."""
        if orientation_xyzw is not None:
            status, rpy = quaternion_to_rpy(*orientation_xyzw)
            if status == REJECTED:
                self._reject("rejected_bad_quaternion", "NaN/infinite/zero quaternion(s) rejected")
                return False
            if status == NORMALISED:
                self._count(normalised_quaternion=1)
            return self.add_attitude(t_s, *rpy)
        values = tuple(angular_velocity or ()) + tuple(linear_acceleration or ())
        if len(values) != 6:
            self._reject("rejected_no_attitude", "IMU sample(s) with neither orientation nor gyro + accelerometer")
            return False
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in values):
            self._reject("rejected_nonfinite", "sample(s) with a non-finite stamp or value rejected")
            return False
        if not self._accept_time(t_s):
            return False
        roll_acc, pitch_acc = gravity_roll_pitch(*values[3:])
        roll = self._gyro_filter.update(t_s, values[0], roll_acc)
        return self._add(t_s, roll, pitch_acc, self._yaw)  # no yaw from gyro + gravity: keep the last one, if any

    def add_imu_batch(self, t_s, orientation_xyzw, has_orientation, angular_velocity, linear_acceleration,
                      has_angular_velocity=None, has_linear_acceleration=None) -> int:
        """Many Imu samples at once (offline replay): the quaternions convert with numpy, then each
        sample takes the same path as `add_imu`; a False in has_angular_velocity or
        has_linear_acceleration is add_imu's None. Returns the number accepted."""
        t_s = np.asarray(t_s, float)
        q = np.asarray(orientation_xyzw, float)
        has = np.asarray(has_orientation, bool)
        with np.errstate(all="ignore"):
            rpy, status = quaternions_to_rpy(q)
        clean = has & (status == 0) & np.isfinite(t_s) & np.all(np.isfinite(rpy), axis=1)
        accepted = 0
        gyro, accel = np.asarray(angular_velocity, float), np.asarray(linear_acceleration, float)
        for i, (t, ok, angles) in enumerate(zip(t_s.tolist(), clean.tolist(), rpy.tolist())):
            last = self._last_t
            if ok and (last is None or last < t <= last + MAX_FORWARD_JUMP_S):
                self._backwards = 0  # what _accept_time does for a good stamp
                accepted += self._add(t, *angles)
            elif not has[i]:
                given_gyro = has_angular_velocity is None or has_angular_velocity[i]
                given_accel = has_linear_acceleration is None or has_linear_acceleration[i]
                accepted += self.add_imu(t, None, tuple(gyro[i]) if given_gyro else None,
                                         tuple(accel[i]) if given_accel else None)
            else:  # anything doubtful takes the per-sample path, which counts and reports it
                accepted += self.add_imu(t, tuple(q[i].tolist()))
        return accepted

    def add_attitude(self, t_s, roll_rad, pitch_rad, yaw_rad) -> bool:
        """One attitude sample (rad, REP-103). False if rejected."""
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (roll_rad, pitch_rad, yaw_rad)):
            self._reject("rejected_nonfinite", "sample(s) with a non-finite stamp or value rejected")
            return False
        if not self._accept_time(t_s):
            return False
        return self._add(t_s, roll_rad, pitch_rad, yaw_rad)

    def _add(self, t, roll, pitch, yaw) -> bool:
        inputs_changed = self._inputs_changed  # a roll half cycle's check below runs at its earlier crossing
        sequence = self._roll_detector.sequence
        hc = self._roll_detector.update(t, roll)
        if self._roll_detector.sequence != sequence:  # a gap, or a clock re-anchored
            self._rd.reset()  # its grid must stay uniform
            if self._last_t is not None:
                self._count(gaps=1)
                self._input_event(t, f"gap of {t - self._last_t:.3f} s in the IMU samples: cycle sequence restarted")
        health = self._health
        rate = health["imu_rate_hz"]
        if self._last_t is not None:
            instant = 1.0 / (t - self._last_t)
            rate = instant if rate is None else rate + 0.01 * (instant - rate)
        self._last_t = t
        self._now = t if self._now is None else max(self._now, t)
        self._roll, self._pitch, self._yaw = roll, pitch, yaw
        health["samples"] += 1
        health["imu_rate_hz"], health["last_imu_time_s"] = rate, t
        level = self._roll_detector.level
        if level is not None:
            self._rd.add(t, roll - level)
            self._coupling.add(t, roll - level, pitch)
        if hc is not None:
            self._on_roll_half_cycle(hc)
        pitch_hc = self._pitch_detector.update(t, pitch)
        if pitch_hc is not None:
            self._on_pitch_half_cycle(pitch_hc)
        if pitch_hc is not None or inputs_changed:
            self._evaluate(t)
        return True

    def set_speed(self, t_s, speed_mps):
        if self._valid_input(t_s, speed_mps, "speed", 0.0, 50.0, "m/s"):
            self._set_input("speed", t_s, speed_mps, last_speed_time_s=t_s)

    def set_heading(self, t_s, heading_rad):
        if self._valid_input(t_s, heading_rad, "heading", -4 * math.pi, 4 * math.pi, "deg"):
            self._set_input("heading", t_s, heading_rad % (2 * math.pi), last_heading_time_s=t_s)

    def set_wave_period(self, t_s, period_s):
        if self._valid_input(t_s, period_s, "wave period", 1e-3, 100.0, "s"):
            self._set_input("wave_period", t_s, period_s, last_wave_time_s=t_s)

    def set_wave_direction(self, t_s, from_rad):
        if self._valid_input(t_s, from_rad, "wave direction", -4 * math.pi, 4 * math.pi, "deg"):
            self._set_input("wave_from", t_s, from_rad % (2 * math.pi))

    def _set_input(self, name, t_s, value, **health):
        """Store a speed/heading/wave value; it is evaluated at the next IMU sample or output
        (snapshot, pop_events). They usually come together: one check for all of them instead
        of one each (a third of replay time), and no passing mix of a new speed and an old heading."""
        self._inputs[name] = (t_s, value)
        self._now = t_s if self._now is None else max(self._now, t_s)
        if health:
            self._health.update(health)
        self._inputs_changed = True

    def _evaluate_inputs_changed(self):
        """The check of a pending input change, at the latest IMU stamp (the latches' timeline;
        the node clock in `_now` may lead it), or the input's own stamp when there is no IMU."""
        if self._inputs_changed:
            self._evaluate(self._last_t if self._last_t is not None else self._now)

    def _input(self, name):
        """The latest value of an input, or None once it is older than inputs.timeout_s."""
        stamped = self._inputs.get(name)
        if stamped is None:
            return None
        t, value = stamped
        return value if self._now is None or self._now - t <= self.config.inputs.timeout_s else None

    def _valid_input(self, t_s, value, name, low, high, unit) -> bool:
        """A finite stamp and a value in [low, high] (SI); the message shows `unit` (deg for angles)."""
        ok = all(isinstance(v, (int, float)) and math.isfinite(v) for v in (t_s, value)) and low <= value <= high
        if not ok:
            to_unit = math.degrees if unit == "deg" else float
            last = f"{to_unit(value):.6g} {unit}" if isinstance(value, (int, float)) else repr(value)
            self._reject("rejected_input_values", f"{name} value(s) rejected (last {last}, expected "
                         f"{to_unit(low):g} to {to_unit(high):g} {unit})")
        return ok

    # --- estimation ------------------------------------------------------------
    def _on_roll_half_cycle(self, hc: HalfCycle):
        estimation = self.config.estimation
        self._roll_cycles.append(hc)
        durations = sorted(h.duration for h in self._roll_cycles)
        self._rd.configure(durations[len(durations) // 2])
        run = self._decay_run
        if run and not self._continues_decay(run, hc):
            run.clear()
        run.append(hc)
        reference = estimation.reference_amplitude_rad
        if len(run) >= 2 * estimation.min_cycles:
            result = analyse(list(run), reference, estimation.outlier_sigma)
            if result is not None and self._is_decaying(result) and not self._locked_to_waves(result):
                self._set_estimate(result, "decay", hc.t_end)
        te, te_source, _ = self._encounter()
        coupling = self._coupling.value(te) if self._pitch_cycles else None  # needs a pitch signal
        pitch_amplitude = self._pitch_cycles[-1].amplitude if self._pitch_cycles else None
        event = self._onset.update(hc.t_end, hc.amplitude, hc.duration, te, te_source,
                                   pitch_amplitude_rad=pitch_amplitude, coupling=coupling)
        if event is not None:
            self.events.append(event)
        self._since_rd += 1
        decay_recent = self._estimate_source == "decay" and len(run) >= 2 * estimation.min_cycles
        if estimation.random_decrement and not decay_recent and self._since_rd >= RANDOM_DECREMENT_EVERY:
            self._since_rd = 0
            result = self._rd.estimate(reference, estimation.outlier_sigma, self._measured_encounter()[0])
            if result is not None and self._plausible_free_response(result):
                self._set_estimate(result, "random_decrement", hc.t_end)
        self._evaluate(hc.t_end)
        if self.history is not None:
            t0, t0_std, source = self._natural_period()
            stability = self._stability()
            self.history.append(HistoryPoint(hc, t0, t0_std, source, stability.gm_m, stability.gm_std_m, te,
                                             self._estimate.damping if self._estimate else None))

    def damping_points(self):
        """(φm, D) of every half-cycle pair in the current estimate's window (for the report)."""
        return decay_points(list(self._decay_run)) if self._estimate_source == "decay" else ([], [])

    @staticmethod
    def _continues_decay(run, hc: HalfCycle) -> bool:
        """Amplitude not grown beyond noise and duration close to the last full cycle's.

        Across a gap only the amplitude is checked: the fit gives each uninterrupted run its
        own intercept and pairs no extremes across the gap, so a decay survives a dropout.
        """
        last = run[-1]
        if hc.sequence != last.sequence or hc.t_start != last.t_end:
            return hc.amplitude <= DECAY_MAX_GROWTH * last.amplitude
        typical = 0.5 * (last.duration + run[-2].duration) if len(run) > 1 else last.duration
        return (hc.amplitude <= DECAY_MAX_GROWTH * last.amplitude
                and abs(hc.duration - typical) <= DECAY_DURATION_TOLERANCE * typical)

    @staticmethod
    def _is_decaying(result: DecayResult) -> bool:
        """Free decay only if the amplitudes really fall: steady forced roll has D ≈ 0, build-up D < 0."""
        damping = result.damping
        return damping is not None and damping.D > max(3.0 * damping.D_std, MIN_DECAY_DAMPING)

    def _plausible_free_response(self, result: DecayResult) -> bool:
        """A signature that does not decay, or that only repeats the encounter period, is forced roll."""
        if result.damping is None or not 0.002 < result.damping.D < 0.5:
            return False
        return not self._locked_to_waves(result)

    def _locked_to_waves(self, result: DecayResult) -> bool:
        """Roll at Te (synchronous) or 2 Te (parametric) in regular waves is forced, not free:
        steady parametric roll fluctuates enough to pass for a light decay. Irregular seas lock
        nothing (and there the spectral mode already skips the encounter peak)."""
        te, source = self._encounter()[:2]
        if te is None or not math.isfinite(te) or (source == "pitch" and not self._pitch_is_regular()):
            return False
        return any(abs(result.damped_period_s / (k * te) - 1.0) <= WAVE_LOCK_TOLERANCE for k in (1, 2))

    def _pitch_is_regular(self) -> bool:
        """Regular waves: the pitch half periods scatter by less than 10 %."""
        durations = np.array([hc.duration for hc in self._pitch_cycles])
        return len(durations) > 2 and durations.std() < 0.1 * durations.mean()

    def _set_estimate(self, result: DecayResult, source: str, t: float):
        self._estimate, self._estimate_source = result, source
        if self._coefficient.calibrate(result.natural_period_s, result.natural_period_std_s):
            self._calibrated_from = (result.natural_period_s, result.natural_period_std_s)
            self._raise(t, AlertKind.INPUT, OK, f"rolling coefficient C calibrated to {self._coefficient.value:.3f} "
                        f"from GM_ref {self.config.ship.gm_reference_m:.2f} m", {})
        if self._t0_reference is None:
            self._t0_reference = result.natural_period_s

    def _on_pitch_half_cycle(self, hc: HalfCycle):
        """Te from the pitch half cycles (pitch responds at ωe), refitted once per half cycle."""
        self._pitch_cycles.append(hc)
        self._pitch_te = None
        if len(self._pitch_cycles) >= 6:
            fitted = fit_half_period(list(self._pitch_cycles), self.config.estimation.outlier_sigma)
            if fitted is not None:
                self._pitch_te = 2 * fitted[0]

    def _measured_encounter(self):
        return (self._pitch_te, "pitch") if self._pitch_te is not None else (None, "none")

    def _waves(self):
        """(wave period s, waves-from deg true): topics first, else the waves.* parameters."""
        waves = self.config.waves
        period = self._input("wave_period")
        period = period if period is not None else (waves.period_s or None)
        wave_from = self._input("wave_from")
        if wave_from is not None:
            return period, math.degrees(wave_from)
        return period, waves.from_deg if period is not None and waves.period_s > 0 else None

    def _heading_deg(self):
        """Compass heading (deg true): the heading topic, else the IMU yaw (compass = 90° − ENU yaw)."""
        heading = self._input("heading")
        if heading is not None:
            return math.degrees(heading)
        return None if self._yaw is None else (90.0 - math.degrees(self._yaw)) % 360.0

    def _encounter(self):
        """(Te, source, μ): from speed, heading and waves when all are known, else from pitch."""
        period, waves_from = self._waves()
        heading = self._heading_deg()
        te_pitch, _ = self._measured_encounter()
        mu = None if heading is None or waves_from is None else encounter.mu_from_compass(heading, waves_from)
        speed = self._input("speed")
        if period is not None and mu is not None and speed is not None:
            te = encounter.encounter(period, speed, mu).period_s
            if te_pitch is not None:
                disagree = encounter.encounter_periods_disagree(te, te_pitch, self.config.resonance.encounter_tolerance)
                self._latch(self._last_t or 0.0, AlertKind.ENCOUNTER_CHECK, WARN if disagree else OK,
                            f"encounter period from waves {te:.1f} s and from pitch {te_pitch:.1f} s "
                            + ("disagree: check the wave input" if disagree else "agree again"),
                            {"encounter_period_waves_s": te, "encounter_period_pitch_s": te_pitch})
            return te, "waves", mu
        if te_pitch is not None:
            return te_pitch, "pitch", mu
        return None, "none", mu

    def _wave_periods_from_pitch(self) -> tuple[float, ...]:
        """The wave period without a wave sensor: every Tw consistent with the Te measured from
        pitch at the current speed and encounter angle (`encounter.wave_periods_from_encounter`;
        up to three in following seas). Needs the direction the waves come from on its topic."""
        te_pitch, _ = self._measured_encounter()
        speed, heading, wave_from = self._input("speed"), self._heading_deg(), self._input("wave_from")
        if None in (te_pitch, speed, heading, wave_from):
            return ()
        mu = encounter.mu_from_compass(heading, math.degrees(wave_from))
        return tuple(encounter.wave_periods_from_encounter(te_pitch, speed, mu))

    def _assess(self):
        t0, _, source = self._natural_period()
        te, te_source, mu = self._encounter()
        period, _ = self._waves()
        damping = self._estimate.damping.D if self._estimate is not None and self._estimate.damping else None
        wavelength = encounter.wavelength(period) if period is not None else None
        return resonance.assess(t0, te, self.config.resonance, ship_length_m=self.config.ship.length_m,
                                damping=damping, mu_rad=mu, wavelength_m=wavelength,
                                natural_period_source=source, encounter_source=te_source)

    def _advice(self, risk):
        period, waves_from = self._waves()
        heading = self._heading_deg()
        speed = self._input("speed")
        if None in (risk.natural_period_s, period, waves_from, heading, speed):
            return None
        state = advisory.State(risk.natural_period_s, speed, heading, period, waves_from,
                               risk.damping, risk.natural_period_source)
        return advisory.advise(state, self._advisory_settings)

    # --- warnings --------------------------------------------------------------
    def _reject(self, counter, message):
        """Count a rejected input; report it at the 1st, 10th, 100th, … so a storm cannot flood."""
        self._health[counter] += 1
        count = self._health[counter]
        if math.log10(count).is_integer():
            self._input_event(self._last_t, f"{count} {message}")

    def _input_event(self, t, message):
        self.events.append(Alert(float(t) if t is not None and math.isfinite(t) else 0.0, AlertKind.INPUT, WARN,
                                 message, {}))

    def _raise(self, t, kind, level, message, inputs):
        self.events.append(Alert(float(t), kind, level, message, inputs))

    def _latch(self, t, kind: AlertKind, level, message, inputs):
        """Raise an alert when the latched level of `kind` changes (no hold: it follows `level`)."""
        alert = self._alerts.update(kind, float(t), level, lambda _: (message, inputs))
        if alert is not None:
            self.events.append(alert)

    def _evaluate(self, t):
        """Checks that run on every roll and pitch half cycle and after input changes."""
        self._inputs_changed = False
        ship, limits = self.config.ship, self.config.limits
        self.events.extend(self._risk_tracker.update(float(t), self._assess()))
        snap_t0, _, _ = self._natural_period()
        stability = self._stability()
        if stability.gm_m is not None:
            low = stability.gm_m < ship.gm_minimum_m
            self._latch(t, AlertKind.LOW_GM, WARN if low else OK,
                        f"GM {stability.gm_m:.2f} m {'below' if low else 'back above'} the minimum "
                        f"{ship.gm_minimum_m:.2f} m", {"gm_m": stability.gm_m, "natural_period_s": snap_t0})
        if self._t0_reference and self._estimate_source != "prior":
            rise = snap_t0 / self._t0_reference - 1.0
            lost = rise > GM_LOSS_RISE
            self._latch(t, AlertKind.GM_LOSS, WARN if lost else OK,
                        f"natural period {snap_t0:.2f} s is {100 * rise:+.0f} % on {self._t0_reference:.2f} s: "
                        + ("GM lost (shifted cargo, water on deck, icing?)" if lost else "back to normal"),
                        {"natural_period_s": snap_t0, "reference_period_s": self._t0_reference})
        if self._roll_cycles:
            amplitude = math.degrees(self._roll_cycles[-1].amplitude)
            level = ERROR if amplitude >= limits.roll_alarm_deg else WARN if amplitude >= limits.roll_warn_deg else OK
            self._latch(t, AlertKind.ROLL_LIMIT, level, f"roll amplitude {amplitude:.1f} deg", {"roll_amplitude_deg": amplitude})

    def _stability(self):
        """GM from the measured T0; none from the prior T0, which would only echo ship.gm_reference_m."""
        t0, t0_std, source = self._natural_period()
        return self._coefficient.stability(None if source == "prior" else t0, t0_std)

    def _natural_period(self):
        if self._estimate is not None:
            return self._estimate.natural_period_s, self._estimate.natural_period_std_s, self._estimate_source
        prior = self._coefficient.prior_period()
        if prior is not None:
            return prior, None, "prior"
        return None, None, "none"

    # --- outputs ---------------------------------------------------------------
    def pop_events(self) -> list[Alert]:
        self._evaluate_inputs_changed()
        events, self.events = self.events, []
        return events

    def snapshot(self, now_s: float | None = None) -> Snapshot:
        """The current estimates; `now_s` (the node's clock) lets inputs go stale without samples."""
        if now_s is not None and math.isfinite(now_s):
            self._now = now_s if self._now is None else max(self._now, now_s)
        self._evaluate_inputs_changed()
        t0, t0_std, source = self._natural_period()
        estimate = self._estimate
        last = self._roll_cycles[-1] if self._roll_cycles else None
        te, te_source, _ = self._encounter()
        risk = self._assess()
        return Snapshot(
            time_s=self._last_t,
            roll_rad=self._roll,
            pitch_rad=self._pitch,
            mean_roll_rad=self._roll_detector.level,
            roll_amplitude_rad=last.amplitude if last else None,
            natural_period_s=t0,
            natural_period_std_s=t0_std,
            damped_period_s=estimate.damped_period_s if estimate else None,
            period_source=source,
            cycles_used=int(estimate.cycles_used) if estimate else 0,
            damping=estimate.damping if estimate else None,
            stability=self._stability(),
            encounter_period_s=te,
            encounter_source=te_source,
            wave_periods_from_pitch_s=self._wave_periods_from_pitch(),
            risk=risk,
            alert_levels=self._alerts.levels,
            advisory=self._advice(risk),
            health=self.health,
        )
