"""Platform-independent aerodynamic pieces (VDMNav eq. (8), (9) and the air data below (15))."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import sympy as sp

from vdm_estimator.symbolic.program import EPS_V, Program, SafeAtan2


@dataclass(frozen=True)
class AirData:
    """Air-relative quantities (symbols bound in a program).

    V_b: air-relative velocity in body (3, 1) [m/s]; V: regularised airspeed [m/s]; V2 = |V_b|^2;
    alpha, beta [rad]; qbar [Pa]; wt: non-dimensional rates [wx~, wy~, wz~].
    """

    V_b: sp.Matrix
    V: sp.Expr
    V2: sp.Expr
    alpha: sp.Expr
    beta: sp.Expr
    qbar: sp.Expr
    wt: sp.Matrix


@dataclass(frozen=True)
class AeroOutput:
    """Wind-axis forces [F_x, F_y, F_z] (N, F_x = -drag, F_z = -lift) and body moments (N m)."""

    F_w: sp.Matrix
    M_b: sp.Matrix


#: Platform aerodynamics: (air data, actuator states, coefficients, params) -> forces/moments.
AeroModel = Callable[
    [AirData, Mapping[str, sp.Expr], Mapping[str, sp.Expr], Mapping[str, sp.Expr]], AeroOutput
]


def air_data(
    prog: Program,
    R_nb: sp.Matrix,
    v_n: sp.Matrix,
    w_n: sp.Matrix,
    omega_b: sp.Matrix,
    p: Mapping[str, sp.Expr],
) -> AirData:
    """V_b = R_nb^T (v_n - w_n), V, alpha = atan2(Vz, Vx), beta = asin(Vy / V), qbar, rates."""
    V_b = prog.add_vec("Vb", R_nb.T * (v_n - w_n))
    V2 = prog.add("V2", V_b[0] ** 2 + V_b[1] ** 2 + V_b[2] ** 2)
    V = prog.add("V", sp.sqrt(V2 + EPS_V**2))
    alpha = prog.add("alpha", SafeAtan2(V_b[2], V_b[0]))
    beta = prog.add("beta", sp.asin(V_b[1] / V))
    qbar = prog.add("qbar", p["rho"] * V2 / 2)
    inv2V = prog.add("inv2V", 1 / (2 * V))
    wt = prog.add_vec(
        "wt",
        [p["b"] * omega_b[0] * inv2V, p["c"] * omega_b[1] * inv2V, p["b"] * omega_b[2] * inv2V],
    )
    return AirData(V_b, V, V2, alpha, beta, qbar, wt)


def thrust(
    prog: Program, air: AirData, n: sp.Expr, coef: Mapping[str, sp.Expr], p: Mapping[str, sp.Expr]
) -> sp.Expr:
    """Eq. (9) F_T = rho n^2 D^4 (C_FT1 + C_FT2 J + C_FT3 J^2), J = V / (n D), n in rev/s.

    Expanded in n so that a stopped propeller (n = 0) is not a division by zero; the J^2 term
    uses the unregularised V^2 so that thrust vanishes at n = V = 0.
    """
    D = p["D"]
    return prog.add(
        "F_T",
        p["rho"]
        * D**2
        * (coef["C_FT1"] * n**2 * D**2 + coef["C_FT2"] * n * air.V * D + coef["C_FT3"] * air.V2),
    )


def wind_to_body(prog: Program, air: AirData, F_w: sp.Matrix) -> sp.Matrix:
    """Eq. (8): R_bw^T F_w with R_bw = R_beta R_alpha as printed."""
    ca, sa = sp.cos(air.alpha), sp.sin(air.alpha)
    cb, sb = sp.cos(air.beta), sp.sin(air.beta)
    R_beta = sp.Matrix([[cb, sb, 0], [-sb, cb, 0], [0, 0, 1]])
    R_alpha = sp.Matrix([[ca, 0, sa], [0, 1, 0], [-sa, 0, ca]])
    trig = {e: prog.add(n, e) for n, e in (("ca", ca), ("sa", sa), ("cb", cb), ("sb", sb))}
    R_bw = (R_beta * R_alpha).subs(trig)
    return prog.add_vec("Fwb", R_bw.T * F_w)
