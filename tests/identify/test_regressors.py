"""Regressors vs the generated VDM (eq. (4), (8)-(15), (21)-(26)) and the actuator model (5)."""

from __future__ import annotations

import importlib

import numpy as np
import pytest
from conftest import config

from shared.earth import gravity_n, omega_en_n, omega_ie_n
from shared.rotations import quat_from_euler, quat_to_dcm
from vdm_estimator.identify.preprocess import simulate_actuators
from vdm_estimator.identify.regressors import air_data, model_for, predict
from vdm_estimator.identify.solver import geometry


@pytest.mark.parametrize("name", ["tp2", "concordes"])
def test_regressors_match_generated_model(name: str) -> None:
    G = importlib.import_module(f"vdm_estimator.generated.{name}_full")
    cfg = config(name)
    model = model_for(cfg.kind)
    assert model.all_names == tuple(G.COEF_NAMES)
    rng = np.random.default_rng(3)
    sb = G.STATE_BLOCKS
    for _ in range(5):
        x = np.zeros(G.N_X)
        x[0:3] = [0.8, 0.1, 500.0]
        x[3:6] = [20.0, 3.0, 1.0] + rng.normal(0, 2, 3)
        q = quat_from_euler(*rng.uniform(-0.4, 0.4, 3))
        x[6:10] = q
        x[10:13] = rng.normal(0, 0.3, 3)
        coef = cfg.coefficient_values() * rng.uniform(0.5, 1.5, G.COEF_NAMES.__len__())
        x[sb["coef"][0] : sb["coef"][0] + sb["coef"][1]] = coef
        a0, na = sb["act"]
        x[a0 : a0 + na] = np.concatenate([[90.0], rng.normal(0, 0.1, na - 1)])
        w0 = sb["wind"][0]
        x[w0 : w0 + 3] = rng.normal(0, 3, 3)
        out = np.zeros(G.N_X)
        G.f(x, np.zeros(G.N_U), cfg.param_vector(G.P_NAMES), out)
        R = quat_to_dcm(q)
        V_b = R.T @ (x[3:6] - x[w0 : w0 + 3])
        vals = dict(zip(G.COEF_NAMES, coef, strict=True))
        omega = x[None, 10:13]
        pr = predict(
            model.build(air_data(V_b[None], cfg.rho), omega, x[None, a0 : a0 + na], geometry(cfg)),
            model,
            vals,
        )
        inertia = np.array(cfg.inertia)
        M = np.array([pr["Mx"][0], pr["My"][0], pr["Mz"][0]])
        w = x[10:13]
        np.testing.assert_allclose(
            out[10:13], np.linalg.solve(inertia, M - np.cross(w, inertia @ w)), rtol=1e-6, atol=1e-8
        )
        lat, h, v = x[0], x[2], x[3:6]
        vdot = (
            R @ (pr["force"][0] / cfg.mass)
            + gravity_n(lat, h)
            - np.cross(2 * omega_ie_n(lat) + omega_en_n(lat, h, v), v)
        )
        np.testing.assert_allclose(out[3:6], vdot, rtol=1e-6, atol=1e-6)


def test_actuator_lag_step_response() -> None:
    cfg = config("tp2")
    t = np.arange(0.0, 1.0, 0.01)
    u = np.array([[0.2, 0.0, 0.0, 0.0], [0.8, 1.0, -1.0, 0.5]])
    a = simulate_actuators(t, np.array([0.0, 0.1]), u, cfg)
    for j, act in enumerate(cfg.actuators):
        start, end = act.gain * u[0, j] + act.offset, act.gain * u[1, j] + act.offset
        expect = np.where(t <= 0.1, start, end + (start - end) * np.exp(-(t - 0.1) / act.tau))
        np.testing.assert_allclose(a[:, j], expect, atol=1e-9 * max(1.0, abs(end)))


def test_force_rows_are_body_axes() -> None:
    """Pure lift at alpha: body force = R_bw^T [0, 0, -L] has a forward component L sin(alpha)."""
    cfg = config("tp2")
    model = model_for(cfg.kind)
    alpha = 0.1
    V_b = 20.0 * np.array([[np.cos(alpha), 0.0, np.sin(alpha)]])
    vals = dict.fromkeys(model.all_names, 0.0)
    vals["C_Fz1"] = -1.0
    F = predict(
        model.build(air_data(V_b, cfg.rho), np.zeros((1, 3)), np.zeros((1, 4)), geometry(cfg)),
        model,
        vals,
    )["force"][0]
    lift = 0.5 * cfg.rho * 400.0 * cfg.S
    np.testing.assert_allclose(F, [lift * np.sin(alpha), 0.0, -lift * np.cos(alpha)], rtol=1e-5)
