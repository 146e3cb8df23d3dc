"""Layout helpers: named slices, retract/local round trips, clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from vdm_estimator.layout import Model, load_model

from .helpers import envelope_state


def test_local_inverts_retract(model: Model) -> None:
    lay = model.layout
    rng = np.random.default_rng(4)
    x, _ = envelope_state(model, rng)
    dx = rng.normal(0, 0.1, lay.n_dx)
    dx[lay.sdx("pos")] = rng.normal(0, 50.0, 3)
    x2 = lay.retract(x, dx)
    np.testing.assert_allclose(np.linalg.norm(x2[lay.sx("quat")]), 1.0, atol=1e-12)
    np.testing.assert_allclose(lay.local(x2, x), dx, rtol=1e-9, atol=1e-9)


def test_position_error_is_ned_metres() -> None:
    model = load_model("tp2", "reduced", jit=False)
    lay = model.layout
    x, _ = envelope_state(model, np.random.default_rng(2))
    dx = np.zeros(lay.n_dx)
    dx[lay.sdx("pos")] = [100.0, 0.0, -10.0]  # 100 m north, 10 m up
    x2 = lay.retract(x, dx)
    assert x2[lay.sx("pos")][0] > x[lay.sx("pos")][0]
    assert x2[lay.sx("pos")][2] == pytest.approx(x[lay.sx("pos")][2] + 10.0)


def test_slices_and_errors() -> None:
    lay = load_model("tp2", "full", jit=False).layout
    assert lay.sx("coef") == slice(13, 34)
    assert lay.sdx("att") == slice(6, 9)
    with pytest.raises(KeyError, match="no state block 'att'"):
        lay.sx("att")
    with pytest.raises(ValueError, match="dx has shape"):
        lay.retract(np.zeros(lay.n_x), np.zeros(lay.n_x))
    with pytest.raises(ValueError, match="unknown model"):
        load_model("tp3", "full")
