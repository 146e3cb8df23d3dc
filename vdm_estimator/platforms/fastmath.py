"""Numba kernels of the estimator's hot path that are not generated maths (retraction)."""

from __future__ import annotations

import math

import numba
import numpy as np
import numpy.typing as npt

Arr = npt.NDArray[np.float64]
IArr = npt.NDArray[np.int64]

_A = 6378137.0
_E2 = 0.0066943799901413165


@numba.njit(cache=True)
def retract_inplace(
    x: Arr, dx: Arr, out: Arr, pos0: int, dpos0: int, q0: int, att0: int, add: IArr, add_dx: IArr
) -> None:  # pragma: no cover - compiled
    """``out = x [+] dx``: NED-metre position error, body-frame attitude error
    ``q = q_hat (x) Exp(dtheta)``, other blocks additive (docs/conventions.md)."""
    for i in range(x.shape[0]):
        out[i] = x[i]
    lat = x[pos0]
    h = x[pos0 + 2]
    s = math.sin(lat)
    w = 1.0 - _E2 * s * s
    rm = _A * (1.0 - _E2) / w**1.5
    rn = _A / math.sqrt(w)
    out[pos0] = lat + dx[dpos0] / (rm + h)
    out[pos0 + 1] = x[pos0 + 1] + dx[dpos0 + 1] / ((rn + h) * math.cos(lat))
    out[pos0 + 2] = h - dx[dpos0 + 2]
    tx, ty, tz = dx[att0], dx[att0 + 1], dx[att0 + 2]
    th = math.sqrt(tx * tx + ty * ty + tz * tz)
    if th < 1e-12:
        e0, sc = 1.0, 0.5
    else:
        e0, sc = math.cos(0.5 * th), math.sin(0.5 * th) / th
    e1, e2, e3 = sc * tx, sc * ty, sc * tz
    p0, p1, p2, p3 = x[q0], x[q0 + 1], x[q0 + 2], x[q0 + 3]
    r0 = p0 * e0 - p1 * e1 - p2 * e2 - p3 * e3
    r1 = p0 * e1 + p1 * e0 + p2 * e3 - p3 * e2
    r2 = p0 * e2 - p1 * e3 + p2 * e0 + p3 * e1
    r3 = p0 * e3 + p1 * e2 - p2 * e1 + p3 * e0
    n = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2 + r3 * r3)
    out[q0] = r0 / n
    out[q0 + 1] = r1 / n
    out[q0 + 2] = r2 / n
    out[q0 + 3] = r3 / n
    for j in range(add.shape[0]):
        out[add[j]] = x[add[j]] + dx[add_dx[j]]
