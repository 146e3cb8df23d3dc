"""``vdmnav import`` progress: drawn on a terminal up to the whole flight, none with --quiet."""

from __future__ import annotations

import io
import sys
from pathlib import Path

import pytest

from shared import keys
from shared.flightlog import FlightInfo, read_flight
from shared.messages import Baro
from shared.progress import Progress
from vdm_estimator.cli import main
from vdm_estimator.importers.output import write_log

from .test_csv_import import _folder


class FakeTty(io.StringIO):
    def isatty(self) -> bool:
        return True


def _final_lines(text: str) -> list[str]:
    return [ln.split("\r")[-1].strip() for ln in text.split("\n") if "\r" in ln]


def test_csv_import_progress_on_a_terminal_and_quiet(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Given a CSV folder of 50 IMU samples at 100 Hz (0.49 s of flight) and a terminal
    d = _folder(tmp_path)
    tty = FakeTty()
    monkeypatch.setattr(sys, "stderr", tty)
    # When it is imported
    assert main(["import", "csv", str(d), "-o", str(tmp_path / "f.mcap")]) == 0
    # Then one progress line ends at the whole flight
    lines = _final_lines(tty.getvalue())
    assert len(lines) == 1 and lines[0].startswith("import f.mcap: 0.5 / 0.5 s flight (100.0 %)")
    # And with --quiet nothing is drawn
    quiet = FakeTty()
    monkeypatch.setattr(sys, "stderr", quiet)
    assert main(["import", "csv", str(d), "-o", str(tmp_path / "g.mcap"), "--quiet"]) == 0
    assert quiet.getvalue() == "" and read_flight(tmp_path / "g.mcap").info.duration_s > 0


def test_write_log_reports_the_fraction_of_items_written(tmp_path: Path) -> None:
    # Given 10 items stream by stream (times not in order) of a 9-s flight
    info = FlightInfo("t", "tp2", 10**18, 9.0, ())
    items = [(keys.BARO, Baro(10**18 + k * 10**9, "b", 400.0 + k, 0.5), 0) for k in range(10)]
    items = items[5:] + items[:5]
    seen: list[float] = []

    def make(label: str, total_s: float) -> Progress:
        bar = Progress(total_s, label, stream=FakeTty(), interval_s=0.0)
        orig = bar.update
        bar.update = lambda s: (seen.append(s), orig(s))[-1]  # type: ignore[method-assign]
        return bar

    write_log(tmp_path / "f.mcap", info, items, make)
    # Then the flight time done grows with the items written, to the whole flight
    assert seen == pytest.approx([0.9 * (k + 1) for k in range(10)])
    assert read_flight(tmp_path / "f.mcap").count(keys.BARO) == 10
