# How `vdmnav simulate --engine jsbsim` flies the JSBSim model `c172p` (the Cessna 172P that ships
# inside the `jsbsim` wheel; its XML stays in the wheel, nothing of it is copied here). This file
# holds only our side of the flight: the cruise point, the mapping of our normalised commands to
# the model's FCS properties, where its surface deflections and propeller speed are read, the
# sensor lever arms and our autopilot's gains. Units SI, angles rad (docs/conventions.md).
schema: 1
model: c172p
kind: conventional          # conventional: u = [throttle, aileron, elevator, rudder]; delta: [throttle, elevon_L, elevon_R]
platform_config: jsbsim_c172p   # configs/<name>.yaml: the VDM platform config of this airframe
cruise: {airspeed: 50.0, height_agl: 150.0}
mission_scale: 2.5          # mission distances x this (the missions are sized for 25 m/s)
settle_s: 20.0              # flown under our autopilot before the recording starts
commands:                   # our command -> JSBSim property (sign checked at set-up against docs/conventions.md)
  throttle: [fcs/throttle-cmd-norm]
  aileron: [fcs/aileron-cmd-norm]
  elevator: [fcs/elevator-cmd-norm]
  rudder: [fcs/rudder-cmd-norm]
deflections:                # actuator state = sum(weight * property) [rad]
  aileron: {fcs/left-aileron-pos-rad: 0.5, fcs/right-aileron-pos-rad: -0.5}
  elevator: {fcs/elevator-pos-rad: 1.0}
  rudder: {fcs/rudder-pos-rad: 1.0}
propeller_rpm: propulsion/engine/propeller-rpm
start_properties:           # set once after loading (engine running, mixture rich)
  fcs/mixture-cmd-norm: 0.9
  propulsion/set-running: -1
lever_arms: {r_bI: [0.3, 0.0, -0.1], r_bG: [0.0, 0.0, -1.2], r_bP: [0.3, -2.5, -0.6]}
autopilot:
  k_chi: 1.2
  ki_chi: 0.02
  phi_max: 0.5
  k_phi: 1.6
  k_p: 0.25
  k_theta: 2.5
  k_q: 0.6
  theta_max: 0.25
  k_h: 0.03
  ki_h: 0.004
  k_V: 0.08
  ki_V: 0.02
  k_r: 0.5
  k_beta: 1.0
  climb_rate: 2.0
  chi_inf: 1.0
  k_path: 0.01
  k_orbit: 2.0
  k_turn: 0.3
