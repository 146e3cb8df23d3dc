"""With ``atmosphere.model: isa`` the VDM's air density follows its height state, the forces
scale with it and its height derivative is in ``F`` and in the IMU's ``H`` (finite
differences); with ``constant`` (the default) it stays the configured ``rho``."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from shared.atmosphere import isa_density
from tests.core.test_contract import MSG, _fd_column, flying_state
from vdm_estimator.config import load_platform_config
from vdm_estimator.platforms import load_platform
from vdm_estimator.sensors import SENSORS


@pytest.mark.parametrize("name", ["tp2", "concordes"])
def test_density_follows_the_height_state(name: str) -> None:
    cfg = dataclasses.replace(load_platform_config(name), atmosphere="isa")
    pl = load_platform(cfg)
    x = flying_state(pl, np.random.default_rng(7))
    x[pl.layout.sx("omega")] = 0.0  # no gyroscopic term: the angular acceleration is M / I
    rho_i = pl.model.p_index("rho")
    u, xd = np.array([0.5] + [0.0] * (pl.n_u - 1)), np.zeros(pl.n_x)
    omega_dot = {}
    for h in (300.0, 3000.0):
        x[pl.layout.sx("pos").start + 2] = h
        pl.f(x, u, xd)
        assert pl.p[rho_i] == pytest.approx(isa_density(h), rel=1e-12)
        omega_dot[h] = xd[pl.layout.sx("omega")].copy()
    # aerodynamic and propeller moments only: the angular acceleration scales with rho
    ratio = isa_density(3000.0) / isa_density(300.0)
    assert np.allclose(omega_dot[3000.0], ratio * omega_dot[300.0], rtol=1e-6, atol=1e-12)
    const = load_platform(load_platform_config(name))
    const.f(x, u, xd)
    assert const.p[rho_i] == cfg.rho


@pytest.mark.parametrize("name", ["tp2", "concordes"])
def test_density_derivative_is_in_the_jacobians(name: str) -> None:
    cfg = dataclasses.replace(load_platform_config(name), atmosphere="isa")
    pl = load_platform(cfg)
    x = flying_state(pl, np.random.default_rng(8))
    u = np.array([0.5] + [0.1] * (pl.n_u - 1))
    xd, F = np.zeros(pl.n_x), np.zeros((pl.n_dx, pl.n_dx))
    pl.f(x, u, xd)
    pl.F(x, u, F)
    j = pl.down_dx
    num = _fd_column(pl, x, u, xd, j, eps=1.0, dt=1e-2)  # a metre: the density's scale
    rows = [i for i in range(pl.n_dx) if i not in range(pl.layout.sdx("pos").stop)]
    assert np.allclose(num[rows], F[rows, j], rtol=1e-3, atol=1e-6), num[rows] - F[rows, j]
    imu = SENSORS["imu"](cfg.sensors["imu"])
    imu.bind(pl)
    z, _ = imu.measurement(MSG["imu"])
    y, H = np.zeros(6), np.zeros((6, pl.n_dx))
    imu.observe(x, u, z, y, H)
    e = np.zeros(pl.n_dx)
    e[j] = 1.0
    xp, xm, yp, ym = np.zeros(pl.n_x), np.zeros(pl.n_x), np.zeros(6), np.zeros(6)
    pl.retract(x, e, xp)
    pl.retract(x, -e, xm)
    imu.observe(xp, u, z, yp, np.zeros_like(H))
    imu.observe(xm, u, z, ym, np.zeros_like(H))
    assert np.allclose(-(yp - ym) / 2.0, H[:, j], rtol=1e-3, atol=1e-7)
    assert np.abs(H[:3, j]).max() > 1e-5  # the specific force does depend on the height
