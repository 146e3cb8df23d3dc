"""``vdmnav identify FLIGHT --platform CONFIG [--window START:END] -o COEFFS.yaml``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from shared.progress import add_quiet_argument, command_progress
from vdm_estimator.identify.api import identify, load_identification_config, validated
from vdm_estimator.identify.preprocess import NAV_SOURCE_TEXT, NAV_SOURCES, IdentificationError


def parse_window(text: str | None) -> tuple[float, float] | None:
    """``START:END`` in seconds after the flight start (either side may be empty)."""
    if text is None:
        return None
    parts = text.split(":")
    if len(parts) != 2:
        raise IdentificationError(f"--window {text!r}: expected START:END in seconds")
    try:
        lo = float(parts[0]) if parts[0].strip() else float("-inf")
        hi = float(parts[1]) if parts[1].strip() else float("inf")
    except ValueError:
        raise IdentificationError(f"--window {text!r}: START and END must be numbers (s)") from None
    if not hi > lo:
        raise IdentificationError(f"--window {text!r}: END must be after START")
    return lo, hi


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register the ``identify`` subcommand."""
    p = subparsers.add_parser(
        "identify", help="identify a platform's aerodynamic coefficients from a flight with GNSS"
    )
    p.add_argument("flight", type=Path, help="flight log (.mcap)")
    p.add_argument("--platform", required=True, help="platform config (name or YAML path)")
    p.add_argument("--window", default=None, help="START:END seconds after flight start")
    p.add_argument("-o", "--output", type=Path, default=None, help="output YAML (coefficients:)")
    p.add_argument("--wind-segment", type=float, default=120.0, help="wind segment length [s]")
    p.add_argument("--min-duration", type=float, default=30.0, help="shortest window [s]")
    p.add_argument(
        "--actuators", choices=("commands", "reference"), default="commands",
        help="actuator states from the commands via eq. (5) (default) or the log's reference",
    )  # fmt: skip
    p.add_argument(
        "--no-nuisance", action="store_true",
        help="fit the VDM terms only (no offsets / cross terms the VDM lacks)",
    )  # fmt: skip
    p.add_argument(
        "--nav-source", choices=NAV_SOURCES, default=NAV_SOURCES[0],
        help="velocity/attitude source: GiiNav INS/GNSS over the log (default, as on any real "
        "flight) or the log's reference trajectory (simulator logs only)",
    )  # fmt: skip
    p.add_argument(
        "--air-data", choices=("accelerometer", "segment", "reference"), default="accelerometer",
        help="moment air data: gust-resolving wind from the force equation (default), the "
        "segment wind, or the log's reference wind (simulator logs)",
    )  # fmt: skip
    p.add_argument("--no-prior", action="store_true", help="ignore the config's a-priori values")
    p.add_argument(
        "--sigma-floor", type=float, default=0.2,
        help="identified sigma written >= this fraction of |value| (room for the filter to "
        "adapt; 0.2); a kept prior is written as it is",
    )  # fmt: skip
    p.add_argument(
        "--no-validate", action="store_true",
        help="write the identified coefficients without checking that they navigate better than "
        "the priors (by default the VDM flies outages inside the window with both: "
        "vdm_estimator/identify/validate.py)",
    )  # fmt: skip
    add_quiet_argument(p)
    p.set_defaults(func=run)


def nav_source_line(source: str, has_reference: bool) -> str:
    """The summary line naming the navigation source identification used."""
    line = f"navigation source: {source} ({NAV_SOURCE_TEXT[source]})"
    if source != "reference" and has_reference:
        line += "; the log's reference trajectory is not used (--nav-source reference)"
    return line


def run(args: argparse.Namespace) -> int:
    """Run identification; prints the report; writes the YAML section. 0 ok, 2 bad input."""
    from vdm_estimator.identify.flight import load_flight

    try:
        cfg = load_identification_config(args.platform)
        fi = load_flight(args.flight, args.nav_source, cfg, command_progress(args.quiet))
        print(nav_source_line(fi.nav_source, fi.has_reference), flush=True)
        res = identify(
            fi, cfg, parse_window(args.window), min_duration_s=args.min_duration,
            wind_segment_s=args.wind_segment, actuator_source=args.actuators,
            nuisance=not args.no_nuisance, use_prior=not args.no_prior,
            sigma_floor=args.sigma_floor, air=args.air_data,
        )  # fmt: skip
        if not args.no_validate:
            print("validating: navigating outages inside the window with the identified "
                  "coefficients and with the priors", flush=True)  # fmt: skip
            res = validated(res, args.flight, args.platform, cfg)
    except IdentificationError as exc:
        print(f"vdmnav identify: error: {exc}", file=sys.stderr)
        return 2
    print(res.report)
    if args.output is not None:
        args.output.write_text(
            f"# vdmnav identify {args.flight} --platform {args.platform} window "
            f"{res.window[0]:.1f}:{res.window[1]:.1f} s (navigation source: {fi.nav_source})\n"
            + res.yaml_text
        )
        print(f"wrote {args.output}")
    return 0
