# Ground truth of harbour_decay.mcap, simulated by roll_monitor.sim.simulate (scenario harbour_decay).
scenario: harbour_decay
description: 60 m coaster, rolling-period test in harbour, T0 8.0 s, free decay from 4 deg
seed: 101
duration_s: 150.0
start_time_s: 1700000000.0
sample_rate_hz: 20.0
imu_samples: 3001
natural_period_s: 8.012741
damped_period_s: 8.016349
zeta: 0.03
b2_per_rad: 0.0
c3_per_rad2: 0.0
damping_D1: 0.03
damping_D2_per_rad: 0.0
damping_D2_per_deg: 0.0
damping_line: D(phi_a) = zeta + 4*b2/(3*pi)*phi_a (phi_a in rad; equivalent linearisation of b2*phi'|phi'|)
damping_at_5_deg: 0.03
gm_m: 1.27
rolling_coefficient: 0.41045
rolling_coefficient_a749: 0.41045
beam_m: 11.0
length_m: 60.0
draught_m: 4.0
speed_kn: 0.0
heading_deg: 270.0
wave_kind: none
wave_period_s: null
wave_height_m: null
wave_length_m: null
wave_from_deg: null
mu_deg: null
encounter_period_s: null
tuning_T0_over_Te: null
parametric_h: 0.0
parametric_detuning: null
parametric_threshold_h: null
parametric_threshold: h > 4*sqrt(zeta^2 + s^2), s = omega_e/(2*omega_0) - 1 (damped Mathieu, first order)
initial_roll_deg: 4.0
list_deg: 0.0
roll_noise_deg: 0.01
gyro_bias_deg_s: 0.0
dropped_fraction: 0.0
jitter_s: 0.0
max_abs_roll_deg: 4.0
first_exceeds_5_deg_time_s: null
first_exceeds_10_deg_time_s: null
