# Ground truth of beam_sea_synchronous.mcap, simulated by roll_monitor.sim.simulate (scenario beam_sea_synchronous).
scenario: beam_sea_synchronous
description: 120 m cargo ship in regular beam swell, Te = T0 = 15.5 s, synchronous roll builds from 1 deg beyond 10 deg
seed: 303
duration_s: 420.0
start_time_s: 1700000000.0
sample_rate_hz: 20.0
imu_samples: 8401
natural_period_s: 15.484571
damped_period_s: 15.491544
zeta: 0.03
b2_per_rad: 0.1
c3_per_rad2: 0.5
damping_D1: 0.03
damping_D2_per_rad: 0.04244132
damping_D2_per_deg: 0.00074074
damping_line: D(phi_a) = zeta + 4*b2/(3*pi)*phi_a (phi_a in rad; equivalent linearisation of b2*phi'|phi'|)
damping_at_5_deg: 0.0337037
gm_m: 1.0
rolling_coefficient: 0.387114
rolling_coefficient_a749: 0.387114
beam_m: 20.0
length_m: 120.0
draught_m: 7.0
speed_kn: 10.0
heading_deg: 0.0
wave_kind: regular
wave_period_s: 15.48
wave_height_m: 3.5
wave_length_m: 374.01
wave_from_deg: 270.0
mu_deg: 90.0
encounter_period_s: 15.48
tuning_T0_over_Te: 1.000295
parametric_h: 0.0
parametric_detuning: -0.499852
parametric_threshold_h: 2.003007
parametric_threshold: h > 4*sqrt(zeta^2 + s^2), s = omega_e/(2*omega_0) - 1 (damped Mathieu, first order)
initial_roll_deg: 1.0
list_deg: 0.0
roll_noise_deg: 0.05
gyro_bias_deg_s: 0.0
dropped_fraction: 0.0
jitter_s: 0.0
max_abs_roll_deg: 14.1153
first_exceeds_5_deg_time_s: 29.95
first_exceeds_10_deg_time_s: 69.25
