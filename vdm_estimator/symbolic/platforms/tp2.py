"""TP2, conventional fixed wing: VDMNav eq. (10)-(15); 21 coefficients, actuators n, da, de, dr."""

from __future__ import annotations

from collections.abc import Mapping

import sympy as sp

from vdm_estimator.symbolic.aero import AeroOutput, AirData
from vdm_estimator.symbolic.platforms import PlatformSpec

COEFFICIENTS = (
    "C_FT1", "C_FT2", "C_FT3", "C_Fx1", "C_Fx_alpha", "C_Fx_alpha2", "C_Fx_beta2", "C_Fy1",
    "C_Fz1", "C_Fz_alpha", "C_Mx_da", "C_Mx_beta", "C_Mx_wx", "C_Mx_wz", "C_My1", "C_My_de",
    "C_My_wy", "C_My_alpha", "C_Mz_dr", "C_Mz_wz", "C_Mz_beta",
)  # fmt: skip
ACTUATORS = ("n", "da", "de", "dr")
COMMANDS = ("throttle", "aileron", "elevator", "rudder")


def aero(
    air: AirData, a: Mapping[str, sp.Expr], C: Mapping[str, sp.Expr], p: Mapping[str, sp.Expr]
) -> AeroOutput:
    """Wind-axis forces eq. (10)-(12) and body moments eq. (13)-(15)."""
    al, be, wt = air.alpha, air.beta, air.wt
    qS = air.qbar * p["S"]
    F_w = sp.Matrix(
        [
            qS * (C["C_Fx1"] + C["C_Fx_alpha"] * al + C["C_Fx_alpha2"] * al**2
                  + C["C_Fx_beta2"] * be**2),
            qS * C["C_Fy1"] * be,
            qS * (C["C_Fz1"] + C["C_Fz_alpha"] * al),
        ]
    )  # fmt: skip
    M_b = sp.Matrix(
        [
            qS * p["b"] * (C["C_Mx_da"] * a["da"] + C["C_Mx_beta"] * be + C["C_Mx_wx"] * wt[0]
                           + C["C_Mx_wz"] * wt[2]),
            qS * p["c"] * (C["C_My1"] + C["C_My_de"] * a["de"] + C["C_My_wy"] * wt[1]
                           + C["C_My_alpha"] * al),
            qS * p["b"] * (C["C_Mz_dr"] * a["dr"] + C["C_Mz_wz"] * wt[2] + C["C_Mz_beta"] * be),
        ]
    )  # fmt: skip
    return AeroOutput(F_w, M_b)


SPEC = PlatformSpec("tp2", COEFFICIENTS, ACTUATORS, COMMANDS, aero)
