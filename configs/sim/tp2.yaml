# Truth model of the simulated TP2-class conventional fixed wing (Aerosonde figures, Beard & McLain
# 2nd ed. via ../../../shared/reference/PARAMETERS.md and mavsim's aerosonde set). This is the
# simulator's "real aircraft": richer than the VDM, and its coefficients are perturbed at run time
# by `perturbation.fraction` (seeded) so they differ from the a-priori values of configs/tp2.yaml.
# Units SI; angles rad; propeller speed rev/s.
schema: 1
platform: tp2
kind: conventional
airframe: {mass: 11.0, Jx: 0.8244, Jy: 1.135, Jz: 1.759, Jxz: 0.1204, S: 0.55, b: 2.8956, c: 0.18994, D: 0.508}
rho0: 1.225          # sea-level density of the ISA model [kg/m^3]
aero:                # stability-axis coefficients (B&M notation); rates non-dimensional
  CL0: 0.23
  CLa: 5.61
  CLq: 7.95
  CLde: 0.13
  CD0: 0.043
  CDa: 0.03
  k_ind: 0.0232      # 1 / (pi e AR), e = 0.9, AR = b^2/S
  CDq: 0.0
  CDde: 0.0135
  CDda: 0.01
  CDdr: 0.01
  CDb2: 0.12
  M_blend: 50.0
  alpha0: 0.47
  Cm0: 0.0135
  Cma: -2.74
  Cmq: -38.21
  Cmde: -0.99
  CY0: 0.0
  CYb: -0.98
  CYp: 0.0
  CYr: 0.0
  CYda: 0.075
  CYdr: 0.19
  Cl0: 0.0
  Clb: -0.13
  Clp: -0.51
  Clr: 0.25
  Clda: 0.17
  Cldr: 0.0024
  Cn0: 0.0
  Cnb: 0.073
  Cnp: -0.069
  Cnr: -0.095
  Cnda: -0.011
  Cndr: -0.069
propulsion:          # thrust rho n^2 D^4 C_T(J), torque rho n^2 D^5 C_Q(J), J = V/(n D)
  CT0: 0.09357
  CT1: -0.06044
  CT2: -0.1079
  CQ0: 0.005230
  CQ1: 0.004970
  CQ2: -0.01664
  KV_rpm_per_V: 200.0
  R_motor: 0.042     # [ohm]
  i0: 1.5            # no-load current [A]
  V_max: 44.4        # battery voltage [V]
  J_rotor: 0.004     # propeller + rotor inertia [kg m^2]
actuators:
  tau_servo: 0.045   # [s]
  rate_servo: 6.0    # [rad/s]
  defl_max: 0.4363   # deflection per unit command [rad]
  offsets: [0.004, -0.006, 0.003]   # truth trim offsets of aileron, elevator, rudder [rad]
lever_arms: {r_bI: [0.05, 0.0, -0.02], r_bG: [-0.3, 0.0, -0.15], r_bP: [0.6, 0.4, 0.0]}
perturbation:
  fraction: 0.2      # 1-sigma relative change of every aero/propulsion coefficient (clipped at 2 sigma)
  airframe_seed: 1   # the perturbed airframe is the same for every flight seed unless changed
cruise: {airspeed: 25.0, height_agl: 150.0}
autopilot:
  k_chi: 1.2
  ki_chi: 0.02
  phi_max: 0.55
  k_phi: 1.6
  k_p: 0.25
  k_theta: 2.5
  k_q: 0.6
  theta_max: 0.3
  k_h: 0.03
  ki_h: 0.004
  k_V: 0.08
  ki_V: 0.02
  k_r: 0.5
  k_beta: 1.0
  climb_rate: 2.0
  chi_inf: 1.0
  k_path: 0.02
  k_orbit: 2.0
  k_turn: 0.3
