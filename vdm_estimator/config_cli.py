"""``vdmnav config-check CONFIG...``: validate platform configurations."""

from __future__ import annotations

import argparse
import sys

from vdm_estimator.config import ConfigError, load_platform_config
from vdm_estimator.config_model import check_model


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("config-check", help="validate platform configuration files")
    p.add_argument("configs", nargs="+", help="platform names (tp2, concordes) or YAML paths")
    p.epilog = (
        "Checks every key (unknown keys and units are errors), and that the actuators and "
        "coefficients fit the generated model of platform.kind, as navigate needs."
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    rc = 0
    for name in args.configs:
        try:
            cfg = check_model(load_platform_config(name))
        except ConfigError as exc:
            print(f"error: {exc}", file=sys.stderr)
            rc = 1
            continue
        prior = "" if cfg.coefficients_source == "config" else f" (generic {cfg.kind} priors)"
        print(
            f"{cfg.path}: {cfg.name} (kind {cfg.kind}, model {cfg.model}), "
            f"{len(cfg.coefficients)} coefficients{prior}, "
            f"actuators {', '.join(a.name for a in cfg.actuators)}: ok"
        )
    return rc
