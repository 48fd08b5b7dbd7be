# Rolling-period test in harbour (IMO A.749 Annex 1, ships <= 70 m): a 60 m coaster is
# heeled to 4 deg and released. Linear damping only, low noise. True C = the A.749
# formula (0.410), so GM from the measured period should match gm_m.
description: 60 m coaster, rolling-period test in harbour, T0 8.0 s, free decay from 4 deg
duration_s: 150.0
seed: 101
ship:
  length_m: 60.0
  beam_m: 11.0
  draught_m: 4.0
  gm_m: 1.27               # T0 = 2*0.41045*11/sqrt(1.27) = 8.01 s
  rolling_coefficient: 0.0 # 0 = A.749 formula
  zeta: 0.03
  b2_per_rad: 0.0
  c3_per_rad2: 0.0
  max_speed_kn: 12.0
voyage:
  speed_kn: 0.0
  heading_deg: 270.0
waves:
  kind: none
initial:
  roll_deg: 4.0
sensors:
  rate_hz: 20.0
  roll_noise_deg: 0.01
  gyro_noise_deg_s: 0.01
