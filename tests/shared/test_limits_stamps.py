"""Plausibility limits and the flight-clock stamp guard (no Zenoh: the service-level behaviour
is tested over real sessions in tests/services/test_svc_faults.py)."""

from __future__ import annotations

import math

import pytest

from shared.flightlog_codec import encode as fast_encode
from shared.limits import BAD_ACTUATORS, BAD_SIGMA, OUT_OF_RANGE, SampleLimits, check, load_limits
from shared.messages import ControlCommand, GnssPos, GnssVel, ImuSample, MessageError, encode
from shared.stamp_guard import StampGuard
from vdm_estimator.config import resolve_config_path

S = 1_000_000_000


def _imu(f: float = 0.0, w: float = 0.0) -> ImuSample:
    return ImuSample(1, "t", (f, 0.0, -9.8), (w, 0.0, 0.0), 0.01)


def test_limits_from_the_platform_config() -> None:
    lim = load_limits(resolve_config_path("tp2"))
    assert lim.n_actuators == 4
    assert lim.accel_full_scale == pytest.approx(98.0665)
    assert lim.gyro_full_scale == pytest.approx(math.radians(400), rel=1e-4)
    assert check(_imu(50.0, 6.0), lim) is None
    assert check(_imu(1e300), lim)[0] == OUT_OF_RANGE  # type: ignore[index]
    assert check(_imu(0.0, 7.5), lim)[0] == OUT_OF_RANGE  # type: ignore[index]
    cc = ControlCommand(1, "t", tuple([0.1] * 12))
    assert check(cc, lim)[0] == BAD_ACTUATORS  # type: ignore[index]
    assert check(ControlCommand(1, "t", (0.5,)), lim)[0] == BAD_ACTUATORS  # type: ignore[index]
    assert check(ControlCommand(1, "t", (0.5, 0.0, 0.1, -0.1)), lim) is None


def test_gnss_sigma_must_be_positive() -> None:
    lim = SampleLimits()
    ok = GnssPos(1, "t", (0.8, 0.1, 300.0), (1.0, 1.0, 2.0))
    assert check(ok, lim) is None
    assert check(GnssPos(1, "t", ok.lla, (0.0, 1.0, 2.0)), lim)[0] == BAD_SIGMA  # type: ignore[index]
    bad_v = GnssVel(1, "t", (20.0, 0.0, 0.0), (0.1, -0.1, 0.1))
    assert check(bad_v, lim)[0] == BAD_SIGMA  # type: ignore[index]
    assert check(GnssPos(1, "t", (0.8, 4.0, 300.0), (1, 1, 1)), lim)[0] == OUT_OF_RANGE  # type: ignore[index]


def test_one_future_sample_never_moves_the_clock() -> None:
    g = StampGuard(max_ahead_s=2.0, confirm=10)
    t = 1000 * S
    assert g.check(t) is None
    assert g.check(t + 600 * S) is not None  # +600 s: future
    assert g.check(t + 86_400 * S) is not None  # +1 day
    assert g.check(t + S // 100) is None and g.clock_ns == t + S // 100
    assert g.check(t + 3 * S // 2) is None  # a 1.5-s gap is accepted at once
    assert g.jumps == 0


def test_a_real_jump_is_accepted_after_confirmation() -> None:
    g = StampGuard(max_ahead_s=2.0, confirm=10)
    g.check(0)
    t = 30 * S  # ingest restarted 30 s later: samples every 10 ms from there
    verdicts = [g.check(t + i * S // 100) for i in range(12)]
    assert all(v is not None for v in verdicts[:9]) and verdicts[9] is None
    assert verdicts[10] is None and g.jumps == 1


def test_host_clock_bounds_even_the_first_sample() -> None:
    now = 5000 * S
    g = StampGuard(host_ahead_s=1.0, now_ns=lambda: now)
    assert g.check(now + 10 * S) is not None
    assert g.check(now) is None


def test_encode_refuses_non_finite() -> None:
    bad = ImuSample(1, "t", (math.nan, 0.0, 0.0), (0.0, 0.0, 0.0), 0.01)
    for enc in (encode, fast_encode):
        with pytest.raises(MessageError, match="f_b"):
            enc(bad)
    inf = GnssPos(1, "t", (0.8, 0.1, math.inf), (1.0, 1.0, 1.0))
    with pytest.raises(MessageError, match="lla"):
        fast_encode(inf)


def test_resync_takes_the_next_stamp_as_the_clock() -> None:
    g = StampGuard(max_ahead_s=2.0, confirm=10)
    assert g.check(0) is None
    g.resync()  # samples were lost (an inbox overflowed)
    assert g.check(30 * S) is None and g.clock_ns == 30 * S and g.resyncs == 1
    assert g.check(90 * S) is not None  # the guard holds again from the new clock
