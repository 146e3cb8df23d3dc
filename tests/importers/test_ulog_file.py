"""ULog import from real ULog files (written by ``tests/importers/ulog_file.py``, read by pyulog):
stream choice by usable rate, multi-instances, vehicle type, actuator mapping from parameters,
overrides, and the printed summary."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shared import keys
from shared.flightlog import read_flight
from tests.importers.test_ulog_map import topics
from tests.importers.ulog_file import write_ulog
from vdm_estimator.cli import main
from vdm_estimator.importers.csv_tables import DataImportError
from vdm_estimator.importers.ulog import import_ulog
from vdm_estimator.importers.ulog_actuators import parse_map

FW_CA = {  # PX4 1.13+ plane: left/right aileron, elevator, rudder, pusher along x
    "CA_AIRFRAME": 1,
    "CA_SV_CS0_TYPE": 1,
    "CA_SV_CS1_TYPE": 2,
    "CA_SV_CS2_TYPE": 3,
    "CA_SV_CS3_TYPE": 4,
    "CA_SV_CS0_TRQ_R": -0.5,
    "CA_SV_CS1_TRQ_R": 0.5,
    "CA_SV_CS2_TRQ_P": 1.0,
    "CA_SV_CS3_TRQ_Y": 1.0,
}


def _u(path: Path) -> np.ndarray:
    return np.array([m.u for m in read_flight(path).stream(keys.CC)])


def test_gnss_and_airspeed_by_usable_rate(tmp_path: Path) -> None:
    t = topics(new=True)
    fast = t.pop("sensor_gps")
    slow = {k: v[::10] for k, v in fast.items()}  # 1 in 10: 2 fixes
    t["sensor_gps"] = slow
    t["vehicle_gps_position"] = fast  # same fields, 19 3D fixes
    asv = t.pop("airspeed_validated")
    t["airspeed_validated"] = {k: v[:8] for k, v in asv.items()}
    t["airspeed"] = asv
    t["vehicle_air_data:1"] = {k: v[::2] for k, v in t["vehicle_air_data"].items()}
    write_ulog(tmp_path / "a.ulg", t, FW_CA)
    info, s = import_ulog(tmp_path / "a.ulg", tmp_path / "f.mcap")
    rows = {r.stream: r for r in s.streams}
    assert rows[keys.GNSS_POS].source == "vehicle_gps_position" and rows[keys.GNSS_POS].count == 19
    assert rows[keys.GNSS_POS].rate_hz == pytest.approx(5.0)
    assert rows[keys.AIRSPEED].source == "airspeed" and rows[keys.AIRSPEED].count == 100
    assert rows[keys.BARO].source == "vehicle_air_data" and rows[keys.BARO].count == 50
    skipped = dict(s.skipped)
    assert "1 usable 3D-fix samples" in skipped["sensor_gps"]
    assert "8 usable airspeed" in skipped["airspeed_validated"]
    assert "25 usable baro" in skipped["vehicle_air_data:1"]
    log = read_flight(tmp_path / "f.mcap")
    assert log.count(keys.GNSS_POS) == 19 and log.count(keys.AIRSPEED) == 100


def test_second_gps_instance_wins(tmp_path: Path) -> None:
    t = topics(new=True)
    g = t["sensor_gps"]
    t["sensor_gps"] = {k: v[:5] for k, v in g.items()}
    t["sensor_gps:1"] = g
    write_ulog(tmp_path / "a.ulg", t, FW_CA)
    _, s = import_ulog(tmp_path / "a.ulg", tmp_path / "f.mcap")
    assert {r.stream: r.source for r in s.streams}[keys.GNSS_POS] == "sensor_gps:1"


def test_px4_113_servos_mapped_by_ca_parameters(tmp_path: Path) -> None:
    t = topics(new=True)
    n = len(t["actuator_servos"]["timestamp"])
    # left aileron -0.2 / right +0.2 (roll right), elevator +0.3 (pitch up), rudder +0.1 (yaw right)
    for i, v in enumerate([-0.2, 0.2, 0.3, 0.1]):
        t["actuator_servos"][f"control[{i}]"] = np.full(n, v)
    m = t["actuator_motors"]
    m["control[1]"] = np.full(len(m["timestamp"]), 0.4)  # motor 1 is the pusher
    write_ulog(tmp_path / "a.ulg", t, FW_CA | {"CA_ROTOR1_AX": 1.0})
    _, s = import_ulog(tmp_path / "a.ulg", tmp_path / "f.mcap")
    assert _u(tmp_path / "f.mcap")[0] == pytest.approx((0.4, 0.2, -0.3, -0.1))
    assert s.mapping["throttle"] == "actuator_motors[1]" and s.vehicle.startswith("fixed-wing")
    assert s.mapping["elevator"] == "-actuator_servos[2]"
    # the delta wing gets elevons from the same surfaces: L = e + a, R = e - a
    import_ulog(tmp_path / "a.ulg", tmp_path / "d.mcap", platform="concordes")
    assert _u(tmp_path / "d.mcap")[0] == pytest.approx((0.4, -0.1, -0.5))


def test_vtol_uses_the_fixed_wing_control_group(tmp_path: Path) -> None:
    t = topics(new=False)
    c0 = t["actuator_controls_0"]
    t["actuator_controls_1"] = {k: (v if k == "timestamp" else v * 0 + 0.5) for k, v in c0.items()}
    n = len(t["sensor_combined"]["timestamp"])
    t["vehicle_status"] = {
        "timestamp": t["sensor_combined"]["timestamp"][::100],
        "is_vtol": np.ones(n // 100, bool),
    }
    write_ulog(tmp_path / "v.ulg", t, {})
    _, s = import_ulog(tmp_path / "v.ulg", tmp_path / "f.mcap")
    assert (
        s.vehicle.startswith("vtol")
        and dict(s.skipped)["actuator_controls_0"] == "multicopter group of a VTOL"
    )
    assert _u(tmp_path / "f.mcap")[0] == pytest.approx((0.5, 0.5, -0.5, -0.5))


def test_multicopter_is_refused_unless_mapped(tmp_path: Path) -> None:
    t = topics(new=True)
    del t["actuator_servos"]
    m = t["actuator_motors"]
    for i in range(1, 4):
        m[f"control[{i}]"] = np.full(len(m["timestamp"]), 0.1 * i)
    write_ulog(tmp_path / "q.ulg", t, {"CA_AIRFRAME": 0, "MAV_TYPE": 2})
    with pytest.raises(
        DataImportError, match=r"multicopter \(CA_AIRFRAME=0 \(multirotor\)\).*--map"
    ):
        import_ulog(tmp_path / "q.ulg", tmp_path / "f.mcap")
    assert not (tmp_path / "f.mcap").exists()
    texts = ("throttle=actuator_motors[0]", "aileron=actuator_motors[1]",
             "elevator=-actuator_motors[2]", "rudder=actuator_motors[3]")  # fmt: skip
    maps = tuple(parse_map(x) for x in texts)
    _, s = import_ulog(tmp_path / "q.ulg", tmp_path / "f.mcap", overrides=maps)
    assert _u(tmp_path / "f.mcap")[0] == pytest.approx((0.7, 0.1, -0.2, 0.3))
    assert s.mapping["elevator"] == "-actuator_motors[2] (--map)"


def test_pwm_outputs_mapped_by_function_parameters(tmp_path: Path) -> None:
    t = topics(new=True)
    del t["actuator_servos"], t["actuator_motors"]
    cb = t["sensor_combined"]["timestamp"][::5]
    # MAIN1 motor 1 at 1600 (min 1100, max 1900 -> 0.625); MAIN2 servo 1 (aileron) 1750 reversed;
    # MAIN3 servo 2 (elevator) 1250
    pwm = {"output[0]": 1600.0, "output[1]": 1750.0, "output[2]": 1250.0}
    t["actuator_outputs"] = {"timestamp": cb} | {k: np.full(len(cb), v) for k, v in pwm.items()}
    params = {"CA_AIRFRAME": 1, "PWM_MAIN_FUNC1": 101, "PWM_MAIN_FUNC2": 201, "PWM_MAIN_FUNC3": 202,
              "PWM_MAIN_MIN1": 1100, "PWM_MAIN_MAX1": 1900, "PWM_MAIN_REV": 2,
              "CA_SV_CS0_TYPE": 15, "CA_SV_CS1_TYPE": 3, "CA_SV_CS0_TRQ_R": 1.0,
              "CA_SV_CS1_TRQ_P": 1.0}  # fmt: skip
    write_ulog(tmp_path / "p.ulg", t, params)
    with pytest.raises(DataImportError, match="no actuator mapping for rudder"):
        import_ulog(tmp_path / "p.ulg", tmp_path / "f.mcap")
    import_ulog(
        tmp_path / "p.ulg",
        tmp_path / "f.mcap",
        overrides=(parse_map("rudder=actuator_outputs[2]"),),
    )
    # aileron reversed: -(2*(1750-1000)/1000 - 1) = -0.5; elevator -(2*0.25-1) = 0.5;
    # rudder as logged
    assert _u(tmp_path / "f.mcap")[0] == pytest.approx((0.625, -0.5, 0.5, -0.5))


def test_cli_prints_the_summary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_ulog(tmp_path / "a.ulg", topics(new=True), FW_CA)
    assert main(["import", "ulog", str(tmp_path / "a.ulg"), "-o", str(tmp_path / "f.mcap")]) == 0
    out = capsys.readouterr().out
    assert "vehicle: fixed-wing (CA_AIRFRAME=1)" in out
    assert "sensor/imu" in out and "sensor_combined" in out and "250.0" in out
    assert "actuators: throttle = actuator_motors[0]" in out
    with pytest.raises(SystemExit):  # argparse names the bad --map value
        main(["import", "ulog", str(tmp_path / "a.ulg"), "-o", "x", "--map", "bad"])
    assert "--map 'bad': expected NAME=[-]TOPIC[INDEX]" in capsys.readouterr().err


def test_bad_map_argument_is_rejected() -> None:
    with pytest.raises(ValueError, match="NAME=\\[-\\]TOPIC\\[INDEX\\]"):
        parse_map("elevator=actuator_servos")
