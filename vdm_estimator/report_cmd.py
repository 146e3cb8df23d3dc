"""``vdmnav report``: run the standard scenarios end to end and write ``docs/results.md``.

Each case simulates a flight (``vdmnav simulate``), navigates it with every method
(``vdmnav navigate``) and evaluates the outages (``vdmnav evaluate``), through the same commands a
user runs; flights are cached in the work folder, so re-running only re-navigates.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shared.progress import add_quiet_argument
from vdm_estimator.evaluation.report import METHOD_LABELS


@dataclass(frozen=True)
class Case:
    """One report case: a scenario with simulator and navigator options."""

    label: str
    scenario: str
    sim_args: tuple[str, ...] = ()
    nav_args: tuple[str, ...] = ("--methods", "vdm,vdm_full,vdm_airspeed,ins,dead_reckoning")
    config: str = "tp2"
    group: str = "paper-like flights"  # PAPER_GROUP
    notes: str = ""
    tags: dict[str, str] = field(default_factory=dict)
    #: a JSBSim model of the ``jsbsim`` wheel's aircraft folder: the flight is simulated by
    #: JSBSim (``--engine jsbsim``) instead of our own engine
    jsbsim_model: str = ""


def jsbsim_aircraft_dir() -> str | None:
    """The aircraft folder shipped inside the ``jsbsim`` wheel, or None without the extra."""
    try:
        import jsbsim
    except ImportError:
        return None
    return str(Path(jsbsim.get_default_root_dir()) / "aircraft")


def _cli(argv: list[str]) -> int:
    from vdm_estimator.cli import main

    return main(argv)


def _slug(case: Case) -> str:
    return case.label.replace(" ", "_").replace("/", "-").replace("%", "pc")


def cached_result(case: Case, work: Path) -> dict[str, Any] | None:
    """The case's evaluation from an earlier run in ``work``, or None."""
    res = work / "results" / f"{_slug(case)}.json"
    if not res.exists():
        return None
    cached: dict[str, Any] = json.loads(res.read_text())
    return cached


def run_case(
    case: Case,
    work: Path,
    seed: int,
    duration: float | None,
    reuse: bool = False,
    quiet: bool = False,
) -> dict[str, Any]:
    """Simulate (cached), navigate and evaluate one case; returns the evaluation object.
    ``reuse``: take the case's evaluation from an earlier run in ``work`` when there is one;
    ``quiet``: no progress lines from simulate and navigate (they draw them on a terminal)."""
    q = ["--quiet"] if quiet else []
    slug = _slug(case)
    flight = work / "flights" / f"{slug}.mcap"
    sol = work / "solutions" / f"{slug}.npz"
    res = work / "results" / f"{slug}.json"
    plots = work / "plots" / slug
    if reuse and (cached := cached_result(case, work)) is not None:
        return cached
    if not flight.exists():
        flight.parent.mkdir(parents=True, exist_ok=True)
        argv = ["simulate", "--scenario", case.scenario, "--seed", str(seed), "-o", str(flight)]
        if case.jsbsim_model:
            aircraft = jsbsim_aircraft_dir()
            if aircraft is None:
                raise RuntimeError(f"{case.label} needs the jsbsim extra")
            argv += ["--engine", "jsbsim", "--aircraft-dir", aircraft, "--model",
                     case.jsbsim_model]  # fmt: skip
        if duration:
            argv += ["--duration", str(duration)]
        if _cli(argv + list(case.sim_args) + q) != 0:
            raise RuntimeError(f"simulate failed for {case.label}")
    t = time.perf_counter()
    # exit 2: navigated, but a VDM run was unhealthy most of the flight (reported, kept)
    if _cli(["navigate", str(flight), "--config", case.config, "-o", str(sol), *case.nav_args,
             *q]) not in (0, 2):  # fmt: skip
        raise RuntimeError(f"navigate failed for {case.label}")
    nav_s = time.perf_counter() - t
    argv = ["evaluate", str(sol), "--reference", str(flight), "--json", str(res)]
    if _cli(argv + ["--plots", str(plots)]) != 0:
        raise RuntimeError(f"evaluate failed for {case.label}")
    out: dict[str, Any] = json.loads(res.read_text())
    out["navigate_s"] = nav_s
    out["plots"] = str(plots)
    res.write_text(json.dumps(out, indent=2))
    return out


#: table columns (methods and oracles) of docs/results.md
COLUMNS = ("vdm", "vdm_full", "vdm_airspeed", "ins", "dead_reckoning", "wind_floor", "wind_hold")


def _row(case: Case, o: dict[str, Any]) -> str:
    methods = o["methods"]
    cells = []
    for name in COLUMNS:
        m = methods.get(name)
        cells.append("-" if m is None else f"{m['rms_h_m']:.0f} / {m['max_h_m']:.0f}")
    head = f"| {case.label} | {o['start_s'] / 60:.0f}+{o['duration_s'] / 60:.0f} min | "
    return head + " | ".join(cells) + " |"


def _rms(o: dict[str, Any], name: str) -> float | None:
    m = o["methods"].get(name)
    return None if m is None else float(m["rms_h_m"])


def _verdict(ok: bool, miss: str = "missed") -> str:
    return "met" if ok else miss


def _outage_targets(tag: str, o: dict[str, Any]) -> list[str]:
    vdm, ins, dr = _rms(o, "vdm"), _rms(o, "ins"), _rms(o, "dead_reckoning")
    air, full = _rms(o, "vdm_airspeed"), _rms(o, "vdm_full")
    rows: list[str] = []
    if vdm is None:
        return rows
    if dr is not None:
        v = _verdict(vdm <= dr, f"missed by {vdm / dr:.2f}x")
        rows.append(f"- {tag}: VDM {vdm:.0f} m vs dead reckoning {dr:.0f} m: {v}")
        if air is not None:
            v = _verdict(air < dr, f"missed by {air / dr:.2f}x")
            rows.append(f"- {tag}: VDM + airspeed {air:.0f} m vs dead reckoning {dr:.0f} m: {v}")
    if ins is not None and o["duration_s"] >= 290:
        need = 5.0 if o["duration_s"] >= 470 else 3.0
        v = _verdict(ins / vdm >= need)
        rows.append(f"- {tag}: coasting / VDM = {ins / vdm:.1f} (target >= {need:.0f}): {v}")
    if full is not None and abs(full - vdm) > 1e-9:
        v = _verdict(vdm <= 1.1 * full)
        rows.append(
            f"- {tag}: reduced {vdm:.0f} m vs full {full:.0f} m ({vdm / full - 1:+.0%}, "
            f"target within 10 %): {v}"
        )
    return rows


def target_lines(results: list[tuple[Case, dict[str, Any]]]) -> list[str]:
    """The issue's accuracy targets on the paper-like flights: met, or missed by how much."""
    rows: list[str] = []
    vdm_all: list[float] = []
    floor_all: list[float] = []
    hold_all: list[float] = []
    for case, res in results:
        if case.group != PAPER_GROUP:
            continue
        for o in res["outages"]:
            tag = f"{case.label} {o['start_s'] / 60:.0f}+{o['duration_s'] / 60:.0f} min"
            rows += _outage_targets(tag, o)
            vdm, floor = _rms(o, "vdm"), _rms(o, "wind_floor")
            if vdm is not None and floor is not None:
                vdm_all.append(vdm)
                floor_all.append(floor)
                hold = _rms(o, "wind_hold")
                hold_all.append(float("nan") if hold is None else hold)
    if vdm_all:
        mv, mf = float(np.mean(vdm_all)), float(np.mean(floor_all))
        v = _verdict(mv <= 2.5 * mf)
        rows.append(
            f"- mean VDM RMS {mv:.0f} m / mean wind floor {mf:.0f} m = {mv / mf:.1f} "
            f"(target <= 2.5): {v}"
        )
        mh = float(np.mean(hold_all))
        if np.isfinite(mh):
            rows.append(
                f"- for context: mean held-wind oracle {mh:.0f} m (true air data, wind of the "
                f"minute before the outage held): mean VDM / held-wind oracle = {mv / mh:.1f}"
            )
    return rows


def results_markdown(
    results: list[tuple[Case, dict[str, Any]]],
    command: str,
    by_seed: dict[int, list[tuple[Case, dict[str, Any]]]] | None = None,
    left_out: list[str] | None = None,
) -> str:
    """The ``docs/results.md`` text: the targets (the robust-VDM issue's over every seed of
    ``by_seed``, default: ``results`` alone), one table per group of ``results``, cells
    ``RMS / max`` horizontal [m]; ``left_out``: lines on cases not run."""
    cols = COLUMNS
    lines = [
        "# Results",
        "",
        f"Produced by `{command}`. Cells are horizontal error RMS / max [m] over each GNSS",
        "outage, against the simulator's truth. The wind floor is the oracle that knows the",
        "true air-relative velocity and holds the best constant wind of the outage; the",
        "held-wind oracle knows the true air-relative velocity too but holds the true mean wind",
        "of the minute before the outage: what the wind's change across the outage costs a",
        "navigator that holds the wind it knew (a navigator whose wind estimate moves during",
        "the outage can land on either side of it; `vdm_estimator/evaluation/floor.py`).",
        "",
    ]
    groups: dict[str, list[tuple[Case, dict[str, Any]]]] = {}
    for case, res in results:
        groups.setdefault(case.group, []).append((case, res))
    seeds = by_seed if by_seed is not None else {0: results}
    robust = robust_target_lines(seeds)
    if robust:
        lines += [
            "## Targets (issue: A VDM estimator that never loses the aircraft, section 4), "
            f"over seed(s) {', '.join(map(str, sorted(seeds)))}",
            "",
            *robust,
            "",
        ]
    if left_out:
        lines += [*left_out, ""]
    targets = target_lines(results)
    if targets:
        lines += ["## Targets (issue: Evaluation and reports, section 4)", "", *targets, ""]
    for group, items in groups.items():
        lines += [f"## {group}", ""]
        labels = " | ".join(METHOD_LABELS[c] for c in cols)
        lines.append(f"| case | outage | {labels} |")
        lines.append("|---|---|" + "---:|" * len(cols))
        for case, res in items:
            for o in res["outages"]:
                lines.append(_row(case, o))
        lines.append("")
        for case, _ in items:
            if case.notes:
                lines.append(f"- {case.label}: {case.notes}")
        lines.append("")
    return "\n".join(lines)


#: methods of the seed-spread table
SPREAD_COLUMNS = ("vdm", "vdm_airspeed", "ins", "dead_reckoning", "wind_floor", "wind_hold")

OutageKey = tuple[str, str, float, float]  # group, case label, start [s], duration [s]


def _seed_values(per_seed: dict[int, dict[str, Any]], name: str) -> list[float]:
    """Method ``name``'s horizontal RMS of one outage on every seed that has it [m]."""
    return [r for o in per_seed.values() if (r := _rms(o, name)) is not None]


def outages_by_seed(
    by_seed: dict[int, list[tuple[Case, dict[str, Any]]]],
) -> dict[OutageKey, dict[int, dict[str, Any]]]:
    """Every outage of every case, matched over the seeds by group, label and start time (a
    seed lacking one is left out of it), in the cases' order."""
    rows: dict[OutageKey, dict[int, dict[str, Any]]] = {}
    for seed in sorted(by_seed):
        for case, res in by_seed[seed]:
            for o in res["outages"]:
                rows.setdefault((case.group, case.label, o["start_s"], o["duration_s"]), {})[
                    seed
                ] = o
    return rows


def seed_spread_markdown(by_seed: dict[int, list[tuple[Case, dict[str, Any]]]]) -> list[str]:
    """Every case over several seeds: per outage and method the mean horizontal RMS and its
    range over the seeds [m], then how often the VDM beat coasting and dead reckoning."""
    seeds = sorted(by_seed)
    rows = outages_by_seed(by_seed)
    labels = " | ".join(METHOD_LABELS[c] for c in SPREAD_COLUMNS)
    lines = [
        f"## Seed spread (seeds {', '.join(map(str, seeds))})",
        "",
        "Horizontal RMS over the outage [m], mean (min-max) over the seeds: each seed flies the",
        "same mission with other turbulence, sensor noise and clock draws.",
        "",
        f"| group | case | outage | {labels} |",
        "|---|---|---|" + "---:|" * len(SPREAD_COLUMNS),
    ]
    wins_ins = wins_dr = n = 0
    for (group, label, start, dur), per_seed in rows.items():
        cells = []
        for name in SPREAD_COLUMNS:
            v = _seed_values(per_seed, name)
            cells.append(f"{np.mean(v):.0f} ({min(v):.0f}-{max(v):.0f})" if v else "-")
        lines.append(
            f"| {group} | {label} | {start / 60:.0f}+{dur / 60:.0f} min | "
            + " | ".join(cells)
            + " |"
        )
        for o in per_seed.values():
            vdm, ins, dr = _rms(o, "vdm"), _rms(o, "ins"), _rms(o, "dead_reckoning")
            if vdm is not None and ins is not None and dr is not None:
                n += 1
                wins_ins += vdm < ins
                wins_dr += vdm <= dr
    if n:
        lines += [
            "",
            f"VDM better than inertial coasting in {wins_ins} of {n} outages, no worse than "
            f"wind-relative dead reckoning in {wins_dr} of {n}.",
        ]
    return lines + [""]


def _mean(per_seed: dict[int, dict[str, Any]], name: str) -> float | None:
    v = _seed_values(per_seed, name)
    return float(np.mean(v)) if v else None


#: the NEES per degree of freedom an honest filter's horizontal position has over an outage
NEES_BAND = (0.3, 3.0)


def robust_target_lines(by_seed: dict[int, list[tuple[Case, dict[str, Any]]]]) -> list[str]:
    """The accuracy targets of the issue "A VDM estimator that never loses the aircraft"
    (section 4, and the NEES band of section 1) over every seed: met, or missed by how much.

    Ratios to coasting are of the RMS means over the seeds (the issue: "mean over seeds"); the
    dead-reckoning counts are over the paper-like outages of every seed (5 per seed: 12 of 15
    over three seeds is 80 %)."""
    rows = outages_by_seed(by_seed)
    lines: list[str] = []
    missed_full: list[str] = []
    n_full = 0
    dr_n = dr_ok = air_n = air_ok = air_div = 0
    nees_n = nees_ok = 0
    for (group, label, start, dur), per_seed in rows.items():
        tag = f"{label} {start / 60:.0f}+{dur / 60:.0f} min"
        vdm, ins, full = _mean(per_seed, "vdm"), _mean(per_seed, "ins"), _mean(per_seed, "vdm_full")
        if vdm is not None and ins is not None and ins > 0:
            need = 0.5 if dur >= 290 else 1.0
            r = vdm / ins
            lines.append(
                f"- {tag}: VDM / coasting = {r:.2f} over {len(per_seed)} seed(s) "
                f"(target <= {need:g}): {_verdict(r <= need)}"
            )
            if label == "wind 0":
                lines.append(f"- calm air {tag}: VDM / coasting = {r:.2f} (target < 0.3): "
                             f"{_verdict(r < 0.3)}")  # fmt: skip
        if vdm is not None and full is not None and abs(full - vdm) > 1e-9:
            n_full += 1
            if vdm > 1.1 * full:
                missed_full.append(f"{tag} {vdm / full - 1:+.0%}")
        for o in per_seed.values():
            m = o["methods"].get("vdm")
            if m is not None and m.get("nees_pos_h") is not None:
                nees_n += 1
                nees_ok += NEES_BAND[0] <= m["nees_pos_h"] <= NEES_BAND[1]
            if group != PAPER_GROUP:
                continue
            v, dr, air = _rms(o, "vdm"), _rms(o, "dead_reckoning"), _rms(o, "vdm_airspeed")
            if v is not None and dr is not None:
                dr_n += 1
                dr_ok += v <= dr
            if air is not None and dr is not None:
                air_n += 1
                air_ok += air < dr
                air_div += bool(o["methods"]["vdm_airspeed"].get("diverged"))
    if dr_n:
        need_n = int(np.ceil(0.8 * dr_n))
        lines.append(
            f"- paper-like outages: VDM no worse than wind-relative dead reckoning on {dr_ok} of "
            f"{dr_n} (target >= {need_n}): {_verdict(dr_ok >= need_n)}"
        )
    if air_n:
        lines.append(
            f"- paper-like outages: VDM + airspeed better than dead reckoning on {air_ok} of "
            f"{air_n}, diverged on {air_div} (target: all, none): "
            f"{_verdict(air_ok == air_n and air_div == 0)}"
        )
    if n_full:
        lines.append(
            f"- reduced state within 10 % of the full state on {n_full - len(missed_full)} of "
            f"{n_full} outages: {_verdict(not missed_full)}"
            + (f" ({'; '.join(missed_full)})" if missed_full else "")
        )
    if nees_n:
        lines.append(
            f"- VDM horizontal-position NEES per dof within {NEES_BAND[0]:g}-{NEES_BAND[1]:g} on "
            f"{nees_ok} of {nees_n} outage runs: {_verdict(nees_ok == nees_n)}"
        )
    return lines


PAPER_GROUP = "paper-like flights"
#: The paper-like flights (issue "Evaluation and reports" section 3).
PAPER_CASES = (
    Case("rtf14", "rtf14", notes="28 min, 5-min outages after 9 and 18 min (paper RTF_STIM14)"),
    Case("rtf15", "rtf15", notes="16 min, 8-min outage after 6 min (paper RTF_STIM15)"),
    Case("off13", "off13", notes="23 min, 2-min outage (paper OFF_STIM13)"),
    Case("delta", "delta", config="concordes", notes="delta wing, 2-min outage"),
)
_S = "sensitivity (base: rtf15)"
_FAST = ("--methods", "vdm,ins,dead_reckoning")
#: The sensitivity study, each a variation of ``rtf15``.
SENSITIVITY_CASES = (
    Case("coef error 30%", "rtf15", ("--coef-error", "0.3"), _FAST, group=_S),
    Case("coef error 100%", "rtf15", ("--coef-error", "1.0"), _FAST, group=_S),
    Case("wind 0", "rtf15", ("--wind-speed", "0", "--turbulence", "none"), _FAST, group=_S),
    Case("wind 5 light", "rtf15", ("--wind-speed", "5", "--turbulence", "light"), _FAST, group=_S),
    Case(
        "wind 5 moderate",
        "rtf15",
        ("--wind-speed", "5", "--turbulence", "moderate"),
        _FAST,
        group=_S,
    ),
    Case(
        "wind 10 light", "rtf15", ("--wind-speed", "10", "--turbulence", "light"), _FAST, group=_S
    ),
    Case(
        "wind 10 moderate",
        "rtf15",
        ("--wind-speed", "10", "--turbulence", "moderate"),
        _FAST,
        group=_S,
    ),
    Case("MEMS IMU", "rtf15", ("--imu", "mems"), _FAST, group=_S),
    Case("GNSS latency 300 ms", "rtf15", ("--gnss-latency-ms", "300:300"), _FAST, group=_S),
)
THIRD_PARTY_GROUP = "third-party flight dynamics (JSBSim)"
#: Flights of physics this project did not write (issue "Flights of physics we did not write"):
#: models that ship inside the ``jsbsim`` wheel, flown by our autopilot through our missions.
THIRD_PARTY_CASES = (
    Case(
        "JSBSim c172p",
        "rtf15",
        ("--duration", "900"),
        ("--methods", "vdm,vdm_airspeed,ins,dead_reckoning"),
        config="jsbsim_c172p",
        group=THIRD_PARTY_GROUP,
        notes="the jsbsim wheel's Cessna 172P flying the rtf15 mission for 900 s, navigated with "
        "the a-priori coefficients of configs/jsbsim_c172p.yaml (Aerosonde-derived)",
        jsbsim_model="c172p",
    ),
)


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("report", help="run the standard scenarios and write docs/results.md")
    p.add_argument("--work", default="out/report", help="folder for flights, solutions, plots")
    p.add_argument("--out", default="docs/results.md", help="markdown file to write")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--duration", type=float, default=None, help="shorten every flight (s)")
    p.add_argument("--only", nargs="*", default=None, help="case labels to run")
    p.add_argument("--no-sensitivity", action="store_true", help="no sensitivity study")
    p.add_argument(
        "--no-third-party", action="store_true", help="no JSBSim flights (needs the jsbsim extra)"
    )
    p.add_argument("--reuse", action="store_true", help="reuse evaluations already in --work")
    p.add_argument(
        "--assemble",
        action="store_true",
        help="run nothing: write the report from the evaluations already in --work (e.g. of "
        "runs split over processes), listing the case x seed left out",
    )
    p.add_argument(
        "--seeds",
        default="",
        help="extra seeds for every selected case (e.g. 1,2): the targets are then judged over "
        "all seeds and a seed-spread table is added (flights and solutions in WORK/seed<N>/)",
    )
    add_quiet_argument(p)
    p.set_defaults(func=run)


def select_cases(args: argparse.Namespace) -> tuple[list[Case], list[str]]:
    """The cases ``args`` selects, and notes on those left out and why."""
    cases = list(PAPER_CASES) + ([] if args.no_sensitivity else list(SENSITIVITY_CASES))
    notes: list[str] = []
    if not args.no_third_party:
        if jsbsim_aircraft_dir() is None:
            notes.append(
                f"- {THIRD_PARTY_GROUP}: not run, the `jsbsim` extra is not installed "
                "(`pip install -e '.[jsbsim]'`)"
            )
        else:
            cases += list(THIRD_PARTY_CASES)
    if args.only:
        cases = [c for c in cases if c.label in args.only]
    return cases, notes


def run(args: argparse.Namespace) -> int:
    cases, left_out = select_cases(args)
    for line in left_out:
        print(line)
    work = Path(args.work)
    extra = [int(v) for v in str(args.seeds).split(",") if v.strip()]
    by_seed: dict[int, list[tuple[Case, dict[str, Any]]]] = {}
    for seed in [args.seed, *extra]:
        folder = work if seed == args.seed else work / f"seed{seed}"
        by_seed[seed] = []
        missing = []
        for case in cases:
            if args.assemble:
                if (res := cached_result(case, folder)) is None:
                    missing.append(case.label)
                    continue
            else:
                print(f"== {case.label}" + ("" if seed == args.seed else f" (seed {seed})"))
                res = run_case(case, folder, seed, args.duration, args.reuse, args.quiet)
            by_seed[seed].append((case, res))
        if missing:
            left_out.append(f"- seed {seed}: not evaluated (`--assemble`): {', '.join(missing)}")
    results = by_seed[args.seed]
    command = "vdmnav report" + (f" --duration {args.duration}" if args.duration else "")
    command += f" --seeds {','.join(map(str, extra))}" if extra else ""
    command += " --assemble" if args.assemble else ""
    text = results_markdown(results, command, by_seed, left_out)
    if extra:
        text += "\n" + "\n".join(seed_spread_markdown(by_seed))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text + "\n")
    (work / "results.json").write_text(
        json.dumps([{"case": c.label, **r} for c, r in results], indent=2)
    )
    print(text)
    print(f"wrote {args.out}")
    return 0
