"""Flight data -> time-aligned samples for identification.

Inputs are plain arrays (:class:`FlightInputs`), filled from a flight log by
:mod:`vdm_estimator.identify.flight` or built directly by tests.  :func:`prepare` produces
:class:`Samples` on a decimated IMU time grid:

* rates and specific force smoothed by a Savitzky-Golay filter, the angular acceleration
  ``omega_dot`` as its first derivative;
* the IMU lever-arm effect of eq. (17) removed: ``f_b = f_imu - (Omega_dot + Omega Omega) r_bI``;
* velocity and attitude from the navigation source (reference or INS/GNSS) interpolated;
* actuator states from the commands through eq. (5) (first-order lag, zero-order-hold command,
  exact discretisation), or from reference actuator states when asked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from scipy.signal import lfilter, lfilter_zi, savgol_filter

from shared.rotations import quat_to_dcm_many as _quat_to_dcm_many
from vdm_estimator.config import PlatformConfig

Arr = npt.NDArray[np.float64]


class IdentificationError(ValueError):
    """Bad input for identification (names what is wrong and where)."""


#: navigation sources of :func:`vdm_estimator.identify.flight.load_flight`, the default first
NAV_SOURCES = ("giinav", "reference")
#: what each source is, for the CLI's summary
NAV_SOURCE_TEXT = {
    "giinav": "GiiNav INS/GNSS solution over the log",
    "reference": "the log's reference trajectory (simulator truth)",
}


@dataclass
class FlightInputs:
    """Raw flight arrays; times in seconds from a common origin (GPS time).

    t_imu (N,), f_imu (N, 3) [m/s^2], w_imu (N, 3) [rad/s] at the IMU (interval end stamps,
    ``imu_dt`` the averaging interval [s]); nav_t (M,), v_n (M, 3), q_nb (M, 4) from the
    navigation source; cmd_t (K,), u (K, n_u) normalised commands; gnss_t (G,) GNSS fix times.
    """

    t_imu: Arr
    f_imu: Arr
    w_imu: Arr
    nav_t: Arr
    v_n: Arr
    q_nb: Arr
    cmd_t: Arr
    u: Arr
    gnss_t: Arr
    imu_dt: float = 0.0
    act_ref: Arr | None = None  #: (M, n_act) reference actuator states at nav_t
    wind_ref: Arr | None = None  #: (M, 3) reference wind at nav_t [m/s]
    nav_source: str = "reference"
    tas_t: Arr | None = None  #: (P,) pitot sample times [s]
    tas: Arr | None = None  #: (P,) pitot true airspeed along body x [m/s]
    tas_sigma: float = 0.5  #: pitot white noise 1-sigma [m/s]
    h_mean: float = math.nan  #: mean GNSS height of the flight [m] (its air density), NaN: none
    truth: dict[str, float] = field(default_factory=dict)
    label: str = "<memory>"
    has_reference: bool = False  #: the log has a reference trajectory (used or not)


@dataclass
class Samples:
    """Aligned samples (N on the decimated grid): t [s], v_n, R_nb (N, 3, 3), omega, omega_dot,
    f_b (at the centre of mass), act (N, n_act), wind_ref (N, 3) or None."""

    t: Arr
    v_n: Arr
    R_nb: Arr
    omega: Arr
    omega_dot: Arr
    f_b: Arr
    act: Arr
    wind_ref: Arr | None
    tas: Arr | None = None  #: (N,) pitot airspeed [m/s] (NaN where none), or None
    tas_sigma: float = 0.5
    h_mean: float = math.nan  #: mean height [m] (``FlightInputs.h_mean``)


def quat_to_dcm_many(q: Arr) -> Arr:
    """``R_nb`` (N, 3, 3) from scalar-first Hamilton quaternions ``q`` (N, 4)."""
    return _quat_to_dcm_many(q / np.linalg.norm(q, axis=1, keepdims=True))


def _interp(t: Arr, tp: Arr, xp: Arr) -> Arr:
    return np.stack([np.interp(t, tp, xp[:, k]) for k in range(xp.shape[1])], axis=1)


def _interp_quat(t: Arr, tp: Arr, q: Arr) -> Arr:
    q = q.copy()
    flip = np.sum(q[1:] * q[:-1], axis=1) < 0.0
    sign = np.cumprod(np.concatenate([[1.0], np.where(flip, -1.0, 1.0)]))
    qi = _interp(t, tp, q * sign[:, None])
    return qi / np.linalg.norm(qi, axis=1, keepdims=True)


def simulate_actuators(t: Arr, cmd_t: Arr, u: Arr, cfg: PlatformConfig) -> Arr:
    """Actuator states (len(t), n_act) from commands through eq. (5).

    ``a_dot = (g(u) - a) / tau`` (``g`` the actuator's ``gain u + offset`` or its measured table)
    with the command held between samples; exact
    discretisation on the (uniform) grid ``t``; starts in equilibrium with the first command.
    """
    if u.shape[1] != len(cfg.actuators):
        raise IdentificationError(
            f"commands have {u.shape[1]} channels, config {cfg.path} has {len(cfg.actuators)} "
            f"actuators ({', '.join(cfg.command_names)})"
        )
    idx = np.clip(np.searchsorted(cmd_t, t, side="right") - 1, 0, cmd_t.size - 1)
    held = u[idx]
    dt = float(np.median(np.diff(t)))
    out = np.empty((t.size, u.shape[1]))
    for j, a in enumerate(cfg.actuators):
        target = a.target(held[:, j])
        e = np.exp(-dt / a.tau)
        # a[k] = e a[k-1] + (1 - e) target[k-1]: the command at t[k] acts after t[k].
        b, den = [0.0, 1.0 - e], [1.0, -e]
        out[:, j], _ = lfilter(b, den, target, zi=lfilter_zi(b, den) * target[0])
    return out


def _savgol_window(dt: float, span_s: float) -> int:
    w = max(5, int(round(span_s / dt)) | 1)
    return w


def prepare(
    fi: FlightInputs,
    cfg: PlatformConfig,
    window: tuple[float, float] | None = None,
    rate_hz: float = 25.0,
    smooth_s: float = 0.04,
    actuator_source: str = "commands",
) -> Samples:
    """Aligned, smoothed, lever-arm corrected samples over ``window`` (seconds, inclusive).

    Raises :class:`IdentificationError` for missing streams or a window without data.
    """
    t_mid = fi.t_imu - 0.5 * fi.imu_dt
    lo, hi = window if window is not None else (-np.inf, np.inf)
    lo = max(lo, fi.nav_t[0] if fi.nav_t.size else np.inf, fi.cmd_t[0] if fi.cmd_t.size else lo)
    hi = min(hi, fi.nav_t[-1] if fi.nav_t.size else -np.inf)
    sel = (t_mid >= lo) & (t_mid <= hi)
    if np.count_nonzero(sel) < 20:
        raise IdentificationError(
            f"{fi.label}: fewer than 20 IMU samples with navigation data in the window "
            f"[{lo:.1f}, {hi:.1f}] s"
        )
    t = t_mid[sel]
    dt = float(np.median(np.diff(t)))
    w = _savgol_window(dt, smooth_s)
    if w >= t.size:
        raise IdentificationError(f"{fi.label}: window too short for smoothing ({t.size} samples)")
    omega = savgol_filter(fi.w_imu[sel], w, 3, axis=0)
    omega_dot = savgol_filter(fi.w_imu[sel], w, 3, deriv=1, delta=dt, axis=0)
    f_imu = savgol_filter(fi.f_imu[sel], w, 3, axis=0)
    r = np.asarray(cfg.r_bI)
    f_b = f_imu - np.cross(omega_dot, r) - np.cross(omega, np.cross(omega, r))
    if actuator_source == "reference":
        if fi.act_ref is None:
            raise IdentificationError(
                f"{fi.label}: --actuators reference: no reference actuator states "
                "(simulator logs only, with --nav-source reference)"
            )
        act = _interp(t, fi.nav_t, fi.act_ref)[:, : len(cfg.actuators)]
    else:
        act = simulate_actuators(t, fi.cmd_t, fi.u, cfg)
    step = max(1, int(round(1.0 / (rate_hz * dt))))
    k = slice(w // 2, t.size - w // 2, step)  # drop the filter's edge samples
    tk = t[k]
    wind = None if fi.wind_ref is None else _interp(tk, fi.nav_t, fi.wind_ref)
    tas = None
    if fi.tas is not None and fi.tas_t is not None and fi.tas.size > 1:
        tas = np.interp(tk, fi.tas_t, fi.tas, left=np.nan, right=np.nan)
    return Samples(
        t=tk,
        v_n=_interp(tk, fi.nav_t, fi.v_n),
        R_nb=quat_to_dcm_many(_interp_quat(tk, fi.nav_t, fi.q_nb)),
        omega=omega[k],
        omega_dot=omega_dot[k],
        f_b=f_b[k],
        act=act[k],
        wind_ref=wind,
        tas=tas,
        tas_sigma=fi.tas_sigma,
        h_mean=fi.h_mean,
    )
