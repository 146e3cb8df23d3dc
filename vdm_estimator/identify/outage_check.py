"""``vdmnav outage-check``: do the identified coefficients navigate GNSS outages (issue 14 sec. 4)?

Protocol (the default :data:`STUDY`; every time is seconds after the flight's start):

1. **Calibration flight**: an ordinary mission (the standard mission's loiter, survey legs,
   figure-eights, climb and speed changes without doublets, multisines or throttle sweeps; it
   loops), light turbulence, mean wind (-3, 4, 0) m/s, seed ``--seed``, 1590 s long.
2. **Identification**: ``identify`` on its first 10 minutes (0-600 s) from the navigation
   solution (``--nav-source giinav``, the source a real user's log has: GiiNav's INS/GNSS
   solution over the log, never the simulator's truth), with ``identify``'s defaults, its
   validation included (``identify/validate.py``: the identified set is written only if it
   navigates outages inside the window no worse than the priors); the ``coefficients:``
   section it writes replaces the shipped config's (``identified.yaml``).
3. **Outages in the same flight**: a 5-minute outage at 660 s (one minute after the calibration
   window) and an 8-minute outage at 1080 s (two minutes of GNSS after the first), 30 s of flight
   after it.
4. **Second flight**: the same ordinary mission on another day: seed ``--seed`` + 100, mean wind
   (4, 1, 0) m/s, light turbulence, 1050 s long, a 5-minute outage at 120 s (two minutes of GNSS
   after take-off: where the starting coefficients matter, since the filter has had little time to
   adapt them) and an 8-minute outage at 540 s.
5. **Navigation** of both flights, GNSS withheld in the outages: the VDM filter (``vdm``) started
   from the identified coefficients and from the priors (the shipped config), inertial coasting
   (``ins``, GiiNav) and wind-relative dead reckoning (``dead_reckoning``).
6. **Evaluation** against the simulator's truth (``vdmnav evaluate``'s metrics): horizontal RMS
   and maximum error over each outage [m].

Verdicts per outage (the issue's criterion, formerly the assertions of a slow test): the VDM with
the identified coefficients no worse than with the priors (RMS), and better than coasting (RMS).

Platforms: ``tp2`` (the ``rtf15`` airframe and mission scale), ``delta`` (config ``concordes``,
the ``delta`` scenario's mission scale 0.5) and ``c172p`` (JSBSim's Cessna 172P of the ``jsbsim``
wheel, config ``jsbsim_c172p``; skipped with a message without the ``jsbsim`` extra).

``--rates IMU,GNSS,COMMANDS`` (e.g. ``10,5,3``) runs the telemetry-rate case: both flights are
simulated at full rate and thinned to those rates (``vdm_estimator.sim.link_rates``: IMU interval
means, GNSS fixes and commands subsampled) before identification and navigation, as a user whose
log is the autopilot's telemetry has them.

Everything is written to ``--work`` (flights, the identified section and config, one JSON per
navigation run, ``outage_check.json``) and reused from there when present: a re-run only does what
is missing. The runs go to a pool of ``--jobs`` processes.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import multiprocessing
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from vdm_estimator.config import resolve_config_path
from vdm_estimator.sim import missions as ms
from vdm_estimator.sim import scenarios
from vdm_estimator.sim.link_rates import LinkRates, write_thinned
from vdm_estimator.sim.wind import WindConfig

Span = tuple[float, float]  # (start [s], duration [s])
Wind = tuple[float, float, float]


class OutageCheckError(RuntimeError):
    """The check cannot run as asked (a work folder of another check)."""


@dataclass(frozen=True)
class PlatformSpec:
    """A platform of the check: its config, the scenario whose airframe and mission scale the
    ordinary mission takes, and the flight engine (``model``: a JSBSim model of the wheel)."""

    name: str
    config: str
    base_scenario: str
    model: str = ""  # JSBSim model name; empty: our own engine

    @property
    def engine(self) -> str:
        return "jsbsim" if self.model else "native"


PLATFORMS: dict[str, PlatformSpec] = {
    "tp2": PlatformSpec("tp2", "tp2", "rtf15"),
    "delta": PlatformSpec("delta", "concordes", "delta"),
    "c172p": PlatformSpec("c172p", "jsbsim_c172p", "rtf15", model="c172p"),
}


@dataclass(frozen=True)
class FlightPlan:
    """One flight of the check: its name, duration [s], outages, mean wind, seed offset."""

    name: str
    duration_s: float
    outages: tuple[Span, ...]
    wind: Wind
    seed_offset: int = 0
    turbulence: str = "light"


@dataclass(frozen=True)
class Protocol:
    """The calibration window [s] on the first flight, and the flights."""

    calibration: Span  # (start, end) on flights[0]
    flights: tuple[FlightPlan, ...]


#: The study of issue 14 section 4 (module docstring).
STUDY = Protocol(
    (0.0, 600.0),
    (
        FlightPlan("calibration", 1590.0, ((660.0, 300.0), (1080.0, 480.0)), (-3.0, 4.0, 0.0)),
        FlightPlan("second", 1050.0, ((120.0, 300.0), (540.0, 480.0)), (4.0, 1.0, 0.0), 100),
    ),
)
#: A smoke run of the same steps (tests): 80 s of calibration, a 40-s and a 25-s outage.
QUICK = Protocol(
    (0.0, 80.0),
    (
        FlightPlan("calibration", 140.0, ((85.0, 40.0),), (-3.0, 4.0, 0.0)),
        FlightPlan("second", 90.0, ((50.0, 25.0),), (4.0, 1.0, 0.0), 100),
    ),
)
PROTOCOLS = {"study": STUDY, "quick": QUICK}

#: the runs of each flight: label -> (config: "identified" or "prior", navigate methods)
RUNS: dict[str, tuple[str, tuple[str, ...]]] = {
    "identified": ("identified", ("vdm",)),
    "prior": ("prior", ("vdm", "ins")),
    "dead_reckoning": ("prior", ("dead_reckoning",)),
}
#: table columns: (label, run, method of that run)
COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("VDM identified", "identified", "vdm"),
    ("VDM prior", "prior", "vdm"),
    ("coasting", "prior", "ins"),
    ("dead reckoning", "dead_reckoning", "dead_reckoning"),
)
NAV_SOURCE = "giinav"


def ordinary_mission(h0: float, V: float, scale: float) -> list[ms.Row]:
    """The standard mission without its excitation legs: what users fly."""
    return ms.standard_mission(h0, V, scale, excite=False)


@contextmanager
def registered_scenario(spec: PlatformSpec, plan: FlightPlan) -> Iterator[str]:
    """A scenario for ``plan`` (``spec``'s airframe and mission scale, the ordinary mission),
    registered under a temporary name for the simulators while the block runs."""
    base = scenarios.get_scenario(spec.base_scenario)
    name = f"outage_check_{spec.name}_{plan.name}"
    scenarios.SCENARIOS[name] = dataclasses.replace(
        base, name=name, duration_s=plan.duration_s, outages=plan.outages,
        mission=ordinary_mission,
        description=f"outage check ({plan.name} flight): ordinary mission, {base.platform}",
        wind=WindConfig(mean_n=plan.wind, variation=0.0, turbulence=plan.turbulence),
    )  # fmt: skip
    try:
        yield name
    finally:
        del scenarios.SCENARIOS[name]


def jsbsim_aircraft_dir() -> str | None:
    """The aircraft folder inside the ``jsbsim`` wheel, or None without the extra."""
    from vdm_estimator.report_cmd import jsbsim_aircraft_dir as aircraft

    return aircraft()


def simulate_flight(
    spec: PlatformSpec, plan: FlightPlan, seed: int, path: Path, rates: LinkRates | None = None
) -> Path:
    """Fly ``plan`` (seed ``seed + plan.seed_offset``) into the flight log ``path``; with
    ``rates``, the full-rate flight goes to ``NAME.full.mcap`` beside it and ``path`` holds it
    thinned to those rates."""
    from vdm_estimator.sim.output import write_flight
    from vdm_estimator.sim.runner import SimSettings, simulate

    settings = SimSettings(seed=seed + plan.seed_offset)
    path.parent.mkdir(parents=True, exist_ok=True)
    part = path.with_suffix(".part.mcap")
    with registered_scenario(spec, plan) as name:
        if spec.model:
            from vdm_estimator.sim.jsbsim_engine import flight_info_jsbsim, simulate_jsbsim

            aircraft = jsbsim_aircraft_dir()
            if aircraft is None:
                raise RuntimeError("the JSBSim flights need the jsbsim extra")
            jr = simulate_jsbsim(name, aircraft, spec.model, settings)
            write_flight(jr.run, part, flight_info_jsbsim(jr))
        else:
            write_flight(simulate(name, settings), part)
    if rates is not None:
        full = path.with_suffix(".full.mcap")
        part.replace(full)
        write_thinned(full, part, rates)
    part.replace(path)
    return path


def identified_config(prior_config: Path, section_yaml: str, out: Path) -> Path:
    """The shipped config with its ``coefficients:`` section replaced by ``identify``'s."""
    from vdm_estimator.identify.validate import with_section

    raw = with_section(prior_config, section_yaml)
    out.write_text(
        f"# {prior_config.name} with the coefficients of vdmnav identify (outage check)\n"
        + yaml.safe_dump(raw, sort_keys=False)
    )
    return out


def identify_flight(spec: PlatformSpec, flight: Path, window: Span, folder: Path) -> dict[str, Any]:
    """``identify`` on ``window`` of ``flight`` from the navigation solution; writes the section
    (``identified_coefficients.yaml``) and the config (``identified.yaml``) into ``folder``."""
    from vdm_estimator.config import load_platform_config
    from vdm_estimator.identify.api import identify, load_identification_config, validated
    from vdm_estimator.identify.flight import load_flight

    cfg = load_identification_config(spec.config)
    fi = load_flight(flight, NAV_SOURCE, cfg)
    res = validated(identify(fi, cfg, window), flight, spec.config, cfg)
    (folder / "identified_coefficients.yaml").write_text(
        f"# vdmnav identify {flight.name} --platform {spec.config} --window "
        f"{res.window[0]:g}:{res.window[1]:g} (navigation source: {fi.nav_source})\n"
        + res.yaml_text
    )
    (folder / "identify_report.txt").write_text(res.report + "\n")
    cfg_path = identified_config(
        resolve_config_path(spec.config), res.yaml_text, folder / "identified.yaml"
    )
    load_platform_config(cfg_path)  # the written config loads
    written = [r.written for r in res.coefficients]
    summary = {
        "nav_source": fi.nav_source,
        "window_s": list(res.window),
        "config": str(cfg_path),
        "identified": sum(w == "identified" for w in written),
        "identified_names": [r.name for r in res.coefficients if r.written == "identified"],
        "refused_names": [r.name for r in res.coefficients if r.rejected],
        "coefficients": len(written),
        "validation": res.validation.as_dict() if res.validation is not None else None,
    }
    (folder / "identify.json").write_text(json.dumps(summary, indent=2))
    return summary


def navigate_and_evaluate(
    flight: Path, config: Path, outages: Sequence[Span], methods: Sequence[str], out: Path
) -> dict[str, Any]:
    """Navigate ``flight`` with ``methods`` and ``config``, GNSS withheld in ``outages``, and
    evaluate against the flight's truth; the evaluation object is written to ``out``."""
    from shared.flightlog import read_flight
    from vdm_estimator.config import load_platform_config
    from vdm_estimator.evaluation.cli_helpers import solution_trajectories
    from vdm_estimator.evaluation.reference import reference_from_flight
    from vdm_estimator.evaluation.report import evaluate
    from vdm_estimator.navigate_methods import navigate_methods

    t = time.perf_counter()
    sol = navigate_methods(read_flight(flight), load_platform_config(config), outages, methods)
    nav_s = time.perf_counter() - t
    ref = reference_from_flight(flight, "truth")
    res = evaluate(str(flight), ref.trajectory, solution_trajectories(sol), outages, ref.t0_ns,
                   ref.as_dict())  # fmt: skip
    res["config"] = str(config)
    res["navigate_s"] = nav_s
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=2))
    return res


def _cached(path: Path) -> dict[str, Any] | None:
    if not path.exists():
        return None
    data: dict[str, Any] = json.loads(path.read_text())
    return data


def _submit_or_cached(
    pool: Executor, out: Path, fn: Callable[..., dict[str, Any]], *args: Any
) -> Future[dict[str, Any]]:
    """A future of ``fn(*args)``, or a done one holding ``out``'s content when it exists."""
    cached = _cached(out)
    if cached is not None:
        done: Future[dict[str, Any]] = Future()
        done.set_result(cached)
        return done
    return pool.submit(fn, *args)


def check_work_folder(
    work: Path, spec: PlatformSpec, seed: int, protocol: Protocol, rates: LinkRates | None = None
) -> None:
    """Create ``work``, or check that what it holds was made for the same platform, seed,
    protocol and rates (its ``protocol.json``): reusing another check's flights would mix them
    up."""
    work.mkdir(parents=True, exist_ok=True)
    stamp = work / "protocol.json"
    this: dict[str, Any] = {
        "platform": spec.name, "seed": seed, "protocol": dataclasses.asdict(protocol)
    }  # fmt: skip
    if rates is not None:
        this["rates_hz"] = dataclasses.asdict(rates)
    this = json.loads(json.dumps(this))
    if stamp.exists():
        if json.loads(stamp.read_text()) != this:
            raise OutageCheckError(
                f"{work} holds the runs of another platform, seed, protocol or rates ({stamp}); "
                "give another --work"
            )
    else:
        stamp.write_text(json.dumps(this, indent=2))


def run_check(
    spec: PlatformSpec,
    seed: int,
    work: Path,
    jobs: int = 2,
    protocol: Protocol = STUDY,
    rates: LinkRates | None = None,
) -> dict[str, Any]:
    """Run the protocol for one platform and seed in ``work`` (reusing what is there), the
    flights thinned to ``rates`` if given; returns the result object (also written as
    ``work/outage_check.json``)."""
    check_work_folder(work, spec, seed, protocol, rates)
    flights = {p.name: work / f"{p.name}.mcap" for p in protocol.flights}
    prior = resolve_config_path(spec.config)
    ctx = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(max(1, jobs), mp_context=ctx) as pool:
        sims = {
            p.name: pool.submit(simulate_flight, spec, p, seed, flights[p.name], rates)
            for p in protocol.flights
            if not flights[p.name].exists()
        }
        runs: dict[tuple[str, str], Future[dict[str, Any]]] = {}

        def submit(plan: FlightPlan, label: str, config: Path) -> None:
            out = work / "results" / f"{plan.name}_{label}.json"
            methods = RUNS[label][1]
            runs[plan.name, label] = _submit_or_cached(
                pool, out, navigate_and_evaluate, flights[plan.name], config, plan.outages,
                methods, out,
            )  # fmt: skip

        cal = protocol.flights[0]
        if cal.name in sims:
            sims[cal.name].result()
        ident = _submit_or_cached(
            pool, work / "identify.json", identify_flight, spec, flights[cal.name],
            protocol.calibration, work,
        )  # fmt: skip
        for plan in protocol.flights:  # the prior runs need no identification: start them now
            if plan.name in sims:
                sims[plan.name].result()
            for label, (which, _) in RUNS.items():
                if which == "prior":
                    submit(plan, label, prior)
        id_info = ident.result()
        for plan in protocol.flights:
            submit(plan, "identified", work / "identified.yaml")
        results = {key: f.result() for key, f in runs.items()}
    out = assemble(spec, seed, protocol, id_info, results, rates)
    (work / "outage_check.json").write_text(json.dumps(out, indent=2))
    return out


def _cell(res: dict[str, Any], outage: int, method: str) -> dict[str, float]:
    m = res["outages"][outage]["methods"][method]
    return {"rms_h_m": float(m["rms_h_m"]), "max_h_m": float(m["max_h_m"])}


def assemble(
    spec: PlatformSpec,
    seed: int,
    protocol: Protocol,
    identification: dict[str, Any],
    results: dict[tuple[str, str], dict[str, Any]],
    rates: LinkRates | None = None,
) -> dict[str, Any]:
    """The result object: per flight and outage each column's RMS / max and the verdicts."""
    flights = []
    for plan in protocol.flights:
        rows = []
        for k, (start, dur) in enumerate(plan.outages):
            cells = {col: _cell(results[plan.name, run], k, meth) for col, run, meth in COLUMNS}
            ident, prior = cells["VDM identified"]["rms_h_m"], cells["VDM prior"]["rms_h_m"]
            coast = cells["coasting"]["rms_h_m"]
            rows.append({
                "start_s": start, "duration_s": dur, "cells": cells,
                "identified_no_worse_than_prior": bool(ident <= prior),
                "identified_better_than_coasting": bool(ident < coast),
            })  # fmt: skip
        flights.append({
            "flight": plan.name, "seed": seed + plan.seed_offset, "wind_n": list(plan.wind),
            "turbulence": plan.turbulence, "duration_s": plan.duration_s, "outages": rows,
        })  # fmt: skip
    return {
        "platform": spec.name, "config": spec.config, "engine": spec.engine, "seed": seed,
        "calibration_window_s": list(protocol.calibration), "identification": identification,
        "flights": flights, "rates_hz": None if rates is None else dataclasses.asdict(rates),
    }  # fmt: skip


def _rms_max(c: dict[str, float]) -> str:
    return f"{c['rms_h_m']:.0f} / {c['max_h_m']:.0f}"


def markdown(result: dict[str, Any]) -> str:
    """One table per flight (cells: horizontal RMS / max over the outage [m]) and the verdicts."""
    idn = result["identification"]
    lo, hi = idn["window_s"]
    lines = [
        f"Outage check: {result['platform']} (config `{result['config']}`, engine "
        f"{result['engine']}), seed {result['seed']}; identification on {lo:.0f}-{hi:.0f} s of "
        f"the calibration flight from the navigation source `{idn['nav_source']}`: "
        f"{idn['identified']} of {idn['coefficients']} coefficients identified"
        + (f" ({', '.join(idn['identified_names'])})" if idn.get("identified_names") else "")
        + (
            f"; {len(idn['refused_names'])} determined but refused by the validation "
            f"({', '.join(idn['refused_names'])})"
            if idn.get("refused_names")
            else ""
        )
        + ", the others written at their prior."
        + _rates_text(result.get("rates_hz")),
    ]
    if idn.get("validation"):
        from vdm_estimator.identify.validate import Validation

        lines.append(Validation.from_dict(idn["validation"]).summary() + ".")
    for fl in result["flights"]:
        w = ", ".join(f"{v:g}" for v in fl["wind_n"])
        lines += [
            "",
            f"Flight `{fl['flight']}` (seed {fl['seed']}, mean wind ({w}) m/s, "
            f"{fl['turbulence']} turbulence, {fl['duration_s']:.0f} s); horizontal RMS / max [m]:",
            "",
            "| outage | " + " | ".join(c[0] for c in COLUMNS) + " |",
            "|---|" + "---:|" * len(COLUMNS),
        ]
        for o in fl["outages"]:
            cells = " | ".join(_rms_max(o["cells"][c[0]]) for c in COLUMNS)
            lines.append(f"| {_outage_label(o)} | {cells} |")
        lines.append("")
        for o in fl["outages"]:
            c = o["cells"]
            ident, prior = c["VDM identified"]["rms_h_m"], c["VDM prior"]["rms_h_m"]
            coast = c["coasting"]["rms_h_m"]
            lines.append(
                f"- {fl['flight']} {_outage_label(o)}: identified no worse than prior "
                f"({ident:.0f} vs {prior:.0f} m, {ident / prior:.2f}x): "
                f"{_yes(o['identified_no_worse_than_prior'])}; identified better than coasting "
                f"({ident:.0f} vs {coast:.0f} m, {ident / coast:.2f}x): "
                f"{_yes(o['identified_better_than_coasting'])}"
            )
    return "\n".join(lines)


def _rates_text(rates: dict[str, float] | None) -> str:
    if not rates:
        return ""
    return (f" Flights thinned to telemetry rates: IMU {rates['imu_hz']:g} Hz, GNSS "
            f"{rates['gnss_hz']:g} Hz, commands {rates['cmd_hz']:g} Hz.")  # fmt: skip


def _outage_label(o: dict[str, Any]) -> str:
    """``11+5 min`` (start + duration) for whole minutes, else ``95+40 s``."""
    start, dur = float(o["start_s"]), float(o["duration_s"])
    if start % 60 == 0 and dur % 60 == 0:
        return f"{start / 60:.0f}+{dur / 60:.0f} min"
    return f"{start:.0f}+{dur:.0f} s"


def _yes(ok: bool) -> str:
    return "met" if ok else "missed"


def all_finite(result: dict[str, Any]) -> bool:
    """Whether every cell of every table is a finite number."""
    return all(
        math.isfinite(v)
        for fl in result["flights"]
        for o in fl["outages"]
        for c in o["cells"].values()
        for v in c.values()
    )


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``outage-check``."""
    p = sub.add_parser(
        "outage-check",
        help="identify on a calibration flight, then navigate 5- and 8-min GNSS outages with "
        "the identified coefficients, the priors, coasting and dead reckoning (issue 14 sec. 4)",
        description=(__doc__ or "").split("\n\n")[0],
    )
    p.add_argument("--platform", choices=tuple(PLATFORMS), default="tp2")
    p.add_argument("--seed", type=int, default=0, help="calibration flight seed (second: +100)")
    p.add_argument("--work", type=Path, default=None,
                   help="folder for flights and results, reused when present "
                   "(default out/outage_check/PLATFORM/seedN, seedN-quick for --protocol "
                   "quick, -10-5-3hz appended for --rates 10,5,3)")  # fmt: skip
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--protocol", choices=tuple(PROTOCOLS), default="study",
                   help="study (default: the module docstring's) or quick (a smoke run: 80-s "
                   "calibration, 40-s and 25-s outages; its numbers mean nothing)")  # fmt: skip
    p.add_argument("--rates", type=LinkRates.parse, default=None, metavar="IMU,GNSS,COMMANDS",
                   help="the telemetry-rate case: thin both flights to these rates [Hz] "
                   "(e.g. 10,5,3) before identification and navigation")  # fmt: skip
    p.add_argument("--json", type=Path, default=None, help="also write the result object here")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the check; prints the tables. 0 done (whatever the verdicts), 2 platform unavailable
    or a work folder of another check."""
    spec = PLATFORMS[args.platform]
    if spec.model and jsbsim_aircraft_dir() is None:
        print(f"vdmnav outage-check: platform {spec.name} is skipped: it needs the jsbsim extra "
              "(pip install -e '.[jsbsim]')", file=sys.stderr)  # fmt: skip
        return 2
    quick = "-quick" if args.protocol == "quick" else ""
    rates = "" if args.rates is None else f"-{args.rates.label()}"
    work = args.work or Path("out/outage_check") / spec.name / f"seed{args.seed}{quick}{rates}"
    try:
        result = run_check(spec, args.seed, work, args.jobs, PROTOCOLS[args.protocol], args.rates)
    except OutageCheckError as exc:
        print(f"vdmnav outage-check: {exc}", file=sys.stderr)
        return 2
    print(markdown(result))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2))
        print(f"wrote {args.json}")
    return 0
