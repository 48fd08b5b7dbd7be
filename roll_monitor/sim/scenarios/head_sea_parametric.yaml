# Principal parametric roll in head seas: wave length = ship length (GM varies most),
# speed such that Te = T0/2, GM variation h = 0.30 > 4D = 0.08. Roll grows from 0.5 deg
# beyond 20 deg; the hardening GZ (c3) and quadratic damping bound it. Wave topics published.
description: 280 m container ship in regular head seas, lambda = L, Te = T0/2, h = 0.30 > 4D; parametric roll from 0.5 deg beyond 20 deg
duration_s: 600.0
seed: 404
ship:
  length_m: 280.0
  beam_m: 40.0
  draught_m: 12.0
  natural_period_s: 22.46  # with C = 0.40: GM = (2*0.40*40/22.46)^2 = 2.03 m
  rolling_coefficient: 0.40
  zeta: 0.02
  b2_per_rad: 0.15
  c3_per_rad2: 1.5
  max_speed_kn: 22.0
voyage:
  speed_kn: 8.0
  heading_deg: 300.0
waves:
  kind: regular
  mu_deg: 180.0            # head seas: waves from 300 deg
  period_s: 13.39          # lambda = 9.80665*13.39^2/(2 pi) = 280 m
  height_m: 6.0
  parametric_h: 0.30
  pitch_gain: 1.0
initial:
  roll_deg: 0.5
sensors:
  rate_hz: 10.0
  roll_noise_deg: 0.05
  gyro_noise_deg_s: 0.02
  waves: true
params:                  # the bridge knows C, the loading computer's GM (prior T0) and the waves
  rolling_coefficient: true
  gm_reference: true
  waves: true
