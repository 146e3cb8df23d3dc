"""A platform plug-in: one generated VDM layout (full or reduced) plus its configuration.

:class:`VdmPlatform` implements :class:`~vdm_estimator.core.model.PlatformModel` over a
:class:`~vdm_estimator.layout.Model` (generated ``f``, ``F``, ``G``, ``h_<s>``, ``H_<s>``, VDMNav
eq. (1)-(20)). Concrete platforms (``tp2``, ``concordes``) only name their generated modules.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from vdm_estimator.config import PlatformConfig
from vdm_estimator.core.model import Arr
from vdm_estimator.layout import Model, load_model
from vdm_estimator.platforms.fastmath import retract_inplace

GenFn = Callable[[Arr, Arr, Arr, Arr], None]


class VdmPlatform:
    """Dynamics of one state layout of one platform.

    Parameters
    ----------
    model
        Loaded generated model (:func:`vdm_estimator.layout.load_model`).
    cfg
        Platform configuration (parameters, process noise, coefficient priors).
    overrides
        Parameter values replacing the configuration's (reduced layout: frozen coefficients).
    """

    #: platform id; subclasses set it (also the generated module prefix)
    name: str = ""

    def __init__(
        self, model: Model, cfg: PlatformConfig, overrides: dict[str, float] | None = None
    ) -> None:
        self.model = model
        self.cfg = cfg
        self.layout = model.layout
        self.reduced = "coef" not in model.layout.state_blocks
        self.n_x, self.n_dx = model.layout.n_x, model.layout.n_dx
        self.n_w, self.n_u = model.n_w, len(model.u_names)
        self.p = cfg.param_vector(model.p_names, overrides)
        self.qc = self._qc()
        self.quat: slice | None = model.layout.sx("quat")
        self._f, self._F, self._G = model.f, model.F, model.G
        self._add = np.array(
            [
                i
                for b in self.layout.state_blocks
                if b not in ("pos", "quat")
                for i in range(self.layout.sx(b).start, self.layout.sx(b).stop)
            ],
            dtype=np.int64,
        )
        self._add_dx = np.array(
            [
                i
                for b in self.layout.state_blocks
                if b not in ("pos", "quat")
                for i in range(self.layout.sdx(b).start, self.layout.sdx(b).stop)
            ],
            dtype=np.int64,
        )
        self._pos0 = self.layout.sx("pos").start
        self._dpos0 = self.layout.sdx("pos").start
        self._q0 = self.layout.sx("quat").start
        self._att0 = self.layout.sdx("att").start

    @classmethod
    def load(cls, cfg: PlatformConfig, reduced: bool = False) -> VdmPlatform:
        """Platform over ``vdm_estimator.generated.<name>_{full,reduced}``."""
        if not cls.name:
            raise TypeError("VdmPlatform.load: use a concrete platform class (name set)")
        return cls(load_model(cls.name, "reduced" if reduced else "full"), cfg)

    def _qc(self) -> Arr:
        """Diagonal of the continuous noise PSD Qc, in NOISE_BLOCKS order (docs/estimator.md)."""
        pn = self.cfg.filter.process_noise
        qc = np.zeros(self.n_w)
        nb = self.model.noise_blocks
        sigmas: dict[str, Arr] = {
            "force": np.full(3, pn.force),
            "ang_acc": np.full(3, pn.moment),
            "act": np.array([a.sigma for a in self.cfg.actuators]),
            "wind": np.full(3, pn.wind),
            "bias_f": np.full(3, pn.bias_f),
            "bias_w": np.full(3, pn.bias_w),
        }
        if "coef" in nb:
            prior = {c.name: c.sigma for c in self.cfg.coefficients}
            sigmas["coef"] = pn.coef_rel * np.array([prior[n] for n in self.model.coef_names])
        for block, (start, size) in nb.items():
            if block not in sigmas or sigmas[block].shape != (size,):
                raise ValueError(
                    f"platform {self.name}: no process noise of size {size} for noise block "
                    f"{block!r} (config {self.cfg.path})"
                )
            qc[start : start + size] = sigmas[block] ** 2
        return qc

    # ------------------------------------------------------------------ dynamics
    def f(self, x: Arr, u: Arr, out: Arr) -> None:
        """x_dot (n_x,), VDMNav eq. (1)-(6)."""
        self._f(x, u, self.p, out)

    def F(self, x: Arr, u: Arr, out: Arr) -> None:
        """Error-state Jacobian (n_dx, n_dx)."""
        self._F(x, u, self.p, out)

    def G(self, x: Arr, u: Arr, out: Arr) -> None:
        """Noise-input Jacobian (n_dx, n_w)."""
        self._G(x, u, self.p, out)

    def retract(self, x: Arr, dx: Arr, out: Arr) -> None:
        """``out = x [+] dx`` (docs/conventions.md: NED-metre position, body attitude error)."""
        retract_inplace(
            x, dx, out, self._pos0, self._dpos0, self._q0, self._att0, self._add, self._add_dx
        )

    def local(self, x: Arr, x_ref: Arr) -> Arr:
        """Error state ``dx`` with ``x = x_ref [+] dx``."""
        return self.layout.local(x, x_ref)

    def observation(self, sensor: str) -> tuple[GenFn, GenFn]:
        """Generated ``(h_<sensor>, H_<sensor>)``; KeyError naming the sensor if absent."""
        if sensor not in self.model.h:
            raise KeyError(
                f"platform {self.name}: no generated observation {sensor!r}; "
                f"has {sorted(self.model.h)}"
            )
        return self.model.h[sensor], self.model.H[sensor]

    def coefficient_estimates(self, x: Arr) -> dict[str, float]:
        """Coefficients by name: from the state (full layout) or from ``p`` (reduced)."""
        names = self.model.coef_names
        if not self.reduced:
            return dict(zip(names, (float(v) for v in x[self.layout.sx("coef")]), strict=True))
        return {n: float(self.p[self.model.p_index(n)]) for n in names}


def actuator_steady_state(cfg: PlatformConfig, u: Arr) -> Arr:
    """Actuator states in equilibrium with commands ``u``: ``a = gain u + offset`` (eq. (5))."""
    return np.array([a.gain * float(ui) + a.offset for a, ui in zip(cfg.actuators, u, strict=True)])
