"""Fixtures for the symbolic/generated-model tests."""

from __future__ import annotations

import pytest

from vdm_estimator.layout import Model, load_model

from .helpers import MODELS

#: Compiled (numba) for TP2; plain-Python bodies for ConcordeS to keep a cold test run short
#: (test_compiled_matches_python checks that both paths agree).
JIT = {"tp2": True, "concordes": False}


@pytest.fixture(params=MODELS, ids=lambda m: f"{m[0]}_{m[1]}")
def model(request: pytest.FixtureRequest) -> Model:
    plat, variant = request.param
    return load_model(plat, variant, jit=JIT[plat])
