"""``vdmnav import ardupilot`` on DataFlash logs written by ``tests/importers/dataflash_file.py``
(read back by pymavlink): GPS time, servo mapping through SERVOn_*, XKF1 track, refusal of a
multicopter, the printed summary."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shared import geoid, keys
from shared.flightlog import read_flight
from shared.gpstime import LEAP_S
from tests.importers.dataflash_file import DataFlash
from vdm_estimator.cli import main
from vdm_estimator.importers.ardupilot import import_ardupilot
from vdm_estimator.importers.csv_tables import DataImportError

WEEK, MS0 = 2300, 100_000_000  # GPS week and ms of week at boot 10 s
GPS0_NS = (WEEK * 604_800_000 + MS0) * 10**6
PLANE = {"SERVO1_FUNCTION": 4, "SERVO2_FUNCTION": 19, "SERVO3_FUNCTION": 70, "SERVO4_FUNCTION": 21,
         "SERVO5_FUNCTION": 4, "SERVO5_REVERSED": 1, "SERVO2_TRIM": 1400, "SERVO3_MIN": 1000,
         "SERVO3_MAX": 2000}  # fmt: skip


def _log(path: Path, params: dict[str, float], motors: bool = False) -> None:
    d = DataFlash()
    d.fmt("PARM", "QNf", "TimeUS,Name,Value")
    d.fmt("IMU", "QBffffff", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ")
    d.fmt("GPS", "QBBIHLLefff", "TimeUS,I,Status,GMS,GWk,Lat,Lng,Alt,Spd,GCrs,VZ")
    d.fmt("RCOU", "QHHHHH", "TimeUS,C1,C2,C3,C4,C5")
    d.fmt("ARSP", "QBf", "TimeUS,I,Airspeed")
    d.fmt("BARO", "QBf", "TimeUS,I,Alt")
    d.fmt("XKF1", "QBfffffffff", "TimeUS,C,Roll,Pitch,Yaw,VN,VE,VD,PN,PE,PD")
    d.fmt("ORGN", "QBLLe", "TimeUS,Type,Lat,Lng,Alt")
    for k, v in params.items():
        d.rec("PARM", TimeUS=0, Name=k, Value=v)
    d.rec("ORGN", TimeUS=1, Type=0, Lat=47.0, Lng=8.0, Alt=500.0)
    for i in range(500):  # 100 Hz IMU from boot 10 s
        tu = 10_000_000 + i * 10_000
        d.rec("IMU", TimeUS=tu, I=0, GyrX=0.01, GyrY=0.0, GyrZ=0.0, AccX=0.1, AccY=0.0, AccZ=-9.8)
        if i % 20 == 0:  # 5 Hz GPS; the first has no 3D fix
            d.rec("GPS", TimeUS=tu, I=0, Status=3 if i else 2, GMS=MS0 + i * 10, GWk=WEEK,
                  Lat=47.0, Lng=8.0, Alt=500.0, Spd=20.0, GCrs=90.0, VZ=-1.0)  # fmt: skip
        if i % 5 == 0:
            pwm = (1000, 1500, 1500, 1500, 1500) if motors else (1700, 1200, 1600, 1300, 1700)
            d.rec("RCOU", TimeUS=tu, **{f"C{n + 1}": v for n, v in enumerate(pwm)})
            d.rec("ARSP", TimeUS=tu, I=0, Airspeed=21.0)
            d.rec("BARO", TimeUS=tu, I=0, Alt=12.0)
            d.rec("XKF1", TimeUS=tu, C=0, Roll=10.0, Pitch=0.0, Yaw=90.0, VN=0.0, VE=20.0,
                  VD=0.0, PN=100.0, PE=0.0, PD=-10.0)  # fmt: skip
    d.write(path)


def test_dataflash_import(tmp_path: Path) -> None:
    _log(tmp_path / "a.bin", PLANE)
    info, s = import_ardupilot(tmp_path / "a.bin", tmp_path / "f.mcap")
    log = read_flight(tmp_path / "f.mcap")
    assert log.errors == [] and info.t0_ns == GPS0_NS
    assert log.count(keys.IMU) == 500 and log.count(keys.GNSS_POS) == 24
    pos = log.stream(keys.GNSS_POS)[0]
    assert pos.t_ns == GPS0_NS + 200_000_000
    n = geoid.undulation(np.radians(47.0), np.radians(8.0)) or 0.0  # Alt is AMSL
    assert pos.lla == pytest.approx((np.radians(47.0), np.radians(8.0), 500.0 + n))
    assert log.stream(keys.GNSS_VEL)[0].v_n == pytest.approx((0.0, 20.0, -1.0), abs=1e-6)
    # throttle C3 (1600-1000)/1000; aileron avg(C1 (1700-1500)/400, C5 reversed -(0.5)) = 0;
    # elevator C2 (1200 - trim 1400)/(1400-1100) = -2/3 -> negated; rudder C4 -0.5 -> negated
    assert log.stream(keys.CC)[0].u == pytest.approx((0.6, 0.0, 2 / 3, 0.5))
    assert s.mapping["aileron"] == "RCOU.C1 avg RCOU.C5" and s.mapping["elevator"] == "-RCOU.C2"
    ekf = log.stream(keys.REFERENCE_AUTOPILOT)
    assert len(ekf) == 100 and ekf[0].v_n == pytest.approx((0.0, 20.0, 0.0))
    assert ekf[0].lla[2] == pytest.approx(510.0, abs=0.01) and ekf[0].lla[0] > np.radians(47.0)
    assert log.count(keys.AIRSPEED) == 100 and log.count(keys.BARO) == 100
    assert LEAP_S == 18


def test_multicopter_refused(tmp_path: Path) -> None:
    _log(tmp_path / "q.bin", {f"SERVO{n}_FUNCTION": 32 + n for n in range(1, 5)}, motors=True)
    with pytest.raises(DataImportError, match="multicopter.*--map"):
        import_ardupilot(tmp_path / "q.bin", tmp_path / "f.mcap")
    assert not (tmp_path / "f.mcap").exists()


def test_cli_summary_and_bad_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _log(tmp_path / "a.bin", PLANE)
    assert (
        main(["import", "ardupilot", str(tmp_path / "a.bin"), "-o", str(tmp_path / "f.mcap")]) == 0
    )
    out = capsys.readouterr().out
    assert "vehicle: fixed-wing" in out and "reference/autopilot" in out and "100.0" in out
    (tmp_path / "bad.bin").write_bytes(b"\x00" * 100)
    assert (
        main(["import", "ardupilot", str(tmp_path / "bad.bin"), "-o", str(tmp_path / "g.mcap")])
        == 1
    )
    assert "bad.bin" in capsys.readouterr().err
