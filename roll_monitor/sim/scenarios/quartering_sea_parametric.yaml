# Parametric roll in stern-quartering seas (mu = 35 deg, ITTC convention 0 = following):
# Te = T0/2 with a low-GM ship, lambda = L. NO wave sensor and no wave parameters: the
# encounter period must come from the IMU pitch, with speed and heading.
description: 200 m container ship in regular quartering seas (mu 35 deg), Te = T0/2, no wave sensor; parametric roll
duration_s: 900.0
seed: 505
ship:
  length_m: 200.0
  beam_m: 32.0
  draught_m: 10.0
  natural_period_s: 29.70  # with C = 0.40: GM = (2*0.40*32/29.7)^2 = 0.74 m
  rolling_coefficient: 0.40
  zeta: 0.02
  b2_per_rad: 0.15
  c3_per_rad2: 1.5
  max_speed_kn: 20.0
voyage:
  speed_kn: 10.0
  heading_deg: 120.0
waves:
  kind: regular
  mu_deg: 35.0
  period_s: 11.32          # lambda = 200 m
  height_m: 5.0
  slope_coefficient: 0.7
  parametric_h: 0.30
  pitch_gain: 1.0
initial:
  roll_deg: 0.5
sensors:
  rate_hz: 10.0
  roll_noise_deg: 0.05
  gyro_noise_deg_s: 0.02
  waves: false
params:                  # C and the loading computer's GM (prior T0); nothing about the waves
  rolling_coefficient: true
  gm_reference: true
