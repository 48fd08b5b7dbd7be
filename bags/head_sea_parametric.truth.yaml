# Ground truth of head_sea_parametric.mcap, simulated by roll_monitor.sim.simulate (scenario head_sea_parametric).
scenario: head_sea_parametric
description: 280 m container ship in regular head seas, lambda = L, Te = T0/2, h = 0.30 > 4D; parametric roll from 0.5 deg beyond 20 deg
seed: 404
duration_s: 600.0
start_time_s: 1700000000.0
sample_rate_hz: 10.0
imu_samples: 6001
natural_period_s: 22.46
damped_period_s: 22.464493
zeta: 0.02
b2_per_rad: 0.15
c3_per_rad2: 1.5
damping_D1: 0.02
damping_D2_per_rad: 0.06366198
damping_D2_per_deg: 0.00111111
damping_line: D(phi_a) = zeta + 4*b2/(3*pi)*phi_a (phi_a in rad; equivalent linearisation of b2*phi'|phi'|)
damping_at_5_deg: 0.02555556
gm_m: 2.029927
rolling_coefficient: 0.4
rolling_coefficient_a749: 0.329267
beam_m: 40.0
length_m: 280.0
draught_m: 12.0
speed_kn: 8.0
heading_deg: 300.0
wave_kind: regular
wave_period_s: 13.39
wave_height_m: 6.0
wave_length_m: 279.835
wave_from_deg: 300.0
mu_deg: 180.0
encounter_period_s: 11.186974
tuning_T0_over_Te: 2.007692
parametric_h: 0.3
parametric_detuning: 0.003846
parametric_threshold_h: 0.081466
parametric_threshold: h > 4*sqrt(zeta^2 + s^2), s = omega_e/(2*omega_0) - 1 (damped Mathieu, first order)
initial_roll_deg: 0.5
list_deg: 0.0
roll_noise_deg: 0.05
gyro_bias_deg_s: 0.0
dropped_fraction: 0.0
jitter_s: 0.0
max_abs_roll_deg: 23.1597
first_exceeds_5_deg_time_s: 186.4
first_exceeds_10_deg_time_s: 241.8
