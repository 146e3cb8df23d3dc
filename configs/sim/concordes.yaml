# Truth model of the simulated ConcordeS-class delta wing (Zagi figures, Beard & McLain App. E via
# ../../../shared/reference/PARAMETERS.md). Elevons: delta_a = (dL - dR)/2, delta_e = (dL + dR)/2.
# Coefficients are perturbed at run time by `perturbation.fraction` (seeded).
schema: 1
platform: concordes
kind: delta
airframe: {mass: 1.56, Jx: 0.1147, Jy: 0.0576, Jz: 0.1712, Jxz: 0.0015, S: 0.2589, b: 1.4224, c: 0.3302, D: 0.20}
rho0: 1.225
aero:
  CL0: 0.09167
  CLa: 3.5016
  CLq: 2.8932
  CLde: 0.2724
  CD0: 0.01631
  CDa: 0.0
  k_ind: 0.0455      # 1 / (pi e AR), e = 0.9, AR = 7.81
  CDq: 0.0
  CDde: 0.3045
  CDda: 0.05
  CDdr: 0.0
  CDb2: 0.05
  M_blend: 50.0
  alpha0: 0.4712
  Cm0: -0.02338
  Cma: -0.5675
  Cmq: -1.399
  Cmde: -0.3254
  CY0: 0.0
  CYb: -0.07359
  CYp: 0.0
  CYr: 0.0
  CYda: 0.0
  CYdr: 0.0
  Cl0: 0.0
  Clb: -0.02854
  Clp: -0.3209
  Clr: 0.03066
  Clda: 0.1682
  Cldr: 0.0
  Cn0: 0.0
  Cnb: 0.01          # B&M tabulate -0.0004 (neutral); the truth assumes winglets: directionally stable
  Cnp: -0.01297
  Cnr: -0.015        # B&M tabulate -0.00434; winglets add yaw damping
  Cnda: -0.00328
  Cndr: 0.0
propulsion:
  CT0: 0.09357
  CT1: -0.06044
  CT2: -0.1079
  CQ0: 0.005230
  CQ1: 0.004970
  CQ2: -0.01664
  KV_rpm_per_V: 1200.0
  R_motor: 0.12
  i0: 0.6
  V_max: 14.8
  J_rotor: 2.0e-5
actuators:
  tau_servo: 0.035
  rate_servo: 8.0
  defl_max: 0.4363
  offsets: [0.005, -0.004, 0.0]   # truth offsets of left and right elevon [rad] (third unused)
lever_arms: {r_bI: [0.03, 0.0, -0.01], r_bG: [-0.1, 0.0, -0.06], r_bP: [0.25, 0.0, 0.0]}
perturbation: {fraction: 0.2, airframe_seed: 2}
cruise: {airspeed: 17.0, height_agl: 120.0}
autopilot:
  k_chi: 0.8
  ki_chi: 0.02
  phi_max: 0.45
  k_phi: 0.8
  k_p: 0.15
  k_theta: 1.5
  k_q: 0.25
  theta_max: 0.3
  k_h: 0.03
  ki_h: 0.004
  k_V: 0.08
  ki_V: 0.03
  k_r: 0.0
  k_beta: 0.0
  climb_rate: 1.5
  chi_inf: 1.0
  k_path: 0.03
  k_orbit: 2.0
  k_turn: 0.3
