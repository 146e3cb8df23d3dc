"""A flight thinned to telemetry rates (``vdm_estimator.sim.link_rates``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shared import keys
from shared.flightlog import read_flight
from shared.messages import ControlCommandRaw, ImuSample
from vdm_estimator.sim.link_rates import LinkRates, stream_rate_hz, write_thinned


@pytest.fixture(scope="module")
def thin(short_flight: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("link") / "short-10-1-3hz.mcap"
    write_thinned(short_flight, out, LinkRates(10.0, 1.0, 3.0))
    return out


def test_rates_of_the_thinned_streams(short_flight: Path, thin: Path) -> None:
    # Given the 90-s flight (IMU 100 Hz, GNSS 5 Hz, commands 50 Hz) thinned to 10 / 1 / 3 Hz
    full, log = read_flight(short_flight), read_flight(thin)
    # Then each thinned stream has its asked rate and the others are copied unchanged
    assert stream_rate_hz(log, keys.IMU) == pytest.approx(10.0, rel=0.01)
    assert stream_rate_hz(log, keys.GNSS_POS) == pytest.approx(1.0, rel=0.02)
    assert stream_rate_hz(log, keys.CC_RAW) == pytest.approx(3.0, rel=0.03)
    assert stream_rate_hz(log, keys.CC) == pytest.approx(3.0, rel=0.03)
    assert log.count(keys.REFERENCE_TRUTH) == full.count(keys.REFERENCE_TRUTH)
    assert log.count(keys.TIME_SYNC) == full.count(keys.TIME_SYNC)
    # position and velocity keep the same epochs
    pos = log.arrays(keys.GNSS_POS)["t_ns"]
    np.testing.assert_array_equal(pos, log.arrays(keys.GNSS_VEL)["t_ns"])
    assert log.info.extra["link_rates_hz"] == "10-1-3hz"
    assert log.info.t0_ns == full.info.t0_ns and log.info.outages == full.info.outages


def test_imu_blocks_are_interval_means(short_flight: Path, thin: Path) -> None:
    # Given the full-rate IMU and its 10-Hz blocks
    src = [m for m in read_flight(short_flight).stream(keys.IMU) if isinstance(m, ImuSample)]
    out = [m for m in read_flight(thin).stream(keys.IMU) if isinstance(m, ImuSample)]
    by_stamp = {m.t_ns: i for i, m in enumerate(src)}
    # Then every block is stamped at a source sample and is the dt-weighted mean of the samples
    # since the previous block, its dt their span
    for prev, blk in zip(out[:20], out[1:21], strict=True):
        i0, i1 = by_stamp[prev.t_ns] + 1, by_stamp[blk.t_ns] + 1
        part = src[i0:i1]
        dt = np.array([m.dt_s for m in part])
        assert blk.dt_s == pytest.approx(dt.sum())
        assert blk.dt_s == pytest.approx(0.1, abs=0.006)
        np.testing.assert_allclose(blk.f_b, dt @ np.array([m.f_b for m in part]) / dt.sum())
        np.testing.assert_allclose(blk.omega_b, dt @ np.array([m.omega_b for m in part]) / dt.sum())


def test_commands_slotted_on_the_autopilot_clock(thin: Path) -> None:
    raw = [m for m in read_flight(thin).stream(keys.CC_RAW) if isinstance(m, ControlCommandRaw)]
    slots = [m.t_ap_ns // (1_000_000_000 // 3) for m in raw]
    assert len(set(slots)) == len(slots)  # one per 1/3-s slot of the autopilot clock


def test_streams_not_above_the_rate_are_copied(short_flight: Path, tmp_path: Path) -> None:
    out = tmp_path / "same.mcap"
    write_thinned(short_flight, out, LinkRates(100.0, 5.0, 50.0))
    full, log = read_flight(short_flight), read_flight(out)
    for s in (keys.IMU, keys.GNSS_POS, keys.CC_RAW):
        assert log.count(s) == full.count(s)


@pytest.mark.parametrize(
    ("text", "what"),
    [("10,5", "IMU,GNSS,COMMANDS"), ("10,a,3", "not numbers"), ("10,0,3", "gnss_hz")],
)
def test_bad_rates_named(text: str, what: str) -> None:
    with pytest.raises(ValueError, match=what):
        LinkRates.parse(text)
