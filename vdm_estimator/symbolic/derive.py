"""Assemble the generated functions of one layout: f, F, G, h_<sensor>, H_<sensor>.

F is the Jacobian at dx = 0 of d/dt local(x, x_hat) with x = retract(x_hat, dx), both evolving
by f. With the conventions of ``docs/conventions.md`` this is, per error block:

- pos (NED m):  D(x_hat) d(r_dot)/d(dx) + D_dot D^-1 on the pos columns,
- att (body):   d(omega_eff)/d(dx) - [omega_eff]x on the att columns,
  where q_dot = 1/2 q (x) omega_eff, omega_eff = omega - R_nb^T (omega_ie + omega_en) (eq. (3)),
- others:       d(x_dot)/d(dx),

and d(.)/d(dx) is the chain rule through retract (forward mode over the program).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from vdm_estimator.symbolic.layout_spec import Layout
from vdm_estimator.symbolic.model import SENSORS, Model, build_model
from vdm_estimator.symbolic.program import Program, Tangent, forward_tangents, prune
from vdm_estimator.symbolic.quat import right_tangent, skew


@dataclass(frozen=True)
class GenFunction:
    """One generated function: ``out[index] = expr`` after ``assigns``; ``shape`` of out."""

    name: str
    doc: str
    shape: tuple[int, ...]
    assigns: list[tuple[sp.Symbol, sp.Expr]]
    outputs: list[tuple[tuple[int, ...], sp.Expr]]


def _dx_seeds(m: Model) -> dict[sp.Symbol, Tangent]:
    """d x / d dx at dx = 0 through retract (conventions.md)."""
    lay = m.layout
    eb = lay.error_blocks()
    X = {s.name: s for s in m.x}
    seeds: dict[sp.Symbol, Tangent] = {
        X["lat"]: {0: m.dinv_pos[0]},
        X["lon"]: {1: m.dinv_pos[1]},
        X["h"]: {2: sp.Integer(-1)},
    }
    q = sp.Matrix([X[f"q{i}"] for i in range(4)])
    T = right_tangent(q)
    a0 = eb["att"][0]
    for k in range(4):
        seeds[q[k]] = {a0 + j: T[k, j] for j in range(3) if T[k, j] != 0}
    col = {n: i for i, n in enumerate(_error_names(lay))}
    for blk in lay.blocks:
        if blk.name in ("pos", "quat"):
            continue
        for n in blk.names:
            seeds[X[n]] = {col[n]: sp.Integer(1)}
    return seeds


def _error_names(lay: Layout) -> list[str]:
    out: list[str] = []
    for blk in lay.blocks:
        out += [f"d_att{j}" for j in range(3)] if blk.name == "quat" else list(blk.names)
    return out


def _matrix_outputs(
    tans: list[Tangent], scale: list[sp.Expr] | None = None
) -> list[tuple[tuple[int, ...], sp.Expr]]:
    outs: list[tuple[tuple[int, ...], sp.Expr]] = []
    for i, t in enumerate(tans):
        for c in sorted(t):
            e = t[c] if scale is None else scale[i] * t[c]
            outs.append(((i, c), e))
    return outs


def _error_rate_matrix(
    m: Model, tans: list[Tangent], with_corr: bool
) -> list[tuple[tuple[int, ...], sp.Expr]]:
    """Rows of the error-state rate: scale pos rows by D, add the D_dot/att corrections."""
    lay = m.layout
    a0 = lay.error_blocks()["att"][0]
    scale = [*m.d_pos, *([sp.Integer(1)] * (lay.n_dx - 3))]
    entries = dict(_matrix_outputs(tans, scale))
    if with_corr:
        for i in range(3):
            key = (i, i)
            entries[key] = entries.get(key, sp.Integer(0)) + m.pos_corr[i]
        sk = skew(sp.Matrix(m.omega_eff))
        for i in range(3):
            for j in range(3):
                if sk[i, j] != 0:
                    key = (a0 + i, a0 + j)
                    entries[key] = entries.get(key, sp.Integer(0)) - sk[i, j]
    return [(k, entries[k]) for k in sorted(entries) if entries[k] != 0]


def _fn(
    name: str,
    doc: str,
    shape: tuple[int, ...],
    prog: Program,
    outputs: list[tuple[tuple[int, ...], sp.Expr]],
) -> GenFunction:
    return GenFunction(name, doc, shape, prune(prog, [e for _, e in outputs]), outputs)


def derive_all(layout: Layout) -> list[GenFunction]:
    """All generated functions of ``layout``, in a fixed order."""
    m = build_model(layout)
    n_x, n_dx = layout.n_x, layout.n_dx
    fns = [_fn("f", "Continuous-time state derivative x_dot, eq. (1)-(6).", (n_x,), m.prog,
               [((i,), e) for i, e in enumerate(m.f)])]  # fmt: skip
    seeds = _dx_seeds(m)
    obs_all = [e for s in SENSORS for e in m.obs[s]]
    prog_F, tans_all = forward_tangents(m.prog, [*m.rate, *obs_all], seeds)
    tans, tans_obs = tans_all[:n_dx], tans_all[n_dx:]
    fns.append(_fn("F", "Error-state Jacobian of the continuous-time error dynamics.",
                   (n_dx, n_dx), prog_F, _error_rate_matrix(m, tans, True)))  # fmt: skip
    mw = build_model(layout, with_noise=True)
    prog_G, tans_w = forward_tangents(mw.prog, mw.rate, {s: {i: sp.Integer(1)} for i, s in
                                                         enumerate(mw.w)})  # fmt: skip
    fns.append(_fn("G", "Noise-input matrix d(dx_dot)/dw.", (n_dx, layout.n_w), prog_G,
                   _error_rate_matrix(mw, tans_w, False)))  # fmt: skip
    k = 0
    for s in SENSORS:
        obs = m.obs[s]
        fns.append(_fn(f"h_{s}", f"Observation model of {s}.", (len(obs),), m.prog,
                       [((i,), e) for i, e in enumerate(obs)]))  # fmt: skip
        tans_h = tans_obs[k : k + len(obs)]
        k += len(obs)
        fns.append(_fn(f"H_{s}", f"Jacobian of h_{s} w.r.t. the error state.",
                       (len(obs), n_dx), prog_F, _matrix_outputs(tans_h)))  # fmt: skip
    return fns
