"""Flight simulator: 6-DoF truth over WGS84, autopilot, sensors, clocks, standard scenarios.

Pipeline (see :mod:`vdm_estimator.sim.runner`): the truth model (``configs/sim/<platform>.yaml``)
is perturbed by a seeded amount, trimmed in cruise, then a numba-compiled loop integrates the
autopilot, actuators and rigid-body dynamics with RK4 (default 500 Hz). Sensor errors are generated
vectorised with numpy from the stored truth afterwards, and everything is written as a flight log
(``shared.flightlog``). Frames, units and signs follow ``docs/conventions.md``.
"""
