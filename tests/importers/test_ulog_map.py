"""ULog mapping layer on pyulog-like topic tables (``{topic: {field: array}}``).

Not a binary ULog: the tables are what ``pyulog.ULog.data_list[i].data`` holds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shared import keys
from shared.flightlog import read_flight
from vdm_estimator.importers import ulog
from vdm_estimator.importers.csv import PLATFORM_ACTUATORS
from vdm_estimator.importers.ulog_map import ClockMap, UlogMapError, convert

TP2 = PLATFORM_ACTUATORS["tp2"]

# 2024-01-01T00:00:00Z in Unix us, and the same instant in GPS ns (from 1980-01-06, + 18 leap s)
UTC0_US = 1_704_067_200 * 10**6
GPS0_NS = (1_704_067_200 - 315_964_800 + 18) * 10**9


def topics(new: bool = True) -> dict[str, dict[str, np.ndarray]]:
    boot = np.arange(1000) * 4000 + 10_000_000  # 250 Hz from boot 10 s
    gb = boot[::50]
    sc = {"timestamp": boot, "gyro_integral_dt": np.full(1000, 4000)}
    for i in range(3):
        sc[f"gyro_rad[{i}]"] = np.full(1000, 0.01 * i)
        sc[f"accelerometer_m_s2[{i}]"] = np.full(1000, [0.1, 0.0, -9.8][i])
    gps = {
        "timestamp": gb,
        "time_utc_usec": UTC0_US + (gb - gb[0]),
        "fix_type": np.array([2] + [3] * (len(gb) - 1)),
        "eph": np.full(len(gb), 1.2),
        "epv": np.full(len(gb), 2.0),
        "s_variance_m_s": np.full(len(gb), 0.3),
        "vel_n_m_s": np.full(len(gb), 20.0),
        "vel_e_m_s": np.zeros(len(gb)),
        "vel_d_m_s": np.zeros(len(gb)),
    }
    if new:
        gps |= {
            "latitude_deg": np.full(len(gb), 47.0),
            "longitude_deg": np.full(len(gb), 8.0),
            "altitude_ellipsoid_m": np.full(len(gb), 500.0),
        }
    else:
        gps |= {
            "lat": np.full(len(gb), 470_000_000),
            "lon": np.full(len(gb), 80_000_000),
            "alt_ellipsoid": np.full(len(gb), 500_000),
        }
    t: dict[str, dict[str, np.ndarray]] = {
        "sensor_combined": sc,
        ("sensor_gps" if new else "vehicle_gps_position"): gps,
        ("airspeed_validated" if new else "airspeed"): {
            "timestamp": boot[::10],
            "true_airspeed_m_s": np.full(100, 21.0),
        },
        "vehicle_air_data": {"timestamp": boot[::20], "baro_alt_meter": np.full(50, 450.0)},
    }
    cb = boot[::5]
    if new:
        t["actuator_servos"] = {"timestamp": cb} | {
            f"control[{i}]": np.full(len(cb), [0.1, -0.2, 0.3, 0.0][i]) for i in range(4)
        }
        t["actuator_motors"] = {"timestamp": cb[::2], "control[0]": np.full(len(cb[::2]), 0.7)}
    else:
        t["actuator_controls_0"] = {"timestamp": cb} | {
            f"control[{i}]": np.full(len(cb), [0.1, -0.2, 0.3, 0.7, 0, 0, 0, 0][i])
            for i in range(8)
        }
    return t


def test_clock_maps_utc_to_gps() -> None:
    boot = np.array([10_000_000, 11_000_000, 12_000_000])
    c = ClockMap(boot, UTC0_US + boot - boot[0], "sensor_gps")
    assert c.gps_ns_of(np.array([10_000_000]))[0] == GPS0_NS
    assert c.gps_ns_of(np.array([10_500_000]))[0] == GPS0_NS + 500_000_000
    with pytest.raises(UlogMapError, match="time_utc_usec"):
        ClockMap(boot, np.zeros(3), "sensor_gps")


@pytest.mark.parametrize("new", [True, False])
def test_convert_both_px4_generations(new: bool) -> None:
    params = {"CA_AIRFRAME": 1.0} if new else {"MAV_TYPE": 1.0}
    items = list(convert(topics(new), params, TP2))
    by: dict[str, list[object]] = {}
    for s, msg, t in items:
        by.setdefault(s, []).append((msg, t))
    assert len(by[keys.IMU]) == 1000 and len(by[keys.GNSS_POS]) == 19  # first fix is 2D
    imu0, t_imu0 = by[keys.IMU][0]  # type: ignore[misc]
    assert imu0.t_ns == GPS0_NS and t_imu0 == GPS0_NS and imu0.dt_s == pytest.approx(0.004)
    assert imu0.f_b == (0.1, 0.0, -9.8)
    pos = by[keys.GNSS_POS][0][0]  # type: ignore[index]
    assert pos.lla == pytest.approx((np.radians(47.0), np.radians(8.0), 500.0))
    raw, t_raw = by[keys.CC_RAW][0]  # type: ignore[misc]
    assert raw.t_ns == 0 and raw.t_ap_ns == 10_000_000_000 and t_raw == GPS0_NS
    # conventions: aileron as PX4's roll, elevator and rudder negated (PX4 pitch up, yaw right)
    assert raw.u == pytest.approx((0.7, 0.1, 0.2, -0.3))
    assert by[keys.CC][0][0].u == raw.u  # type: ignore[index]
    ts = by[keys.TIME_SYNC][1][0]  # type: ignore[index]
    assert ts.t_ns - GPS0_NS == ts.t_ap_ns - 10_000_000_000
    assert len(by[keys.AIRSPEED]) == 100 and len(by[keys.BARO]) == 50


def test_missing_topics_are_named() -> None:
    t = topics()
    del t["actuator_servos"]
    with pytest.raises(UlogMapError, match="no actuator mapping for throttle"):
        list(convert(t, {}, TP2))
    t = topics()
    del t["sensor_gps"]
    with pytest.raises(UlogMapError, match="no GNSS topic"):
        list(convert(t, {}, TP2))


def test_import_ulog_writes_a_flight(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(ulog, "load_ulog", lambda p: ulog.UlogData(topics(), {}))
    info, summary = ulog.import_ulog(tmp_path / "x.ulg", tmp_path / "f.mcap")
    log = read_flight(tmp_path / "f.mcap")
    assert log.errors == [] and log.info == info and info.t0_ns == GPS0_NS
    assert log.count(keys.CC_RAW) == 200 and log.count(keys.TIME_SYNC) == 20
    assert any("no CA_SV_CS*_TYPE" in w for w in summary.warnings)


def test_bad_ulog_file(tmp_path: Path) -> None:
    p = tmp_path / "bad.ulg"
    p.write_bytes(b"not a ulog")
    with pytest.raises(ulog.DataImportError, match="bad.ulg"):
        ulog.import_ulog(p, tmp_path / "f.mcap")
