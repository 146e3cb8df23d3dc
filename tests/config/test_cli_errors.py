"""One top-level error handler: bad files, configs and arguments end ``vdmnav`` and every
``python -m services.*`` with one line on stderr naming what and where, exit 1, no traceback."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _run(*argv: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run(
        [sys.executable, *argv], cwd=REPO, env=env, capture_output=True, text=True, timeout=120
    )


def _assert_one_line(p: subprocess.CompletedProcess[str], *words: str) -> None:
    assert p.returncode == 1, (p.returncode, p.stderr)
    assert "Traceback" not in p.stderr and "Traceback" not in p.stdout
    text = (p.stderr + p.stdout).strip()
    errors = [ln for ln in text.splitlines() if "error" in ln.lower()]
    assert len(errors) == 1, text
    for w in words:
        assert w in errors[0], errors[0]


def test_identify_missing_file(tmp_path: Path) -> None:
    p = _run("-m", "vdm_estimator.cli", "identify", str(tmp_path / "none.mcap"),
             "--platform", "tp2", "-o", str(tmp_path / "c.yaml"))  # fmt: skip
    _assert_one_line(p, "none.mcap")


def test_service_bad_config_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("zenoh: [unclosed\n")
    _assert_one_line(_run("-m", "services.giinav", "--config", str(bad)), "bad.yaml")


def test_service_bad_zenoh_config(tmp_path: Path) -> None:
    bad = tmp_path / "z.json5"
    bad.write_text("{ mode: ")
    _assert_one_line(_run("-m", "services.time_sync", "--zenoh-config", str(bad)), "z.json5")


@pytest.mark.parametrize("module", ["services.vdm", "services.router"])
def test_service_bad_value(module: str) -> None:
    argv = ["--inbox-size", "0"] if module == "services.vdm" else ["--listen", "nonsense"]
    _assert_one_line(_run("-m", module, "--connect", "tcp/127.0.0.1:9", *argv))


def _imu_only_flight(path: Path) -> Path:
    """A 10-s flight of IMU samples only (nothing GiiNav can align on)."""
    from shared import keys
    from shared.flightlog import FlightInfo, FlightLogWriter
    from shared.messages import ImuSample

    t0 = 1_400_000_000 * 10**9
    info = FlightInfo("imu_only", "tp2", t0, 10.0, ())
    with FlightLogWriter(path, info) as w:
        for i in range(1, 1001):
            t = t0 + i * 10_000_000
            w.write(keys.IMU, ImuSample(t, "t", (0.0, 0.0, -9.8), (0.0, 0.0, 0.0), 0.01))
    return path


def test_navigate_outage_beyond_the_flight(tmp_path: Path) -> None:
    log = _imu_only_flight(tmp_path / "f.mcap")
    p = _run("-m", "vdm_estimator.cli", "navigate", str(log), "--config", "tp2",
             "--outage", "500:20", "-o", str(tmp_path / "s.npz"))  # fmt: skip
    _assert_one_line(p, "--outage 500:20", "10 s")


def test_navigate_without_usable_data_fails(tmp_path: Path) -> None:
    log = _imu_only_flight(tmp_path / "f.mcap")
    p = _run("-m", "vdm_estimator.cli", "navigate", str(log), "--config", "tp2",
             "-o", str(tmp_path / "s.npz"))  # fmt: skip
    assert p.returncode != 0, p.stdout
    assert "Traceback" not in p.stderr
    assert not (tmp_path / "s.npz").exists()


def test_navigate_damaged_log(tmp_path: Path) -> None:
    log = tmp_path / "damaged.mcap"
    log.write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 100)
    p = _run("-m", "vdm_estimator.cli", "navigate", str(log), "--config", "tp2",
             "-o", str(tmp_path / "s.npz"))  # fmt: skip
    _assert_one_line(p, "damaged.mcap")
