"""Mission building blocks: legs (rows of the ``L_*`` layout) in local North/East metres.

Heights are ellipsoidal [m], airspeeds [m/s]. Orbits with ``direction = +1`` turn clockwise seen
from above. A mission is a list of rows; the autopilot loops back to ``loop_leg`` after the last.
"""

from __future__ import annotations

import math

import numpy as np

from vdm_estimator.sim import layout as L  # noqa: N812

Row = list[float]


def _row(**kw: float) -> Row:
    r = [0.0] * L.NL
    for k, v in kw.items():
        r[getattr(L, "L_" + k.upper())] = float(v)
    return r


def line(n0: float, e0: float, n1: float, e1: float, h: float, V: float, exc: int = 0,
         amp: float = 0.0, period: float = 12.0) -> Row:  # fmt: skip
    """Fly the straight line (n0, e0) -> (n1, e1); ends past its end point."""
    return _row(type=L.LEG_LINE, n0=n0, e0=e0, n1=n1, e1=e1, h=h, v=V, exc=exc,
                exc_amp=amp, exc_period=period)  # fmt: skip


def orbit(cn: float, ce: float, R: float, direction: float, h: float, V: float,
          turns: float = 1.0, duration: float = 0.0, exc: int = 0, amp: float = 0.0,
          period: float = 12.0) -> Row:  # fmt: skip
    """Orbit centre (cn, ce), radius R [m]; ends after ``turns`` turns (or ``duration`` s)."""
    if R <= 0.0 or direction not in (-1.0, 1.0):
        raise ValueError(f"orbit: radius {R} must be > 0 and direction +/-1, got {direction}")
    return _row(type=L.LEG_ORBIT, n0=cn, e0=ce, r=R, dir=direction, h=h, v=V,
                sweep=2.0 * math.pi * turns if duration <= 0.0 else 0.0, dur=duration,
                exc=exc, exc_amp=amp, exc_period=period)  # fmt: skip


def figure_eight(cn: float, ce: float, R: float, h: float, V: float, loops: int = 1) -> list[Row]:
    """Two tangent orbits at (cn, ce), east one clockwise, west one counter-clockwise."""
    out: list[Row] = []
    for _ in range(loops):
        out.append(orbit(cn, ce + R, R, 1.0, h, V))
        out.append(orbit(cn, ce - R, R, -1.0, h, V))
    return out


def survey(cn: float, ce: float, length: float, spacing: float, n_lines: int, heading: float,
           h: float, V: float) -> list[Row]:  # fmt: skip
    """Back-and-forth survey lines of ``length`` [m], ``spacing`` [m] apart, along ``heading``."""
    ch, sh = math.cos(heading), math.sin(heading)
    out: list[Row] = []
    for i in range(n_lines):
        off = (i - (n_lines - 1) / 2.0) * spacing
        a = np.array([cn - 0.5 * length * ch - off * sh, ce - 0.5 * length * sh + off * ch])
        b = np.array([cn + 0.5 * length * ch - off * sh, ce + 0.5 * length * sh + off * ch])
        p, q = (a, b) if i % 2 == 0 else (b, a)
        out.append(line(p[0], p[1], q[0], q[1], h, V))
    return out


def standard_mission(h0: float, V: float, scale: float, excite: bool = True) -> list[Row]:
    """A mission cycle (about 12 min for the TP2 at ``scale`` 1): loiter, survey, figure-eights,
    climb, excitation manoeuvres, descent. Distances scale with ``scale``."""
    s = scale
    legs: list[Row] = [orbit(0.0, 250.0 * s, 250.0 * s, 1.0, h0, V)]
    legs += survey(900.0 * s, 0.0, 1000.0 * s, 160.0 * s, 6, 0.3, h0, V)
    legs += figure_eight(0.0, 0.0, 200.0 * s, h0, V, loops=2)
    legs.append(line(0.0, 0.0, -1200.0 * s, -600.0 * s, h0 + 80.0, V * 1.1))
    if excite:
        legs.append(line(-1200.0 * s, -600.0 * s, 0.0, -1400.0 * s, h0 + 80.0, V,
                         exc=L.EXC_DOUBLETS, amp=0.12, period=12.0))  # fmt: skip
    legs.append(orbit(-300.0 * s, -900.0 * s, 300.0 * s, -1.0, h0 - 20.0, V * 0.9, turns=1.5))
    if excite:
        legs.append(line(-300.0 * s, -1200.0 * s, 900.0 * s, -200.0 * s, h0, V,
                         exc=L.EXC_MULTISINE, amp=0.06))  # fmt: skip
        legs.append(orbit(300.0 * s, 300.0 * s, 350.0 * s, 1.0, h0 + 30.0, V, turns=1.0,
                          exc=L.EXC_THROTTLE, amp=0.15, period=20.0))  # fmt: skip
    return legs


def as_array(legs: list[Row]) -> np.ndarray:
    """Legs as a float64 array (n_legs, NL) for the compiled loop."""
    if not legs:
        raise ValueError("mission has no legs")
    return np.array(legs, dtype=np.float64)
