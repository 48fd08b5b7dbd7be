# Ground truth of quartering_sea_parametric.mcap, simulated by roll_monitor.sim.simulate (scenario quartering_sea_parametric).
scenario: quartering_sea_parametric
description: 200 m container ship in regular quartering seas (mu 35 deg), Te = T0/2, no wave sensor; parametric roll
seed: 505
duration_s: 900.0
start_time_s: 1700000000.0
sample_rate_hz: 10.0
imu_samples: 9001
natural_period_s: 29.7
damped_period_s: 29.705942
zeta: 0.02
b2_per_rad: 0.15
c3_per_rad2: 1.5
damping_D1: 0.02
damping_D2_per_rad: 0.06366198
damping_D2_per_deg: 0.00111111
damping_line: D(phi_a) = zeta + 4*b2/(3*pi)*phi_a (phi_a in rad; equivalent linearisation of b2*phi'|phi'|)
damping_at_5_deg: 0.02555556
gm_m: 0.742963
rolling_coefficient: 0.4
rolling_coefficient_a749: 0.3606
beam_m: 32.0
length_m: 200.0
draught_m: 10.0
speed_kn: 10.0
heading_deg: 120.0
wave_kind: regular
wave_period_s: 11.32
wave_height_m: 5.0
wave_length_m: 200.002
wave_from_deg: 335.0
mu_deg: 35.0
encounter_period_s: 14.865691
tuning_T0_over_Te: 1.997889
parametric_h: 0.3
parametric_detuning: -0.001056
parametric_threshold_h: 0.080111
parametric_threshold: h > 4*sqrt(zeta^2 + s^2), s = omega_e/(2*omega_0) - 1 (damped Mathieu, first order)
initial_roll_deg: 0.5
list_deg: 0.0
roll_noise_deg: 0.05
gyro_bias_deg_s: 0.0
dropped_fraction: 0.0
jitter_s: 0.0
max_abs_roll_deg: 22.7938
first_exceeds_5_deg_time_s: 217.0
first_exceeds_10_deg_time_s: 277.8
