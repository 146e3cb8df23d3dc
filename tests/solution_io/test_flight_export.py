"""``vdmnav export``: every message kind of a flight log as JSON MCAP (read back with the
``mcap`` reader, validated against its schema) and as CSV tables."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import jsonschema
import pytest
from mcap.reader import make_reader

from shared import keys
from shared.flightlog import FlightInfo, FlightLogWriter
from shared.messages import MESSAGE_TYPES
from tests.flightlog.samples import T0, samples
from vdm_estimator.cli import main


def _flight(path: Path) -> list[tuple[str, object]]:
    items = samples()
    with FlightLogWriter(path, FlightInfo("test", "tp2", T0, 1.0, ((0.5, 0.2),))) as w:
        for k in range(3):
            for suffix, msg in items:
                w.write(suffix, msg, log_time_ns=T0 + k * 1000)
    return items


def test_mcap_json_export(tmp_path: Path) -> None:
    items = _flight(tmp_path / "f.mcap")
    assert main(["export", str(tmp_path / "f.mcap"), "-o", str(tmp_path / "v.mcap")]) == 0
    kinds: dict[str, int] = {}
    with (tmp_path / "v.mcap").open("rb") as fh:
        reader = make_reader(fh)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        for schema, channel, message in reader.iter_messages():
            obj = json.loads(message.data)
            jsonschema.validate(obj, json.loads(schema.data))
            assert channel.topic == keys.key(next(s for s, m in items if obj["k"] == m.KIND))
            kinds[obj["k"]] = kinds.get(obj["k"], 0) + 1
            if obj["k"] == "imu":
                assert obj["f_b"] == [0.1, -0.2, -9.81]
            if obj["k"] == "matrix":
                assert isinstance(obj["value"][0], list)
    assert kinds == {k: 3 for k in MESSAGE_TYPES}
    assert meta["vdmnav.flight"]["platform"] == "tp2"


def test_csv_export(tmp_path: Path) -> None:
    _flight(tmp_path / "f.mcap")
    out = tmp_path / "csv"
    assert main(["export", str(tmp_path / "f.mcap"), "--format", "csv", "-o", str(out)]) == 0
    with (out / f"{keys.IMU.replace('/', '_')}.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 3 and int(rows[1]["log_time_ns"]) == T0 + 1000
    assert float(rows[0]["f_b.2"]) == pytest.approx(-9.81) and rows[0]["source"] == "imu"
    assert json.loads((out / "flight.json").read_text())["scenario"] == "test"


def test_export_of_a_missing_file_is_an_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["export", str(tmp_path / "nope.mcap"), "-o", str(tmp_path / "v.mcap")]) == 1
    assert "nope.mcap" in capsys.readouterr().out
