# Non-resonant roll in an irregular (JONSWAP) swell on the bow quarter: Tp = 16 s is far
# from T0 = 10 s, the peak encounter period ~14 s is away from T0 and T0/2. The roll is
# still narrow-banded at T0 (the spectrum's tail excites it): T0 is found by random
# decrement over ~100 natural periods.
description: 100 m ship in a JONSWAP sea (Hs 3.5 m, Tp 16 s) on the bow quarter (mu 120 deg), non-resonant, T0 10 s by random decrement
duration_s: 1000.0
seed: 606
ship:
  length_m: 100.0
  beam_m: 16.0
  draught_m: 6.0
  gm_m: 1.55               # T0 = 2*0.39133*16/sqrt(1.55) = 10.06 s (A.749 C)
  rolling_coefficient: 0.0
  zeta: 0.04
  b2_per_rad: 0.10
  c3_per_rad2: 0.0
  max_speed_kn: 16.0
voyage:
  speed_kn: 12.0
  heading_deg: 200.0
waves:
  kind: irregular
  mu_deg: 120.0
  period_s: 16.0
  height_m: 3.5
  gamma: 3.3
  components: 200
  slope_coefficient: 0.7
  pitch_gain: 1.0
sensors:
  rate_hz: 10.0
  roll_noise_deg: 0.05
  gyro_noise_deg_s: 0.02
  waves: true
params:
  waves: true
