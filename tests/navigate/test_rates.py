"""The hand-over from GiiNav works at any IMU rate >= 10 Hz and GNSS 1-20 Hz (issue: real-flight
rates). The 200-Hz simulated flight is thinned by ``vdm_estimator.sim.link_rates``: IMU interval
means over blocks (stamped at the block's end, as a slower IMU would report), GNSS fixes
subsampled, the commands left at 50 Hz."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shared.flightlog import read_flight
from vdm_estimator.config import load_platform_config
from vdm_estimator.navigate import run_navigation
from vdm_estimator.outages import outage_windows_ns
from vdm_estimator.sim.link_rates import LinkRates, thinned
from vdm_estimator.sim.output import write_flight
from vdm_estimator.sim.runner import SimSettings, simulate

NS = 1_000_000_000


@pytest.fixture(scope="module")
def flight200(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rates") / "short200.mcap"
    write_flight(simulate("short", SimSettings(seed=2, imu_rate_hz=200)), path)
    return path


@pytest.mark.parametrize(("imu_hz", "gnss_hz"), [(10, 5), (50, 5), (100, 5), (200, 1)])
def test_handover_and_navigation_at_telemetry_rates(
    flight200: Path, imu_hz: int, gnss_hz: int
) -> None:
    # Given the 200-Hz IMU / 5-Hz GNSS flight decimated to imu_hz / gnss_hz, GNSS out at 45-65 s
    log = read_flight(flight200)
    cfg = load_platform_config("tp2")
    outages = outage_windows_ns(log.info.t0_ns, [(45.0, 20.0)])
    msgs = thinned(log, LinkRates(imu_hz, gnss_hz, 50.0))
    # When it navigates
    raw = run_navigation(msgs, cfg, outages)
    # Then the VDM started before the outage and navigated, finite, through it to the end
    t = raw["t_ns"]
    assert len(t) > 0, f"no VDM solution at {imu_hz}/{gnss_hz} Hz"
    assert t[0] < outages[0][0] - 5 * NS
    assert t[-1] > log.info.t0_ns + 85 * NS
    assert np.isfinite(raw["lla"]).all()
