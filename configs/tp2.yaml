# VDMNav platform configuration: TP2-class conventional fixed wing (aileron, elevator, rudder, one propeller).
# The real TP2's figures are not public; this configuration uses the published Aerosonde set
# (Beard & McLain 2nd ed., byu-magicc/mavsim_public aerosonde_parameters.py, via
# ../shared/reference/PARAMETERS.md) mapped onto the VDM of eq. (9)-(15).
# Every entry: value, unit, description, source; optional min/max bounds checked at load time.
schema: 1
platform:
  name: tp2
  kind: conventional

airframe:
  mass: {value: 11.0, unit: kg, min: 0.1, max: 100, description: "take-off mass m_0 of eq. (8)", source: "Aerosonde, B&M 2nd ed."}
  Ixx: {value: 0.8244, unit: kg m^2, min: 0.0, max: 100, description: "moment of inertia about body x", source: "Aerosonde Jx"}
  Iyy: {value: 1.135, unit: kg m^2, min: 0.0, max: 100, description: "moment of inertia about body y", source: "Aerosonde Jy"}
  Izz: {value: 1.759, unit: kg m^2, min: 0.0, max: 100, description: "moment of inertia about body z", source: "Aerosonde Jz"}
  Ixy: {value: 0.0, unit: kg m^2, min: -100, max: 100, description: "product of inertia int(x y dm)", source: "symmetric airframe"}
  Ixz: {value: 0.1204, unit: kg m^2, min: -100, max: 100, description: "product of inertia int(x z dm); tensor element is -Ixz", source: "Aerosonde Jxz = 0.1204"}
  Iyz: {value: 0.0, unit: kg m^2, min: -100, max: 100, description: "product of inertia int(y z dm)", source: "symmetric airframe"}
  S: {value: 0.55, unit: m^2, min: 0.01, max: 20, description: "wing surface", source: "Aerosonde"}
  b: {value: 2.8956, unit: m, min: 0.1, max: 20, description: "wing span", source: "Aerosonde"}
  c: {value: 0.18994, unit: m, min: 0.01, max: 5, description: "mean aerodynamic chord", source: "Aerosonde"}
  D: {value: 0.508, unit: m, min: 0.01, max: 5, description: "propeller diameter", source: "Aerosonde"}

atmosphere:
  model: constant  # rho below whatever the height (isa: the ISA 1976 troposphere at the height state; docs/estimator.md round 7)
  rho: {value: 1.2, unit: kg/m^3, min: 0.3, max: 1.5, description: "air density of the constant model (with isa: before the first height)", source: "ISA 1976 at 500 m: 1.167; rounded"}

# Eq. (5): a_dot = (gain * u + offset - a) / tau. Commands u are normalised (docs/conventions.md).
actuators:
  - name: n
    command: throttle
    tau: {value: 0.065, unit: s, min: 0.001, max: 5, description: "motor/propeller speed lag", source: "static motor test of the simulated airframe (linearised DC motor + propeller at cruise); PARAMETERS.md: motor about 80 ms"}
    gain: {value: 104.0, unit: rev/s, min: -1000, max: 1000, description: "propeller speed per unit throttle", source: "static motor test, linear fit around cruise"}
    offset: {value: 27.0, unit: rev/s, min: -1000, max: 1000, description: "intercept of the linear throttle map (fit around cruise)", source: "static motor test, linear fit around cruise"}
    sigma: {value: 2.0, unit: rev/s/sqrt(s), min: 0, max: 1000, description: "process noise of the actuator state", source: "tuned"}
  - name: da
    command: aileron
    tau: {value: 0.04, unit: s, min: 0.001, max: 5, description: "aileron servo lag", source: "PARAMETERS.md: servos about 40 ms"}
    gain: {value: 0.4363, unit: rad, min: -2, max: 2, description: "aileron deflection per unit command (25 deg)", source: "chosen"}
    offset: {value: 0.0, unit: rad, min: -1, max: 1, description: "aileron trim offset", source: "chosen"}
    sigma: {value: 0.01, unit: rad/sqrt(s), min: 0, max: 10, description: "process noise of the actuator state", source: "tuned"}
  - name: de
    command: elevator
    tau: {value: 0.04, unit: s, min: 0.001, max: 5, description: "elevator servo lag", source: "PARAMETERS.md: servos about 40 ms"}
    gain: {value: 0.4363, unit: rad, min: -2, max: 2, description: "elevator deflection per unit command (25 deg)", source: "chosen"}
    offset: {value: 0.0, unit: rad, min: -1, max: 1, description: "elevator trim offset", source: "chosen"}
    sigma: {value: 0.01, unit: rad/sqrt(s), min: 0, max: 10, description: "process noise of the actuator state", source: "tuned"}
  - name: dr
    command: rudder
    tau: {value: 0.04, unit: s, min: 0.001, max: 5, description: "rudder servo lag", source: "PARAMETERS.md: servos about 40 ms"}
    gain: {value: 0.4363, unit: rad, min: -2, max: 2, description: "rudder deflection per unit command (25 deg)", source: "chosen"}
    offset: {value: 0.0, unit: rad, min: -1, max: 1, description: "rudder trim offset", source: "chosen"}
    sigma: {value: 0.01, unit: rad/sqrt(s), min: 0, max: 10, description: "process noise of the actuator state", source: "tuned"}

# A-priori coefficients of eq. (16) (order as in the paper, with NOTES.md's reading of the moment list).
# sigma: 1-sigma a-priori uncertainty (50 % of the value; 100 % or absolute for terms without counterpart).
# sign: -1 = the estimate is kept negative (clamped at 0): damping derivatives, static pitch stability, lift and
#   side-force slopes are negative for every airframe that flies (docs/estimator.md, robustness).
coefficients:
  C_FT1: {value: 0.09357, sigma: 0.047, unit: "-", description: "thrust polynomial, constant", source: "Aerosonde C_T0"}
  C_FT2: {value: -0.06044, sigma: 0.03, unit: "-", description: "thrust polynomial, J", source: "Aerosonde C_T1"}
  C_FT3: {value: -0.1079, sigma: 0.054, unit: "-", description: "thrust polynomial, J^2", source: "Aerosonde C_T2"}
  C_Fx1: {value: -0.044, sigma: 0.022, unit: "-", description: "x force, constant (-C_D0)", source: "derived: -(B&M Aerosonde drag polar C_D0 0.043 + k (C_L0 + C_La a)^2) fitted over alpha -0.05..0.15 rad in wind axes"}
  C_Fx_alpha: {value: -0.06, sigma: 0.06, unit: 1/rad, description: "x force, alpha", source: "derived: same wind-axis polar fit (F_x = -drag)"}
  C_Fx_alpha2: {value: -0.73, sigma: 0.37, unit: 1/rad^2, description: "x force, alpha^2", source: "derived: same wind-axis polar fit, induced drag k C_La^2 with e 0.9"}
  C_Fx_beta2: {value: 0.0, sigma: 0.5, unit: 1/rad^2, description: "x force, beta^2", source: "no counterpart: 0, large sigma"}
  C_Fy1: {value: -0.98, sigma: 0.49, sign: -1, unit: 1/rad, description: "side force, beta", source: "Aerosonde C_Y_beta"}
  C_Fz1: {value: -0.23, sigma: 0.115, unit: "-", description: "z force, constant (-C_L0)", source: "PARAMETERS.md mapping"}
  C_Fz_alpha: {value: -5.61, sigma: 2.8, sign: -1, unit: 1/rad, description: "z force, alpha", source: "Aerosonde -C_L_alpha (wind axes: F_z = -lift)"}
  C_Mx_da: {value: 0.17, sigma: 0.085, unit: 1/rad, description: "roll moment, aileron", source: "Aerosonde C_l_da"}
  C_Mx_beta: {value: -0.13, sigma: 0.065, unit: 1/rad, description: "roll moment, beta", source: "Aerosonde C_l_beta"}
  C_Mx_wx: {value: -0.51, sigma: 0.25, sign: -1, unit: "-", description: "roll moment, non-dimensional roll rate", source: "Aerosonde C_l_p"}
  C_Mx_wz: {value: 0.25, sigma: 0.125, unit: "-", description: "roll moment, non-dimensional yaw rate", source: "Aerosonde C_l_r"}
  C_My1: {value: 0.0135, sigma: 0.0135, unit: "-", description: "pitch moment, constant", source: "Aerosonde C_m0"}
  C_My_de: {value: -0.99, sigma: 0.5, unit: 1/rad, description: "pitch moment, elevator", source: "Aerosonde C_m_de"}
  C_My_wy: {value: -38.21, sigma: 19.0, sign: -1, unit: "-", description: "pitch moment, non-dimensional pitch rate", source: "Aerosonde C_m_q"}
  C_My_alpha: {value: -2.74, sigma: 1.37, sign: -1, unit: 1/rad, description: "pitch moment, alpha", source: "Aerosonde C_m_alpha"}
  C_Mz_dr: {value: -0.069, sigma: 0.035, unit: 1/rad, description: "yaw moment, rudder", source: "Aerosonde C_n_dr"}
  C_Mz_wz: {value: -0.095, sigma: 0.048, sign: -1, unit: "-", description: "yaw moment, non-dimensional yaw rate", source: "Aerosonde C_n_r"}
  C_Mz_beta: {value: 0.073, sigma: 0.037, unit: 1/rad, description: "yaw moment, beta", source: "Aerosonde C_n_beta"}

lever_arms:
  r_bI: {value: [0.05, 0.0, -0.02], unit: m, description: "IMU position in body frame (from CoM)", source: "chosen payload bay"}
  r_bG: {value: [-0.3, 0.0, -0.15], unit: m, description: "GNSS antenna position in body frame", source: "chosen on the fuselage top"}
  r_bP: {value: [0.6, 0.4, 0.0], unit: m, description: "pitot tube position in body frame", source: "chosen on the wing"}

# Sensor observation settings. period_s: expected period; wait_s: how long the timer waits for late data;
# gate: chi-square gate probability of the innovation test.
sensors:
  imu:
    sigma_f: {value: 0.25, unit: m/s^2, min: 0, max: 50, description: "accelerometer observation noise (vibration-dominated)", source: "tuned; STIM318 VRW 0.06 m/s/sqrt(h) is far smaller"}
    model_sigma_f: {value: 0.968, unit: m/s^2, min: 0, max: 50, description: "the force model's error in the accelerometer rows (they compare the measured specific force with the model's): R = sigma_f^2 + model_sigma_f^2", source: "measured (docs/estimator.md round 10): a total of 1.0 against the sensor's 0.25 alone, over 12 outages of 11 flights (ours and JSBSim c172p) mean 547 -> 350 m; the a-priori coefficients' 20-50 % sigmas put the cruise force model 1-4 m/s^2 off"}
    sigma_w: {value: 0.002, unit: rad/s, min: 0, max: 1, description: "gyro observation noise", source: "tuned; STIM318 ARW 0.15 deg/sqrt(h)"}
    period_s: {value: 0.01, unit: s, min: 0.0001, max: 1, description: "expected IMU period at the filter", source: "100 Hz"}
    wait_s: {value: 0.02, unit: s, min: 0, max: 5, description: "waiting time for late IMU data", source: "chosen"}
    gate: {value: 0.9999, unit: "-", min: 0.5, max: 1, description: "chi-square gate probability", source: "chosen"}
    accel_full_scale: {value: 98.0665, unit: m/s^2, min: 1, max: 10000, description: "accelerometer measuring range per axis: a larger sample is rejected at decode (shared/limits.py)", source: "STIM318 10 g version"}
    gyro_full_scale: {value: 6.9813, unit: rad/s, min: 0.1, max: 100, description: "gyro measuring range per axis: a larger sample is rejected at decode", source: "STIM318 400 deg/s"}
  gnss_pos:
    sigma_ned: {value: [1.5, 1.5, 3.0], unit: m, description: "position noise when the receiver gives none", source: "PARAMETERS.md single point"}
    period_s: {value: 0.2, unit: s, min: 0.01, max: 10, description: "expected period", source: "5 Hz"}
    wait_s: {value: 0.35, unit: s, min: 0, max: 5, description: "waiting time for late data (GNSS latency up to 300 ms)", source: "chosen"}
    gate: {value: 0.9999, unit: "-", min: 0.5, max: 1, description: "chi-square gate probability", source: "chosen"}
  gnss_vel:
    sigma_n: {value: [0.05, 0.05, 0.1], unit: m/s, description: "velocity noise when the receiver gives none", source: "PARAMETERS.md"}
    period_s: {value: 0.2, unit: s, min: 0.01, max: 10, description: "expected period", source: "5 Hz"}
    wait_s: {value: 0.35, unit: s, min: 0, max: 5, description: "waiting time for late data", source: "chosen"}
    gate: {value: 0.9999, unit: "-", min: 0.5, max: 1, description: "chi-square gate probability", source: "chosen"}
  baro:
    enabled: {value: true, unit: "-", description: "fuse barometric height whenever the flight log has one (a baro offset state is estimated)", source: "issue: the baro is fused whenever the log has one"}
    sigma_m: {value: 1.0, unit: m, min: 0, max: 100, description: "barometric height noise", source: "chosen"}
    bias_sigma_m: {value: 10.0, unit: m, min: 0, max: 1000, description: "initial 1-sigma of the baro offset state (baro = h + offset)", source: "chosen: a pressure altimeter set to an unknown QNH"}
    bias_random_walk: {value: 0.05, unit: m/sqrt(s), min: 0, max: 10, description: "random walk of the baro offset", source: "chosen: ~1.5 m drift over 10 min"}
    period_s: {value: 0.05, unit: s, min: 0.001, max: 10, description: "expected period", source: "20 Hz"}
    wait_s: {value: 0.1, unit: s, min: 0, max: 5, description: "waiting time", source: "chosen"}
    gate: {value: 0.9999, unit: "-", min: 0.5, max: 1, description: "chi-square gate probability", source: "chosen"}
  airspeed:
    enabled: {value: false, unit: "-", description: "fuse pitot airspeed (complementary sensor)", source: "off by default"}
    sigma_mps: {value: 0.5, unit: m/s, min: 0, max: 20, description: "true airspeed noise", source: "chosen"}
    period_s: {value: 0.05, unit: s, min: 0.001, max: 10, description: "expected period", source: "20 Hz"}
    wait_s: {value: 0.1, unit: s, min: 0, max: 5, description: "waiting time", source: "chosen"}
    gate: {value: 0.9999, unit: "-", min: 0.5, max: 1, description: "chi-square gate probability", source: "chosen"}
  rpm:
    enabled: {value: false, unit: "-", description: "fuse propeller speed", source: "off by default"}
    sigma_rpm: {value: 60.0, unit: rev/min, min: 0, max: 10000, description: "propeller speed noise", source: "chosen"}
    period_s: {value: 0.05, unit: s, min: 0.001, max: 10, description: "expected period", source: "20 Hz"}
    wait_s: {value: 0.1, unit: s, min: 0, max: 5, description: "waiting time", source: "chosen"}
    gate: {value: 0.9999, unit: "-", min: 0.5, max: 1, description: "chi-square gate probability", source: "chosen"}

filter:
  period_s: {value: 0.01, unit: s, min: 0.001, max: 0.1, description: "EKF prediction period (RK4 step)", source: "paper: 10 ms"}
  reduce_after_s: {value: 600.0, unit: s, min: 0, max: 100000, description: "switch full -> reduced state this long after initialisation", source: "paper: 10 min"}
  retention_s: {value: 1.0, unit: s, min: 0.01, max: 60, description: "how long saved states are kept for back-propagation", source: "chosen: > max GNSS latency"}
  buffer_capacity: {value: 4096, unit: samples, min: 16, max: 1000000, description: "per-stream circular buffer capacity", source: "chosen"}
  process_noise:
    force: {value: 0.3, unit: m/s^2/sqrt(Hz), min: 0, max: 100, description: "model uncertainty of the specific force (body)", source: "tuned"}
    moment: {value: 0.5, unit: rad/s^2/sqrt(Hz), min: 0, max: 100, description: "model uncertainty of the angular acceleration (body)", source: "tuned"}
    wind: {value: 0.05, unit: m/s/sqrt(s), min: 0, max: 10, description: "wind random walk, used only for an axis whose Gauss-Markov model is off (wind_model tau <= 0)", source: "tuned"}
    coef_rel: {value: 1.0e-4, unit: 1/sqrt(s), min: 0, max: 1, description: "coefficient random walk, relative to each coefficient's a-priori sigma", source: "tuned"}
    bias_f: {value: 1.0e-4, unit: m/s^2/sqrt(s), min: 0, max: 1, description: "accelerometer bias random walk", source: "STIM318 class"}
    bias_w: {value: 1.0e-6, unit: rad/s/sqrt(s), min: 0, max: 1, description: "gyro bias random walk", source: "STIM318 class"}
  # Wind model (read by vdm_estimator/tuning.py; docs/estimator.md "Wind model").
  wind_model:
    horizontal_sigma: {value: 0.8, unit: m/s, min: 0, max: 20, description: "horizontal gust 1-sigma of the Gauss-Markov wind about the tracked mean", source: "tuned on rtf15 + off13 (mean outage RMS 264 m vs 309 m at 1.5; docs/estimator.md)"}
    horizontal_tau_s: {value: 8.0, unit: s, min: 0, max: 1000, description: "horizontal gust time constant (0: random walk process_noise.wind)", source: "Dryden L_u / V = 200 m / 25 m/s"}
    vertical_sigma: {value: 1.0, unit: m/s, min: 0, max: 20, description: "vertical gust 1-sigma (Gauss-Markov about zero)", source: "between Dryden light (0.7) and moderate (1.4)"}
    vertical_tau_s: {value: 2.0, unit: s, min: 0, max: 1000, description: "vertical gust time constant (0: random walk)", source: "Dryden L_w / V = 50 m / 25 m/s"}
    mean_sigma: {value: 0.05, unit: m/s/sqrt(s), min: 0, max: 10, description: "random walk of the mean horizontal wind state (the gusts decay to it; its uncertainty is in P)", source: "chosen: the simulated mean wind moves ~1.5 m/s over 900 s (0.6 m/s per minute at most); docs/estimator.md round 5"}
    coast_sigma: {value: 0.4, unit: m/s/sqrt(s), min: 0, max: 10, description: "horizontal wind drive while coasting (no GNSS accepted)", source: "tuned: = the gust drive sqrt(2 sigma^2/tau) = 0.4, i.e. the gusts stay free while coasting (rtf15 458 -> 352 m, off13 70 -> 66 m; docs/estimator.md round 3)"}
    coast_after_s: {value: 1.0, unit: s, min: 0, max: 100, description: "no GNSS accepted this long -> coasting", source: "chosen: 5 GNSS periods"}
  # Coefficient dynamics (vdm_estimator/tuning.py CoefficientModel; docs/estimator.md round 5).
  coefficient_model:
    tau_s: {value: 0.0, unit: s, min: 0, max: 1000000, description: "Gauss-Markov time constant of the coefficients toward their priors (0: random walk coef_rel); held and considered (Schmidt) while coasting either way", source: "measured (docs/estimator.md round 5): 600 s gave rtf15 seeds 0/1 549/570 m and off13 97 m against 473/456 and 86 m with the random walk (its drive 2 sigma0^2/tau is ~600x the random walk)"}
  recovery:
    after_s: {value: 5.0, unit: s, min: 0, max: 600, description: "consecutive GNSS gate rejections this long -> reset the observed block and force-fuse (0: off)", source: "chosen, PX4-style reset"}
  init:
    wind_sigma: {value: 3.0, unit: m/s, min: 0, max: 50, description: "initial wind sigma", source: "chosen"}
    omega_sigma: {value: 0.01, unit: rad/s, min: 0, max: 10, description: "initial body-rate sigma", source: "chosen"}
