# VDMNav platform configuration: ConcordeS-class delta wing (two elevons, one propeller), eq. (21)-(26).
# The real ConcordeS figures are not public; this configuration uses the published Zagi flying wing
# (Beard & McLain App. E, SuwonLee-KMU/pyMAV via ../shared/reference/PARAMETERS.md).
# Every entry: value, unit, description, source; optional min/max bounds checked at load time.
schema: 1
platform:
  name: concordes
  kind: delta

airframe:
  mass: {value: 1.56, unit: kg, min: 0.1, max: 100, description: "take-off mass m_0 of eq. (8)", source: "Zagi, B&M App. E"}
  Ixx: {value: 0.1147, unit: kg m^2, min: 0.0, max: 100, description: "moment of inertia about body x", source: "Zagi Jx"}
  Iyy: {value: 0.0576, unit: kg m^2, min: 0.0, max: 100, description: "moment of inertia about body y", source: "Zagi Jy"}
  Izz: {value: 0.1712, unit: kg m^2, min: 0.0, max: 100, description: "moment of inertia about body z", source: "Zagi Jz"}
  Ixy: {value: 0.0, unit: kg m^2, min: -100, max: 100, description: "product of inertia int(x y dm)", source: "symmetric airframe"}
  Ixz: {value: 0.0015, unit: kg m^2, min: -100, max: 100, description: "product of inertia int(x z dm); tensor element is -Ixz", source: "Zagi Jxz = 0.0015"}
  Iyz: {value: 0.0, unit: kg m^2, min: -100, max: 100, description: "product of inertia int(y z dm)", source: "symmetric airframe"}
  S: {value: 0.2589, unit: m^2, min: 0.01, max: 20, description: "wing surface", source: "Zagi"}
  b: {value: 1.4224, unit: m, min: 0.1, max: 20, description: "wing span", source: "Zagi"}
  c: {value: 0.3302, unit: m, min: 0.01, max: 5, description: "mean aerodynamic chord", source: "Zagi"}
  D: {value: 0.20, unit: m, min: 0.01, max: 5, description: "propeller diameter", source: "PARAMETERS.md: about 0.20"}

atmosphere:
  model: constant  # rho below whatever the height (isa: the ISA 1976 troposphere at the height state; docs/estimator.md round 7)
  rho: {value: 1.2, unit: kg/m^3, min: 0.3, max: 1.5, description: "air density of the constant model (with isa: before the first height)", source: "ISA 1976 at 500 m: 1.167; rounded"}

# Eq. (5): a_dot = (gain * u + offset - a) / tau. Commands u are normalised (docs/conventions.md).
actuators:
  - name: n
    command: throttle
    tau: {value: 0.03, unit: s, min: 0.001, max: 5, description: "motor/propeller speed lag", source: "static motor test of the simulated airframe (linearised at cruise)"}
    gain: {value: 218.0, unit: rev/s, min: -1000, max: 1000, description: "propeller speed per unit throttle", source: "static motor test, linear fit around cruise"}
    offset: {value: 36.0, unit: rev/s, min: -1000, max: 1000, description: "intercept of the linear throttle map (fit around cruise)", source: "static motor test, linear fit around cruise"}
    sigma: {value: 3.0, unit: rev/s/sqrt(s), min: 0, max: 1000, description: "process noise of the actuator state", source: "tuned"}
  - name: dL
    command: elevon_left
    tau: {value: 0.04, unit: s, min: 0.001, max: 5, description: "left elevon servo lag", source: "PARAMETERS.md: servos about 40 ms"}
    gain: {value: 0.4363, unit: rad, min: -2, max: 2, description: "left elevon deflection per unit command (25 deg)", source: "chosen"}
    offset: {value: 0.0, unit: rad, min: -1, max: 1, description: "left elevon trim offset", source: "chosen"}
    sigma: {value: 0.01, unit: rad/sqrt(s), min: 0, max: 10, description: "process noise of the actuator state", source: "tuned"}
  - name: dR
    command: elevon_right
    tau: {value: 0.04, unit: s, min: 0.001, max: 5, description: "right elevon servo lag", source: "PARAMETERS.md: servos about 40 ms"}
    gain: {value: 0.4363, unit: rad, min: -2, max: 2, description: "right elevon deflection per unit command (25 deg)", source: "chosen"}
    offset: {value: 0.0, unit: rad, min: -1, max: 1, description: "right elevon trim offset", source: "chosen"}
    sigma: {value: 0.01, unit: rad/sqrt(s), min: 0, max: 10, description: "process noise of the actuator state", source: "tuned"}

# A-priori coefficients of eq. (21)-(26) plus the thrust polynomial of eq. (9).
coefficients:
  C_FT1: {value: 0.09357, sigma: 0.094, unit: "-", description: "thrust polynomial, constant", source: "Aerosonde shape (Zagi motor model differs): 100 % sigma"}
  C_FT2: {value: -0.06044, sigma: 0.06, unit: "-", description: "thrust polynomial, J", source: "Aerosonde shape: 100 % sigma"}
  C_FT3: {value: -0.1079, sigma: 0.11, unit: "-", description: "thrust polynomial, J^2", source: "Aerosonde shape: 100 % sigma"}
  C_Fx0: {value: -0.05, sigma: 0.05, unit: "-", description: "x force, constant (-C_D0)", source: "derived: -(Zagi C_D0 0.0163 + elevon drag C_D_de 0.3045 x ~0.1 rad trim deflection): 100 % sigma"}
  C_Fx_alpha2: {value: -0.74, sigma: 0.37, unit: 1/rad^2, description: "x force, alpha^2", source: "derived: Zagi drag polar (k = 0.0455) fitted as c0 + c2 alpha^2 over alpha 0..0.15 rad"}
  C_Fy0: {value: 0.0, sigma: 0.01, unit: "-", description: "side force, constant", source: "symmetric airframe"}
  C_Fy_beta: {value: -0.07359, sigma: 0.037, unit: 1/rad, description: "side force, beta", source: "Zagi C_Y_beta"}
  C_Fz0: {value: -0.09167, sigma: 0.046, unit: "-", description: "z force, constant (-C_L0)", source: "Zagi mapping"}
  C_Fz_alpha: {value: -3.518, sigma: 1.76, unit: 1/rad, description: "z force, alpha", source: "Zagi mapping"}
  C_Mx0: {value: 0.0, sigma: 0.005, unit: "-", description: "roll moment, constant", source: "symmetric airframe"}
  C_Mx_da: {value: 0.1682, sigma: 0.084, unit: 1/rad, description: "roll moment, differential elevon", source: "Zagi C_l_da"}
  C_My0: {value: -0.063, sigma: 0.03, unit: "-", description: "pitch moment, constant", source: "derived: Zagi C_m0 + C_m_alpha x alpha_trim (0.07 rad); eq. (25) has no alpha term"}
  C_My_de: {value: -0.3254, sigma: 0.16, unit: 1/rad, description: "pitch moment, symmetric elevon", source: "Zagi C_m_de"}
  C_Mz_beta: {value: -0.0004, sigma: 0.01, unit: 1/rad, description: "yaw moment, beta", source: "Zagi C_n_beta (as tabulated)"}

lever_arms:
  r_bI: {value: [0.03, 0.0, -0.01], unit: m, description: "IMU position in body frame (from CoM)", source: "chosen payload bay"}
  r_bG: {value: [-0.1, 0.0, -0.06], unit: m, description: "GNSS antenna position in body frame", source: "chosen on the fuselage top"}
  r_bP: {value: [0.25, 0.0, 0.0], unit: m, description: "pitot tube position in body frame", source: "chosen on the wing"}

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
    wind: {value: 0.05, unit: m/s/sqrt(s), min: 0, max: 10, description: "wind random walk", source: "tuned"}
    coef_rel: {value: 1.0e-4, unit: 1/sqrt(s), min: 0, max: 1, description: "coefficient random walk, relative to each coefficient's a-priori sigma", source: "tuned"}
    bias_f: {value: 1.0e-4, unit: m/s^2/sqrt(s), min: 0, max: 1, description: "accelerometer bias random walk", source: "STIM318 class"}
    bias_w: {value: 1.0e-6, unit: rad/s/sqrt(s), min: 0, max: 1, description: "gyro bias random walk", source: "STIM318 class"}
  # Wind model (read by vdm_estimator/tuning.py; docs/estimator.md "Wind model").
  wind_model:
    horizontal_sigma: {value: 0.8, unit: m/s, min: 0, max: 20, description: "horizontal gust 1-sigma of the Gauss-Markov wind about the tracked mean", source: "as tp2 (delta 72 -> 66 m with coast_sigma 0.4; docs/estimator.md round 3)"}
    horizontal_tau_s: {value: 8.0, unit: s, min: 0, max: 1000, description: "horizontal gust time constant (0: random walk process_noise.wind)", source: "Dryden L_u / V"}
    vertical_sigma: {value: 1.0, unit: m/s, min: 0, max: 20, description: "vertical gust 1-sigma (Gauss-Markov about zero)", source: "between Dryden light (0.7) and moderate (1.4)"}
    vertical_tau_s: {value: 2.0, unit: s, min: 0, max: 1000, description: "vertical gust time constant (0: random walk)", source: "Dryden L_w / V"}
    mean_sigma: {value: 0.05, unit: m/s/sqrt(s), min: 0, max: 10, description: "random walk of the mean horizontal wind state (the gusts decay to it; its uncertainty is in P)", source: "as tp2"}
    coast_sigma: {value: 0.4, unit: m/s/sqrt(s), min: 0, max: 10, description: "horizontal wind drive while coasting (no GNSS accepted)", source: "= the gust drive: the gusts stay free while coasting"}
    coast_after_s: {value: 1.0, unit: s, min: 0, max: 100, description: "no GNSS accepted this long -> coasting", source: "chosen: 5 GNSS periods"}
  init:
    wind_sigma: {value: 3.0, unit: m/s, min: 0, max: 50, description: "initial wind sigma", source: "chosen"}
    omega_sigma: {value: 0.01, unit: rad/s, min: 0, max: 10, description: "initial body-rate sigma", source: "chosen"}
