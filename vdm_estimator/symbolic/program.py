"""Straight-line programs of named sympy assignments and their forward-mode tangents.

A :class:`Program` is an ordered list ``symbol = expression`` where each expression may use the
inputs and earlier symbols. Jacobians are built by the chain rule over these small assignments
(forward mode, sparse), never by differentiating one giant expression.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import sympy as sp

#: Regularisation of airspeed-like norms [m/s]: V_safe = sqrt(V^2 + EPS_V^2).
EPS_V = 1.0e-3


class SafeAtan2(sp.Function):  # type: ignore[misc]
    """atan2(y, x) whose derivative uses x^2 + y^2 + EPS_V^2 (finite at x = y = 0)."""

    nargs = 2

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        y, x = self.args
        den = x**2 + y**2 + EPS_V**2
        return x / den if argindex == 1 else -y / den


Tangent = dict[int, sp.Expr]


@dataclass
class Program:
    """Ordered assignments; ``add`` returns a fresh symbol bound to ``expr``."""

    assigns: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)
    _names: set[str] = field(default_factory=set)

    def add(self, name: str, expr: sp.Expr) -> sp.Expr:
        """Bind ``expr`` to a new symbol ``name`` (atoms are returned unchanged)."""
        expr = sp.sympify(expr)
        if expr.is_Atom:
            return expr
        if name in self._names:
            raise ValueError(f"Program.add: duplicate intermediate name {name!r}")
        self._names.add(name)
        sym = sp.Symbol(name, real=True)
        self.assigns.append((sym, expr))
        return sym

    def add_vec(self, name: str, exprs: Iterable[sp.Expr]) -> sp.Matrix:
        """Bind each element of ``exprs`` to ``name_<i>``; returns a column matrix."""
        return sp.Matrix([self.add(f"{name}_{i}", e) for i, e in enumerate(exprs)])


def _partial_sym(prog: Program, owner: sp.Symbol, arg: sp.Symbol, d: sp.Expr) -> sp.Expr:
    if d.is_Atom or (d.is_Mul and len(d.args) == 2 and all(a.is_Atom for a in d.args)):
        return d
    return prog.add(f"p_{owner.name}__{arg.name}", d)


def _tangent_of(
    prog: Program,
    expr: sp.Expr,
    tangents: Mapping[sp.Symbol, Tangent],
    owner: sp.Symbol | None,
) -> Tangent:
    """Tangent (column -> expression) of ``expr`` given tangents of its free symbols."""
    out: dict[int, sp.Expr] = {}
    args = sorted((s for s in expr.free_symbols if s in tangents), key=lambda s: s.name)
    for a in args:
        d = sp.diff(expr, a)
        if d == 0:
            continue
        if owner is not None:
            d = _partial_sym(prog, owner, a, d)
        for col, t in tangents[a].items():
            out[col] = out.get(col, sp.Integer(0)) + d * t
    return {c: e for c, e in out.items() if e != 0}


def forward_tangents(
    base: Program,
    outputs: list[sp.Expr],
    seeds: Mapping[sp.Symbol, Tangent],
) -> tuple[Program, list[Tangent]]:
    """Forward-mode derivative program of ``outputs`` w.r.t. the seeded directions.

    Parameters
    ----------
    base : program defining the intermediates used by ``outputs``.
    outputs : expressions in inputs and intermediates.
    seeds : input symbol -> {column: d input / d column}.

    Returns
    -------
    A new program (``base`` followed by partials and tangents) and, per output, its tangent.
    """
    prog = Program(list(base.assigns), set(base._names))
    tangents: dict[sp.Symbol, Tangent] = {k: dict(v) for k, v in seeds.items()}
    for sym, expr in base.assigns:
        tan = _tangent_of(prog, expr, tangents, sym)
        if not tan:
            continue
        tangents[sym] = {c: prog.add(f"d_{sym.name}__{c}", e) for c, e in sorted(tan.items())}
    return prog, [_tangent_of(prog, o, tangents, None) for o in outputs]


def prune(prog: Program, roots: Iterable[sp.Expr]) -> list[tuple[sp.Symbol, sp.Expr]]:
    """Assignments needed by ``roots``, in program order."""
    needed: set[sp.Symbol] = set()
    for r in roots:
        needed |= sp.sympify(r).free_symbols
    kept: list[tuple[sp.Symbol, sp.Expr]] = []
    for sym, expr in reversed(prog.assigns):
        if sym in needed:
            kept.append((sym, expr))
            needed |= expr.free_symbols
    kept.reverse()
    return kept
