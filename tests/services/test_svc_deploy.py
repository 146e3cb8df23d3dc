"""deploy/: systemd units (``systemd-analyze verify`` when available, else a parse check) and
the Zenoh json5 configs."""

from __future__ import annotations

import configparser
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import zenoh
from svc_helpers import REPO

DEPLOY = REPO / "deploy"
UNITS = sorted((DEPLOY / "systemd").glob("vdmnav*"))
SERVICES = [u for u in UNITS if u.suffix == ".service"]


def parse(unit: Path) -> configparser.ConfigParser:
    """A unit file as sections (systemd allows repeated keys: keep the last)."""
    cp = configparser.ConfigParser(strict=False, interpolation=None)
    cp.optionxform = str  # type: ignore[assignment,method-assign]
    cp.read_string(unit.read_text())
    return cp


def test_units_parse_and_declare_restart_and_ordering() -> None:
    assert {u.name for u in UNITS} >= {
        "vdmnav.target",
        "vdmnav-router.service",
        "vdmnav-ingest.service",
        "vdmnav-time-sync.service",
        "vdmnav-recorder.service",
    }
    target = parse(DEPLOY / "systemd" / "vdmnav.target")
    # repeated Wants= lines accumulate in systemd; configparser keeps the last, so read the text
    wanted = " ".join(
        line.split("=", 1)[1]
        for line in (DEPLOY / "systemd" / "vdmnav.target").read_text().splitlines()
        if line.startswith("Wants=")
    )
    assert target["Install"]["WantedBy"] == "multi-user.target"
    for unit in SERVICES:
        cp = parse(unit)
        assert cp["Service"]["Restart"] == "on-failure", unit.name
        assert cp["Unit"]["PartOf"] == "vdmnav.target", unit.name
        assert cp["Service"]["EnvironmentFile"] == "/etc/vdmnav/vdmnav.env"
        assert "-m services." in cp["Service"]["ExecStart"]
        assert unit.name in wanted, unit.name
        if unit.name != "vdmnav-router.service":
            assert "vdmnav-router.service" in cp["Unit"]["After"], unit.name
    env = (DEPLOY / "vdmnav.env").read_text()
    for var in ("VDMNAV_CONFIG", "VDMNAV_VEHICLE", "VDMNAV_ZENOH_ARGS", "VDMNAV_MAVLINK"):
        assert f"\n{var}=" in env


def test_realtime_chain_runs_at_raised_priority() -> None:
    """The processes a sample crosses on its way to a solution (``services.up.PRIORITY``, the
    ones ``vdmnav up --nice`` raises) run at ``Nice=-10``; the recorder does not."""
    from services.up import PRIORITY

    for unit in SERVICES:
        name = unit.stem.removeprefix("vdmnav-").replace("-", "_")
        nice = parse(unit)["Service"].get("Nice")
        if name in PRIORITY:
            assert nice is not None and int(nice) < 0, unit.name
        else:
            assert nice is None, unit.name


@pytest.mark.skipif(shutil.which("systemd-analyze") is None, reason="no systemd-analyze here")
def test_systemd_analyze_verify_is_clean(tmp_path: Path) -> None:
    # install-time paths -> this checkout, so ExecStart and EnvironmentFile resolve
    for unit in UNITS:
        text = unit.read_text()
        text = text.replace("/opt/vdmnav/venv/bin/python", sys.executable)
        text = text.replace("/etc/vdmnav/vdmnav.env", str(DEPLOY / "vdmnav.env"))
        text = text.replace("/opt/vdmnav/src", str(REPO))
        (tmp_path / unit.name).write_text(text)
    env = dict(os.environ, SYSTEMD_UNIT_PATH=f"{tmp_path}:")
    r = subprocess.run(
        ["systemd-analyze", "verify", "--man=no", *sorted(str(p) for p in tmp_path.iterdir())],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert r.returncode == 0 and not r.stderr.strip() and not r.stdout.strip(), r.stderr + r.stdout


@pytest.mark.parametrize("name", ["onboard-router.json5", "ground.json5"])
def test_zenoh_configs_load(name: str) -> None:
    cfg = zenoh.Config.from_file(str(DEPLOY / "zenoh" / name))
    assert cfg.get_json("scouting/multicast/enabled") == "false"
    mode = cfg.get_json("mode")
    assert mode == ('"router"' if name.startswith("onboard") else '"client"')


def test_units_run_with_their_own_tls_identity() -> None:
    """Each onboard unit connects with mutual TLS as itself (the router's ACL subjects)."""
    from shared.certs import IDENTITIES

    env = (DEPLOY / "vdmnav.env").read_text()
    assert "--tls /etc/vdmnav/certs" in env and "tls/localhost:7447" in env
    for unit in SERVICES:
        name = unit.stem.removeprefix("vdmnav-").replace("-", "_")
        cmd = parse(unit)["Service"]["ExecStart"]
        if name == "router":
            assert "onboard-router.json5" in cmd
            continue
        assert f"--identity {name}" in cmd and name in IDENTITIES, unit.name
