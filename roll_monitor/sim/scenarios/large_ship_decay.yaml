# Free roll decay of a large container ship at sea (calm water), from 12 deg: quadratic
# damping is significant (D rises from 0.020 at small roll to 0.047 at 12 deg), a 10 Hz IMU
# with noise, a 1.5 deg static list, 5 % dropped samples and stamp jitter. True C = 0.40
# (the A.749 formula says 0.30): the params give the loading computer's GM for calibration.
description: 350 m container ship, free decay from 12 deg, T0 27 s, quadratic damping, 10 Hz IMU with list, noise, drops, jitter
duration_s: 600.0
seed: 202
ship:
  length_m: 350.0
  beam_m: 48.0
  draught_m: 14.0
  gm_m: 2.0                # T0 = 2*0.40*48/sqrt(2.0) = 27.15 s
  rolling_coefficient: 0.40
  zeta: 0.02
  b2_per_rad: 0.30         # D(phi_a) = 0.02 + 0.1273*phi_a  (phi_a in rad)
  c3_per_rad2: 0.3
  max_speed_kn: 22.0
voyage:
  speed_kn: 0.0
  heading_deg: 45.0
waves:
  kind: none
initial:
  roll_deg: 12.0
sensors:
  rate_hz: 10.0
  roll_noise_deg: 0.1
  list_deg: 1.5
  gyro_bias_deg_s: 0.02
  gyro_noise_deg_s: 0.05
  dropped_fraction: 0.05
  jitter_s: 0.01
params:
  gm_reference: true
