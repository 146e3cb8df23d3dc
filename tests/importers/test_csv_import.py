"""Generic CSV import: a good folder round-trips; bad input names file, column and row."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shared import keys
from shared.flightlog import read_flight
from vdm_estimator.importers.csv import import_csv
from vdm_estimator.importers.csv_tables import DataImportError

T0 = 1_400_000_000.0


def _write(path: Path, header: str, rows: list[list[float]]) -> None:
    path.write_text(header + "\n" + "\n".join(",".join(repr(x) for x in r) for r in rows) + "\n")


def _folder(d: Path, n: int = 50) -> Path:
    t = [T0 + 0.01 * i for i in range(n)]
    _write(
        d / "imu.csv",
        "t_s,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z",
        [[x, 0.1, 0.0, -9.8, 0.01, 0.0, 0.0] for x in t],
    )
    _write(
        d / "gnss.csv",
        "t_s,lat_deg,lon_deg,height_m,vel_n,vel_e,vel_d,std_n,std_e,std_d",
        [[x, 47.0, 8.0, 500.0, 20.0, 0.0, 0.0, 1.5, 2.0, 4.0] for x in t[::10]],
    )
    _write(
        d / "commands.csv",
        "t_s,throttle,aileron,elevator,rudder",
        [[x, 0.6, 0.1, -0.1, 0.0] for x in t[::2]],
    )
    _write(d / "baro.csv", "t_s,height_m", [[x, 480.0] for x in t[::5]])
    _write(
        d / "reference.csv",
        "t_s,lat_deg,lon_deg,height_m,vel_n,vel_e,vel_d,qw,qx,qy,qz",
        [[x, 47.0, 8.0, 500.0, 20.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0] for x in t[::10]],
    )
    return d


def test_good_folder_imports(tmp_path: Path) -> None:
    out = tmp_path / "f.mcap"
    info = import_csv(_folder(tmp_path), out, outages=((0.1, 0.2),))
    log = read_flight(out)
    assert log.errors == []
    assert log.info == info and info.platform == "tp2" and info.outages == ((0.1, 0.2),)
    assert info.t0_ns == 1_400_000_000_000_000_000
    imu = log.arrays(keys.IMU)
    assert imu["f_b"].shape == (50, 3) and imu["dt_s"] == pytest.approx(0.01, abs=1e-6)
    assert imu["t_ns"][1] - imu["t_ns"][0] == pytest.approx(10_000_000, abs=1000)
    pos = log.arrays(keys.GNSS_POS)
    assert pos["lla"][0] == pytest.approx([np.radians(47.0), np.radians(8.0), 500.0])
    assert pos["sigma_ned"][0] == pytest.approx([1.5, 2.0, 4.0])  # given
    vel = log.arrays(keys.GNSS_VEL)  # not given: 0, the config's sigma applies
    assert vel["sigma_n"][0].tolist() == [0.0, 0.0, 0.0]
    assert log.arrays(keys.BARO)["sigma_m"].tolist() == [0.0] * 10
    assert log.arrays(keys.CC)["u"][0].tolist() == [0.6, 0.1, -0.1, 0.0]
    assert log.count(keys.BARO) == 10 and log.count(keys.REFERENCE_TRUTH) == 5
    assert keys.AIRSPEED not in log.suffixes()


def test_concordes_commands(tmp_path: Path) -> None:
    d = _folder(tmp_path)
    _write(d / "commands.csv", "t_s,throttle,elevon_left,elevon_right", [[T0, 0.5, 0.2, -0.2]])
    import_csv(d, tmp_path / "f.mcap", platform="concordes")
    assert read_flight(tmp_path / "f.mcap").stream(keys.CC)[0].u == (0.5, 0.2, -0.2)
    with pytest.raises(DataImportError, match="commands.csv.*missing column 'throttle'"):
        _write(d / "commands.csv", "t_s,elevon_left,elevon_right", [[T0, 0.2, -0.2]])
        import_csv(d, tmp_path / "f.mcap", platform="concordes")


@pytest.mark.parametrize(
    ("file", "edit", "match"),
    [
        ("imu.csv", lambda s: s.replace("gyro_z", "gz"), r"imu.csv: missing column 'gyro_z'"),
        (
            "imu.csv",
            lambda s: s.replace("-9.8", "nan", 1),
            r"imu.csv: column 'acc_z', row 1: non-finite",
        ),
        ("imu.csv", lambda s: s.replace("-9.8", "abc", 1), r"column 'acc_z', row 1: not a number"),
        (
            "imu.csv",
            lambda s: s.replace("0.01,0.0,0.0\n", "99.0,0.0,0.0\n", 3),
            r"column 'gyro_x', row 1: value 99.0 outside",
        ),
        ("gnss.csv", lambda s: s.replace("47.0", "470.0", 1), r"gnss.csv: column 'lat_deg', row 1"),
        (
            "commands.csv",
            lambda s: s.replace("0.6,", "1.6,", 1),
            r"commands.csv: column 'throttle', row 1",
        ),
        (
            "baro.csv",
            lambda s: s.replace(repr(T0 + 0.05), repr(T0), 1),
            r"baro.csv: column 't_s', row 2: time",
        ),
        (
            "reference.csv",
            lambda s: s.replace("1.0,0.0,0.0,0.0\n", "0.5,0.0,0.0,0.0\n", 1),
            r"reference.csv: columns qw,qx,qy,qz, row 1",
        ),
    ],
)
def test_bad_input_names_file_column_row(
    tmp_path: Path, file: str, edit: object, match: str
) -> None:
    d = _folder(tmp_path)
    p = d / file
    p.write_text(edit(p.read_text()))  # type: ignore[operator]
    with pytest.raises(DataImportError, match=match):
        import_csv(d, tmp_path / "f.mcap")
    assert not (tmp_path / "f.mcap").exists()


def test_missing_required_file(tmp_path: Path) -> None:
    d = _folder(tmp_path)
    (d / "gnss.csv").unlink()
    with pytest.raises(DataImportError, match="required file gnss.csv"):
        import_csv(d, tmp_path / "f.mcap")


def test_other_airframe_imports_with_its_own_config(tmp_path: Path) -> None:
    import yaml

    from vdm_estimator.config import CONFIG_DIR

    raw = yaml.safe_load((CONFIG_DIR / "concordes.yaml").read_text())
    raw["platform"] = {"name": "mywing", "kind": "delta"}
    cfg = tmp_path / "mywing.yaml"
    cfg.write_text(yaml.safe_dump(raw))
    (tmp_path / "in").mkdir()
    d = _folder(tmp_path / "in")
    _write(d / "commands.csv", "t_s,throttle,elevon_left,elevon_right", [[T0, 0.5, 0.2, -0.2]])
    info = import_csv(d, tmp_path / "f.mcap", platform=str(cfg))
    assert info.platform == str(cfg)
    assert read_flight(tmp_path / "f.mcap").stream(keys.CC)[0].u == (0.5, 0.2, -0.2)


def test_failed_import_leaves_no_part_file_and_errs_on_stderr(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from vdm_estimator.cli import main

    d = _folder(tmp_path)
    p = d / "reference.csv"  # read last: the .part file exists when it fails
    p.write_text(p.read_text().replace("1.0,0.0,0.0,0.0\n", "0.5,0.0,0.0,0.0\n", 1))
    out = tmp_path / "f.mcap"
    assert main(["import", "csv", str(d), "-o", str(out)]) == 1
    cap = capsys.readouterr()
    assert "reference.csv" in cap.err and "error" not in cap.out
    assert not out.exists() and not (tmp_path / "f.mcap.part").exists()


def test_partial_gnss_sigmas_are_an_error(tmp_path: Path) -> None:
    d = _folder(tmp_path)
    p = d / "gnss.csv"
    p.write_text(p.read_text().replace(",std_e,std_d", "").replace(",2.0,4.0", ""))
    with pytest.raises(DataImportError, match="std_n,std_e,std_d: give all three or none"):
        import_csv(d, tmp_path / "f.mcap")


def test_disabled_pitot_is_not_used_by_identify(tmp_path: Path) -> None:
    import dataclasses

    from vdm_estimator.config import load_platform_config
    from vdm_estimator.identify.flight import load_flight

    d = _folder(tmp_path)
    _write(d / "airspeed.csv", "t_s,tas_mps", [[T0 + 0.05 * i, 20.0] for i in range(10)])
    out = tmp_path / "f.mcap"
    import_csv(d, out)
    cfg = load_platform_config("tp2")
    assert not cfg.sensors["airspeed"].enabled
    assert load_flight(out, "reference", cfg).tas is None
    on = dict(cfg.sensors)
    on["airspeed"] = dataclasses.replace(on["airspeed"], enabled=True)
    fi = load_flight(out, "reference", dataclasses.replace(cfg, sensors=on))
    assert fi.tas is not None and fi.tas_sigma == 0.5  # none given: the config's sigma
