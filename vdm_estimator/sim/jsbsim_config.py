"""How we fly a JSBSim model: ``configs/sim/jsbsim/<model>.yaml`` -> :class:`JsbsimAircraft`.

The aircraft's own files (``DIR/<model>/<model>.xml`` and its engines) are JSBSim's and stay
outside the repository; this YAML holds only our side: cruise point, the mapping of our
normalised commands (docs/conventions.md) to the model's FCS properties, where its deflections
and propeller speed are read, lever arms and our autopilot's gains. Errors name file and key.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vdm_estimator.sim import layout as L  # noqa: N812
from vdm_estimator.sim.config import CONFIG_DIR, SimConfigError, load_yaml, need, num, vec

JSBSIM_CONFIG_DIR = CONFIG_DIR / "jsbsim"
#: our command names per platform kind, in the order of ``u[1:]``
SURFACES: dict[str, tuple[str, ...]] = {
    "conventional": ("aileron", "elevator", "rudder"),
    "delta": ("elevon_left", "elevon_right"),
}


@dataclass(frozen=True)
class JsbsimAircraft:
    """A JSBSim model and how we fly it. ``commands[name]``: FCS properties our command ``name``
    (``throttle`` or a surface of :data:`SURFACES`) is written to; ``deflections[name]``:
    (property, weight) pairs summed into that actuator's deflection [rad]."""

    model: str
    kind: str
    platform_config: str
    airspeed: float
    height_agl: float
    mission_scale: float
    settle_s: float
    commands: dict[str, tuple[str, ...]]
    deflections: dict[str, tuple[tuple[str, float], ...]]
    propeller_rpm: str
    start_properties: dict[str, float]
    r_bI: np.ndarray
    r_bG: np.ndarray
    r_bP: np.ndarray
    gains: dict[str, float]
    source: str

    @property
    def surfaces(self) -> tuple[str, ...]:
        """Our surface command names, in the order of ``u[1:]``."""
        return SURFACES[self.kind]


def config_path(model: str, path: Path | None = None) -> Path:
    """``path`` or ``configs/sim/jsbsim/<model>.yaml``; the error lists the shipped ones."""
    p = JSBSIM_CONFIG_DIR / f"{model}.yaml" if path is None else path
    if not p.exists():
        known = ", ".join(sorted(f.stem for f in JSBSIM_CONFIG_DIR.glob("*.yaml")))
        raise SimConfigError(
            f"{p}: no JSBSim flight config for model {model!r} (shipped: {known}); write one "
            "as docs/simulator.md says and pass it with --jsbsim-config"
        )
    return p


def _props(v: Any, where: str) -> tuple[str, ...]:
    if isinstance(v, str):
        v = [v]
    if not isinstance(v, list) or not v or not all(isinstance(s, str) and s for s in v):
        raise SimConfigError(f"{where}: expected a property name or a list of them, got {v!r}")
    return tuple(v)


def load_jsbsim_aircraft(model: str, path: Path | None = None) -> JsbsimAircraft:
    """Load and check the flight config of JSBSim model ``model``."""
    p = config_path(model, path)
    d = load_yaml(p)
    w = str(p)
    kind = need(d, "kind", w)
    if kind not in SURFACES:
        raise SimConfigError(f"{w}.kind: expected one of {', '.join(SURFACES)}, got {kind!r}")
    cmd_d = need(d, "commands", w)
    defl_d = need(d, "deflections", w)
    thr = need(cmd_d, "throttle", f"{w}.commands")
    commands = {"throttle": _props(thr, f"{w}.commands.throttle")}
    deflections: dict[str, tuple[tuple[str, float], ...]] = {}
    for s in SURFACES[kind]:
        commands[s] = _props(need(cmd_d, s, f"{w}.commands"), f"{w}.commands.{s}")
        terms = need(defl_d, s, f"{w}.deflections")
        if not isinstance(terms, dict) or not terms:
            raise SimConfigError(f"{w}.deflections.{s}: expected {{property: weight, ...}}")
        deflections[s] = tuple((str(k), num(terms, k, f"{w}.deflections.{s}")) for k in terms)
    extra = set(cmd_d) - set(commands)
    if extra:
        raise SimConfigError(f"{w}.commands: unknown command(s) {sorted(extra)} for kind {kind!r}")
    start = d.get("start_properties", {}) or {}
    if not isinstance(start, dict):
        raise SimConfigError(f"{w}.start_properties: expected a mapping")
    cr = need(d, "cruise", w)
    la = need(d, "lever_arms", w)
    ap = need(d, "autopilot", w)
    gains = {str(k): num(ap, k, f"{w}.autopilot") for k in ap}
    for k in L.AP_NAMES[L.A_K_CHI :]:
        if k != "loop_leg" and k not in gains:
            raise SimConfigError(f"{w}.autopilot: missing key {k!r}")
    rpm = need(d, "propeller_rpm", w)
    if not isinstance(rpm, str):
        raise SimConfigError(f"{w}.propeller_rpm: expected a property name, got {rpm!r}")
    return JsbsimAircraft(
        model=str(need(d, "model", w)),
        kind=kind,
        platform_config=str(need(d, "platform_config", w)),
        airspeed=num(cr, "airspeed", f"{w}.cruise", 3.0, 150.0),
        height_agl=num(cr, "height_agl", f"{w}.cruise", 10.0, 5000.0),
        mission_scale=num(d, "mission_scale", w, 0.05, 50.0),
        settle_s=num(d, "settle_s", w, 0.0, 600.0),
        commands=commands,
        deflections=deflections,
        propeller_rpm=rpm,
        start_properties={str(k): num(start, k, f"{w}.start_properties") for k in start},
        r_bI=vec(la, "r_bI", f"{w}.lever_arms"),
        r_bG=vec(la, "r_bG", f"{w}.lever_arms"),
        r_bP=vec(la, "r_bP", f"{w}.lever_arms"),
        gains=gains,
        source=w,
    )
