# Synchronous roll: regular beam swell whose period equals the natural roll period
# (Te = Tw in beam seas, tuning T0/Te = 1). Roll builds up from 1 deg to beyond 10 deg.
description: 120 m cargo ship in regular beam swell, Te = T0 = 15.5 s, synchronous roll builds from 1 deg beyond 10 deg
duration_s: 420.0
seed: 303
ship:
  length_m: 120.0
  beam_m: 20.0
  draught_m: 7.0
  gm_m: 1.0                # T0 = 2*0.3871*20/sqrt(1.0) = 15.48 s (A.749 C)
  rolling_coefficient: 0.0
  zeta: 0.03
  b2_per_rad: 0.10
  c3_per_rad2: 0.5
  max_speed_kn: 15.0
voyage:
  speed_kn: 10.0
  heading_deg: 0.0
waves:
  kind: regular
  mu_deg: 90.0             # beam seas: waves from 270 deg (west) on a northerly course
  period_s: 15.48
  height_m: 3.5
  slope_coefficient: 0.7
  pitch_gain: 1.0
initial:
  roll_deg: 1.0
sensors:
  rate_hz: 20.0
  roll_noise_deg: 0.05
  gyro_noise_deg_s: 0.02
  waves: true
params:                  # the bridge knows the waves and the loading computer's GM (prior T0)
  gm_reference: true
  waves: true
