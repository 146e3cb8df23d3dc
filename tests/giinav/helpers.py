"""Test helpers: run GiiNav over a simulated flight and record errors and NEES."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from shared import earth
from shared.rotations import quat_conj, quat_exp, quat_log, quat_mult, quat_to_dcm
from vdm_estimator.giinav import GiiNav, GiiNavConfig, ImuNoise
from vdm_estimator.giinav.baselines import in_outage
from vdm_estimator.giinav.testing import SensorSim, Truth, sensor_events

LLA0 = np.array([np.radians(46.52), np.radians(6.63), 650.0])
LEVER = np.array([0.4, 0.05, -0.25])
WIND = (4.0, -3.0, 0.0)


@dataclass
class Record:
    """Per-second samples: time [s from start], NED position error [m], velocity error,
    body attitude error [rad], NEES (3 blocks), and the 15x15 covariances."""

    t: np.ndarray
    pos_err: np.ndarray
    vel_err: np.ndarray
    att_err: np.ndarray
    nees: np.ndarray
    P: np.ndarray
    wind: np.ndarray
    nav: GiiNav


def perturbed_start(truth: Truth, nav: GiiNav, seed: int, att_sigma: float = 0.02) -> None:
    """Initialise the EKF at t0 with errors drawn from its own initial covariance."""
    rng = np.random.default_rng(seed)
    q0 = truth.q_nb[0]
    nav.initialise(int(truth.t_ns[0]), truth.lla[0], truth.v_n[0], q0)
    P0 = nav.ekf.P.copy()
    e = rng.multivariate_normal(np.zeros(9), P0[0:9, 0:9])
    x = nav.ekf.x
    x[6:10] = quat_mult(q0, quat_exp(-e[6:9]))  # q_true = q_hat Exp(dth)
    lat, h = truth.lla[0, 0], truth.lla[0, 2]
    x[0:3] = truth.lla[0] - earth.d_inv(lat, h) * e[0:3]
    x[3:6] = truth.v_n[0] - e[3:6]


def run_flight(
    truth: Truth,
    imu: ImuNoise,
    sim: SensorSim,
    cfg: GiiNavConfig,
    init_seed: int | None = 7,
    outages: Sequence[tuple[float, float]] = (),
) -> Record:
    """Run over the flight (``init_seed`` None: align in the air), sample once per second."""
    ev, _, _ = sensor_events(truth, imu, sim)
    nav = GiiNav(cfg)
    if init_seed is not None:
        perturbed_start(truth, nav, init_seed)
    t0 = int(truth.t_ns[0])
    outs = [(t0 + int(a * 1e9), t0 + int(b * 1e9)) for a, b in outages]
    rec: dict[str, list[np.ndarray]] = {k: [] for k in ("t", "p", "v", "a", "n", "P", "w")}
    n_imu = 0
    for e in ev:
        if e.kind == "imu":
            assert e.b is not None
            nav.process_imu(e.t_ns, e.a, e.b)
            n_imu += 1
            if n_imu % 100 == 0 and nav.aligned:
                _record(nav, truth, n_imu, rec)
        elif e.kind == "gnss_pos":
            nav.set_gnss_enabled(not in_outage(e.t_ns, outs))
            assert e.b is not None
            nav.process_gnss_pos(e.t_ns, e.a, e.b)
        elif e.kind == "gnss_vel":
            nav.set_gnss_enabled(not in_outage(e.t_ns, outs))
            assert e.b is not None
            nav.process_gnss_vel(e.t_ns, e.a, e.b)
        elif e.kind == "airspeed":
            nav.process_airspeed(e.t_ns, float(e.a[0]))
    arr = {k: np.array(v) for k, v in rec.items()}
    return Record(arr["t"], arr["p"], arr["v"], arr["a"], arr["n"], arr["P"], arr["w"], nav)


def _record(nav: GiiNav, truth: Truth, k: int, rec: dict[str, list[np.ndarray]]) -> None:
    s = nav.solution()
    assert s.t_ns == truth.t_ns[k]
    dp = earth.lla_to_ned(truth.lla[k], s.lla)
    dv = truth.v_n[k] - s.v_n
    da = quat_log(quat_mult(quat_conj(s.q_nb), truth.q_nb[k]))
    P = s.covariance
    nees = [
        float(e @ np.linalg.solve(P[i : i + 3, i : i + 3], e))
        for i, e in ((0, dp), (3, dv), (6, da))
    ]
    rec["t"].append(np.array((truth.t_ns[k] - truth.t_ns[0]) * 1e-9))
    rec["p"].append(dp)
    rec["v"].append(dv)
    rec["a"].append(da)
    rec["n"].append(np.array(nees))
    rec["P"].append(P[0:15, 0:15])
    rec["w"].append(s.wind_n if s.wind_n is not None else np.zeros(3))
    _ = quat_to_dcm


def horiz(e: np.ndarray) -> np.ndarray:
    """Horizontal norm of (N, 3) NED errors."""
    return np.asarray(np.hypot(e[:, 0], e[:, 1]))
