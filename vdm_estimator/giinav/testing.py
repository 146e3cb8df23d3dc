"""Truth-trajectory generator producing consistent IMU, GNSS, airspeed and truth over WGS84.

The trajectory is defined analytically in air-relative terms: airspeed ``V(t)``, flight-path angle
``gamma(t)`` and turn rate ``psi_dot(t)`` are sums of raised-cosine steps (C1 smooth), the wind
``w_n`` is constant. Attitude is coordinated flight: yaw = heading ``psi``, pitch = ``gamma +
alpha0``, roll = ``atan(V psi_dot / g0)``. Ground velocity ``v_n = V u(gamma, psi) + w_n``.
Position is integrated from ``v_n`` with a DOP853 solver (rtol 1e-12) over the rotating Earth, and
the IMU outputs (interval averages of ``f_b`` and ``omega_ib^b``, stamped at the interval end) are
computed by 4-point Gauss-Legendre quadrature of the exact kinematic expressions
``f_b = R_bn (v_n_dot + (2 w_ie + w_en) x v_n - g_n)``, ``omega_ib^b = omega_nb^b + R_bn w_in^n``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba as nb
import numpy as np
import numpy.typing as npt
from scipy.integrate import solve_ivp

from shared import earth
from shared.rotations import dcm_to_quat, euler_from_quat
from vdm_estimator.giinav._kernels import gravity_k, radii_k
from vdm_estimator.giinav.baselines import SensorEvent
from vdm_estimator.giinav.config import ImuNoise

Arr = npt.NDArray[np.float64]
G0 = 9.80665


@dataclass(frozen=True)
class SmoothSteps:
    """``x(t) = x0 + sum_k delta_k S((t - t_k)/T_k)``, S a raised-cosine step (0 -> 1)."""

    x0: float
    steps: tuple[tuple[float, float, float], ...] = ()  # (t_k [s], T_k [s], delta_k)

    def eval(self, t: Arr) -> tuple[Arr, Arr, Arr, Arr]:
        """Value, first and second derivative, and time integral from 0, each shape of ``t``."""
        if not self.steps:
            z = np.zeros_like(t)
            return z + self.x0, z, z.copy(), self.x0 * t
        st = np.asarray(self.steps, float)
        tk, T, dk = st[None, :, 0], st[None, :, 1], st[None, :, 2]
        tt = t[:, None]
        u = np.clip((tt - tk) / T, 0.0, 1.0)
        inside = (tt > tk) & (tt < tk + T)
        w = math.pi / T
        x = self.x0 + (dk * 0.5 * (1.0 - np.cos(math.pi * u))).sum(axis=1)
        d1 = np.where(inside, dk * 0.5 * w * np.sin(math.pi * u), 0.0).sum(axis=1)
        d2 = np.where(inside, dk * 0.5 * w**2 * np.cos(math.pi * u), 0.0).sum(axis=1)
        ii = T * (0.5 * u - np.sin(math.pi * u) / (2.0 * math.pi)) + np.maximum(tt - tk - T, 0.0)
        integ = self.x0 * t + (dk * ii).sum(axis=1)
        return x, d1, d2, integ


@dataclass(frozen=True)
class FlightProfile:
    """Air-relative flight profile: speed [m/s], flight path [rad], turn rate [rad/s]."""

    speed: SmoothSteps
    gamma: SmoothSteps
    turn_rate: SmoothSteps
    psi0: float = 0.0
    alpha0: float = 0.0
    wind_n: tuple[float, float, float] = (0.0, 0.0, 0.0)


def manoeuvring_profile(
    duration_s: float,
    seed: int = 0,
    speed0: float = 25.0,
    psi0: float = 0.3,
    alpha0: float = 0.04,
    wind_n: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> FlightProfile:
    """Straight legs, coordinated turns (up to ~0.15 rad/s), climbs/descents, speed changes."""
    rng = np.random.default_rng(seed)
    sp: list[tuple[float, float, float]] = []
    ga: list[tuple[float, float, float]] = []
    tr: list[tuple[float, float, float]] = []
    t, rate, gam, spd = 5.0, 0.0, 0.0, speed0
    while t < duration_s - 20.0:
        new_rate = float(rng.choice([-0.15, -0.1, 0.0, 0.0, 0.1, 0.15]))
        tr.append((t, 4.0, new_rate - rate))
        rate = new_rate
        new_gam = float(rng.choice([-0.06, 0.0, 0.0, 0.08]))
        ga.append((t + 2.0, 5.0, new_gam - gam))
        gam = new_gam
        new_spd = float(np.clip(spd + rng.normal(0.0, 2.0), 20.0, 30.0))
        sp.append((t + 1.0, 6.0, new_spd - spd))
        spd = new_spd
        t += float(rng.uniform(15.0, 30.0))
    tr.append((t, 4.0, -rate))
    ga.append((t, 5.0, -gam))
    return FlightProfile(
        SmoothSteps(speed0, tuple(sp)),
        SmoothSteps(0.0, tuple(ga)),
        SmoothSteps(0.0, tuple(tr)),
        psi0=psi0,
        alpha0=alpha0,
        wind_n=wind_n,
    )


@dataclass
class Truth:
    """Consistent truth and sensor data. Times are GPS ns (int64).

    ``t_ns`` (K+1,) are the IMU epochs; ``lla``/``v_n``/``q_nb`` truth at those epochs (shapes
    (K+1, 3), (K+1, 3), (K+1, 4)); ``f_b``/``omega_b`` (K, 3) are the IMU interval averages
    stamped at ``t_ns[1:]``. GNSS at ``gnss_idx`` (indices into ``t_ns``): antenna ``gnss_lla``
    and ``gnss_v_n``. ``tas`` (K+1,) true airspeed along body x. ``euler`` (K+1, 3) roll/pitch/yaw.
    """

    t_ns: npt.NDArray[np.int64]
    lla: Arr
    v_n: Arr
    q_nb: Arr
    euler: Arr
    f_b: Arr
    omega_b: Arr
    gnss_idx: npt.NDArray[np.int64]
    gnss_lla: Arr
    gnss_v_n: Arr
    tas: Arr
    lever_gnss: Arr = field(default_factory=lambda: np.zeros(3))
    wind_n: Arr = field(default_factory=lambda: np.zeros(3))


def _kinematics(p: FlightProfile, t: Arr) -> tuple[Arr, Arr, Arr, Arr, Arr]:
    """v_n, v_n_dot, R_nb (N,3,3), omega_nb^b (N,3), air velocity in NED (N,3)."""
    V, Vd, _, _ = p.speed.eval(t)
    g, gd, _, _ = p.gamma.eval(t)
    r, rd, _, ri = p.turn_rate.eval(t)
    psi = p.psi0 + ri
    cg, sg, cp, s_p = np.cos(g), np.sin(g), np.cos(psi), np.sin(psi)
    u = np.stack([cg * cp, cg * s_p, -sg], axis=1)
    ud = np.stack([-sg * gd * cp - cg * s_p * r, -sg * gd * s_p + cg * cp * r, -cg * gd], axis=1)
    v_air = V[:, None] * u
    v = v_air + np.asarray(p.wind_n)[None, :]
    vd = Vd[:, None] * u + V[:, None] * ud
    xr = V * r / G0
    phi = np.arctan(xr)
    phid = (Vd * r + V * rd) / G0 / (1.0 + xr**2)
    th = g + p.alpha0
    thd = gd
    cf, sf, ct, st = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th)
    w_nb = np.stack([phid - r * st, thd * cf + r * sf * ct, -thd * sf + r * cf * ct], axis=1)
    R = np.empty((t.size, 3, 3))
    R[:, 0, 0] = ct * cp
    R[:, 0, 1] = sf * st * cp - cf * s_p
    R[:, 0, 2] = cf * st * cp + sf * s_p
    R[:, 1, 0] = ct * s_p
    R[:, 1, 1] = sf * st * s_p + cf * cp
    R[:, 1, 2] = cf * st * s_p - sf * cp
    R[:, 2, 0] = -st
    R[:, 2, 1] = sf * ct
    R[:, 2, 2] = cf * ct
    return v, vd, R, w_nb, v_air


def _earth_terms(lat: Arr, h: Arr, v: Arr) -> tuple[Arr, Arr, Arr]:
    """w_ie^n, w_en^n (N,3) and gravity magnitude (N,) (vectorised shared.earth formulas)."""
    wie = np.stack([earth.OMEGA_IE * np.cos(lat), 0 * lat, -earth.OMEGA_IE * np.sin(lat)], axis=1)
    M, N, g = _radii_gravity(lat, h)
    wen = np.stack([v[:, 1] / (N + h), -v[:, 0] / (M + h), -v[:, 1] * np.tan(lat) / (N + h)], 1)
    return wie, wen, g


@nb.njit(cache=True)
def _radii_gravity(lat: Arr, h: Arr) -> tuple[Arr, Arr, Arr]:
    """Vectorised radii (M, N) and normal gravity (numba copies of shared.earth, tested)."""
    M = np.empty_like(lat)
    N = np.empty_like(lat)
    g = np.empty_like(lat)
    for i in range(lat.size):
        M[i], N[i] = radii_k(lat[i])
        g[i] = gravity_k(lat[i], h[i])
    return M, N, g


def _imu_at(p: FlightProfile, t: Arr, pos: Arr) -> tuple[Arr, Arr]:
    """Exact f_b and omega_ib^b (N,3) at times t with positions pos (N,3)."""
    v, vd, R, w_nb, _ = _kinematics(p, t)
    wie, wen, g = _earth_terms(pos[:, 0], pos[:, 2], v)
    f_n = vd + np.cross(2.0 * wie + wen, v)
    f_n[:, 2] -= g
    f_b = np.einsum("nji,nj->ni", R, f_n)
    w_ib = w_nb + np.einsum("nji,nj->ni", R, wie + wen)
    return f_b, w_ib


def generate(
    profile: FlightProfile,
    duration_s: float,
    lla0: Arr,
    imu_rate_hz: float = 100.0,
    gnss_rate_hz: float = 10.0,
    lever_gnss: Arr | None = None,
    t0_ns: int = 1_000_000_000_000,
) -> Truth:
    """Generate the truth trajectory and noise-free sensor data (see :class:`Truth`)."""
    lever = np.zeros(3) if lever_gnss is None else np.asarray(lever_gnss, float)
    n_imu = int(round(duration_s * imu_rate_hz))
    dt = 1.0 / imu_rate_hz
    t: Arr = np.arange(n_imu + 1, dtype=np.float64) * dt

    def rhs(tt: float, y: Arr) -> Arr:
        v = _kinematics(profile, np.array([tt]))[0][0]
        return earth.d_inv(float(y[0]), float(y[2])) * v

    sol = solve_ivp(
        rhs,
        (0.0, t[-1]),
        np.asarray(lla0, float),
        method="DOP853",
        rtol=1e-12,
        atol=[1e-14, 1e-14, 1e-7],
        dense_output=True,
        max_step=2.0,
    )
    lla = sol.sol(t).T
    xg, wg = np.polynomial.legendre.leggauss(4)
    tq = (t[:-1, None] + dt * (0.5 + 0.5 * xg[None, :])).ravel()
    f_q, w_q = _imu_at(profile, tq, sol.sol(tq).T)
    wts = 0.5 * wg
    f_b = (f_q.reshape(n_imu, 4, 3) * wts[None, :, None]).sum(axis=1)
    om_b = (w_q.reshape(n_imu, 4, 3) * wts[None, :, None]).sum(axis=1)
    v, _, R, w_nb, v_air = _kinematics(profile, t)
    q = np.array([dcm_to_quat(Ri) for Ri in R])
    eul = np.array([euler_from_quat(qi) for qi in q])
    tas = np.einsum("nji,nj->ni", R, v_air)[:, 0]
    step = int(round(imu_rate_hz / gnss_rate_hz))
    gi = np.arange(step, n_imu + 1, step)
    g_lla = lla[gi].copy()
    g_v = v[gi].copy()
    for j, k in enumerate(gi):
        off_n = R[k] @ lever
        g_lla[j] += earth.d_inv(float(lla[k, 0]), float(lla[k, 2])) * off_n
        g_v[j] += R[k] @ np.cross(w_nb[k], lever)
    t_ns = t0_ns + np.round(t * 1e9).astype(np.int64)
    return Truth(
        t_ns,
        lla,
        v,
        q,
        eul,
        f_b,
        om_b,
        gi,
        g_lla,
        g_v,
        tas,
        lever,
        np.asarray(profile.wind_n, float),
    )


@dataclass(frozen=True)
class SensorSim:
    """Sensor error settings for :func:`sensor_events` (IMU errors from an ImuNoise)."""

    gnss_pos_sigma: tuple[float, float, float] = (1.0, 1.0, 2.0)
    gnss_vel_sigma: float = 0.05
    gnss_latency_s: float = 0.0
    airspeed_rate_hz: float = 10.0
    airspeed_sigma: float = 0.3
    seed: int = 0


def imu_errors(truth: Truth, imu: ImuNoise, rng: np.random.Generator) -> tuple[Arr, Arr, Arr, Arr]:
    """Noisy IMU (f_b, omega_b) and the true biases (K,3) each: turn-on + Gauss-Markov + white."""
    k = truth.f_b.shape[0]
    dt = (truth.t_ns[1] - truth.t_ns[0]) * 1e-9
    ba = rng.normal(0.0, imu.accel_bias_init_sigma, 3) + _gm(
        rng, k, dt, imu.accel_bias_sigma, imu.accel_bias_tau
    )
    bg = rng.normal(0.0, imu.gyro_bias_init_sigma, 3) + _gm(
        rng, k, dt, imu.gyro_bias_sigma, imu.gyro_bias_tau
    )
    f = truth.f_b + ba + rng.normal(0.0, imu.vrw / math.sqrt(dt), (k, 3))
    w = truth.omega_b + bg + rng.normal(0.0, imu.arw / math.sqrt(dt), (k, 3))
    return f, w, ba, bg


def _gm(rng: np.random.Generator, k: int, dt: float, sigma: float, tau: float) -> Arr:
    """First-order Gauss-Markov sequences (k, 3), stationary sigma, time constant tau [s]."""
    if tau <= 0 or sigma == 0:
        return np.zeros((k, 3))
    a = math.exp(-dt / tau)
    e = rng.normal(0.0, sigma * math.sqrt(1 - a * a), (k, 3))
    out = np.empty((k, 3))
    out[0] = rng.normal(0.0, sigma, 3)
    for i in range(1, k):
        out[i] = a * out[i - 1] + e[i]
    return out


def sensor_events(
    truth: Truth, imu: ImuNoise, sim: SensorSim
) -> tuple[list[SensorEvent], Arr, Arr]:
    """Time-ordered events (IMU, GNSS pos/vel with latency, airspeed) and true biases (ba, bg)."""
    rng = np.random.default_rng(sim.seed)
    f, w, ba, bg = imu_errors(truth, imu, rng)
    ev: list[tuple[int, int, SensorEvent]] = []
    for k in range(f.shape[0]):
        t = int(truth.t_ns[k + 1])
        ev.append((t, 0, SensorEvent(t, "imu", f[k], w[k])))
    sp = np.asarray(sim.gnss_pos_sigma)
    lat_ns = int(round(sim.gnss_latency_s * 1e9))
    for j, k in enumerate(truth.gnss_idx):
        t = int(truth.t_ns[k])
        lla = truth.gnss_lla[j].copy()
        M, N = earth.radii(float(lla[0]))
        e = rng.normal(0.0, 1.0, 3) * sp
        lla += np.array([e[0] / (M + lla[2]), e[1] / ((N + lla[2]) * math.cos(lla[0])), -e[2]])
        v = truth.gnss_v_n[j] + rng.normal(0.0, sim.gnss_vel_sigma, 3)
        ev.append((t + lat_ns, 1, SensorEvent(t, "gnss_pos", lla, sp.copy())))
        ev.append((t + lat_ns, 2, SensorEvent(t, "gnss_vel", v, np.full(3, sim.gnss_vel_sigma))))
    if sim.airspeed_rate_hz > 0:
        step = max(1, int(round(1e9 / sim.airspeed_rate_hz / (truth.t_ns[1] - truth.t_ns[0]))))
        for k in range(step, truth.t_ns.size, step):
            t = int(truth.t_ns[k])
            tas = truth.tas[k] + rng.normal(0.0, sim.airspeed_sigma)
            ev.append((t, 3, SensorEvent(t, "airspeed", np.array([tas]))))
    ev.sort(key=lambda e: (e[0], e[1]))
    return [e[2] for e in ev], ba, bg
