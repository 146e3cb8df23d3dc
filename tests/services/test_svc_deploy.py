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
    from services.up import DEPLOYED_NICE, PRIORITY

    for unit in SERVICES:
        name = unit.stem.removeprefix("vdmnav-").replace("-", "_")
        nice = parse(unit)["Service"].get("Nice")
        if name in PRIORITY:  # (make demo runs the graph at the same niceness when it may)
            assert nice is not None and int(nice) == DEPLOYED_NICE < 0, unit.name
        else:
            assert nice is None, unit.name


def test_units_run_unprivileged_hardened_and_watched() -> None:
    """Every unit: a non-root user, the hardening of issue 15, a writable numba cache; every
    unit but the router's (no ``shared.service`` loop) notifies readiness and keep-alives."""
    for unit in SERVICES:
        sv = parse(unit)["Service"]
        assert sv["User"] == "vdmnav" and sv["Group"] == "vdmnav", unit.name
        for key, value in (("ProtectSystem", "strict"), ("ProtectHome", "yes"),
                           ("NoNewPrivileges", "yes"), ("PrivateTmp", "yes"),
                           ("CapabilityBoundingSet", "")):  # fmt: skip
            assert sv[key] == value, (unit.name, key)
        env = dict(e.split("=", 1) for e in sv["Environment"].split())
        cache = env["NUMBA_CACHE_DIR"]
        assert cache.startswith("/var/cache/" + sv["CacheDirectory"] + "/"), unit.name
        assert "MemoryDenyWriteExecute" not in sv  # numba's JIT needs W+X pages
        if unit.name == "vdmnav-router.service":
            assert sv["Type"] == "simple" and "WatchdogSec" not in sv
        else:
            assert sv["Type"] == "notify" and sv["NotifyAccess"] == "main", unit.name
            assert 10 <= int(sv["WatchdogSec"]) <= 120, unit.name
    rec = parse(DEPLOY / "systemd" / "vdmnav-recorder.service")["Service"]
    env = (DEPLOY / "vdmnav.env").read_text()
    assert f"\nVDMNAV_RECORD_DIR={rec['ReadWritePaths']}\n" in env
    assert rec["ReadWritePaths"] == "/var/lib/" + rec["StateDirectory"]
    router = parse(DEPLOY / "systemd" / "vdmnav-router.service")["Unit"]
    assert router["Wants"] == router["After"] == "network-online.target"


@pytest.mark.skipif(shutil.which("systemd-analyze") is None, reason="no systemd-analyze here")
def test_systemd_analyze_security_scores_below_4(tmp_path: Path) -> None:
    """``systemd-analyze security --offline`` exposure of every unit (issue 15: below 4; 9.6
    before the hardening)."""
    installed(tmp_path)
    for unit in SERVICES:
        r = subprocess.run(
            ["systemd-analyze", "security", "--offline=true", "--no-pager",
             str(tmp_path / unit.name)],
            capture_output=True, text=True, timeout=60,
            env=dict(os.environ, SYSTEMD_UNIT_PATH=f"{tmp_path}:"),
        )  # fmt: skip
        if "--offline" in r.stderr and "unrecognized" in r.stderr:
            pytest.skip("systemd-analyze without --offline (systemd < 250)")
        score = r.stdout.rsplit("exposure level for", 1)[-1].split(":", 1)[1].split()[0]
        assert float(score) < 4.0, (unit.name, score)


def installed(tmp_path: Path) -> None:
    """The units with install-time paths -> this checkout (ExecStart, EnvironmentFile resolve)."""
    for unit in UNITS:
        text = unit.read_text()
        text = text.replace("/opt/vdmnav/venv/bin/python", sys.executable)
        text = text.replace("/etc/vdmnav/vdmnav.env", str(DEPLOY / "vdmnav.env"))
        text = text.replace("/opt/vdmnav/src", str(REPO))
        (tmp_path / unit.name).write_text(text)


@pytest.mark.skipif(shutil.which("systemd-analyze") is None, reason="no systemd-analyze here")
def test_systemd_analyze_verify_is_clean(tmp_path: Path) -> None:
    installed(tmp_path)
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
