"""Physics of the generated models: WGS84 gravity and radii, Earth rate, singular points, trim."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from scipy.optimize import fsolve

from shared.rotations import quat_from_euler
from vdm_estimator.layout import Model, load_model
from vdm_estimator.symbolic import earth as sym_earth

from .helpers import AEROSONDE, Arr, envelope_state, params


def _num(expr: sp.Expr) -> float:
    return float(expr.subs(sym_earth.EARTH_CONSTANTS))


def _at_rest(model: Model, lat: float, h: float) -> Arr:
    """Zero velocity, zero wind, stopped propeller, level attitude: no aerodynamic force."""
    lay = model.layout
    x = np.zeros(lay.n_x)
    x[lay.sx("pos")] = [lat, 0.3, h]
    x[lay.sx("quat")] = [1.0, 0.0, 0.0, 0.0]
    return x


@pytest.mark.parametrize(("lat", "g_ref"), [(0.0, 9.7803253359), (math.pi / 2, 9.8321849378)])
def test_generated_gravity_is_wgs84_normal_gravity(lat: float, g_ref: float) -> None:
    model = load_model("tp2", "reduced")
    x = _at_rest(model, lat, 0.0)
    out = np.zeros(model.layout.n_x)
    model.f(x, np.zeros(4), params(model), out)
    acc = out[model.layout.sx("vel")]
    assert acc[2] == pytest.approx(g_ref, abs=1e-9)
    np.testing.assert_allclose(acc[:2], 0.0, atol=1e-12)


def test_gravity_decreases_with_height() -> None:
    g0 = _num(sym_earth.normal_gravity(sp.Float(0.7), sp.Float(0.0)))
    g1 = _num(sym_earth.normal_gravity(sp.Float(0.7), sp.Float(1000.0)))
    assert g0 - g1 == pytest.approx(3.086e-3, rel=1e-2)  # free-air gradient ~3.086e-6 /s^2


def test_radii_of_curvature_at_equator_and_pole() -> None:
    M0, N0 = (_num(r) for r in sym_earth.radii(sp.Float(0.0)))
    Mp, Np = (_num(r) for r in sym_earth.radii(sp.pi / 2))
    assert pytest.approx(6335439.327, abs=1e-3) == M0
    assert pytest.approx(6378137.0, abs=1e-6) == N0
    assert Mp == pytest.approx(6399593.626, abs=1e-3)
    assert Np == pytest.approx(6399593.626, abs=1e-3)


def test_attitude_at_rest_turns_against_earth_rate() -> None:
    """q_dot = 1/2 q (x) (-R^T omega_ie): Earth rate 7.292115e-5 rad/s seen by a level body."""
    model = load_model("concordes", "full")
    lat = 0.8
    x = _at_rest(model, lat, 100.0)
    out = np.zeros(model.layout.n_x)
    model.f(x, np.zeros(3), params(model), out)
    w_body = 2.0 * out[model.layout.sx("quat")][1:]
    np.testing.assert_allclose(
        w_body, [-7.292115e-5 * math.cos(lat), 0.0, 7.292115e-5 * math.sin(lat)], atol=1e-15
    )


def _all_outputs(model: Model, x: Arr, u: Arr, p: Arr) -> list[Arr]:
    lay = model.layout
    outs = [np.zeros(lay.n_x), np.zeros((lay.n_dx, lay.n_dx)), np.zeros((lay.n_dx, model.n_w))]
    model.f(x, u, p, outs[0])
    model.F(x, u, p, outs[1])
    model.G(x, u, p, outs[2])
    for s, d in model.sensor_dims.items():
        outs += [np.zeros(d), np.zeros((d, lay.n_dx))]
        model.h[s](x, u, p, outs[-2])
        model.H[s](x, u, p, outs[-1])
    return outs


@pytest.mark.parametrize("case", ["zero_airspeed", "pitch_up_90", "pitch_down_90", "no_prop"])
def test_singular_points_are_finite(model: Model, case: str) -> None:
    lay = model.layout
    x, u = envelope_state(model, np.random.default_rng(5))
    if case == "zero_airspeed":
        x[lay.sx("vel")] = x[lay.sx("wind")]
    elif case.startswith("pitch"):
        sign = 1.0 if case == "pitch_up_90" else -1.0
        x[lay.sx("quat")] = quat_from_euler(0.3, sign * math.pi / 2, 0.2)
        x[lay.sx("wind")] = 0.0
        x[lay.sx("vel")] = [0.0, 0.0, -sign * 20.0]  # flying along the body x axis
    else:
        x[lay.sx("act")][0] = 0.0
    for out in _all_outputs(model, x, u, params(model)):
        assert np.all(np.isfinite(out)), case


def test_aerosonde_trim_gives_zero_accelerations() -> None:
    """Level flight north at 25 m/s: solve alpha, elevator, throttle; all accelerations ~0."""
    model = load_model("tp2", "full")
    lay = model.layout
    p = params(model)
    p[[model.p_index("offset_da"), model.p_index("offset_dr")]] = 0.0
    x0, _ = envelope_state(model, np.random.default_rng(0))
    x0[lay.sx("coef")] = [AEROSONDE[n] for n in model.coef_names]
    x0[lay.sx("pos")] = [0.0, 0.1, 500.0]
    x0[lay.sx("omega")] = 0.0
    x0[lay.sx("wind")] = 0.0
    x0[lay.sx("bias_f")] = 0.0
    x0[lay.sx("bias_w")] = 0.0
    gain_n, gain_de = p[model.p_index("gain_n")], p[model.p_index("gain_de")]
    off_de = p[model.p_index("offset_de")]

    def state(z: Arr) -> tuple[Arr, Arr]:
        alpha, elevator, throttle = z
        x = x0.copy()
        x[lay.sx("quat")] = quat_from_euler(0.0, alpha, 0.0)
        x[lay.sx("vel")] = [25.0, 0.0, 0.0]
        x[lay.sx("act")] = [gain_n * throttle, 0.0, gain_de * elevator + off_de, 0.0]
        return x, np.array([throttle, 0.0, elevator, 0.0])

    def xdot(z: Arr) -> Arr:
        x, u = state(z)
        out = np.zeros(lay.n_x)
        model.f(x, u, p, out)
        return out

    def residual(z: Arr) -> Arr:
        out = xdot(z)
        return np.array([out[lay.sx("vel")][0], out[lay.sx("vel")][2], out[lay.sx("omega")][1]])

    z, _, ok, msg = fsolve(residual, [0.05, -0.2, 0.5], full_output=True)
    assert ok == 1, msg
    alpha, elevator, throttle = z
    assert 0.0 < alpha < math.radians(10.0)
    assert 0.0 < throttle < 1.0
    assert -1.0 < elevator < 0.0  # trailing edge up holds the nose against C_My_alpha < 0
    out = xdot(z)
    np.testing.assert_allclose(out[lay.sx("vel")], 0.0, atol=2e-3)  # transport/Coriolis only
    np.testing.assert_allclose(out[lay.sx("omega")], 0.0, atol=1e-9)
    np.testing.assert_allclose(out[lay.sx("act")], 0.0, atol=1e-9)


def test_compiled_matches_python() -> None:
    """The numba-compiled functions compute what their Python bodies compute."""
    jit, py = load_model("concordes", "reduced"), load_model("concordes", "reduced", jit=False)
    lay = jit.layout
    x, u = envelope_state(jit, np.random.default_rng(8))
    p = params(jit)
    a, b = np.zeros(lay.n_x), np.zeros(lay.n_x)
    jit.f(x, u, p, a)
    py.f(x, u, p, b)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    a2, b2 = np.zeros((3, lay.n_dx)), np.zeros((3, lay.n_dx))
    jit.H["gnss_vel"](x, u, p, a2)
    py.H["gnss_vel"](x, u, p, b2)
    np.testing.assert_allclose(a2, b2, rtol=1e-12, atol=1e-15)
