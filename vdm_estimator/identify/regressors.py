"""Linear-in-the-coefficients regressors of the VDM force and moment models.

Every model equation of VDMNav, eq. (9)-(15) (conventional, TP2) and eq. (9), (21)-(26) (delta
wing, ConcordeS), is linear in its coefficients once the air data (alpha, beta, V), the rates and
the actuator states are known.  The builders here return, per equation group, a design matrix
``A`` such that ``A @ theta`` is the modelled body force [N] or moment [N m].

Groups
------
``force``: ``m f_b = [F_T, 0, 0] + R_bw^T F_w`` (eq. (8)); rows are stacked per sample as
    ``[x_0, y_0, z_0, x_1, ...]`` (shape ``(3 N, n_force)``), so the thrust and the wind-axis
    coefficients are fitted jointly in body axes.
``Mx``, ``My``, ``Mz``: eq. (13)-(15) / (24)-(26), shape ``(N, n_axis)`` each.

Conventions (docs/conventions.md): ``alpha = atan2(V_z, V_x)``, ``beta = asin(V_y / V)``,
``q_bar = rho V^2 / 2``, ``J = V / (n D)`` with ``n`` in rev/s, non-dimensional rates
``b w_x / (2V)``, ``c w_y / (2V)``, ``b w_z / (2V)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

Arr = npt.NDArray[np.float64]

GROUPS: tuple[str, ...] = ("force", "Mx", "My", "Mz")

TP2_NAMES: dict[str, tuple[str, ...]] = {
    "force": ("C_FT1", "C_FT2", "C_FT3", "C_Fx1", "C_Fx_alpha", "C_Fx_alpha2", "C_Fx_beta2",
              "C_Fy1", "C_Fz1", "C_Fz_alpha"),
    "Mx": ("C_Mx_da", "C_Mx_beta", "C_Mx_wx", "C_Mx_wz"),
    "My": ("C_My1", "C_My_de", "C_My_wy", "C_My_alpha"),
    "Mz": ("C_Mz_dr", "C_Mz_wz", "C_Mz_beta"),
}  # fmt: skip

DELTA_NAMES: dict[str, tuple[str, ...]] = {
    "force": ("C_FT1", "C_FT2", "C_FT3", "C_Fx0", "C_Fx_alpha2", "C_Fy0", "C_Fy_beta",
              "C_Fz0", "C_Fz_alpha"),
    "Mx": ("C_Mx0", "C_Mx_da"),
    "My": ("C_My0", "C_My_de"),
    "Mz": ("C_Mz_beta",),
}  # fmt: skip


@dataclass(frozen=True)
class Geometry:
    """Reference geometry: wing surface ``S`` [m^2], span ``b`` [m], chord ``c`` [m], propeller
    diameter ``D`` [m], air density ``rho`` [kg/m^3]."""

    S: float
    b: float
    c: float
    D: float
    rho: float


@dataclass(frozen=True)
class AirData:
    """Per-sample air data derived from ``V_b`` (shape ``(N, 3)``, m/s)."""

    V_b: Arr
    V: Arr
    alpha: Arr
    beta: Arr
    qbar: Arr


def air_data(V_b: Arr, rho: float) -> AirData:
    """Airspeed, angle of attack, sideslip and dynamic pressure of eq. (8)-(15).

    Parameters
    ----------
    V_b : (N, 3) air-relative velocity in body axes [m/s].
    rho : air density [kg/m^3].
    """
    V = np.sqrt(np.sum(V_b * V_b, axis=1) + 1e-6)
    alpha = np.arctan2(V_b[:, 2], V_b[:, 0])
    beta = np.arcsin(np.clip(V_b[:, 1] / V, -1.0, 1.0))
    return AirData(V_b, V, alpha, beta, 0.5 * rho * V * V)


def wind_to_body(alpha: Arr, beta: Arr) -> Arr:
    """``R_bw^T`` of eq. (8), shape ``(N, 3, 3)``: body vector = ``R_bw^T @ wind-axis vector``."""
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    R = np.zeros((alpha.size, 3, 3))
    # R_bw = R_beta R_alpha as printed; rows of R_bw^T = columns of R_bw.
    R[:, 0, 0], R[:, 0, 1], R[:, 0, 2] = ca * cb, -ca * sb, -sa
    R[:, 1, 0], R[:, 1, 1], R[:, 1, 2] = sb, cb, 0.0
    R[:, 2, 0], R[:, 2, 1], R[:, 2, 2] = sa * cb, -sa * sb, ca
    return R


def thrust_columns(ad: AirData, n: Arr, g: Geometry) -> Arr:
    """Eq. (9) columns, shape ``(N, 3)``: ``rho n^2 D^4 [1, J, J^2]`` written without dividing
    by ``n`` (``rho D^2 [D^2 n^2, D V n, V^2]``) so that ``n = 0`` is harmless."""
    k = g.rho * g.D**2
    return np.stack([k * g.D**2 * n * n, k * g.D * ad.V * n, k * ad.V * ad.V], axis=1)


def _force_matrix(ad: AirData, thrust: Arr, wind_cols: list[tuple[int, Arr]], g: Geometry) -> Arr:
    """Stack thrust (body x) and wind-axis columns ``(axis, q_bar S * regressor)`` into the
    ``(3N, k)`` body-force design matrix of eq. (8)."""
    N = ad.V.size
    R = wind_to_body(ad.alpha, ad.beta)
    A = np.zeros((N, 3, thrust.shape[1] + len(wind_cols)))
    A[:, 0, : thrust.shape[1]] = thrust
    for j, (axis, col) in enumerate(wind_cols):
        A[:, :, thrust.shape[1] + j] = R[:, :, axis] * (ad.qbar * g.S * col)[:, None]
    return A.reshape(3 * N, -1)


def _rates(omega: Arr, ad: AirData, g: Geometry) -> tuple[Arr, Arr, Arr]:
    inv2V = 0.5 / ad.V
    return g.b * omega[:, 0] * inv2V, g.c * omega[:, 1] * inv2V, g.b * omega[:, 2] * inv2V


def tp2_regressors(ad: AirData, omega: Arr, act: Arr, g: Geometry) -> dict[str, Arr]:
    """Design matrices of the conventional VDM, eq. (8)-(15) (columns in ``TP2_NAMES`` order).

    Parameters
    ----------
    ad : air data of N samples.
    omega : (N, 3) body rates [rad/s].
    act : (N, 4) actuator states ``[n rev/s, delta_a, delta_e, delta_r rad]``.
    """
    one = np.ones_like(ad.V)
    a, bt = ad.alpha, ad.beta
    wx, wy, wz = _rates(omega, ad, g)
    wind = [(0, one), (0, a), (0, a * a), (0, bt * bt), (1, bt), (2, one), (2, a)]
    qsb, qsc = ad.qbar * g.S * g.b, ad.qbar * g.S * g.c
    return {
        "force": _force_matrix(ad, thrust_columns(ad, act[:, 0], g), wind, g),
        "Mx": qsb[:, None] * np.stack([act[:, 1], bt, wx, wz], axis=1),
        "My": qsc[:, None] * np.stack([one, act[:, 2], wy, a], axis=1),
        "Mz": qsb[:, None] * np.stack([act[:, 3], wz, bt], axis=1),
    }


def delta_regressors(ad: AirData, omega: Arr, act: Arr, g: Geometry) -> dict[str, Arr]:
    """Design matrices of the delta-wing VDM, eq. (9), (21)-(26) (columns in ``DELTA_NAMES``).

    ``act`` is (N, 3): ``[n rev/s, delta_L, delta_R rad]``; ``delta_a = (dL - dR)/2``,
    ``delta_e = (dL + dR)/2``.  ``omega`` is unused by this model (kept for a common signature).
    """
    del omega
    one = np.ones_like(ad.V)
    a, bt = ad.alpha, ad.beta
    da, de = 0.5 * (act[:, 1] - act[:, 2]), 0.5 * (act[:, 1] + act[:, 2])
    wind = [(0, one), (0, a * a), (1, one), (1, bt), (2, one), (2, a)]
    qsb, qsc = ad.qbar * g.S * g.b, ad.qbar * g.S * g.c
    return {
        "force": _force_matrix(ad, thrust_columns(ad, act[:, 0], g), wind, g),
        "Mx": qsb[:, None] * np.stack([one, da], axis=1),
        "My": qsc[:, None] * np.stack([one, de], axis=1),
        "Mz": qsb[:, None] * bt[:, None],
    }


Builder = Callable[[AirData, Arr, Arr, Geometry], dict[str, Arr]]


#: Nuisance terms estimated with the coefficients but absent from the VDM: offsets (accelerometer
#: bias, propeller torque, asymmetry) and rate / control cross terms the real airframe has (roll
#: damping and adverse yaw, C_n_p, C_n_da, C_l_dr; the delta wing's eq. (24)-(26) have no rate
#: damping at all).  Without them the modelled coefficients absorb those effects through the
#: correlations a flight's manoeuvres create.  Reported, never written as coefficients.
#: Names: ``<group>:<term>``, term in ``one`` (constant, N or N m), ``wx``/``wy``/``wz``
#: (non-dimensional rates), ``da``/``de``/``dr`` (surfaces), moments scaled like eq. (13)-(15).
#: ``Q0``/``Q1``/``Q2``: the propeller's reaction torque ``rho n^2 D^5 (C_Q0 + C_Q1 J + C_Q2
#: J^2)`` on the roll axis [N m] (varies with throttle and airspeed; a constant cannot hold it).
#: The force terms (lift from elevator and pitch rate, C_L_de / C_L_q; side force from rudder,
#: roll and yaw rate, C_Y_dr / C_Y_p / C_Y_r) matter most with a gust-resolving wind: without
#: them that wind absorbs them and biases the lift and side-force slopes.
TP2_NUISANCE: dict[str, tuple[str, ...]] = {
    "force": ("Fy:one", "Fz:de", "Fz:wy", "Fy:dr", "Fy:wx", "Fy:wz"),
    "Mx": ("Mx:one", "Mx:dr", "Mx:Q0", "Mx:Q1", "Mx:Q2"),
    "My": (), "Mz": ("Mz:one", "Mz:wx", "Mz:da"),
}  # fmt: skip
DELTA_NUISANCE: dict[str, tuple[str, ...]] = {
    "force": (), "Mx": ("Mx:wx", "Mx:wz", "Mx:Q0", "Mx:Q1", "Mx:Q2"),
    "My": ("My:wy",), "Mz": ("Mz:one", "Mz:wz", "Mz:wx"),
}  # fmt: skip


def _surfaces(kind: str, act: Arr) -> dict[str, Arr]:
    if kind == "delta":
        return {"da": 0.5 * (act[:, 1] - act[:, 2]), "de": 0.5 * (act[:, 1] + act[:, 2])}
    return {"da": act[:, 1], "de": act[:, 2], "dr": act[:, 3]}


def nuisance_column(name: str, kind: str, ad: AirData, omega: Arr, act: Arr, g: Geometry) -> Arr:
    """One nuisance column (``group:term``); force columns are (3N,) in body y (``Fy``)."""
    grp, term = name.split(":")
    if term in ("Q0", "Q1", "Q2"):  # propeller torque rho n^2 D^5 C_Q(J), like eq. (9) [N m]
        n = act[:, 0]
        cols = (g.D**2 * n * n, g.D * ad.V * n, ad.V * ad.V)
        return g.rho * g.D**3 * cols[int(term[1])]
    if term == "one":
        base = np.ones_like(ad.V)
    elif term in ("wx", "wy", "wz"):
        base = _rates(omega, ad, g)["xyz".index(term[1])]
    elif term == "alpha":
        base = ad.alpha
    else:
        base = _surfaces(kind, act)[term]
    if grp.startswith("F"):
        col = np.zeros((ad.V.size, 3))
        col[:, "xyz".index(grp[1])] = base if term == "one" else ad.qbar * g.S * base
        return col.reshape(-1)
    if term == "one":
        return base
    ref = g.c if grp == "My" else g.b
    return ad.qbar * g.S * ref * base


@dataclass(frozen=True)
class PlatformModel:
    """A platform kind's regressor builder, coefficient names per group, nuisance offsets per
    group and actuator count."""

    kind: str
    build: Builder
    names: dict[str, tuple[str, ...]]
    nuisance: dict[str, tuple[str, ...]]
    n_act: int

    @property
    def all_names(self) -> tuple[str, ...]:
        return tuple(n for grp in GROUPS for n in self.names[grp])

    def columns(self, grp: str) -> tuple[str, ...]:
        """Fitted column names of a group: coefficients, then nuisance terms (``nuis:...``)."""
        return self.names[grp] + tuple(f"nuis:{n}" for n in self.nuisance[grp])

    def design(self, ad: AirData, omega: Arr, act: Arr, g: Geometry) -> dict[str, Arr]:
        """Model regressors with the nuisance columns appended."""
        blocks = self.build(ad, omega, act, g)
        out = {}
        for grp, A in blocks.items():
            extra = [nuisance_column(n, self.kind, ad, omega, act, g) for n in self.nuisance[grp]]
            out[grp] = np.column_stack([A, *extra]) if extra else A
        return out


MODELS: dict[str, PlatformModel] = {
    "conventional": PlatformModel("conventional", tp2_regressors, TP2_NAMES, TP2_NUISANCE, 4),
    "delta": PlatformModel("delta", delta_regressors, DELTA_NAMES, DELTA_NUISANCE, 3),
}


def model_for(kind: str) -> PlatformModel:
    """The regressor model of a platform kind (``conventional`` or ``delta``)."""
    try:
        return MODELS[kind]
    except KeyError:
        raise ValueError(f"no identification model for platform kind {kind!r}") from None


def predict(
    blocks: dict[str, Arr], model: PlatformModel, values: dict[str, float]
) -> dict[str, Arr]:
    """Modelled body force ``(N, 3)`` [N] and moments ``(N,)`` [N m] per group."""
    out: dict[str, Arr] = {}
    for grp in GROUPS:
        theta = np.array([values[n] for n in model.names[grp]])
        y = blocks[grp] @ theta
        out[grp] = y.reshape(-1, 3) if grp == "force" else y
    return out
