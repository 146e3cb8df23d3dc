# STIM318-class tactical MEMS IMU (commonly quoted figures; ../../../shared/reference/PARAMETERS.md).
# Errors: turn-on bias (constant, sigma), bias instability (first-order Gauss-Markov, sigma and
# correlation time), white noise (random walk densities), bias random walk, scale factor, vibration.
name: stim318
rate_hz: 100
gyro:
  arw_deg_per_sqrt_h: 0.15
  bias_instability_deg_per_h: 0.3
  bias_tau_s: 600.0
  turn_on_sigma_deg_per_h: 4.0
  rate_random_walk_deg_per_h_per_sqrt_h: 0.05
  scale_factor_sigma_ppm: 200.0
accel:
  vrw_m_per_s_per_sqrt_h: 0.06
  bias_instability_mg: 0.05
  bias_tau_s: 600.0
  turn_on_sigma_mg: 0.75
  random_walk_mg_per_sqrt_h: 0.01
  scale_factor_sigma_ppm: 300.0
vibration:           # airframe vibration seen by the IMU (scales with (n / n_trim)^2)
  accel_broadband_m_s2: 0.15    # 1-sigma white, per axis
  accel_tone_m_s2: 0.3          # amplitude of the blade-passing tone (point-sampled, aliased)
  gyro_broadband_rad_s: 0.002
  blades: 2
