"""Generated Jacobians F, H_<sensor> against central differences of the generated f, h.

Perturbations go through the same retraction the filter uses (Layout.retract); F is checked
against the finite difference of the exact error-state rate Layout.local_rate.
"""

from __future__ import annotations

import numpy as np
import pytest

from vdm_estimator.layout import Model

from .helpers import Arr, envelope_state, params

SEEDS = (11, 12)


def _steps(model: Model, scale: float = 1.0) -> Arr:
    """Central-difference step per error-state element (NED metres are larger)."""
    steps = np.full(model.layout.n_dx, 1e-5 * scale)
    steps[model.layout.sdx("pos")] = 1e-2 * scale
    return steps


def _fd(fun: object, n_dx: int, steps: Arr) -> Arr:
    cols = []
    for j in range(n_dx):
        e = np.zeros(n_dx)
        e[j] = steps[j]
        cols.append((fun(e) - fun(-e)) / (2 * steps[j]))  # type: ignore[operator]
    return np.array(cols).T


def _assert_close(J: Arr, J_num: Arr, what: str, tol: float = 1e-6) -> None:
    scale = 1e-9 + np.abs(J_num).max(axis=1, keepdims=True)
    rel = np.abs(J - J_num) / scale
    i, j = np.unravel_index(int(rel.argmax()), rel.shape)
    assert rel.max() < tol, f"{what}: entry ({i}, {j}) {J[i, j]} vs numeric {J_num[i, j]}"


@pytest.mark.parametrize("seed", SEEDS)
def test_F_matches_finite_difference_of_error_rate(model: Model, seed: int) -> None:
    lay = model.layout
    x, u = envelope_state(model, np.random.default_rng(seed))
    p = params(model)

    def f(xx: Arr) -> Arr:
        out = np.zeros(lay.n_x)
        model.f(xx, u, p, out)
        return out

    fx = f(x)

    def rate(dx: Arr) -> Arr:
        xx = lay.retract(x, dx)
        return lay.local_rate(xx, f(xx), x, fx)

    F = np.full((lay.n_dx, lay.n_dx), np.nan)
    model.F(x, u, p, F)
    _assert_close(F, _fd(rate, lay.n_dx, _steps(model)), f"{model.name} F")
    assert np.abs(rate(np.zeros(lay.n_dx))).max() < 1e-9


@pytest.mark.parametrize("seed", SEEDS)
def test_H_matches_finite_difference_of_h(model: Model, seed: int) -> None:
    lay = model.layout
    x, u = envelope_state(model, np.random.default_rng(seed))
    p = params(model)
    for sensor, dim in model.sensor_dims.items():

        def h(dx: Arr, sensor: str = sensor, dim: int = dim) -> Arr:
            out = np.zeros(dim)
            model.h[sensor](lay.retract(x, dx), u, p, out)
            return out

        H = np.full((dim, lay.n_dx), np.nan)
        model.H[sensor](x, u, p, H)
        # lat/lon outputs (~1 rad) need larger steps against rounding (eps / step)
        big = sensor == "gnss_pos"
        H_num = _fd(h, lay.n_dx, _steps(model, 100.0 if big else 1.0))
        _assert_close(H, H_num, f"{model.name} H_{sensor}", 2e-5 if big else 1e-6)
        assert np.abs(H).max() > 0.0


def test_G_is_the_documented_noise_input(model: Model) -> None:
    """G: body force noise -> vel rows via R_nb; every other noise block -> identity."""
    from shared.rotations import quat_to_dcm

    lay = model.layout
    x, u = envelope_state(model, np.random.default_rng(3))
    G = np.full((lay.n_dx, model.n_w), np.nan)
    model.G(x, u, params(model), G)
    expected = np.zeros_like(G)
    nb = model.noise_blocks
    expected[lay.sdx("vel"), slice(nb["force"][0], nb["force"][0] + 3)] = quat_to_dcm(
        x[lay.sx("quat")]
    )
    pairs = [("omega", "ang_acc"), ("act", "act"), ("wind", "wind"), ("bias_f", "bias_f"),
             ("bias_w", "bias_w"), ("wind_mean", "wind_mean"),
             ("baro_bias", "baro_bias")]  # fmt: skip
    if "coef" in lay.error_blocks:
        pairs.append(("coef", "coef"))
    for blk, noise in pairs:
        s0, n = nb[noise]
        expected[lay.sdx(blk), s0 : s0 + n] = np.eye(n)
    np.testing.assert_allclose(G, expected, atol=1e-12)
