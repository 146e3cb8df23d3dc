# Low-cost consumer MEMS IMU (Laupre et al., Drones 3(1):11, 2019; ../../../shared/reference/PARAMETERS.md).
name: mems
rate_hz: 100
gyro:
  arw_deg_per_sqrt_h: 0.3           # 0.005 deg/s/sqrt(Hz) = 0.005 deg/sqrt(s) = 0.3 deg/sqrt(h)
  bias_instability_deg_per_h: 31.0
  bias_tau_s: 200.0
  turn_on_sigma_deg_per_h: 720.0
  rate_random_walk_deg_per_h_per_sqrt_h: 5.0
  scale_factor_sigma_ppm: 3000.0
accel:
  vrw_m_per_s_per_sqrt_h: 0.0394    # 67 micro-g/sqrt(Hz)
  bias_instability_mg: 0.15
  bias_tau_s: 200.0
  turn_on_sigma_mg: 8.0
  random_walk_mg_per_sqrt_h: 0.1
  scale_factor_sigma_ppm: 5000.0
vibration:
  accel_broadband_m_s2: 0.3
  accel_tone_m_s2: 0.6
  gyro_broadband_rad_s: 0.004
  blades: 2
