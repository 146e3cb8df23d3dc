"""Shared truth trajectories (generated once per session; generation costs seconds)."""

from __future__ import annotations

import numpy as np
import pytest

from vdm_estimator.giinav.testing import Truth, generate, manoeuvring_profile

LLA0 = np.array([np.radians(46.52), np.radians(6.63), 650.0])
LEVER = np.array([0.4, 0.05, -0.25])
WIND = (4.0, -3.0, 0.0)


@pytest.fixture(scope="session")
def truth_coast() -> Truth:
    """8-minute manoeuvring flight, no wind, no lever arm (perfect-IMU coasting)."""
    return generate(manoeuvring_profile(480.0, seed=3), 480.0, LLA0)


@pytest.fixture(scope="session")
def truth_wind() -> Truth:
    """5-minute manoeuvring flight in constant wind, zero alpha (zero sideslip), lever arm."""
    prof = manoeuvring_profile(300.0, seed=1, psi0=2.0, alpha0=0.0, wind_n=WIND)
    return generate(prof, 300.0, LLA0, lever_gnss=LEVER)
