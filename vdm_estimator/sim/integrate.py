"""The compiled simulation loop: autopilot ticks, RK4 dynamics, stored truth rows.

:func:`run_loop` flies a whole flight; :func:`run_span` flies the steps ``k0 .. k1 - 1`` of the
same step grid and carries the state in its arguments, so a flight flown span by span
(:mod:`vdm_estimator.sim.live`) is bit-identical to one :func:`run_loop` call.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vdm_estimator.sim import layout as L  # noqa: N812
from vdm_estimator.sim.autopilot import autopilot_step
from vdm_estimator.sim.dynamics import rk4_step

Arr = np.ndarray


@njit(cache=True)
def run_span(x: Arr, u: Arr, P: Arr, AP: Arr, legs: Arr, s_ap: Arr, wind: Arr, ap_tick: Arr,
             dt: float, dt_ap: float, store_every: int, h_floor: float, k0: int,
             k1: int) -> tuple[Arr, Arr, int]:  # fmt: skip
    """Integrate the global steps ``k0 .. k1 - 1`` (``k1 <= n + 1``, ``n = len(ap_tick) - 1``)
    of ``dt`` [s]; the time of step k is ``k dt``.

    ``x`` (state at step ``k0``), ``u`` (commands held since the last tick) and ``s_ap``
    (autopilot memory) are updated in place: on return they are the values at step ``k1``.
    ``wind`` (n+1, 3) [m/s] and ``ap_tick`` (n+1,) bool are the whole flight's (indexed by the
    global step). Returns (store rows of the steps with ``k % store_every == 0``, command rows
    (n_cmd, 6) = [step, t, u0..u3], status: 0 ok, 1 below ``h_floor``, 2 non-finite state; on a
    failure at step k the rows end with step k's and ``x`` stays at step k)."""
    n = len(ap_tick) - 1
    first = (k0 + store_every - 1) // store_every
    n_store = max((k1 - 1) // store_every - first + 1, 0)
    store = np.zeros((n_store, L.NST))
    n_tick = 0
    for k in range(k0, k1):
        if ap_tick[k]:
            n_tick += 1
    cmds = np.zeros((n_tick, 6))
    aux = np.zeros(12)
    j = 0
    for k in range(k0, k1):
        t = k * dt
        if ap_tick[k]:
            autopilot_step(x, t, wind[k], P, AP, legs, s_ap, dt_ap, u)
            cmds[j, 0] = k
            cmds[j, 1] = t
            cmds[j, 2:6] = u
            j += 1
        wk1 = wind[k + 1] if k < n else wind[k]
        xn = rk4_step(x, u, wind[k], wk1, P, dt, aux)
        if k % store_every == 0:
            row = store[k // store_every - first]
            row[L.ST_T] = t
            row[L.ST_X : L.ST_X + L.NX] = x
            row[L.ST_WDOT : L.ST_WDOT + 3] = aux[0:3]
            row[L.ST_WIND : L.ST_WIND + 3] = wind[k]
            row[L.ST_FB : L.ST_FB + 3] = aux[3:6]
            row[L.ST_VA : L.ST_VA + 3] = aux[6:9]
            row[L.ST_U : L.ST_U + 4] = u
        if not np.all(np.isfinite(xn)):
            return store[: k // store_every - first + 1], cmds[:j], 2
        if xn[2] < h_floor:
            return store[: k // store_every - first + 1], cmds[:j], 1
        x[:] = xn
    return store, cmds, 0


@njit(cache=True)
def run_loop(x0: Arr, u0: Arr, P: Arr, AP: Arr, legs: Arr, s_ap: Arr, wind: Arr,
             ap_tick: Arr, dt: float, dt_ap: float, store_every: int,
             h_floor: float) -> tuple[Arr, Arr, int, int]:  # fmt: skip
    """Integrate ``len(ap_tick) - 1`` steps of ``dt`` [s] from ``x0``.

    ``wind`` (n+1, 3) [m/s] on the step grid; ``ap_tick`` (n+1,) bool: the autopilot runs at
    that step (its commands hold until the next tick). Returns (store rows (n_store, NST), command
    rows (n_cmd, 6) = [step, t, u0..u3], number of command rows, status: 0 ok, 1 below
    ``h_floor``, 2 non-finite state)."""
    x = x0.copy()
    u = u0.copy()
    store, cmds, status = run_span(x, u, P, AP, legs, s_ap, wind, ap_tick, dt, dt_ap,
                                   store_every, h_floor, 0, len(ap_tick))  # fmt: skip
    return store, cmds, len(cmds), status
