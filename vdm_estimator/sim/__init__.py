"""Flight simulator: 6-DoF truth over WGS84, autopilot, sensors, clocks, standard scenarios.

Pipeline: the truth model (``configs/sim/<platform>.yaml``) is perturbed by a seeded amount
(:func:`config.perturb`), trimmed in cruise (:func:`trim.trim`), then a numba-compiled loop
(:func:`integrate.run_loop`) integrates the autopilot (50 Hz of its own drifting clock), the
actuators and the rigid-body dynamics of VDMNav eq. (1)-(4) with RK4 (default 500 Hz, always a
multiple of the IMU rate). Sensor errors are generated vectorised with numpy from the stored
truth (:mod:`sensors`), and everything is written as a flight log (:mod:`output`).
Frames, units and signs follow ``docs/conventions.md``.

Public entry points::

    runner.simulate(name, SimSettings(seed=0, duration_s=None, imu=None, imu_rate_hz=None))
        -> SimRun
    output.write_flight(run, path) -> int          # number of messages written
    output.messages(run) -> list[(suffix, log_time_ns, Message)]
    output.flight_info(run) -> FlightInfo
    cli.add_parser(subparsers), cli.run(args)       # ``vdmnav simulate``
    cli.bench_sim() -> dict                         # 30-minute flight timing
"""
