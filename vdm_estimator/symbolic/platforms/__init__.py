"""Platform aerodynamic models, one module per airframe (VDMNav eq. (9)-(15), (21)-(26))."""

from __future__ import annotations

from dataclasses import dataclass

from vdm_estimator.symbolic.aero import AeroModel


@dataclass(frozen=True)
class PlatformSpec:
    """What a platform declares: coefficient names (state/parameter order), actuators, commands.

    ``actuators[i]`` is driven by ``commands[i]`` through eq. (5).
    """

    name: str
    coefficients: tuple[str, ...]
    actuators: tuple[str, ...]
    commands: tuple[str, ...]
    aero: AeroModel


def get_platform(name: str) -> PlatformSpec:
    """Platform spec by name: ``"tp2"`` or ``"concordes"``."""
    from vdm_estimator.symbolic.platforms import concordes, tp2

    specs = {"tp2": tp2.SPEC, "concordes": concordes.SPEC}
    if name not in specs:
        raise ValueError(f"get_platform: unknown platform {name!r}; known: {sorted(specs)}")
    return specs[name]
