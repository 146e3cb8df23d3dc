"""Does a platform configuration fit the generated VDM model of its kind?

``platform.kind`` picks the generated model (``PlatformConfig.model``: ``tp2`` for
``conventional``, ``concordes`` for ``delta``); whatever ``platform.name`` says, the config's
actuators must be the model's (names and commands, in order: eq. (5) is applied by position)
and its coefficients exactly the model's ``COEF_NAMES`` (a missing one has no prior, an extra
one would be silently unused). :func:`check_model` is what ``vdmnav config-check`` runs and what
``navigate`` and the VDM service run before they start, so a config that would fail in the
filter fails at load, naming the keys.
"""

from __future__ import annotations

import importlib

from vdm_estimator.config import ConfigError, PlatformConfig


def model_names(model: str) -> tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...]]:
    """``(COEF_NAMES, ACT_NAMES, commands)`` of generated model ``model`` (full layout);
    commands without the ``u_`` prefix of ``U_NAMES``."""
    mod = importlib.import_module(f"vdm_estimator.generated.{model}_full")
    cmds = tuple(str(u).removeprefix("u_") for u in mod.U_NAMES)
    return tuple(mod.COEF_NAMES), tuple(mod.ACT_NAMES), cmds


def model_problems(cfg: PlatformConfig) -> list[str]:
    """Every mismatch between ``cfg`` and its kind's generated model (empty: it fits)."""
    coefs, acts, cmds = model_names(cfg.model)
    where = f"platform.kind {cfg.kind!r} (generated model {cfg.model!r})"
    out: list[str] = []
    if len(cfg.actuators) != len(acts):
        out.append(
            f"actuators: {len(cfg.actuators)} given, {where} has {len(acts)}: "
            f"{', '.join(f'{a} ({c})' for a, c in zip(acts, cmds, strict=True))}"
        )
    else:
        for i, (a, name, cmd) in enumerate(zip(cfg.actuators, acts, cmds, strict=True)):
            if a.name != name:
                out.append(f"actuators[{i}].name: {a.name!r}, {where} expects {name!r}")
            if a.command != cmd:
                out.append(f"actuators[{i}].command: {a.command!r}, {where} expects {cmd!r}")
    have = set(cfg.coefficient_names)
    missing = [c for c in coefs if c not in have]
    extra = [c for c in cfg.coefficient_names if c not in set(coefs)]
    if missing:
        out.append(f"coefficients: missing {missing} of {where}")
    if extra:
        out.append(f"coefficients: {extra} are not coefficients of {where} (known: {list(coefs)})")
    return out


def check_model(cfg: PlatformConfig) -> PlatformConfig:
    """``cfg`` when it fits its kind's generated model, else ConfigError listing every problem."""
    problems = model_problems(cfg)
    if problems:
        raise ConfigError(f"{cfg.path}: " + "; ".join(problems))
    return cfg
