"""Contract tests run over every registered platform (both layouts) and sensor.

A new plug-in is tested by registering it (``PLATFORMS`` / ``SENSORS``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.messages import Airspeed, Baro, GnssPos, GnssVel, ImuSample, Rpm
from vdm_estimator.config import load_platform_config
from vdm_estimator.platforms import PLATFORMS, load_platform
from vdm_estimator.platforms.base import VdmPlatform
from vdm_estimator.platforms.reduction import reduce_platform
from vdm_estimator.sensors import SENSORS

MSG = {
    "imu": ImuSample(0, "t", (0.1, -0.2, -9.7), (0.01, 0.02, -0.01), 0.01),
    "gnss_pos": GnssPos(0, "t", (math.radians(46.5), math.radians(6.6), 505.0), (1.0, 1.0, 2.0)),
    "gnss_vel": GnssVel(0, "t", (24.0, 1.0, 0.5), (0.05, 0.05, 0.1)),
    "baro": Baro(0, "t", 503.0, 1.0),
    "airspeed": Airspeed(0, "t", 24.0, 0.5),
    "rpm": Rpm(0, "t", 4500.0, 60.0),
}


def flying_state(pl: VdmPlatform, rng: np.random.Generator) -> np.ndarray:
    L = pl.layout
    x = np.zeros(pl.n_x)
    x[L.sx("pos")] = [math.radians(46.5), math.radians(6.6), 500.0]
    x[L.sx("vel")] = [24.0, 1.0, 0.3]
    q = np.array([1.0, 0.02, 0.05, 0.1]) + 0.01 * rng.normal(size=4)
    x[L.sx("quat")] = q / np.linalg.norm(q)
    x[L.sx("omega")] = [0.01, -0.02, 0.03]
    x[L.sx("act")] = [70.0] + [0.02] * (len(pl.cfg.actuators) - 1)
    x[L.sx("wind")] = [2.0, -1.0, 0.0]
    x[L.sx("bias_f")] = [0.01, -0.02, 0.03]
    x[L.sx("bias_w")] = [1e-4, -2e-4, 3e-4]
    if not pl.reduced:
        x[L.sx("coef")] = pl.cfg.coefficient_values()[: L.sx("coef").stop - L.sx("coef").start]
        prior = {c.name: c.value for c in pl.cfg.coefficients}
        x[L.sx("coef")] = [prior[n] for n in pl.model.coef_names]
    return x


def platforms() -> list[tuple[str, bool]]:
    return [(n, r) for n in PLATFORMS for r in (False, True)]


@pytest.mark.parametrize(("name", "reduced"), platforms())
def test_platform_contract(name: str, reduced: bool) -> None:
    cfg = load_platform_config(name)
    pl = load_platform(cfg, reduced)
    rng = np.random.default_rng(0)
    x = flying_state(pl, rng)
    u = np.full(pl.n_u, 0.1)
    u[0] = 0.5
    # sizes and finiteness of f, F, G, qc
    xd, F, G = np.zeros(pl.n_x), np.zeros((pl.n_dx, pl.n_dx)), np.zeros((pl.n_dx, pl.n_w))
    pl.f(x, u, xd)
    pl.F(x, u, F)
    pl.G(x, u, G)
    assert np.all(np.isfinite(xd)) and np.all(np.isfinite(F)) and np.all(np.isfinite(G))
    assert pl.qc.shape == (pl.n_w,) and np.all(pl.qc >= 0)
    # retract / local are inverse and the retraction keeps a unit quaternion
    dx = 1e-3 * rng.normal(size=pl.n_dx)
    out = np.zeros(pl.n_x)
    pl.retract(x, dx, out)
    assert np.linalg.norm(out[pl.quat]) == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(pl.local(out, x), dx, atol=1e-9)
    # F matches a finite difference of f through the retraction (a few columns, always the
    # position, velocity, wind and mean-wind ones). The position rows are checked with a larger
    # step: a position (lat/lon in rad) resolves ~1e-9 m, so eps * dt must be well above that.
    pos = L_rows(pl, "pos")
    cols = {*rng.choice(pl.n_dx, 6, replace=False), *L_rows(pl, "pos"), *L_rows(pl, "vel"),
            *L_rows(pl, "wind"), *L_rows(pl, "wind_mean")}  # fmt: skip
    for j in sorted(int(c) for c in cols):
        fine = _fd_column(pl, x, u, xd, j, eps=1e-6, dt=1e-4)
        coarse = _fd_column(pl, x, u, xd, j, eps=1e-2, dt=1e-2)
        col = fine.copy()
        col[pos] = coarse[pos]
        tol = 1e-3 * (1 + np.abs(F[:, j]).max())
        assert np.allclose(col, F[:, j], rtol=1e-2, atol=tol), (j, col - F[:, j])


def L_rows(pl: VdmPlatform, block: str) -> list[int]:
    s = pl.layout.sdx(block)
    return list(range(s.start, s.stop))


def _fd_column(
    pl: VdmPlatform, x: np.ndarray, u: np.ndarray, xd: np.ndarray, j: int, eps: float, dt: float
) -> np.ndarray:
    """Column j of F by central differences of the error-state growth over dt."""
    e = np.zeros(pl.n_dx)
    e[j] = eps
    xp, xm, fp, fm = np.zeros(pl.n_x), np.zeros(pl.n_x), np.zeros(pl.n_x), np.zeros(pl.n_x)
    pl.retract(x, e, xp)
    pl.retract(x, -e, xm)
    pl.f(xp, u, fp)
    pl.f(xm, u, fm)
    x1, xp1, xm1 = x + dt * xd, xp + dt * fp, xm + dt * fm
    return (pl.local(xp1, x1) - pl.local(xm1, x1) - 2 * e) / (2 * eps * dt)


@pytest.mark.parametrize("pname", list(PLATFORMS))
@pytest.mark.parametrize("sname", list(SENSORS))
def test_sensor_contract(pname: str, sname: str) -> None:
    cfg = load_platform_config(pname)
    for reduced in (False, True):
        pl = load_platform(cfg, reduced)
        s = SENSORS[sname](cfg.sensors[sname])
        s.bind(pl)
        z, R = s.measurement(MSG[sname])
        assert z.shape == (s.dim,) and R.shape == (s.dim, s.dim)
        assert np.all(np.linalg.eigvalsh(R) > 0) and s.gate > 0
        x = flying_state(pl, np.random.default_rng(1))
        u = np.array([0.5] + [0.1] * (pl.n_u - 1))
        y, H = np.zeros(s.dim), np.zeros((s.dim, pl.n_dx))
        s.observe(x, u, z, y, H)
        # H is the derivative of -y along the retraction (finite differences)
        rng = np.random.default_rng(2)
        for j in rng.choice(pl.n_dx, 8, replace=False):
            e = np.zeros(pl.n_dx)
            e[j] = 1e-4  # larger step: lat/lon residuals cancel digits at 1e-6 m
            xp, xm, yp, ym = np.zeros(pl.n_x), np.zeros(pl.n_x), np.zeros(s.dim), np.zeros(s.dim)
            pl.retract(x, e, xp)
            pl.retract(x, -e, xm)
            s.observe(xp, u, z, yp, np.zeros_like(H))
            s.observe(xm, u, z, ym, np.zeros_like(H))
            num = -(yp - ym) / 2e-4
            assert np.allclose(num, H[:, j], rtol=1e-3, atol=1e-5 * (1 + np.abs(H).max()))
        with pytest.raises(TypeError, match=sname):
            s.measurement(object())


@pytest.mark.parametrize("name", list(PLATFORMS))
def test_reduction_keeps_estimate_and_covariance(name: str) -> None:
    cfg = load_platform_config(name)
    full = load_platform(cfg)
    x = flying_state(full, np.random.default_rng(3))
    A = np.random.default_rng(4).normal(size=(full.n_dx, full.n_dx))
    P = A @ A.T + np.eye(full.n_dx)
    red, convert = reduce_platform(full, x)
    xr, Pr = convert(x, P)
    assert xr.shape == (red.n_x,) and Pr.shape == (red.n_dx, red.n_dx)
    for b in red.layout.state_blocks:
        assert np.array_equal(xr[red.layout.sx(b)], x[full.layout.sx(b)])
    for b in red.layout.error_blocks:
        for c in red.layout.error_blocks:
            Pf = P[full.layout.sdx(b), full.layout.sdx(c)]
            assert np.array_equal(Pr[red.layout.sdx(b), red.layout.sdx(c)], Pf)
    # frozen coefficients are the full state's estimates
    est = full.coefficient_estimates(x)
    assert red.coefficient_estimates(xr) == pytest.approx(est)
    # no jump: same derivative of the common blocks
    u = np.array([0.5] + [0.1] * (full.n_u - 1))
    fd, rd = np.zeros(full.n_x), np.zeros(red.n_x)
    full.f(x, u, fd)
    red.f(xr, u, rd)
    assert np.allclose(rd, convert(fd, P)[0], rtol=1e-9, atol=1e-12)
