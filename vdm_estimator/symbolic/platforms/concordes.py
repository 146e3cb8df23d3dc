"""ConcordeS, delta wing with elevons: VDMNav eq. (21)-(26), actuators [n, dL, dR].

delta_a = (dL - dR) / 2, delta_e = (dL + dR) / 2. Thrust is eq. (9), shared with TP2.
"""

from __future__ import annotations

from collections.abc import Mapping

import sympy as sp

from vdm_estimator.symbolic.aero import AeroOutput, AirData
from vdm_estimator.symbolic.platforms import PlatformSpec

COEFFICIENTS = (
    "C_FT1", "C_FT2", "C_FT3", "C_Fx0", "C_Fx_alpha2", "C_Fy0", "C_Fy_beta", "C_Fz0",
    "C_Fz_alpha", "C_Mx0", "C_Mx_da", "C_My0", "C_My_de", "C_Mz_beta",
)  # fmt: skip
ACTUATORS = ("n", "dL", "dR")
COMMANDS = ("throttle", "elevon_left", "elevon_right")


def aero(
    air: AirData, a: Mapping[str, sp.Expr], C: Mapping[str, sp.Expr], p: Mapping[str, sp.Expr]
) -> AeroOutput:
    """Wind-axis forces eq. (21)-(23) and body moments eq. (24)-(26)."""
    al, be = air.alpha, air.beta
    qS = air.qbar * p["S"]
    d_a = (a["dL"] - a["dR"]) / 2
    d_e = (a["dL"] + a["dR"]) / 2
    F_w = sp.Matrix(
        [
            qS * (C["C_Fx0"] + C["C_Fx_alpha2"] * al**2),
            qS * (C["C_Fy0"] + C["C_Fy_beta"] * be),
            qS * (C["C_Fz0"] + C["C_Fz_alpha"] * al),
        ]
    )
    M_b = sp.Matrix(
        [
            qS * p["b"] * (C["C_Mx0"] + C["C_Mx_da"] * d_a),
            qS * p["c"] * (C["C_My0"] + C["C_My_de"] * d_e),
            qS * p["b"] * C["C_Mz_beta"] * be,
        ]
    )
    return AeroOutput(F_w, M_b)


SPEC = PlatformSpec("concordes", COEFFICIENTS, ACTUATORS, COMMANDS, aero)
