"""Numba kernels of the hot path that the resource manager's epochs run (``core/kernels.py``)."""

from __future__ import annotations

import numpy as np
import pytest

from vdm_estimator.core.kernels import save_if_finite


def test_save_if_finite_copies_a_finite_state() -> None:
    rng = np.random.default_rng(0)
    x, P = rng.normal(size=7), rng.normal(size=(6, 6))
    x_good, P_good = np.zeros(7), np.zeros((6, 6))
    assert save_if_finite(x, P, x_good, P_good)
    assert np.array_equal(x_good, x) and np.array_equal(P_good, P)


@pytest.mark.parametrize("where", ["x", "P_diag"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_save_if_finite_keeps_the_last_good_state(where: str, bad: float) -> None:
    x, P = np.ones(7), np.eye(6)
    x_good, P_good = np.full(7, 2.0), np.full((6, 6), 3.0)
    if where == "x":
        x[4] = bad
    else:
        P[5, 5] = bad
    assert not save_if_finite(x, P, x_good, P_good)
    assert np.all(x_good == 2.0) and np.all(P_good == 3.0)


def test_off_diagonal_non_finite_is_not_checked() -> None:
    # as the guard it replaces: only the state and the covariance diagonal are checked
    x, P = np.ones(3), np.eye(3)
    P[0, 1] = np.nan
    x_good, P_good = np.zeros(3), np.zeros((3, 3))
    assert save_if_finite(x, P, x_good, P_good)
    assert np.isnan(P_good[0, 1])
