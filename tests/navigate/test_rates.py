"""The hand-over from GiiNav works at any IMU rate >= 10 Hz and GNSS 1-20 Hz (issue: real-flight
rates). The 200-Hz simulated flight is decimated: IMU interval means over blocks (stamped at the
block's end, as a slower IMU would report), GNSS fixes subsampled."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from shared import keys
from shared.flightlog import read_flight
from shared.messages import ImuSample, Message
from vdm_estimator.config import load_platform_config
from vdm_estimator.navigate import run_navigation
from vdm_estimator.outages import outage_windows_ns
from vdm_estimator.sim.output import write_flight
from vdm_estimator.sim.runner import SimSettings, simulate

NS = 1_000_000_000


@pytest.fixture(scope="module")
def flight200(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rates") / "short200.mcap"
    write_flight(simulate("short", SimSettings(seed=2, imu_rate_hz=200)), path)
    return path


def decimated(
    msgs: Iterator[tuple[str, int, Message]], imu_every: int, gnss_every: int
) -> Iterator[tuple[str, int, Message]]:
    """IMU: the mean of every ``imu_every`` samples, stamped at the last; GNSS: every
    ``gnss_every``-th fix (position and velocity alike)."""
    block: list[ImuSample] = []
    n_gnss = {keys.GNSS_POS: 0, keys.GNSS_VEL: 0}
    for suffix, t, msg in msgs:
        if suffix == keys.IMU and isinstance(msg, ImuSample):
            block.append(msg)
            if len(block) == imu_every:
                f = tuple(np.mean([m.f_b for m in block], axis=0).tolist())
                w = tuple(np.mean([m.omega_b for m in block], axis=0).tolist())
                yield suffix, t, dataclasses.replace(msg, f_b=f, omega_b=w)
                block = []
        elif suffix in n_gnss:
            n_gnss[suffix] += 1
            if (n_gnss[suffix] - 1) % gnss_every == 0:
                yield suffix, t, msg
        else:
            yield suffix, t, msg


@pytest.mark.parametrize(("imu_hz", "gnss_hz"), [(10, 5), (50, 5), (100, 5), (200, 1)])
def test_handover_and_navigation_at_telemetry_rates(
    flight200: Path, imu_hz: int, gnss_hz: int
) -> None:
    # Given the 200-Hz IMU / 5-Hz GNSS flight decimated to imu_hz / gnss_hz, GNSS out at 45-65 s
    log = read_flight(flight200)
    cfg = load_platform_config("tp2")
    outages = outage_windows_ns(log.info.t0_ns, [(45.0, 20.0)])
    msgs = decimated(log.messages(), 200 // imu_hz, 5 // gnss_hz)
    # When it navigates
    raw = run_navigation(msgs, cfg, outages)
    # Then the VDM started before the outage and navigated, finite, through it to the end
    t = raw["t_ns"]
    assert len(t) > 0, f"no VDM solution at {imu_hz}/{gnss_hz} Hz"
    assert t[0] < outages[0][0] - 5 * NS
    assert t[-1] > log.info.t0_ns + 85 * NS
    assert np.isfinite(raw["lla"]).all()
