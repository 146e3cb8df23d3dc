"""``vdmnav config-check CONFIG...``: validate platform configurations."""

from __future__ import annotations

import argparse

from vdm_estimator.config import ConfigError, load_platform_config


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("config-check", help="validate platform configuration files")
    p.add_argument("configs", nargs="+", help="platform names (tp2, concordes) or YAML paths")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    rc = 0
    for name in args.configs:
        try:
            cfg = load_platform_config(name)
        except ConfigError as exc:
            print(f"error: {exc}")
            rc = 1
            continue
        print(
            f"{cfg.path}: {cfg.name} ({cfg.kind}), {len(cfg.coefficients)} coefficients, "
            f"actuators {', '.join(a.name for a in cfg.actuators)}: ok"
        )
    return rc
