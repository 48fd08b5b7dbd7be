# A 90 m ship at 5 kn in a short-crested JONSWAP sea on the bow quarter, heave in the IMU. After
# the first hour the GM is 10 % lower (T0 10.0 s -> 10.54 s): the seaway estimator gives T0 from
# each 30-min window and the GM-change test flags the drop (`roll-monitor analyze`, gm_change).
description: 3 h at 5 kn in a bow-quarter sea, GM 10 % down after the first hour (T0 10.0 -> 10.54 s)
seed: 21
heading_deg: 30.0
ship: {beam_m: 16.0, length_m: 90.0, draught_m: 6.0, rolling_coefficient: 0.39, zeta: 0.03, b2_per_rad: 0.1}
sensors: {rate_hz: 5.0, heave: true, accel_noise_m_s2: 0.02, accel_bias_m_s2: 0.05}
legs:
  - duration_s: 3600.0
    natural_period_s: 10.0
    speed_kn: 5.0
    roll_deg: 2.0
    waves:
      - {hs_m: 1.0, tp_s: 11.0, gamma: 3.3, mu_deg: 110.0, spreading_s: 2.0}
  - duration_s: 7200.0
    natural_period_s: 10.5409   # 10 / sqrt(0.9)
    speed_kn: 5.0
    roll_deg: 2.0
    waves:
      - {hs_m: 1.0, tp_s: 11.0, gamma: 3.3, mu_deg: 110.0, spreading_s: 2.0}
