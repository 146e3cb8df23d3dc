# Non-IMU sensors, clocks and latencies of the simulator. Times in s, rates in Hz.
# Every rate must divide the IMU rate (sensor samples fall on the stored truth grid).
gnss:
  rate_hz: 5
  white_sigma_ned_m: [0.3, 0.3, 0.6]          # white part of the position error
  gm_sigma_ned_m: [1.0, 1.0, 2.0]             # Gauss-Markov part (correlated)
  gm_tau_s: 300.0
  vel_sigma_ned_mps: [0.04, 0.04, 0.08]
  reported_sigma_ned_m: [1.5, 1.5, 3.0]
  reported_sigma_vel_mps: [0.05, 0.05, 0.1]
  latency_base_s: 0.06                        # arrival = t + base + Exp(mean) (+ occasional spike)
  latency_exp_mean_s: 0.03
  latency_spike_prob: 0.02
  latency_spike_s: [0.15, 0.35]
baro:
  rate_hz: 20
  white_sigma_m: 0.3
  offset_sigma_m: 5.0                          # constant offset at start
  drift_sigma_m: 1.5                           # Gauss-Markov drift
  drift_tau_s: 600.0
  reported_sigma_m: 1.0
airspeed:
  rate_hz: 20
  white_sigma_mps: 0.3
  scale_sigma: 0.02
  reported_sigma_mps: 0.5
rpm:
  rate_hz: 20
  white_sigma_rpm: 20.0
  reported_sigma_rpm: 60.0
autopilot_clock:
  rate_hz: 50
  offset_s_max: 100.0           # |offset| of the autopilot clock (its boot time), uniform
  drift_ppm_max: 100.0          # |drift| uniform in [-max, max]
  jitter_sigma_s: 0.0005        # stamp jitter of each command
  cc_latency_s: [0.005, 0.02]   # telemetry latency of the raw commands (uniform)
time_sync:
  rate_hz: 1
  sigma_s: 0.0002
  latency_s: [0.002, 0.01]
reference:
  rate_hz: 20
