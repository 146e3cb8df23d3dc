"""Shared truth trajectories (generated once per session; generation costs seconds)."""

from __future__ import annotations

import pytest

from vdm_estimator.giinav.testing import Truth, generate, manoeuvring_profile

from .helpers import LEVER, LLA0, WIND


@pytest.fixture(scope="session")
def truth_coast() -> Truth:
    """8-minute manoeuvring flight, no wind, no lever arm (perfect-IMU coasting)."""
    return generate(manoeuvring_profile(480.0, seed=3), 480.0, LLA0)


@pytest.fixture(scope="session")
def truth_wind() -> Truth:
    """5-minute manoeuvring flight in constant wind, zero alpha (zero sideslip), lever arm."""
    prof = manoeuvring_profile(300.0, seed=1, psi0=2.0, alpha0=0.0, wind_n=WIND)
    return generate(prof, 300.0, LLA0, lever_gnss=LEVER)
