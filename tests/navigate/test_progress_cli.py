"""``vdmnav navigate`` progress: a line per pass on a terminal, nothing off one or with --quiet."""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from shared.flightlog import FlightInfo, FlightLogWriter
from vdm_estimator.cli import main
from vdm_estimator.config import load_platform_config
from vdm_estimator.core.synthetic import simulate
from vdm_estimator.platforms import load_platform

ROOT = Path(__file__).resolve().parents[2]
DURATION_S = 80.0


class FakeTty(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.fixture(scope="module")
def flight_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A short synthetic TP2 flight (the VDM itself as truth) as a flight log."""
    fl = simulate(load_platform(load_platform_config("tp2")), DURATION_S, seed=3, settle_s=15.0)
    path = tmp_path_factory.mktemp("progress") / "flight.mcap"
    info = FlightInfo("synthetic", "tp2", int(fl.t_ns[0]), DURATION_S, ())
    with FlightLogWriter(path, info) as w:
        for s, t, m in fl.messages:
            w.write(s, m, t)
    return path


def _argv(flight: Path, out: Path, *extra: str) -> list[str]:
    return ["navigate", str(flight), "--config", "tp2", "--methods", "vdm,dead_reckoning",
            "-o", str(out), *extra]  # fmt: skip


def test_no_progress_when_stderr_is_not_a_terminal(flight_log: Path, tmp_path: Path) -> None:
    # When navigate runs as a child process with stderr on a pipe
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run(
        [sys.executable, "-m", "vdm_estimator.cli", *_argv(flight_log, tmp_path / "s.npz")],
        capture_output=True, text=True, env=env, cwd=ROOT, timeout=300,
    )  # fmt: skip
    # Then it navigates and draws no progress line
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "s.npz").exists()
    assert "\r" not in r.stderr and "s flight" not in r.stderr


def test_progress_per_pass_on_a_terminal_and_quiet(
    flight_log: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Given stderr is a terminal
    tty = FakeTty()
    monkeypatch.setattr(sys, "stderr", tty)
    # When navigate runs two passes (VDM, dead reckoning)
    assert main(_argv(flight_log, tmp_path / "a.npz")) == 0
    # Then each pass ends on its final line: the whole flight done
    lines = [ln.split("\r")[-1].strip() for ln in tty.getvalue().split("\n") if "\r" in ln]
    assert len(lines) == 2, tty.getvalue()
    assert lines[0].startswith("navigate vdm (1/2): ")
    assert lines[1].startswith("navigate dead_reckoning (2/2): ")
    for ln in lines:
        assert f"/ {DURATION_S:.1f} s flight" in ln and "x real time, ETA" in ln
        done = float(ln.split(": ")[1].split(" / ")[0])
        assert DURATION_S - 1.0 < done <= DURATION_S  # the last message's time
    # And with --quiet, nothing is drawn
    quiet = FakeTty()
    monkeypatch.setattr(sys, "stderr", quiet)
    assert main(_argv(flight_log, tmp_path / "b.npz", "--quiet")) == 0
    assert "\r" not in quiet.getvalue() and "s flight" not in quiet.getvalue()
