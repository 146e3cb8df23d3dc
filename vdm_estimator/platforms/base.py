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
from vdm_estimator.platforms.tuning import Tuning, load_tuning

GenFn = Callable[[Arr, Arr, Arr, Arr], None]

#: a sign-constrained coefficient keeps at least this fraction of its a-priori magnitude on its
#: side of zero (0: the sign only; a margin clamped a poorly excited lift slope, docs/estimator.md)
SIGN_MARGIN = 0.0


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
        self.tuning: Tuning = load_tuning(str(cfg.path))
        self.qc = self._qc()
        #: Qc while coasting (no GNSS aiding): horizontal wind drive ``coast_sigma``, never more
        #: than the aided drive (a random-walk wind keeps its own, smaller, noise)
        self.qc_coast = self.qc.copy()
        w0 = model.noise_blocks["wind"][0]
        aided = self.qc[w0 : w0 + 2]
        self.qc_coast[w0 : w0 + 2] = np.minimum(aided, self.tuning.wind.coast_sigma**2)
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
        wm = self.tuning.wind
        # vertical wind as first-order Gauss-Markov (hand-coded on top of the generated f, F)
        self._gm = -1.0 / wm.vertical_tau_s if wm.vertical_tau_s > 0 else 0.0
        self._gm_h = -1.0 / wm.horizontal_tau_s if wm.horizontal_tau_s > 0 else 0.0
        self._w_x = self.layout.sx("wind").start
        self._w_dx = self.layout.sdx("wind").start
        self._wd_x = self._w_x + 2
        self._wd_dx = self._w_dx + 2
        self._coef_bounds = self._sign_bounds()
        #: tracked mean horizontal wind (N, E) [m/s] the Gauss-Markov gust decays to (NaN: unset)
        self.wind_mean = np.full(2, np.nan)
        self._mean_age = 0.0

    def _sign_bounds(self) -> tuple[slice, Arr, Arr] | None:
        """Bounds of the coefficient block from the configuration's ``sign`` (full layout only):
        a sign-constrained coefficient keeps at least ``SIGN_MARGIN`` of its a-priori magnitude
        on its side. None when nothing is constrained."""
        if self.reduced:
            return None
        prior = {c.name: c for c in self.cfg.coefficients}
        names = self.model.coef_names
        lo, hi = np.full(len(names), -np.inf), np.full(len(names), np.inf)
        for i, n in enumerate(names):
            c = prior[n]
            if c.sign < 0:
                hi[i] = -SIGN_MARGIN * abs(c.value)
            elif c.sign > 0:
                lo[i] = SIGN_MARGIN * abs(c.value)
        if np.isinf(lo).all() and np.isinf(hi).all():
            return None
        return self.layout.sx("coef"), lo, hi

    def constrain(self, x: Arr) -> None:
        """Clamp sign-constrained coefficients of ``x`` in place (after each update: the
        projection of a constrained Kalman filter onto its bounds; ``P`` is left as it is).
        Why: in strong turbulence the moment fits drift, and a roll damping of the wrong sign
        made the roll mode unstable: a few gated IMU samples and omega ran to 400 rad/s
        (rtf15 with 10 m/s wind, moderate turbulence)."""
        b = self._coef_bounds
        if b is not None:
            sl, lo, hi = b
            np.clip(x[sl], lo, hi, out=x[sl])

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
            "wind": np.array([*([self._horizontal_wind_sigma()] * 2), self._vertical_wind_sigma()]),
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

    def _horizontal_wind_sigma(self) -> float:
        wm = self.tuning.wind
        if wm.horizontal_tau_s > 0:
            return float(np.sqrt(wm.horizontal_psd))
        return self.cfg.filter.process_noise.wind

    def track_wind_mean(self, x: Arr, dt: float) -> None:
        """Low-pass the horizontal wind estimate of ``x`` into :attr:`wind_mean` over ``dt`` [s]."""
        w = x[self._w_x : self._w_x + 2]
        if not np.isfinite(self.wind_mean).all():
            self.wind_mean[:] = w
            self._mean_age = 0.0
            return
        # growing-window average until the window reaches mean_tau_s, then exponential
        self._mean_age = min(self._mean_age + dt, self.tuning.wind.mean_tau_s)
        self.wind_mean += (dt / self._mean_age) * (w - self.wind_mean)

    def aux_state(self) -> tuple[float, float, float]:
        """Platform state outside ``x`` (tracked mean wind N, E and its age), saved by the
        resource manager with each saved state so back-propagation restores it."""
        return (float(self.wind_mean[0]), float(self.wind_mean[1]), self._mean_age)

    def set_aux_state(self, aux: tuple[float, float, float]) -> None:
        """Restore what :meth:`aux_state` returned."""
        self.wind_mean[0], self.wind_mean[1], self._mean_age = aux

    def _vertical_wind_sigma(self) -> float:
        wm = self.tuning.wind
        if wm.vertical_tau_s > 0:
            return float(np.sqrt(wm.vertical_psd))
        return self.cfg.filter.process_noise.wind

    # ------------------------------------------------------------------ dynamics
    def f(self, x: Arr, u: Arr, out: Arr) -> None:
        """x_dot (n_x,), VDMNav eq. (1)-(6); plus ``w_D_dot = -w_D / tau`` (Gauss-Markov)."""
        self._f(x, u, self.p, out)
        out[self._wd_x] += self._gm * x[self._wd_x]
        if self._gm_h != 0.0 and np.isfinite(self.wind_mean[0]):
            i = self._w_x
            out[i] += self._gm_h * (x[i] - self.wind_mean[0])
            out[i + 1] += self._gm_h * (x[i + 1] - self.wind_mean[1])

    def F(self, x: Arr, u: Arr, out: Arr) -> None:
        """Error-state Jacobian (n_dx, n_dx), with the Gauss-Markov ``-1/tau`` of ``w_D``."""
        self._F(x, u, self.p, out)
        out[self._wd_dx, self._wd_dx] += self._gm
        if np.isfinite(self.wind_mean[0]):
            out[self._w_dx, self._w_dx] += self._gm_h
            out[self._w_dx + 1, self._w_dx + 1] += self._gm_h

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
