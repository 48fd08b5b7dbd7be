# roll_monitor parameters: the ONE file for the live node and for offline replay.
#   ros2 run roll_monitor roll_monitor_node --ros-args --params-file roll_monitor.yaml
#   roll-monitor analyze BAG --params roll_monitor.yaml --json out.json
# Every value below is the default (20 and 20.0 both work for a decimal). Units are in the names: _m metres, _s seconds, _deg degrees, _kn knots.
# Values marked (restart) are read when the node starts; the others can be changed at sea:
#   ros2 param set /roll_monitor ship.draught_m 14.2
/**:
  ros__parameters:
    ship:
      # Moulded beam B at the waterline, m. Needed for GM; 0 = unknown, no GM is computed.
      beam_m: 0.0
      # Waterline length L, m (IMO formula of C; wave length / ship length for parametric roll). 0 =
      # unknown.
      length_m: 0.0
      # Mean draught d, m, for the present loading condition (IMO formula of C). 0 = unknown.
      draught_m: 0.0
      # IMO rolling coefficient C in T0 = 2 C B / sqrt(GM). Best from the ship's own rolling test or
      # stability booklet. 0 = estimate it with the A.749 formula C = 0.373 + 0.023 B/d - 0.043
      # L/100 (rough: -31 % on the KVLCC2 tanker; see formula_coefficient_relative_std).
      rolling_coefficient: 0.0
      # 1-sigma uncertainty of a GIVEN rolling_coefficient, as a fraction of C; it goes into the ± of
      # GM (sigma_GM/GM = sqrt((2 sigma_T0/T0)^2 + (2 sigma_C/C)^2)). 0.09: C changes with the
      # loading; IMO A.749(18) observes f = 2C of 0.88 (ballast) to 0.73 (loaded) on the same
      # coasters. Lower it only for a C measured on this ship in this loading condition.
      rolling_coefficient_relative_std: 0.09
      # 1-sigma uncertainty of the A.749 FORMULA's C (used when rolling_coefficient is 0), as a
      # fraction of C: no scatter is published with the formula; -31 % on KVLCC2, -8.5 % on a
      # cruise ship. GM from the formula is then only good to about ±50 %: give C or gm_reference_m.
      formula_coefficient_relative_std: 0.25
      # GM from the loading computer for this condition, m (free-surface corrected). Calibrates C
      # once from the measured roll period and gives a first T0 before any is measured; 0 = none.
      gm_reference_m: 0.0
      # GM below which the monitor warns "low GM", m (IS Code minimum 0.15 m).
      gm_minimum_m: 0.15
      # Service speed, kn: the advisory never proposes more than this.
      max_speed_kn: 20.0
    imu:
      # How the IMU is mounted: the IMU frame's roll, pitch and yaw in the ship's body frame
      # (REP-103: x forward, y port, z up), deg, intrinsic Z-Y-X (restart). 0, 0, 0 = aligned.
      # An IMU turned 90 deg about its vertical (its x axis to port): mount_yaw_deg 90; upside
      # down: mount_roll_deg 180. Applied to orientation, rates and accelerations.
      mount_roll_deg: 0.0
      mount_pitch_deg: 0.0
      mount_yaw_deg: 0.0
      # At start-up the mean accelerometer reading over this many seconds is checked against the
      # mounting: gravity must point along the ship's up axis, s.
      gravity_check_s: 60.0
      # Gravity further than this from the up axis (after the mounting): the inputs status warns
      # that the mounting disagrees, deg.
      gravity_tolerance_deg: 15.0
    estimation:
      # Full roll cycles needed before the natural period T0 is reported (IMO: at least 5).
      min_cycles: 5
      # Most recent roll cycles used for T0 and damping.
      window_cycles: 30
      # A gap in the IMU data longer than this restarts the cycle count, s (0 = automatic: a tenth
      # of the measured half period, at least 10 sample intervals).
      max_gap_s: 0.0
      # Half periods further than this many robust standard deviations are discarded.
      outlier_sigma: 3.0
      # Roll amplitude at which the damping D is reported, deg (damping grows with amplitude).
      reference_amplitude_deg: 5.0
      # Also estimate T0 from the random decrement signature while the ship rolls in waves. Off:
      # in a narrow sea near the ship's period the signature repeats the waves' period, not the
      # ship's (docs/seaway.md); the seaway estimator below separates the two.
      random_decrement: false
    seaway:
      # T0 and D from roll in a seaway: the frequency response of roll against heave and pitch
      # over a sliding window (docs/seaway.md). An estimate needs 60 % of the window.
      enabled: true
      # Roll history analysed, s (30 min: 60 periods of a ship of T0 = 30 s).
      window_s: 1800.0
      # A new seaway estimate after this much new roll, s.
      update_period_s: 300.0
      # Bins the window averages the IMU into, Hz: at most the IMU's rate (a 1 Hz attitude
      # sensor: 1.0).
      analysis_rate_hz: 4.0
    limits:
      # Roll amplitude that raises a roll-limit WARNING, deg.
      roll_warn_deg: 15.0
      # Roll amplitude that raises a roll-limit ALARM, deg (not below roll_warn_deg).
      roll_alarm_deg: 25.0
    waves:
      # Wave period Tw from the forecast or the officer's estimate, s; the wave/period topic
      # overrides it while fresh. 0 = unknown: the encounter period is taken from the pitch motion.
      period_s: 0.0
      # Direction the waves come FROM, deg true (used when period_s > 0).
      from_deg: 0.0
    inputs:
      # A speed, heading or wave value older than this is stale: the inputs status warns and the
      # value is no longer used (stale waves: the encounter period comes from pitch; stale heading:
      # from the IMU yaw), s.
      timeout_s: 30.0
    node:
      # Settings of the ROS node (roll-monitor analyze accepts and ignores them).
      # No IMU message for longer than this: inputs status ERROR, s.
      imu_timeout_s: 2.0
      # Depth of the IMU subscription queue (best effort); deeper rides out bursts (restart).
      imu_queue_depth: 100
      # The node takes the queued IMU messages every this many s, a batch at a time (restart).
      imu_poll_period_s: 0.02
      # Period of /diagnostics and the estimate topics, s (restart).
      publish_period_s: 1.0
      # A one-off input warning stays visible in the inputs status this long, s.
      event_hold_s: 60.0
      # hardware_id in /diagnostics; empty = the IMU's frame_id.
      hardware_id: ""
    topics:
      # Input topic names (restart), relative: in the node's namespace (root: /imu/data).
      # They can also be remapped: -r imu/data:=/ins/imu
      # IMU, sensor_msgs/Imu (REP-103: x forward, y port, z up; roll positive starboard down).
      imu: imu/data
      # Speed, geometry_msgs/TwistStamped: |(linear.x, linear.y)|, m/s.
      speed: speed
      # Heading, std_msgs/Float64, deg true. If absent, the IMU yaw is used.
      heading: heading
      # Wave period, std_msgs/Float64, s.
      wave_period: wave/period
      # Direction the waves come from, std_msgs/Float64, deg true.
      wave_direction: wave/direction
    resonance:
      # Resonance risk bands and parametric-roll onset detection. Tuned defaults: change with care.
      # Synchronous WARN half-width on |Te/T0 - 1|. At Te/T0 = 1.25 the undamped magnification
      # 1/|1 - (T0/Te)^2| is 2.8, at 0.75 it is 1.3 (the magnification factor, Taylan 2010, Roll Motion of Ships).
      synchronous_warn_band: 0.25
      # Synchronous ERROR half-width on |Te/T0 - 1|: undamped magnification >= 4.3 (4.3 at
      # Te/T0 = 0.9, 5.8 at 1.1), the near-resonant peak of the magnification curve.
      synchronous_alarm_band: 0.1
      # Parametric principal zone WARN half-width on |2 Te/T0 - 1| (Te in 0.4..0.6 T0): twice the
      # common 0.9..1.1 screening band, to warn before the zone is entered.
      parametric_warn_band: 0.2
      # Parametric principal zone ERROR half-width on |2 Te/T0 - 1|: the 0.9..1.1 screening band
      # used with Circ.1228 §4.2.3.2 (widened to the Mathieu band when that is wider).
      parametric_alarm_band: 0.1
      # Parametric second zone (Te ~ T0) WARN half-width on |Te/T0 - 1|; the second Mathieu zone is
      # narrower than the first (width ~ h^2 instead of h).
      second_zone_warn_band: 0.1
      # Parametric second zone ERROR half-width on |Te/T0 - 1|.
      second_zone_alarm_band: 0.05
      # h: amplitude of the GM variation in waves as a fraction of GM, for the damped-Mathieu danger
      # band (order 0.2..0.6 for container ships in steep waves of length ~L; set it per ship from
      # GM on crest and trough).
      gm_variation_fraction: 0.3
      # Parametric roll is assessed when the waves come within this angle of the bow or of the stern
      # (Circ.1228 names head, bow, quartering and following seas; 60 deg includes bow and
      # quartering seas at 45 deg).
      parametric_sector_deg: 60.0
      # Below this wave length / ship length the parametric level is capped at WARN (Circ.1228
      # §4.2.2.1 uses lambda > 0.8 L; λ ~ L is the worst case).
      wavelength_ratio_min: 0.8
      # Above this wave length / ship length the parametric level is capped at WARN (very long waves
      # vary GM little over the hull).
      wavelength_ratio_max: 2.0
      # A level clears only outside half-width * (1 + this): no flapping on a band edge.
      hysteresis: 0.2
      # A lower level must hold this many natural periods T0 before it is reported (minimum hold
      # time; scale-free).
      hold_periods: 3.0
      # Te from the wave input and Te from pitch disagree when they differ by more than this
      # fraction. In irregular seas pitch gives a zero-crossing period, which for a JONSWAP sea is
      # about 0.75-0.8 of the peak period a forecast gives, hence 0.3.
      encounter_tolerance: 0.3
      # Roll half-cycles examined for steady growth (6 = three cycles; parametric roll can grow from
      # 4 to 26 deg in about two cycles, so the window must stay short).
      onset_window_half_cycles: 6
      # Each roll cycle (two successive half cycles) must be within this fraction of 2 Te; covers
      # the scatter of zero-crossing periods and of Te from pitch.
      onset_period_tolerance: 0.15
      # Minimum amplitude growth factor per roll cycle (1.10: apparent damping D <= -0.015; Mathieu
      # with h = 0.3, D = 0.03 grows by 1.33 per cycle).
      onset_min_growth_per_cycle: 1.1
      # Growth below this roll amplitude is ignored as sensor noise, deg.
      onset_min_amplitude_deg: 0.5
      # Minimum roll^2-pitch correlation when pitch is given (damped Mathieu: 0.96..1.0 from the
      # first cycles; independent irregular roll and pitch: rarely above 0.9 over 8 Te).
      onset_min_coupling: 0.9
      # Length of the roll^2-pitch correlation window, in encounter periods Te.
      coupling_window_periods: 8.0
    advisory:
      # Speed and heading advice.
      # Heading grid step, deg (a helmsman's practical unit).
      heading_step_deg: 5.0
      # Speed grid step, kn.
      speed_step_kn: 0.5
      # Lowest speed the advisory proposes, kn (keep steerage way; set per ship).
      min_speed_kn: 3.0
      # Largest course alteration the advisory proposes, deg.
      max_heading_change_deg: 90.0
      # Added to every band half-width when judging a recommendation safe (a 5 % error in T0 or Te,
      # the MSC.363(92) inclinometer period accuracy, must not put it back in a band); also lowers
      # the surf-riding speed limit by this fraction.
      margin: 0.05
      # Course alteration that costs as much as advisory.speed_cost_kn of speed change, deg (design
      # choice).
      heading_cost_deg: 10.0
      # Speed change that costs 1, kn (design choice).
      speed_cost_kn: 2.0
      # k in the surf-riding limit V > k sqrt(L) / cos(180 - alpha), kn, m (MSC.1/Circ.1228 §4.2.1).
      surf_riding_factor: 1.8
