"""A platform plug-in: one generated VDM layout (full or reduced) plus its configuration.

:class:`VdmPlatform` implements :class:`~vdm_estimator.core.model.PlatformModel` over a
:class:`~vdm_estimator.layout.Model` (generated ``f``, ``F``, ``G``, ``h_<s>``, ``H_<s>``, VDMNav
eq. (1)-(20)). Concrete platforms (``tp2``, ``concordes``) only name their generated modules.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from shared.atmosphere import isa_density, isa_density_slope
from vdm_estimator.config import PlatformConfig
from vdm_estimator.core.model import Arr
from vdm_estimator.layout import Model, load_model
from vdm_estimator.platforms.fastmath import retract_inplace
from vdm_estimator.tuning import Tuning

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
        self.tuning: Tuning = cfg.tuning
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
        #: start of the body-frame attitude error and the heading policy (``core/ekf.py``)
        self.att_dx_start = self._att0
        self.model_heading = self.tuning.coasting.model_heading
        wm = self.tuning.wind
        # vertical wind as first-order Gauss-Markov (hand-coded on top of the generated f, F)
        self._gm = -1.0 / wm.vertical_tau_s if wm.vertical_tau_s > 0 else 0.0
        self._gm_h = -1.0 / wm.horizontal_tau_s if wm.horizontal_tau_s > 0 else 0.0
        self._w_x = self.layout.sx("wind").start
        self._w_dx = self.layout.sdx("wind").start
        self._wd_x = self._w_x + 2
        self._wd_dx = self._w_dx + 2
        self._wm_x = self.layout.sx("wind_mean").start
        self._wm_dx = self.layout.sdx("wind_mean").start
        self._coef_bounds = self._sign_bounds()
        self._init_coefficient_model()
        # air density: a parameter of the generated code, set from the height state before
        # every evaluation (ISA); its height derivative enters F and H as a column term
        self._rho_i = model.p_index("rho") if "rho" in model.p_names else -1
        self._isa = cfg.atmosphere == "isa" and self._rho_i >= 0
        self._h_x = self._pos0 + 2
        self.down_dx = self._dpos0 + 2
        self._fp, self._fm = np.zeros(self.n_x), np.zeros(self.n_x)
        #: actuators with a measured command table, by command index (``model_commands``)
        self._mapped = tuple((i, a) for i, a in enumerate(cfg.actuators) if a.map is not None)

    def model_commands(self, u: Arr) -> Arr:
        """The commands the generated code is fed: ``u`` itself, except that an actuator with a
        measured table (``ActuatorConfig.map``, whose generated gain is 1 and offset 0) gets its
        steady state ``g(u)``, so eq. (5) reads ``a_dot = (g(u) - a) / tau``. Returns ``u`` (the
        same array) when no actuator has a table."""
        if not self._mapped:
            return u
        out = np.array(u, dtype=np.float64)
        for i, a in self._mapped:
            out[i] = float(a.target(u[i]))
        return out

    def set_density(self, x: Arr) -> None:
        """The density parameter at ``x``'s height (ISA model; else it stays ``rho``)."""
        if self._isa:
            self.p[self._rho_i] = isa_density(float(x[self._h_x]))

    def density_column(self, fn: GenFn, x: Arr, u: Arr, plus: Arr, minus: Arr) -> float:
        """``d rho / d dx_down`` [kg/m^4] (0 without the ISA model); ``plus - minus`` becomes
        ``d fn / d rho`` times it: ``fn`` (a generated function of ``p``) evaluated at the
        density +-0.1 %, exact for the forces' linear dependence on ``rho``. The error-state
        position is NED, so a metre down is a metre less height. Called after
        :meth:`set_density` for the same ``x`` (its density is the one perturbed)."""
        if not self._isa:
            return 0.0
        rho = float(self.p[self._rho_i])
        d = 1e-3 * rho
        self.p[self._rho_i] = rho + d
        fn(x, u, self.p, plus)
        self.p[self._rho_i] = rho - d
        fn(x, u, self.p, minus)
        self.p[self._rho_i] = rho
        plus -= minus
        return -isa_density_slope(float(x[self._h_x])) / (2.0 * d)

    def _init_coefficient_model(self) -> None:
        """Gauss-Markov pull of the coefficients toward their priors (full layout, ``tau > 0``)
        and the consider mask used while coasting (``docs/estimator.md``, round 5)."""
        #: gain mask of the updates while coasting: 0 on the coefficient (consider) elements
        self.coast_gain_mask = np.ones(self.n_dx)
        co = self.tuning.coasting
        for block, on in (("bias_w", co.consider_gyro_bias), ("bias_f", co.consider_accel_bias)):
            if on and block in self.layout.error_blocks:
                self.coast_gain_mask[self.layout.sdx(block)] = 0.0
        self._c_gm = 0.0
        self._hold = False
        if self.reduced:
            self._c_sx = slice(0, 0)
            self._c_sdx = slice(0, 0)
            self._c0 = np.zeros(0)
            return
        self._c_sx, self._c_sdx = self.layout.sx("coef"), self.layout.sdx("coef")
        prior = {c.name: c for c in self.cfg.coefficients}
        self._c0 = np.array([prior[n].value for n in self.model.coef_names])
        self.coast_gain_mask[self._c_sdx] = 0.0
        tau = self.tuning.coef.tau_s
        self._c_gm = -1.0 / tau if tau > 0 else 0.0
        c0 = self.model.noise_blocks["coef"][0]
        self.qc_coast[c0 : c0 + len(self._c0)] = 0.0  # held while coasting

    def hold_coefficients(self, hold: bool) -> None:
        """Coasting (``hold``): the coefficients neither drift toward the prior nor diffuse."""
        self._hold = hold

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
            "wind_mean": np.full(2, self.tuning.wind.mean_sigma),
            "baro_bias": np.array([baro_bias_sigmas(self.cfg)[1]]),
        }
        if "coef" in nb:
            prior = {c.name: c.sigma for c in self.cfg.coefficients}
            sig0 = np.array([prior[n] for n in self.model.coef_names])
            tau = self.tuning.coef.tau_s
            # Gauss-Markov: drive PSD 2 sigma0^2 / tau keeps the prior sigma stationary
            sigmas["coef"] = sig0 * (np.sqrt(2.0 / tau) if tau > 0 else pn.coef_rel)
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

    def _vertical_wind_sigma(self) -> float:
        wm = self.tuning.wind
        if wm.vertical_tau_s > 0:
            return float(np.sqrt(wm.vertical_psd))
        return self.cfg.filter.process_noise.wind

    # ------------------------------------------------------------------ dynamics
    def f(self, x: Arr, u: Arr, out: Arr) -> None:
        """x_dot (n_x,), VDMNav eq. (1)-(6); plus the Gauss-Markov wind: ``w_D_dot = -w_D /
        tau_v`` and ``w_NE_dot = -(w_NE - wm_NE) / tau_h`` about the mean-wind state ``wm``."""
        self.set_density(x)
        self._f(x, u, self.p, out)
        out[self._wd_x] += self._gm * x[self._wd_x]
        i, m = self._w_x, self._wm_x
        out[i] += self._gm_h * (x[i] - x[m])
        out[i + 1] += self._gm_h * (x[i + 1] - x[m + 1])
        if self._c_gm != 0.0 and not self._hold:
            c = self._c_sx
            out[c] += self._c_gm * (x[c] - self._c0)

    def F(self, x: Arr, u: Arr, out: Arr) -> None:
        """Error-state Jacobian (n_dx, n_dx), with the Gauss-Markov terms of :meth:`f`."""
        self.set_density(x)
        self._F(x, u, self.p, out)
        k = self.density_column(self._f, x, u, self._fp, self._fm)
        if k != 0.0:  # the additive blocks' rows (the density moves no kinematic rate)
            out[self._add_dx, self.down_dx] += k * self._fp[self._add]
        out[self._wd_dx, self._wd_dx] += self._gm
        i, m = self._w_dx, self._wm_dx
        for a in (0, 1):
            out[i + a, i + a] += self._gm_h
            out[i + a, m + a] -= self._gm_h
        if self._c_gm != 0.0 and not self._hold:
            for j in range(self._c_sdx.start, self._c_sdx.stop):
                out[j, j] += self._c_gm

    def G(self, x: Arr, u: Arr, out: Arr) -> None:
        """Noise-input Jacobian (n_dx, n_w)."""
        self.set_density(x)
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


#: barometer offset: initial 1-sigma [m] and random walk [m/sqrt(s)] when the config gives none
BARO_BIAS_SIGMA_M, BARO_BIAS_RW = 10.0, 0.05


def baro_bias_sigmas(cfg: PlatformConfig) -> tuple[float, float]:
    """Initial sigma [m] and random walk [m/sqrt(s)] of the baro offset state
    (``sensors.baro.bias_sigma_m``, ``sensors.baro.bias_random_walk``)."""
    baro = cfg.sensors.get("baro")
    noise = {} if baro is None else baro.noise
    s0 = noise.get("bias_sigma_m", (BARO_BIAS_SIGMA_M,))[0]
    rw = noise.get("bias_random_walk", (BARO_BIAS_RW,))[0]
    return float(s0), float(rw)


def actuator_steady_state(cfg: PlatformConfig, u: Arr) -> Arr:
    """Actuator states in equilibrium with commands ``u``: ``a = g(u)``, eq. (5)'s ``gain u +
    offset`` or the actuator's measured table."""
    return np.array([float(a.target(ui)) for a, ui in zip(cfg.actuators, u, strict=True)])
