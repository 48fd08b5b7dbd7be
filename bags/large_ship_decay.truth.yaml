# Ground truth of large_ship_decay.mcap, simulated by roll_monitor.sim.simulate (scenario large_ship_decay).
scenario: large_ship_decay
description: 350 m container ship, free decay from 12 deg, T0 27 s, quadratic damping, 10 Hz IMU with list, noise, drops, jitter
seed: 202
duration_s: 600.0
start_time_s: 1700000000.0
sample_rate_hz: 10.0
imu_samples: 5701
natural_period_s: 27.1529
damped_period_s: 27.158333
zeta: 0.02
b2_per_rad: 0.3
c3_per_rad2: 0.3
damping_D1: 0.02
damping_D2_per_rad: 0.12732395
damping_D2_per_deg: 0.00222222
damping_line: D(phi_a) = zeta + 4*b2/(3*pi)*phi_a (phi_a in rad; equivalent linearisation of b2*phi'|phi'|)
damping_at_5_deg: 0.03111111
gm_m: 2.0
rolling_coefficient: 0.4
rolling_coefficient_a749: 0.301357
beam_m: 48.0
length_m: 350.0
draught_m: 14.0
speed_kn: 0.0
heading_deg: 45.0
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
initial_roll_deg: 12.0
list_deg: 1.5
roll_noise_deg: 0.1
gyro_bias_deg_s: 0.02
dropped_fraction: 0.05
jitter_s: 0.01
max_abs_roll_deg: 12.0
first_exceeds_5_deg_time_s: 0.0
first_exceeds_10_deg_time_s: 0.0
