"""Helpers for the symbolic/generated-model tests: parameters and envelope states."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from shared.rotations import quat_from_euler
from vdm_estimator.layout import Model

Arr = npt.NDArray[np.float64]

MODELS = [("tp2", "full"), ("tp2", "reduced"), ("concordes", "full"), ("concordes", "reduced")]

#: Aerosonde-like set (PARAMETERS.md), mapped onto the TP2 coefficients.
AEROSONDE = {
    "C_FT1": 0.09357, "C_FT2": -0.06044, "C_FT3": -0.1079, "C_Fx1": -0.0424,
    "C_Fx_alpha": 0.098, "C_Fx_alpha2": 5.63, "C_Fx_beta2": 0.0, "C_Fy1": -0.98,
    "C_Fz1": -0.23, "C_Fz_alpha": -5.652, "C_Mx_da": 0.17, "C_Mx_beta": -0.13,
    "C_Mx_wx": -0.51, "C_Mx_wz": 0.25, "C_My1": 0.0135, "C_My_de": -0.99, "C_My_wy": -38.21,
    "C_My_alpha": -2.74, "C_Mz_dr": -0.069, "C_Mz_wz": -0.095, "C_Mz_beta": 0.073,
}  # fmt: skip
#: Zagi-like delta-wing set (PARAMETERS.md), mapped onto the ConcordeS coefficients.
ZAGI = {
    "C_FT1": 0.09357, "C_FT2": -0.06044, "C_FT3": -0.1079, "C_Fx0": -0.01631,
    "C_Fx_alpha2": 3.51, "C_Fy0": 0.001, "C_Fy_beta": -0.07359, "C_Fz0": -0.09167,
    "C_Fz_alpha": -3.518, "C_Mx0": 0.001, "C_Mx_da": 0.1682, "C_My0": -0.02338,
    "C_My_de": -0.3254, "C_Mz_beta": -0.0004,
}  # fmt: skip
BASE = {
    "m": 11.0, "Ixx": 0.8244, "Iyy": 1.135, "Izz": 1.759, "Ixy": 0.0, "Ixz": 0.1204, "Iyz": 0.0,
    "S": 0.55, "b": 2.8956, "c": 0.18994, "D": 0.508, "rho": 1.225,
    "r_bI_x": 0.1, "r_bI_y": -0.02, "r_bI_z": 0.05, "r_bG_x": -0.3, "r_bG_y": 0.1,
    "r_bG_z": -0.2,
}  # fmt: skip


def coefficients(model: Model) -> dict[str, float]:
    """The coefficient set of a model's platform."""
    return AEROSONDE if "C_Fx1" in model.coef_names else ZAGI


def params(model: Model, base: dict[str, float] | None = None) -> Arr:
    """Parameter vector p for ``model`` (reduced layouts get the coefficients appended)."""
    vals = dict(BASE if base is None else base)
    vals |= coefficients(model)
    for a in model.act_names:
        vals |= {f"tau_{a}": 0.08 if a == "n" else 0.04, f"gain_{a}": 150.0 if a == "n" else 0.4,
                 f"offset_{a}": 0.0 if a == "n" else 0.01}  # fmt: skip
    return np.array([vals[n] for n in model.p_names], dtype=float)


def envelope_state(model: Model, rng: np.random.Generator) -> tuple[Arr, Arr]:
    """Random (x, u) in the flight envelope: airspeed 12-35 m/s, |alpha|,|beta| <= 15 deg."""
    lay = model.layout
    x = np.zeros(lay.n_x)
    x[lay.sx("pos")] = [rng.uniform(-1.2, 1.2), rng.uniform(-3, 3), rng.uniform(0, 2000)]
    roll, pitch, yaw = rng.uniform(-1.05, 1.05), rng.uniform(-0.4, 0.4), rng.uniform(-3, 3)
    q = quat_from_euler(roll, pitch, yaw)
    x[lay.sx("quat")] = q
    Va = rng.uniform(12, 35)
    al, be = np.radians(rng.uniform(-15, 15)), np.radians(rng.uniform(-15, 15))
    V_b = Va * np.array([math.cos(al) * math.cos(be), math.sin(be), math.sin(al) * math.cos(be)])
    from shared.rotations import quat_to_dcm

    wind = rng.uniform(-6, 6, 3)
    x[lay.sx("wind")] = wind
    x[lay.sx("vel")] = quat_to_dcm(q) @ V_b + wind
    x[lay.sx("omega")] = rng.uniform(-0.5, 0.5, 3)
    if "coef" in lay.state_blocks:
        c = coefficients(model)
        x[lay.sx("coef")] = [c[n] * rng.uniform(0.7, 1.3) for n in model.coef_names]
    acts = rng.uniform(-0.3, 0.3, len(model.act_names))
    acts[0] = rng.uniform(60, 140)
    x[lay.sx("act")] = acts
    x[lay.sx("bias_f")] = rng.normal(0, 0.05, 3)
    x[lay.sx("bias_w")] = rng.normal(0, 0.01, 3)
    u = rng.uniform(-0.5, 0.5, len(model.u_names))
    u[0] = rng.uniform(0.2, 1.0)
    return x, u
