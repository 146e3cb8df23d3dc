"""MAVLink: a pymavlink peer posing as PX4 feeds ingest over real UDP on loopback."""

from __future__ import annotations

import math
import os
import threading
import time
from datetime import UTC, datetime, timedelta
from typing import Any

os.environ.setdefault("MAVLINK20", "1")  # PX4 speaks MAVLink 2; pymavlink reads this at import
import numpy as np
import pytest
import zenoh
from pymavlink import mavutil  # noqa: E402
from svc_helpers import free_port, query_status, spawn_service, stop_service, wait_for

from services.ingest import px4
from shared import keys
from shared.atmosphere import isa_density
from shared.messages import Airspeed, Baro, ControlCommandRaw, GnssPos, ImuSample, TimeSync, decode

BOOT0_US = 5_000_000
UTC0_US = 1_700_000_000_300_000
#: UTC0_US as GPS time [ns]: counted from 1980-01-06, 18 leap seconds ahead of UTC
EPOCH_S = (datetime(1980, 1, 6, tzinfo=UTC) - datetime(1970, 1, 1, tzinfo=UTC)).days * 86_400
GPS0_NS = UTC0_US * 1000 - EPOCH_S * 10**9 + 18 * 10**9
N_IMU = 200
#: air data in HIGHRES_IMU: the static pressure of 500 m (ISA) and the dynamic one of 25 m/s
P_500_HPA = 954.61
DP_HPA = 0.5 * isa_density(500.0) * 25.0**2 / 100.0
AIR_FIELDS = px4.ABS_PRESSURE | px4.DIFF_PRESSURE  # pressure_alt not marked: computed


def test_pressure_conversions() -> None:
    # SCALED_PRESSURE (hPa): the baro is the ISA pressure altitude, the pitot sqrt(2 dp / rho)
    sp = mavutil.mavlink.MAVLink_scaled_pressure_message(1000, P_500_HPA, DP_HPA, 2150)
    baro, tas = px4.scaled_pressure_air(sp, 7)
    assert isinstance(baro, Baro) and baro.h_m == pytest.approx(500.0, abs=0.1)
    assert isinstance(tas, Airspeed) and tas.tas_mps == pytest.approx(25.0, abs=0.01)
    assert baro.t_ns == tas.t_ns == 7 and baro.sigma_m == 0.0  # the config's sigma applies
    # a differential pressure of exactly 0: no pitot fitted; no static pressure: nothing
    no_pitot = mavutil.mavlink.MAVLink_scaled_pressure_message(1000, P_500_HPA, 0.0, 2150)
    assert px4.scaled_pressure_air(no_pitot, 7)[1] is None
    assert px4.scaled_pressure_air(mavutil.mavlink.MAVLink_scaled_pressure_message(
        1000, 0.0, DP_HPA, 2150), 7) == (None, None)  # fmt: skip
    # HIGHRES_IMU: only the fields its fields_updated marks; a marked pressure_alt is taken
    hi = mavutil.mavlink.MAVLink_highres_imu_message(
        0, 0, 0, -9.8, 0, 0, 0, 0, 0, 0, P_500_HPA, DP_HPA, 321.0, 40.0, px4.PRESSURE_ALT
    )
    baro, tas = px4.highres_air(hi, 7)
    assert baro is not None and baro.h_m == 321.0 and tas is None
    hi.fields_updated = 0
    assert px4.highres_air(hi, 7) == (None, None)


def test_system_time_pair_is_gps_time_from_1980() -> None:
    utc = datetime(2026, 12, 17, 9, 30, 0, 250_000, tzinfo=UTC)
    msg = mavutil.mavlink.MAVLink_system_time_message(int(utc.timestamp()) * 10**6 + 250_000, 7)
    since = utc + timedelta(seconds=18) - datetime(1980, 1, 6, tzinfo=UTC)
    gps_ns = (since.days * 86_400 + since.seconds) * 10**9 + since.microseconds * 1000
    assert px4.system_time_pair(msg) == (7_000_000, gps_ns)
    assert px4.system_time_pair(mavutil.mavlink.MAVLink_system_time_message(0, 7)) is None


def test_pwm_and_unwrap() -> None:
    assert px4.normalise_pwm(1500, "surface") == 0.0 and px4.normalise_pwm(2000, "throttle") == 1.0
    assert px4.normalise_pwm(900, "throttle") == 0.0 and px4.normalise_pwm(1000, "surface") == -1.0
    u = px4.Unwrapper()
    u.see(2**32 + 10)
    assert u.unwrap(5) == 2**32 + 5 and u.unwrap(2**32 - 3) == 2**32 - 3
    with pytest.raises(ValueError, match="channel"):
        px4.parse_servo_map("17:surface")


def feed_px4(conn: Any, got_timesync: list[int]) -> None:
    """100 Hz IMU, 10 Hz GPS and SYSTEM_TIME, 50 Hz servo outputs: 2 s, paced in real time."""
    for k in range(N_IMU):
        t_us = BOOT0_US + k * 10_000
        if k % 10 == 0:
            conn.mav.system_time_send(UTC0_US + k * 10_000, t_us // 1000)
            conn.mav.gps_raw_int_send(
                t_us,
                3,
                473_977_000,
                85_456_000,
                500_000,
                80,
                120,
                2000,
                9000,
                12,
                alt_ellipsoid=548_000,
                h_acc=1500,
                v_acc=3000,
                vel_acc=300,
            )
        conn.mav.highres_imu_send(
            t_us, 0.1, 0.0, -9.8, 0.01, 0.02, 0.03, 0, 0, 0, P_500_HPA, DP_HPA, 0, 40, AIR_FIELDS
        )
        if k % 2 == 0:
            conn.mav.servo_output_raw_send(t_us % 2**32, 0, 1500, 1600, 1700, 1400, 0, 0, 0, 0)
        while (m := conn.recv_match(blocking=False)) is not None:
            if m.get_type() == "TIMESYNC" and m.tc1 == 0:
                got_timesync.append(m.ts1)
        time.sleep(0.01)  # real time: 100 Hz IMU


def test_px4_peer_feeds_ingest(session: zenoh.Session, router_endpoint: str) -> None:
    port = free_port()
    # free_port() is TCP; the UDP port of the same number is free in practice on loopback
    proc = spawn_service("ingest", router_endpoint, "--mavlink", f"udpin:127.0.0.1:{port}")
    got: dict[str, list[Any]] = {}
    lock = threading.Lock()

    def on(sample: zenoh.Sample) -> None:
        with lock:
            got.setdefault(keys.suffix_of(str(sample.key_expr)), []).append(
                decode(sample.payload.to_bytes())
            )

    _sub = session.declare_subscriber(keys.key("**"), on)
    conn = mavutil.mavlink_connection(
        f"udpout:127.0.0.1:{port}", source_system=1, source_component=1, dialect="common"
    )
    timesync: list[int] = []
    try:
        status = keys.status_key("ingest").split("/", 2)[2]
        # the first status with the link's counters means the UDP socket is bound
        assert wait_for(lambda: any("mav_received" in s.counters for s in got.get(status, [])), 20)
        feed_px4(conn, timesync)
        ok = wait_for(lambda: len(got.get(keys.CC_RAW, [])) == N_IMU // 2, 10)
        assert ok, ({k: len(v) for k, v in got.items()}, query_status(session, "ingest"))
    finally:
        conn.close()
        rc, err = stop_service(proc)
    assert rc == 0, err
    pairs = got[keys.TIME_SYNC]
    assert len(pairs) == N_IMU // 10 and isinstance(pairs[0], TimeSync)
    assert pairs[0].t_ns == GPS0_NS
    imu = [m for m in got[keys.IMU] if isinstance(m, ImuSample)]
    assert len(imu) >= N_IMU - 60  # the first ones arrive before the clock model is valid
    for m in imu:  # sample k at GPS0 + k * 10 ms (the UTC pairs on the 1980 line), within 1 ms
        k = round((m.t_ns - GPS0_NS) / 1e7)
        assert 0 <= k < N_IMU and abs(m.t_ns - (GPS0_NS + k * 10_000_000)) < 1_000_000
    assert imu[-1].f_b == (pytest.approx(0.1), 0.0, pytest.approx(-9.8))
    gp = [m for m in got[keys.GNSS_POS] if isinstance(m, GnssPos)]
    assert gp and math.degrees(gp[0].lla[0]) == pytest.approx(47.3977)
    for fix in gp:  # GPS_RAW_INT every 10th IMU sample, on the same line
        k = round((fix.t_ns - GPS0_NS) / 1e7)
        assert k % 10 == 0 and abs(fix.t_ns - (GPS0_NS + k * 10_000_000)) < 1_000_000
    assert gp[0].lla[2] == pytest.approx(548.0) and gp[0].sigma_ned == (1.5, 1.5, 3.0)
    assert len(got[keys.REFERENCE_GNSS_POS]) == len(gp)
    cc = got[keys.CC_RAW][0]
    assert isinstance(cc, ControlCommandRaw) and cc.t_ap_ns == BOOT0_US * 1000
    assert cc.u == (pytest.approx(0.7), pytest.approx(0.0), pytest.approx(0.2), pytest.approx(-0.2))
    assert timesync  # ingest asked the autopilot for a TIMESYNC round trip
    # the pressure fields of the 100-Hz HIGHRES_IMU: baro and airspeed thinned to 20 Hz, each
    # stamped with its IMU sample
    for suffix, value in ((keys.BARO, 500.0), (keys.AIRSPEED, 25.0)):
        air = got[suffix]
        assert len(imu) // 5 - 2 <= len(air) <= len(imu) // 5 + 2
        stamps = {m.t_ns for m in imu}
        assert all(m.t_ns in stamps for m in air)
        assert np.diff([m.t_ns for m in air]).min() >= 50_000_000
        for m in air:
            v = m.h_m if isinstance(m, Baro) else m.tas_mps
            assert v == pytest.approx(value, abs=0.1)


def test_gps_raw_int_amsl_gets_the_geoid_undulation() -> None:
    """GPS_RAW_INT without ``alt_ellipsoid`` (MAVLink 1, or a receiver without it): ``alt`` is
    AMSL, so the ellipsoidal height is alt + N; with it, ``alt_ellipsoid`` is taken as it is."""
    from shared import geoid

    mav = mavutil.mavlink.MAVLink(None)
    args = (0, 3, 473_977_000, 85_456_000, 500_000, 80, 120, 2000, 9000, 12)
    amsl = px4.gnss(mav.gps_raw_int_encode(*args), 0)
    ell = px4.gnss(mav.gps_raw_int_encode(*args, alt_ellipsoid=548_000), 0)
    assert amsl is not None and ell is not None
    lat, lon = math.radians(47.3977), math.radians(8.5456)
    n = geoid.undulation(lat, lon) or 0.0
    assert amsl[0].lla[2] == pytest.approx(500.0 + n, abs=1e-6)
    assert ell[0].lla[2] == pytest.approx(548.0)
