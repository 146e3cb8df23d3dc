"""In-air initialisation of the VDM filter from a conventional solution (VDMNav Sec. IV, Init).

Sources of each block (``docs/estimator.md``):

- position, velocity, attitude, IMU biases and their joint 15x15 covariance: the conventional
  (GiiNav) solution, error ordering ``[dp_NED, dv_n, dtheta_b, db_f, db_w]``;
- body rate: latest gyro sample minus the gyro bias (zero without one), sigma ``init.omega_sigma``;
- actuators: equilibrium of eq. (5) with the latest commands, ``a = g(u)``, sigma 10 %
  of the command range ``|gain|`` (plus the offset for a zero gain);
- coefficients (full layout): the platform's a-priori values and sigmas;
- gyro bias: the conventional estimate, its sigma capped at ``filter.init.bias_w_sigma_max``
  (``vdm_estimator/tuning.py``);
- wind: the conventional filter's wind estimate if it has one; else from an airspeed sample,
  ``w_n = v_n - R_nb [TAS, 0, 0]`` with sigma ``init.wind_sigma``; else zero with that sigma;
- baro offset: aligned to a baro sample when there is one (:func:`_align_baro`), else zero with
  sigma ``sensors.baro.bias_sigma_m``.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from shared.rotations import quat_to_dcm
from vdm_estimator.core.model import Arr
from vdm_estimator.platforms.base import VdmPlatform, actuator_steady_state, baro_bias_sigmas
from vdm_estimator.sensor_sigma import config_sigma


class ConventionalState(Protocol):
    """What the initialiser reads (``giinav.VdmInitialState`` has these fields)."""

    @property
    def t_ns(self) -> int: ...

    @property
    def lla(self) -> Arr: ...

    @property
    def v_n(self) -> Arr: ...

    @property
    def q_nb(self) -> Arr: ...

    @property
    def bias_f(self) -> Arr: ...

    @property
    def bias_w(self) -> Arr: ...

    @property
    def covariance(self) -> Arr: ...

    @property
    def wind_n(self) -> Arr | None: ...

    @property
    def wind_cov(self) -> Arr | None: ...


_NAV_BLOCKS = (("pos", 0), ("vel", 3), ("att", 6), ("bias_f", 9), ("bias_w", 12))


def initial_state(
    platform: VdmPlatform,
    nav: ConventionalState,
    u: Arr,
    omega_b: Arr | None = None,
    tas: float | None = None,
    baro_h: float | None = None,
) -> tuple[Arr, Arr]:
    """Initial nominal state (n_x,) and error covariance (n_dx, n_dx) of ``platform``.

    ``u`` is the latest command (n_u,), ``omega_b`` the latest gyro sample [rad/s], ``tas`` a
    true-airspeed sample [m/s] and ``baro_h`` a barometric height [m] (all optional; the last
    aligns the baro offset, :func:`_align_baro`).
    """
    L, cfg = platform.layout, platform.cfg
    P_nav = np.asarray(nav.covariance, dtype=np.float64)
    if P_nav.shape != (15, 15) or not np.all(np.isfinite(P_nav)):
        raise ValueError(
            f"initial_state: conventional covariance must be finite 15x15, got {P_nav.shape}"
        )
    if np.shape(u) != (platform.n_u,):
        raise ValueError(f"initial_state: command has shape {np.shape(u)}, need ({platform.n_u},)")
    x = np.zeros(platform.n_x)
    P = np.zeros((platform.n_dx, platform.n_dx))
    q = np.asarray(nav.q_nb, dtype=np.float64)
    x[L.sx("pos")] = nav.lla
    x[L.sx("vel")] = nav.v_n
    x[L.sx("quat")] = q / np.linalg.norm(q)
    x[L.sx("bias_f")] = nav.bias_f
    x[L.sx("bias_w")] = nav.bias_w
    # joint covariance of the conventional blocks, cross terms included
    for bi, oi in _NAV_BLOCKS:
        for bj, oj in _NAV_BLOCKS:
            P[L.sdx(bi), L.sdx(bj)] = P_nav[oi : oi + 3, oj : oj + 3]
    ws = cfg.filter.init_omega_sigma
    if omega_b is not None:
        x[L.sx("omega")] = np.asarray(omega_b, dtype=np.float64) - np.asarray(nav.bias_w)
    P[L.sdx("omega"), L.sdx("omega")] = np.eye(3) * ws * ws
    x[L.sx("act")] = actuator_steady_state(cfg, u)
    act_sig = np.array([0.1 * a.scale for a in cfg.actuators])
    P[L.sdx("act"), L.sdx("act")] = np.diag(act_sig**2)
    if not platform.reduced:
        prior = {c.name: c for c in cfg.coefficients}
        names = platform.model.coef_names
        x[L.sx("coef")] = [prior[n].value for n in names]
        P[L.sdx("coef"), L.sdx("coef")] = np.diag([prior[n].sigma ** 2 for n in names])
    _init_wind(platform, nav, x, P, tas)
    _align_baro(platform, x, P, baro_h)
    _cap_block(P, L.sdx("bias_w"), platform.tuning.init.bias_w_sigma_max)
    return x, 0.5 * (P + P.T)


def _align_baro(platform: VdmPlatform, x: Arr, P: Arr, baro_h: float | None) -> None:
    """The baro offset state ``b`` (``baro = h + b``). Without a baro sample: 0 with the
    configured ``bias_sigma_m``, learnt from GNSS while aided (so too when the baro is not
    fused). With one (``z``, noise ``sigma_m``),
    aligned to it as PX4 EKF2 does at start: ``b = z - h`` with the exact covariance of that
    difference, ``db = dd + n`` (``d`` the down error): ``Cov(b, .) = Cov(d, .)`` and
    ``Var(b) = Var(d) + sigma_m^2``. A pressure altitude is off the ellipsoidal height by the
    geoid (within +-100 m) and the day's QNH (tens of metres); with the offset at 0 +- 10 m
    every baro sample of such a log fell outside the gate and the baro was never fused."""
    L, cfg = platform.layout, platform.cfg
    sb = L.sdx("baro_bias")
    baro = cfg.sensors.get("baro")
    if baro_h is None or not math.isfinite(baro_h) or baro is None or not baro.enabled:
        P[sb, sb] = baro_bias_sigmas(cfg)[0] ** 2
        return
    d, b = platform.down_dx, sb.start
    x[L.sx("baro_bias")] = baro_h - x[L.sx("pos")][2]
    P[b, :] = P[d, :]
    P[:, b] = P[:, d]
    P[b, b] = P[d, d] + float(config_sigma(cfg, "baro", 1)[0]) ** 2


def _init_wind(
    platform: VdmPlatform, nav: ConventionalState, x: Arr, P: Arr, tas: float | None
) -> None:
    """Wind and mean wind. The conventional (or airspeed-derived) wind ``w`` with covariance
    ``C`` initialises the mean ``wm = w_NE`` with ``Cov(wm) = C_NE``; the gust ``w - wm`` is
    independent of it with the Gauss-Markov sigma, so ``Cov(w_NE) = C_NE + sigma_g^2 I`` and
    ``Cov(w_NE, wm) = C_NE``."""
    L, wsig = platform.layout, platform.cfg.filter.init_wind_sigma
    if nav.wind_n is not None:
        x[L.sx("wind")] = nav.wind_n
        wc = np.asarray(nav.wind_cov if nav.wind_cov is not None else np.eye(3) * wsig * wsig)
    else:
        if tas is not None:
            x[L.sx("wind")] = np.asarray(nav.v_n) - quat_to_dcm(x[L.sx("quat")]) @ [tas, 0.0, 0.0]
        wc = np.eye(3) * wsig * wsig
    sw, sm = L.sdx("wind"), L.sdx("wind_mean")
    w0 = sw.start
    x[L.sx("wind_mean")] = x[L.sx("wind")][:2]
    P[sw, sw] = wc
    g2 = (
        platform.tuning.wind.horizontal_sigma**2
        if platform.tuning.wind.horizontal_tau_s > 0
        else 0.0
    )
    P[w0 : w0 + 2, w0 : w0 + 2] += g2 * np.eye(2)
    P[sm, sm] = wc[:2, :2]
    P[w0 : w0 + 2, sm] = wc[:2, :2]
    P[sm, w0 : w0 + 2] = wc[:2, :2]


def _cap_block(P: Arr, block: slice, sigma_max: float) -> None:
    """Scale the rows and columns of ``block`` so no 1-sigma exceeds ``sigma_max`` (0: no cap);
    ``D P D`` with a diagonal ``D <= 1`` stays positive definite."""
    if sigma_max <= 0:
        return
    sd = np.sqrt(np.diag(P)[block])
    scale = np.minimum(1.0, sigma_max / np.maximum(sd, 1e-300))
    P[block, :] *= scale[:, None]
    P[:, block] *= scale[None, :]
