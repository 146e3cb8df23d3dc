"""Run-time access to the generated VDM models: named slices, retract/local, model loading.

Error-state conventions (``docs/conventions.md``): position error in NED metres,
``lat = lat_ref + dN/(M+h)``, ``lon = lon_ref + dE/((N+h) cos lat)``, ``h = h_ref - dD`` with M,
N, h, lat of the reference; attitude error body-frame, ``q = q_ref (x) Exp(dtheta)``; all other
blocks additive.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import ModuleType

import numpy as np
import numpy.typing as npt

from shared import earth
from shared.rotations import quat_conj, quat_exp, quat_log, quat_mult, skew

Arr = npt.NDArray[np.float64]
GenFn = Callable[[Arr, Arr, Arr, Arr], None]
PLATFORMS = ("tp2", "concordes")
VARIANTS = ("full", "reduced")


def _radii_rates(lat: float) -> tuple[float, float]:
    """dM/dlat and dN/dlat of WGS84 [m/rad]."""
    s, c = math.sin(lat), math.cos(lat)
    w2 = 1.0 - earth.E2 * s * s
    dm = 3.0 * earth.A * (1.0 - earth.E2) * earth.E2 * s * c / w2**2.5
    dn = earth.A * earth.E2 * s * c / w2**1.5
    return dm, dn


def _jr_inv(theta: Arr) -> Arr:
    """Inverse right Jacobian of SO(3), (3, 3)."""
    th = float(np.linalg.norm(theta))
    K = skew(theta)
    if th < 1e-6:
        coef = 1.0 / 12.0
    else:
        coef = 1.0 / th**2 - (1.0 + math.cos(th)) / (2.0 * th * math.sin(th))
    return np.eye(3) + 0.5 * K + coef * (K @ K)


@dataclass(frozen=True)
class Layout:
    """State / error-state layout of one generated model (block name -> (start, size))."""

    state_blocks: Mapping[str, tuple[int, int]]
    error_blocks: Mapping[str, tuple[int, int]]
    n_x: int = field(init=False)
    n_dx: int = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_x", sum(s for _, s in self.state_blocks.values()))
        object.__setattr__(self, "n_dx", sum(s for _, s in self.error_blocks.values()))

    def sx(self, name: str) -> slice:
        """Slice of state block ``name`` (``quat`` for the attitude)."""
        return _slice(self.state_blocks, name, "state")

    def sdx(self, name: str) -> slice:
        """Slice of error-state block ``name`` (``att`` for the attitude)."""
        return _slice(self.error_blocks, name, "error state")

    def _check(self, v: Arr, n: int, what: str) -> None:
        if v.shape != (n,):
            raise ValueError(f"Layout: {what} has shape {v.shape}, expected ({n},)")

    def retract(self, x: Arr, dx: Arr) -> Arr:
        """State ``x (+) dx``: x (n_x,), dx (n_dx,) -> (n_x,)."""
        self._check(x, self.n_x, "x")
        self._check(dx, self.n_dx, "dx")
        out = x.copy()
        lat, h = float(x[0]), float(x[2])
        m, n = earth.radii(lat)
        dp = dx[self.sdx("pos")]
        p0 = self.sx("pos").start
        out[p0] = lat + dp[0] / (m + h)
        out[p0 + 1] = x[p0 + 1] + dp[1] / ((n + h) * math.cos(lat))
        out[p0 + 2] = h - dp[2]
        out[self.sx("quat")] = quat_mult(x[self.sx("quat")], quat_exp(dx[self.sdx("att")]))
        for name in self._additive():
            out[self.sx(name)] += dx[self.sdx(name)]
        return out

    def local(self, x: Arr, x_ref: Arr) -> Arr:
        """Error state ``dx`` with ``retract(x_ref, dx) == x``: (n_x,), (n_x,) -> (n_dx,)."""
        self._check(x, self.n_x, "x")
        self._check(x_ref, self.n_x, "x_ref")
        dx = np.zeros(self.n_dx)
        dx[self.sdx("pos")] = self._d_pos(x_ref) * (x[self.sx("pos")] - x_ref[self.sx("pos")])
        dq = quat_mult(quat_conj(x_ref[self.sx("quat")]), x[self.sx("quat")])
        dx[self.sdx("att")] = quat_log(dq)
        for name in self._additive():
            dx[self.sdx(name)] = x[self.sx(name)] - x_ref[self.sx(name)]
        return dx

    def local_rate(self, x: Arr, x_dot: Arr, x_ref: Arr, x_ref_dot: Arr) -> Arr:
        """Exact d/dt local(x, x_ref) given both states and their derivatives, (n_dx,)."""
        dx = self.local(x, x_ref)
        rate = np.zeros(self.n_dx)
        ps = self.sx("pos")
        lat, h = float(x_ref[ps][0]), float(x_ref[ps][2])
        m, n = earth.radii(lat)
        dm, dn = _radii_rates(lat)
        lat_d, h_d = float(x_ref_dot[ps][0]), float(x_ref_dot[ps][2])
        d_dot = np.array(
            [
                dm * lat_d + h_d,
                (dn * lat_d + h_d) * math.cos(lat) - (n + h) * math.sin(lat) * lat_d,
                0.0,
            ]
        )
        rate[self.sdx("pos")] = self._d_pos(x_ref) * (x_dot[ps] - x_ref_dot[ps]) + d_dot * (
            x[ps] - x_ref[ps]
        )
        qs = self.sx("quat")
        qr_c = quat_conj(x_ref[qs])
        dq = quat_mult(qr_c, x[qs])
        dq_dot = quat_mult(quat_conj(x_ref_dot[qs]), x[qs]) + quat_mult(qr_c, x_dot[qs])
        w_body = 2.0 * quat_mult(quat_conj(dq), dq_dot)[1:]
        rate[self.sdx("att")] = _jr_inv(dx[self.sdx("att")]) @ w_body
        for name in self._additive():
            rate[self.sdx(name)] = x_dot[self.sx(name)] - x_ref_dot[self.sx(name)]
        return rate

    def _d_pos(self, x_ref: Arr) -> Arr:
        lat, h = float(x_ref[self.sx("pos")][0]), float(x_ref[self.sx("pos")][2])
        m, n = earth.radii(lat)
        return np.array([m + h, (n + h) * math.cos(lat), -1.0])

    def _additive(self) -> list[str]:
        return [b for b in self.state_blocks if b not in ("pos", "quat")]


def _slice(blocks: Mapping[str, tuple[int, int]], name: str, what: str) -> slice:
    if name not in blocks:
        raise KeyError(f"Layout: no {what} block {name!r}; blocks: {list(blocks)}")
    start, size = blocks[name]
    return slice(start, start + size)


@dataclass(frozen=True)
class Model:
    """A generated model: layout, names and the compiled functions.

    ``f(x, u, p, out)`` -> out (n_x,); ``F`` -> (n_dx, n_dx); ``G`` -> (n_dx, n_w);
    ``h[sensor]`` -> (m,); ``H[sensor]`` -> (m, n_dx).
    """

    name: str
    module: ModuleType
    layout: Layout
    p_names: tuple[str, ...]
    u_names: tuple[str, ...]
    coef_names: tuple[str, ...]
    act_names: tuple[str, ...]
    noise_blocks: Mapping[str, tuple[int, int]]
    n_w: int
    sensor_dims: Mapping[str, int]
    f: GenFn
    F: GenFn
    G: GenFn
    h: Mapping[str, GenFn]
    H: Mapping[str, GenFn]

    def p_index(self, name: str) -> int:
        """Index of parameter ``name`` in p."""
        if name not in self.p_names:
            raise KeyError(f"Model {self.name}: no parameter {name!r}")
        return self.p_names.index(name)


def _fn(mod: ModuleType, name: str, jit: bool) -> GenFn:
    fn = getattr(mod, name)
    return fn if jit else fn.py_func  # type: ignore[no-any-return]


def load_model(platform: str, variant: str, jit: bool = True) -> Model:
    """Import ``vdm_estimator.generated.<platform>_<variant>`` and wrap it as a :class:`Model`.

    With ``jit=False`` the plain-Python bodies of the numba functions are used (no compile,
    ~100x slower; for tests and debugging).
    """
    if platform not in PLATFORMS or variant not in VARIANTS:
        raise ValueError(
            f"load_model: unknown model {platform!r}/{variant!r}; "
            f"platforms {PLATFORMS}, variants {VARIANTS}"
        )
    mod = importlib.import_module(f"vdm_estimator.generated.{platform}_{variant}")
    sensors = tuple(mod.SENSORS)
    return Model(
        name=f"{platform}_{variant}",
        module=mod,
        layout=Layout(dict(mod.STATE_BLOCKS), dict(mod.ERROR_BLOCKS)),
        p_names=tuple(mod.P_NAMES),
        u_names=tuple(mod.U_NAMES),
        coef_names=tuple(mod.COEF_NAMES),
        act_names=tuple(mod.ACT_NAMES),
        noise_blocks=dict(mod.NOISE_BLOCKS),
        n_w=int(mod.N_W),
        sensor_dims=dict(mod.SENSOR_DIMS),
        f=_fn(mod, "f", jit),
        F=_fn(mod, "F", jit),
        G=_fn(mod, "G", jit),
        h={s: _fn(mod, f"h_{s}", jit) for s in sensors},
        H={s: _fn(mod, f"H_{s}", jit) for s in sensors},
    )
