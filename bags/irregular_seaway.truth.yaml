# Ground truth of irregular_seaway.mcap, simulated by roll_monitor.sim.simulate (scenario irregular_seaway).
scenario: irregular_seaway
description: 100 m ship in a JONSWAP sea (Hs 3.5 m, Tp 16 s) on the bow quarter (mu 120 deg), non-resonant, T0 10 s by random decrement
seed: 606
duration_s: 1000.0
start_time_s: 1700000000.0
sample_rate_hz: 10.0
imu_samples: 10001
natural_period_s: 10.058448
damped_period_s: 10.066504
zeta: 0.04
b2_per_rad: 0.1
c3_per_rad2: 0.0
damping_D1: 0.04
damping_D2_per_rad: 0.04244132
damping_D2_per_deg: 0.00074074
damping_line: D(phi_a) = zeta + 4*b2/(3*pi)*phi_a (phi_a in rad; equivalent linearisation of b2*phi'|phi'|)
damping_at_5_deg: 0.0437037
gm_m: 1.55
rolling_coefficient: 0.391333
rolling_coefficient_a749: 0.391333
beam_m: 16.0
length_m: 100.0
draught_m: 6.0
speed_kn: 12.0
heading_deg: 200.0
wave_kind: irregular
wave_period_s: 16.0
wave_height_m: 3.5
wave_length_m: 399.559
wave_from_deg: 140.0
mu_deg: 120.0
encounter_period_s: 14.239905
tuning_T0_over_Te: 0.706356
parametric_h: 0.0
parametric_detuning: -0.646822
parametric_threshold_h: 2.59223
parametric_threshold: h > 4*sqrt(zeta^2 + s^2), s = omega_e/(2*omega_0) - 1 (damped Mathieu, first order)
initial_roll_deg: 0.0
list_deg: 0.0
roll_noise_deg: 0.05
gyro_bias_deg_s: 0.0
dropped_fraction: 0.0
jitter_s: 0.0
max_abs_roll_deg: 7.9209
first_exceeds_5_deg_time_s: 54.4
first_exceeds_10_deg_time_s: null
