"""``vdmnav demo``: the main job on its built-in default.

Simulates a standard flight (``rtf15``: TP2, 16 min, an 8-minute GNSS outage after 6 min), flies
it through the whole Zenoh service graph on loopback (router, ingest, time sync, GiiNav, VDM
estimator, GCS bridge writing a rerun ``.rrd``, recorder) at accelerated time, injects the outage
by a Zenoh put, and prints the outage table (VDM, inertial coasting, wind-relative dead reckoning,
wind floor) with the recording and plots it wrote. ``--offline`` runs the offline runner
(``vdmnav navigate``) instead of the graph.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("demo", help="simulate a flight, fly it through the service graph, evaluate")
    p.add_argument("--out", default="out/demo", help="output folder")
    p.add_argument(
        "--scenario", default="rtf15", help="simulator scenario (vdmnav simulate --list)"
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--duration", type=float, default=None, help="shorten the flight (s)")
    p.add_argument(
        "--speed",
        type=float,
        default=2.0,
        help="replay speed of the graph (x real time; on 2 cores: 2x loses nothing, 3x loses "
        "only recorder/GCS-bridge samples, 4x VDM samples)",
    )
    p.add_argument("--offline", action="store_true", help="offline runner instead of the graph")
    p.add_argument(
        "--qgc", metavar="URL", help="the graph's GCS bridge also speaks MAVLink to QGC at URL"
    )
    from services.gcs_bridge.serve_address import add_rerun_serve

    add_rerun_serve(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from vdm_estimator.cli import main
    from vdm_estimator.sim.scenarios import get_scenario

    if args.rerun_serve is not None:
        if args.offline:
            print("vdmnav demo: --rerun-serve serves the graph's GCS bridge: not with --offline")
            return 2
        from services.gcs_bridge.serve_address import announce

        try:
            announce(args.rerun_serve, "demo")  # before the simulation: fail early
        except OSError as exc:
            print(f"vdmnav demo: {exc}")
            return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scenario = get_scenario(args.scenario)
    flight, sol = out / f"{args.scenario}.mcap", out / f"{args.scenario}.npz"
    sim = ["simulate", "--scenario", args.scenario, "--seed", str(args.seed), "-o", str(flight)]
    if args.duration:
        sim += ["--duration", str(args.duration)]
    print(f"$ vdmnav {' '.join(sim)}", flush=True)
    if main(sim) != 0:
        return 1
    if args.offline:
        nav = ["navigate", str(flight), "--config", scenario.platform, "-o", str(sol)]
        print(f"$ vdmnav {' '.join(nav)}", flush=True)
        if main(nav) not in (0, 2):  # 2: navigated, but the VDM was unhealthy (printed)
            return 1
        extra = ""
    else:
        from services.demo_graph import run_graph_demo
        from shared.flightlog import read_flight

        outages = read_flight(flight).info.outages
        if not outages:
            print(f"error: scenario {args.scenario} has no outage to inject")
            return 1
        start_s, dur_s = outages[0]
        warm_s = _warm_up(flight, scenario.platform)
        print(f"compiled or loaded the navigation code in {warm_s:.1f} s (offline, first 40 s)")
        from services.up import deployed_nice

        nice = deployed_nice()
        prio = f"chain at Nice={nice} as deployed" if nice else "default priority (no CAP_SYS_NICE)"
        print(f"service graph at {args.speed:g}x ({prio}), outage {dur_s:.0f} s injected at "
              f"{start_s:.0f} s")  # fmt: skip
        res = run_graph_demo(flight, out / "graph", args.speed, start_s, dur_s, qgc=args.qgc,
                             nice=nice, rerun_serve=args.rerun_serve)  # fmt: skip
        sol = Path(res["solution"])
        bad = {k: c for k, c in res["codes"].items() if c != 0}
        if bad:
            print(f"error: services exited with {bad}")
            return 1
        if not res["injected"]:
            print("error: the outage was not injected (see above): no outage to evaluate")
            return 1
        extra = f", rerun recording {res['rrd']}, traffic log {res['record']}"
    ev = ["evaluate", str(sol), "--reference", str(flight), "--json", str(out / "evaluation.json"),
          "--plots", str(out / "plots")]  # fmt: skip
    print(f"$ vdmnav {' '.join(ev)}", flush=True)
    if main(ev) != 0:
        return 1
    if not args.offline:
        try:
            if _compare_offline(main, flight, out, start_s, dur_s) != 0:
                print("demo: the offline comparison did not run (see above)")
        except (OSError, KeyError, IndexError, ValueError) as exc:
            print(f"demo: the offline comparison failed: {exc}")
    print(f"demo: flight {flight}, solution {sol}, plots in {out / 'plots'}{extra}")
    return 0


def _compare_offline(
    main: Callable[[list[str]], int], flight: Path, out: Path, start_s: float, dur_s: float
) -> int:
    """The offline runner on the same flight and outage, and the VDM's outage RMS of both:
    through the graph the solution must equal the offline one (issue: within 5 %)."""
    sol = out / "offline.npz"
    nav = ["navigate", str(flight), "--config", _platform(flight), "--outage",
           f"{start_s}:{dur_s}", "--methods", "vdm", "-o", str(sol)]  # fmt: skip
    print(f"$ vdmnav {' '.join(nav)}", flush=True)
    if main(nav) not in (0, 2):
        return 1
    ev = ["evaluate", str(sol), "--reference", str(flight), "--json", str(out / "offline.json")]
    if main(ev) != 0:
        return 1
    g = json.loads((out / "evaluation.json").read_text())["outages"][0]["methods"]["vdm"]
    o = json.loads((out / "offline.json").read_text())["outages"][0]["methods"]["vdm"]
    for label, key in (("horizontal", "rms_h_m"), ("vertical", "rms_v_m")):
        d = 100.0 * (g[key] - o[key]) / max(o[key], 1e-9)
        print(f"demo: VDM {label} RMS over the outage: graph {g[key]:.1f} m, offline "
              f"{o[key]:.1f} m ({d:+.0f} %)")  # fmt: skip
    return 0


def _platform(flight: Path) -> str:
    from shared.flightlog import read_flight
    from vdm_estimator.sim.scenarios import get_scenario

    return get_scenario(read_flight(flight).info.scenario).platform


def _warm_up(flight: Path, platform: str, seconds: float = 40.0) -> float:
    """Run GiiNav and the VDM offline over the flight's first ``seconds`` so numba compiles
    every function they use into its on-disk cache before the graph starts: on a fresh
    machine that takes one to two minutes, which inside the graph stalled the VDM at its
    hand-over (built 118 s late, then 165 000 kept samples in one burst) and starved GiiNav
    (18 352 samples dropped). Returns the seconds it took."""
    import itertools
    import time

    from shared.flightlog import read_flight
    from vdm_estimator.config import load_platform_config
    from vdm_estimator.navigate import run_navigation

    t = time.perf_counter()
    log = read_flight(flight)
    end = log.info.t0_ns + round(seconds * 1e9)
    first = itertools.takewhile(lambda item: item[2].t_ns < end, log.messages())
    run_navigation(first, load_platform_config(platform), [])
    return time.perf_counter() - t
