"""Our normalised commands on a JSBSim model's FCS, with the signs of docs/conventions.md.

A model's ``fcs/*-cmd-norm`` sign conventions are its author's; at set-up :func:`detect_signs`
moves each surface command both ways with the 6-DoF state held (JSBSim integrators off, FCS and
engine still running) and reads the angular acceleration, so that in our terms a positive
aileron rolls right (``C_Mx_da > 0``), a positive elevator pitches down (``C_My_de < 0``), a
positive rudder yaws left (``C_Mz_dr < 0``) and a positive left elevon rolls right and pitches
down. The deflections read back get the sign that makes them grow with our command.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from vdm_estimator.sim.jsbsim_config import JsbsimAircraft
from vdm_estimator.sim.jsbsim_frames import FROZEN, INTEGRATORS, RECT_EULER

#: per surface: (angular acceleration property, expected sign of its response to +command)
RESPONSE: dict[str, tuple[str, float]] = {
    "aileron": ("accelerations/pdot-rad_sec2", 1.0),
    "elevator": ("accelerations/qdot-rad_sec2", -1.0),
    "rudder": ("accelerations/rdot-rad_sec2", -1.0),
    "elevon_left": ("accelerations/qdot-rad_sec2", -1.0),
    "elevon_right": ("accelerations/qdot-rad_sec2", -1.0),
}
PROBE = 0.3  # command amplitude of the sign probe
PROBE_S = 0.5  # held-state time per probe [s]


class ControlSignError(RuntimeError):
    """A command has no measurable effect, or the elevons are swapped."""


@dataclass(frozen=True)
class Controls:
    """Writes our command vector ``u`` (4,) to the model. ``cmd_sign[j]``: factor from our
    surface command j to the model's; ``defl_sign[j]``: factor on the deflection read back."""

    aircraft: JsbsimAircraft
    cmd_sign: np.ndarray
    defl_sign: np.ndarray

    def apply(self, fdm: Any, u: np.ndarray) -> None:
        """Write ``u`` = [throttle, surfaces...] (docs/conventions.md) to the FCS."""
        ac = self.aircraft
        thr = float(min(max(u[0], 0.0), 1.0))
        for p in ac.commands["throttle"]:
            fdm[p] = thr
        for j, s in enumerate(ac.surfaces):
            v = float(min(max(u[1 + j], -1.0), 1.0)) * float(self.cmd_sign[j])
            for p in ac.commands[s]:
                fdm[p] = v


def set_integrators(fdm: Any, frozen: bool) -> None:
    """Hold the 6-DoF state (``frozen``) or integrate it with rectangular Euler."""
    for p in INTEGRATORS:
        fdm[p] = FROZEN if frozen else RECT_EULER


def _respond(
    fdm: Any, ac: JsbsimAircraft, surface: str, value: float, dt: float
) -> tuple[float, float]:
    for s in ac.surfaces:
        for p in ac.commands[s]:
            fdm[p] = value if s == surface else 0.0
    for _ in range(max(1, int(PROBE_S / dt))):
        fdm.run()
    defl = sum(w * fdm[p] for p, w in ac.deflections[surface])
    return float(fdm[RESPONSE[surface][0]]), float(defl)


def detect_signs(fdm: Any, ac: JsbsimAircraft, dt: float) -> Controls:
    """Probe each surface at the current (initialised) state with the state held; the FDM is
    left frozen with zero surface commands."""
    set_integrators(fdm, frozen=True)
    cmd, defl = np.ones(len(ac.surfaces)), np.ones(len(ac.surfaces))
    for j, s in enumerate(ac.surfaces):
        a_p, d_p = _respond(fdm, ac, s, PROBE, dt)
        a_m, d_m = _respond(fdm, ac, s, -PROBE, dt)
        if abs(a_p - a_m) < 1e-4 or abs(d_p - d_m) < 1e-6:
            raise ControlSignError(
                f"{ac.source}: command {s} ({', '.join(ac.commands[s])}) moves "
                f"{RESPONSE[s][0]} by {a_p - a_m:.2e} and the deflection by {d_p - d_m:.2e}: "
                "wrong property names?"
            )
        cmd[j] = RESPONSE[s][1] * np.sign(a_p - a_m)
        defl[j] = np.sign(d_p - d_m) * cmd[j]
    if ac.kind == "delta":
        _check_elevon_sides(fdm, ac, cmd, dt)
    _respond(fdm, ac, ac.surfaces[0], 0.0, dt)
    return Controls(ac, cmd, defl)


def _check_elevon_sides(fdm: Any, ac: JsbsimAircraft, cmd: np.ndarray, dt: float) -> None:
    """A positive left elevon (our sign) must roll right; else left and right are swapped."""
    rolls = []
    for v in (PROBE, -PROBE):
        for p in ac.commands["elevon_left"]:
            fdm[p] = v * float(cmd[0])
        for p in ac.commands["elevon_right"]:
            fdm[p] = 0.0
        for _ in range(max(1, int(PROBE_S / dt))):
            fdm.run()
        rolls.append(float(fdm["accelerations/pdot-rad_sec2"]))
    if rolls[0] - rolls[1] <= 0.0:
        raise ControlSignError(
            f"{ac.source}: a positive left elevon rolls left: commands.elevon_left and "
            "elevon_right look swapped"
        )
