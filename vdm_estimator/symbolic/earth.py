"""WGS84 quantities as sympy expressions (VDMNav eq. (1)-(3)).

Constants are taken from :mod:`shared.earth` so numeric and symbolic code share one source.
They appear in expressions as named symbols (``EARTH_CONSTANTS``) that the generated code defines
as module-level floats.
"""

from __future__ import annotations

import sympy as sp

from shared import earth

A_, E2_, F_, OMEGA_, GE_, KS_, MR_ = sp.symbols("WGS_A WGS_E2 WGS_F WGS_OMEGA WGS_GE WGS_KS WGS_MR")

EARTH_CONSTANTS: dict[sp.Symbol, float] = {
    A_: earth.A,
    E2_: earth.E2,
    F_: earth.F,
    OMEGA_: earth.OMEGA_IE,
    GE_: earth.G_EQUATOR,
    KS_: (earth.B * earth.G_POLE) / (earth.A * earth.G_EQUATOR) - 1.0,
    MR_: earth.OMEGA_IE**2 * earth.A**2 * earth.B / earth.GM,
}


def radii(lat: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """Meridian radius M and prime-vertical radius N [m] of WGS84 at latitude ``lat``."""
    w2 = 1 - E2_ * sp.sin(lat) ** 2
    return A_ * (1 - E2_) / w2 ** sp.Rational(3, 2), A_ / sp.sqrt(w2)


def normal_gravity(lat: sp.Expr, h: sp.Expr) -> sp.Expr:
    """WGS84 normal gravity [m/s^2], Somigliana with the free-air height correction."""
    s2 = sp.sin(lat) ** 2
    g0 = GE_ * (1 + KS_ * s2) / sp.sqrt(1 - E2_ * s2)
    return g0 * (1 - 2 / A_ * (1 + F_ + MR_ - 2 * F_ * s2) * h + 3 / A_**2 * h**2)


def omega_ie_n(lat: sp.Expr) -> sp.Matrix:
    """Earth rate in NED [rad/s], (3, 1)."""
    return sp.Matrix([OMEGA_ * sp.cos(lat), 0, -OMEGA_ * sp.sin(lat)])


def omega_en_n(lat: sp.Expr, h: sp.Expr, v_n: sp.Matrix, rm: sp.Expr, rn: sp.Expr) -> sp.Matrix:
    """Transport rate in NED [rad/s], (3, 1); ``rm``, ``rn`` are M and N at ``lat``."""
    return sp.Matrix([v_n[1] / (rn + h), -v_n[0] / (rm + h), -v_n[1] * sp.tan(lat) / (rn + h)])


def d_inv(lat: sp.Expr, h: sp.Expr, rm: sp.Expr, rn: sp.Expr) -> sp.Matrix:
    """D^-1 of eq. (1): curvilinear rate [lat, lon, h]_dot = D^-1 v_n, (3, 3) diagonal."""
    return sp.diag(1 / (rm + h), 1 / ((rn + h) * sp.cos(lat)), -1)
