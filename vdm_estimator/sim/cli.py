"""``vdmnav simulate``: :func:`add_parser` / :func:`run`, and the :func:`bench_sim` benchmark."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from shared.progress import add_quiet_argument, command_progress
from vdm_estimator.sim import options as opt
from vdm_estimator.sim.output import write_flight
from vdm_estimator.sim.runner import SimSettings, SimulationError, simulate, summary
from vdm_estimator.sim.scenarios import SCENARIOS


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``simulate`` on the ``vdmnav`` sub-command parser."""
    p = subparsers.add_parser(
        "simulate",
        help="simulate a flight scenario into a flight log",
        description="Simulate a standard scenario (6-DoF truth, autopilot, sensors) into an "
        "MCAP flight log.",
    )
    p.add_argument("--scenario", help="scenario name (see --list)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument(
        "--duration", type=float, default=None, help="duration [s] (default: scenario's)"
    )
    p.add_argument("--imu", default=None, help="IMU model: stim318, mems or a YAML path")
    p.add_argument(
        "--imu-rate",
        type=int,
        default=None,
        help="IMU rate [Hz], 100-2000, dividing 1e9 (default: the IMU model's)",
    )
    p.add_argument(
        "--wind-speed",
        type=opt.wind_speed_arg,
        default=None,
        metavar="M_S",
        help="mean wind speed [m/s], 0-30 (default: the scenario's)",
    )
    p.add_argument(
        "--wind-dir",
        type=opt.wind_dir_arg,
        default=None,
        metavar="DEG",
        help="direction the mean wind blows from [deg from North] (default: the "
        "scenario's; North for a calm scenario)",
    )
    p.add_argument(
        "--turbulence",
        type=opt.turbulence_arg,
        default=None,
        metavar="none|light|moderate",
        help="Dryden turbulence level (default: the scenario's)",
    )
    p.add_argument(
        "--gnss-latency-ms",
        type=opt.latency_arg,
        default=None,
        metavar="MEAN[:MAX]",
        help="GNSS latency mean and maximum [ms] (default max 2 MEAN; default: "
        "sensors.yaml's model, mean ~95 ms)",
    )
    p.add_argument(
        "--coef-error",
        type=opt.coef_error_arg,
        default=None,
        metavar="FRACTION",
        help="relative error of the truth aerodynamic/propulsion coefficients w.r.t. "
        "the a-priori ones, 0-1 (default: the truth YAML's, 0.2)",
    )
    p.add_argument(
        "--engine",
        choices=("native", "jsbsim"),
        default="native",
        help="flight dynamics: our own 6-DoF model (default) or JSBSim (extra 'jsbsim'; needs "
        "--aircraft-dir and --model)",
    )
    p.add_argument(
        "--aircraft-dir",
        type=Path,
        default=None,
        help="JSBSim aircraft folder holding MODEL/MODEL.xml (the wheel's own: python -c "
        "'import jsbsim, os; print(os.path.join(jsbsim.get_default_root_dir(), \"aircraft\"))')",
    )
    p.add_argument("--model", default=None, help="JSBSim model name (e.g. c172p)")
    p.add_argument(
        "--jsbsim-config",
        type=Path,
        default=None,
        help="how our autopilot flies the model (default configs/sim/jsbsim/MODEL.yaml)",
    )
    p.add_argument("-o", "--output", type=Path, help="output flight log (.mcap)")
    p.add_argument("--list", action="store_true", help="list the scenarios and exit")
    add_quiet_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``vdmnav simulate``; returns the process exit code."""
    if args.list:
        for name, sc in SCENARIOS.items():
            out = [f"{o[0]:.0f}+{o[1]:.0f}s" for o in sc.outages]
            print(f"{name:12s} {sc.platform:10s} {sc.duration_s / 60:5.1f} min  "
                  f"outages {','.join(out) or '-':20s} {sc.description}")  # fmt: skip
        return 0
    if not args.scenario or args.output is None:
        print("vdmnav simulate: --scenario NAME and -o FLIGHT are required (or --list)",
              file=sys.stderr)  # fmt: skip
        return 2
    settings = SimSettings(
        seed=args.seed, duration_s=args.duration, imu=args.imu, imu_rate_hz=args.imu_rate,
        perturbation=args.coef_error, wind_speed=args.wind_speed, wind_dir_deg=args.wind_dir,
        turbulence=args.turbulence, gnss_latency_s=args.gnss_latency_ms,
    )  # fmt: skip
    if args.engine == "jsbsim":
        return _run_jsbsim(args, settings)
    t = time.perf_counter()
    try:
        sim = simulate(args.scenario, settings, command_progress(args.quiet))
        n = write_flight(sim, args.output)
    except (KeyError, ValueError, SimulationError, OSError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"vdmnav simulate: {msg}", file=sys.stderr)
        return 1
    s = summary(sim)
    print(f"{args.output}: {args.scenario} seed {args.seed}, {s['duration_s']:.0f} s, {n} messages "
          f"in {time.perf_counter() - t:.1f} s (height {s['h_min']:+.0f}..{s['h_max']:+.0f} m, "
          f"airspeed {s['V_min']:.1f}..{s['V_max']:.1f} m/s)")  # fmt: skip
    return 0


def _run_jsbsim(args: argparse.Namespace, settings: SimSettings) -> int:
    """``vdmnav simulate --engine jsbsim``: fly, write, print the summary and real-time factor."""
    if args.aircraft_dir is None or not args.model:
        print("vdmnav simulate: --engine jsbsim needs --aircraft-dir DIR and --model NAME",
              file=sys.stderr)  # fmt: skip
        return 2
    try:
        import jsbsim  # noqa: F401
    except ImportError:
        print("vdmnav simulate: --engine jsbsim needs the 'jsbsim' package: "
              "pip install -e '.[jsbsim]'", file=sys.stderr)  # fmt: skip
        return 2
    from vdm_estimator.sim.jsbsim_controls import ControlSignError
    from vdm_estimator.sim.jsbsim_engine import flight_info_jsbsim, simulate_jsbsim
    from vdm_estimator.sim.jsbsim_frames import JsbsimModelError
    from vdm_estimator.sim.jsbsim_trim import JsbsimTrimError

    t = time.perf_counter()
    try:
        jr = simulate_jsbsim(args.scenario, args.aircraft_dir, args.model, settings,
                             args.jsbsim_config, command_progress(args.quiet))  # fmt: skip
        t_fly = time.perf_counter() - t
        n = write_flight(jr.run, args.output, flight_info_jsbsim(jr))
    except (KeyError, ValueError, SimulationError, OSError, JsbsimModelError, JsbsimTrimError,
            ControlSignError) as exc:  # fmt: skip
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"vdmnav simulate: {msg}", file=sys.stderr)
        return 1
    s = summary(jr.run)
    flown = jr.run.duration_s + jr.aircraft.settle_s
    print(f"{args.output}: {args.scenario} seed {args.seed} on JSBSim {args.model}, "
          f"{s['duration_s']:.0f} s, {n} messages in {time.perf_counter() - t:.1f} s "
          f"(JSBSim {flown / t_fly:.1f}x real time incl. trim and {jr.aircraft.settle_s:.0f}-s "
          f"settle; height {s['h_min']:+.0f}..{s['h_max']:+.0f} m, airspeed "
          f"{s['V_min']:.1f}..{s['V_max']:.1f} m/s)")  # fmt: skip
    return 0


def bench_sim(
    scenario: str = "long30", seed: int = 0, path: str | Path = "/tmp/bench_sim.mcap"
) -> dict[str, float]:
    """Time a full flight (default: the 30-minute ``long30``): truth run and log writing, wall
    clock and CPU (process) time [s], plus the trajectory summary."""
    simulate("calm", SimSettings(duration_s=1.0))  # load the compiled code first
    t0, c0 = time.perf_counter(), time.process_time()
    sim = simulate(scenario, SimSettings(seed=seed))
    t1, c1 = time.perf_counter(), time.process_time()
    n = write_flight(sim, path)
    t2, c2 = time.perf_counter(), time.process_time()
    return {"flight_s": sim.duration_s, "truth_s": t1 - t0, "write_s": t2 - t1,
            "total_s": t2 - t0, "cpu_truth_s": c1 - c0, "cpu_write_s": c2 - c1,
            "cpu_total_s": c2 - c0, "messages": float(n), **summary(sim)}  # fmt: skip


if __name__ == "__main__":
    print(bench_sim())
