"""Air data from the accelerometer: a gust-resolving wind for the moment fits (turbulence).

With turbulence the true angle of attack, sideslip and airspeed move at seconds' time scales,
so the air data of a wind constant per segment carry the gusts as errors (on a
light-turbulence flight the moment fits explained 10-30 % of the variance and the
coefficients were attenuated many times).  The force equation (8) is an air-data sensor:
given the force coefficients and the airspeed (the pitot's when the log has one, else that of
the segment wind), the body y and z specific force determine sideslip and angle of attack at
every sample (lift and side force respond to the gusts instantly).  The corrections to the
segment-wind air data are low-passed (:data:`SMOOTH_S`, the accelerometer's and pitot's white
noise) and the moment equations are fitted with the air data of the implied wind
``w = v_n - R_nb V_b``.

What this cannot do is determine the force slopes themselves (``C_Fz_alpha``, ``C_Fy1`` /
``C_Fy_beta``) in turbulence: the force fit's inertial angles carry the gusts as errors in
variables and the slope is attenuated.  :func:`reliability` measures it -- the fraction of the
inertial angle's variance that is not gust, ``1 - var(alpha_in - alpha_acc) / var(alpha_in)``
(the difference low-passed over :data:`GUST_S`, segment means removed) -- and the report
flags the slope and the moment derivatives scaled by it (``C_My_alpha``, ``C_Mx_beta``,
``C_Mz_beta``) below :data:`MIN_RELIABILITY`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.ndimage import uniform_filter1d

from vdm_estimator.identify.preprocess import Samples
from vdm_estimator.identify.regressors import Geometry, PlatformModel, air_data

Arr = npt.NDArray[np.float64]
IntArr = npt.NDArray[np.intp]
GUST_S = 1.0  #: low-pass of the gust estimate in :func:`reliability` [s]
MIN_RELIABILITY = 0.8  #: below: the flight's inertial angle is mostly gust (slope attenuated)


def body_velocity(V: Arr, alpha: Arr, beta: Arr) -> Arr:
    """``V_b`` (N, 3) [m/s] from airspeed [m/s], angle of attack and sideslip [rad]."""
    cb = np.cos(beta)
    return np.stack([V * np.cos(alpha) * cb, V * np.sin(beta), V * np.sin(alpha) * cb], axis=1)


def invert_forces(
    s: Samples, F_b: Arr, V: Arr, alpha0: Arr, beta0: Arr,
    model: PlatformModel, geo: Geometry, theta: Arr, iters: int = 5,
) -> tuple[Arr, Arr]:  # fmt: skip
    """Angle of attack and sideslip [rad] per sample such that the modelled body y and z force
    (``design(...)['force'] @ theta``, coefficients with nuisance columns) equals ``F_b``
    (N, 3) [N] at airspeed ``V`` [m/s]: vectorised Newton with a finite-difference Jacobian."""
    a, b = alpha0.copy(), beta0.copy()
    eps = 1e-4

    def yz(al: Arr, be: Arr) -> Arr:
        ad = air_data(body_velocity(V, al, be), geo.rho)
        F = (model.design(ad, s.omega, s.act, geo)["force"] @ theta).reshape(-1, 3)
        return F[:, 1:]

    for _ in range(iters):
        f0 = yz(a, b)
        da = (yz(a + eps, b) - f0) / eps
        db = (yz(a, b + eps) - f0) / eps
        r = F_b[:, 1:] - f0
        det = da[:, 1] * db[:, 0] - da[:, 0] * db[:, 1]
        ok = np.abs(det) > 1e-9
        det = np.where(ok, det, 1.0)
        # [[db_y, da_y], [db_z, da_z]] [d_beta, d_alpha] = [r_y, r_z]
        dbeta = np.where(ok, (r[:, 0] * da[:, 1] - r[:, 1] * da[:, 0]) / det, 0.0)
        dalpha = np.where(ok, (db[:, 0] * r[:, 1] - db[:, 1] * r[:, 0]) / det, 0.0)
        a = np.clip(a + dalpha, -0.5, 0.5)
        b = np.clip(b + dbeta, -0.5, 0.5)
    return a, b


def airspeed(s: Samples, V_seg: Arr) -> tuple[Arr, str]:
    """Airspeed [m/s]: the pitot's (gaps filled from ``V_seg``) or ``V_seg``, and the source."""
    if s.tas is None or np.count_nonzero(np.isfinite(s.tas)) < 10:
        return V_seg, "segment wind"
    return np.where(np.isfinite(s.tas), s.tas, V_seg), "pitot"


#: Low-pass of the accelerometer's corrections to the segment-wind air data [s]: airspeed
#: (pitot noise), angle of attack (lift responds to the gusts within the IMU's smoothing),
#: sideslip (the side force is small: its noise dominates below ~0.5 s).
SMOOTH_S: dict[str, float] = {"V": 1.0, "alpha": 0.08, "beta": 0.5}


def _lowpass(x: Arr, span_s: float, dt: float) -> Arr:
    n = max(1, int(round(span_s / dt)))
    return np.asarray(uniform_filter1d(x, n, mode="nearest")) if n > 1 else x


def fine_wind(
    s: Samples, wind_seg: Arr, model: PlatformModel, geo: Geometry, theta_force: Arr,
    F_b: Arr,
) -> tuple[Arr, str]:  # fmt: skip
    """Gust-resolving wind (N, 3) [m/s] NED from the accelerometer air data, and the airspeed
    source.  ``wind_seg`` (N, 3) is the segment wind per sample (start and fallback); the
    accelerometer's corrections to its air data are low-passed per :data:`SMOOTH_S`."""
    ad0 = air_data(np.einsum("nji,nj->ni", s.R_nb, s.v_n - wind_seg), geo.rho)
    V, src = airspeed(s, ad0.V)
    al, be = invert_forces(s, F_b, V, ad0.alpha, ad0.beta, model, geo, theta_force)
    dt = float(np.median(np.diff(s.t))) if s.t.size > 1 else 1.0
    V_b = body_velocity(
        ad0.V + _lowpass(V - ad0.V, SMOOTH_S["V"], dt),
        ad0.alpha + _lowpass(al - ad0.alpha, SMOOTH_S["alpha"], dt),
        ad0.beta + _lowpass(be - ad0.beta, SMOOTH_S["beta"], dt),
    )
    return s.v_n - np.einsum("nij,nj->ni", s.R_nb, V_b), src


def reliability(
    s: Samples, wind_seg: Arr, wind_fine: Arr, seg: IntArr, geo: Geometry
) -> dict[str, float]:
    """Fraction of the segment-wind angle of attack / sideslip variance that is not gust
    (1: calm air; near 0: the inertial angles are mostly turbulence), segment means removed."""
    ad_s = air_data(np.einsum("nji,nj->ni", s.R_nb, s.v_n - wind_seg), geo.rho)
    ad_f = air_data(np.einsum("nji,nj->ni", s.R_nb, s.v_n - wind_fine), geo.rho)
    out = {}
    dt = float(np.median(np.diff(s.t))) if s.t.size > 1 else 1.0
    for name, x, xf in (("alpha", ad_s.alpha, ad_f.alpha), ("beta", ad_s.beta, ad_f.beta)):
        u = _lowpass(x - xf, GUST_S, dt)  # gusts are slow; the accelerometer's noise is not
        xs = x.copy()
        for k in np.unique(seg):
            m = seg == k
            u[m] -= np.mean(u[m])
            xs[m] -= np.mean(xs[m])
        var = float(np.mean(xs * xs))
        out[name] = float(1.0 - np.mean(u * u) / var) if var > 0 else 0.0
    return out
