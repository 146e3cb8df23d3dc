"""Shared simulated flights for the simulator tests (each simulated once per session)."""

from __future__ import annotations

from pathlib import Path

import pytest

from vdm_estimator.sim.output import write_flight
from vdm_estimator.sim.runner import SimRun, SimSettings, simulate


@pytest.fixture(scope="session")
def short_run() -> SimRun:
    """The 90-s ``short`` TP2 flight, seed 3."""
    return simulate("short", SimSettings(seed=3))


@pytest.fixture(scope="session")
def short_flight(short_run: SimRun, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``short_run`` written as a flight log."""
    path = tmp_path_factory.mktemp("sim") / "short.mcap"
    write_flight(short_run, path)
    return path
