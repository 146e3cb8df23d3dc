"""The deployed router configuration (mutual TLS + access control), over real sessions.

The router runs as a process (``python -m services.router``) on
``deploy/zenoh/onboard-router.json5`` as written, with its certificates (``vdmnav certs``)
in a temporary directory and its two listeners moved to free loopback ports."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh
from svc_helpers import REPO, free_port, stop_service, wait_for

from shared import keys
from shared.certs import make_all
from shared.messages import GnssOutageCommand, GnssPos, Status, decode, encode
from shared.zenoh_session import ZenohSettings

NAMES = ("router", "ground", "ingest", "recorder", "intruder")


@pytest.fixture(scope="module")
def certs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("certs")
    make_all(d, NAMES)
    make_all(d / "other_ca", ("ground",))  # a valid-looking certificate from another CA
    return d


@pytest.fixture(scope="module")
def router(certs: Path) -> Iterator[tuple[str, str]]:
    from services.router import secure_args

    onboard, ground = f"tls/127.0.0.1:{free_port()}", f"tls/127.0.0.1:{free_port()}"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen(
        [sys.executable, "-m", "services.router", *secure_args(certs, [onboard, ground]),
         "--acl-count", "all"],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    try:
        yield onboard.replace("127.0.0.1", "localhost"), ground.replace("127.0.0.1", "localhost")
    finally:
        rc, err = stop_service(proc)
        assert rc == 0, err


def client(ep: str, tls_dir: Path | None, identity: str | None) -> zenoh.Session:
    settings = ZenohSettings(
        mode="client",
        connect=(ep,),
        tls_dir=None if tls_dir is None else str(tls_dir),
        identity=identity,
    )
    cfg = settings.to_config()
    if tls_dir is None:  # trust the router, present nothing
        cfg.insert_json5("transport/link/tls/root_ca_certificate", f'"{REPO}/missing-ca.pem"')
    return zenoh.open(cfg)


def open_with_retry(ep: str, tls_dir: Path, identity: str) -> zenoh.Session:
    got: list[zenoh.Session] = []

    def attempt() -> bool:
        try:
            got.append(client(ep, tls_dir, identity))
        except zenoh.ZError:
            return False
        return True

    assert wait_for(attempt, 20, 0.2), f"{identity} could not connect to {ep}"
    return got[0]


def test_a_session_without_a_valid_certificate_cannot_connect(
    certs: Path, router: tuple[str, str]
) -> None:
    onboard, ground = router
    open_with_retry(ground, certs, "ground").close()  # the router is up and reachable
    for ep in (onboard, ground):
        cfg = ZenohSettings(mode="client", connect=(ep,)).to_config()
        cfg.insert_json5("transport/link/tls/root_ca_certificate", f'"{certs / "ca.pem"}"')
        with pytest.raises(zenoh.ZError):  # TLS, trusts the router, has no certificate
            zenoh.open(cfg)
        with pytest.raises(zenoh.ZError):  # a certificate the VDMNav CA did not sign
            zenoh.open(_foreign(certs, ep))
        with pytest.raises(zenoh.ZError):  # plain TCP on a TLS port
            zenoh.open(ZenohSettings(mode="client", connect=(ep.replace("tls/", "tcp/"),))
                       .to_config())  # fmt: skip


def _foreign(certs: Path, ep: str) -> zenoh.Config:
    cfg = ZenohSettings(mode="client", connect=(ep,)).to_config()
    o = certs / "other_ca"
    cfg.insert_json5("transport/link/tls", encode_json({
        "root_ca_certificate": str(certs / "ca.pem"),
        "connect_certificate": str(o / "ground.pem"),
        "connect_private_key": str(o / "ground.key"),
        "enable_mtls": True,
    }))  # fmt: skip
    return cfg


def encode_json(value: object) -> str:
    import json

    return json.dumps(value)


def test_only_the_ground_station_commands_and_only_ingest_senses(
    certs: Path, router: tuple[str, str]
) -> None:
    """A certified session of the wrong identity (the recorder's certificate, and one whose
    name no subject knows) cannot put ``cmd/*`` nor ``sensor/*``: nothing reaches the
    subscriber, and the router counts the refusals; the ground station's command and
    ingest's sample do reach it."""
    onboard, ground = router
    received: list[tuple[str, str]] = []
    statuses: list[Status] = []
    lock = threading.Lock()

    def on_sample(s: zenoh.Sample) -> None:
        msg = decode(s.payload.to_bytes())
        suffix = keys.suffix_of(str(s.key_expr))
        with lock:
            if isinstance(msg, Status) and suffix == "status/router":
                statuses.append(msg)
            else:
                received.append((suffix, msg.source))

    cmd_key, gnss_key = keys.key(keys.CMD_GNSS_OUTAGE), keys.key(keys.GNSS_POS)

    def cmd(source: str) -> bytes:
        return encode(GnssOutageCommand(t_ns=1, source=source, active=True, duration_s=5.0))

    def fix(source: str) -> bytes:
        return encode(GnssPos(t_ns=1, source=source, lla=(0.8, 0.1, 500.0 + 10_000),
                              sigma_ned=(1.0, 1.0, 1.0)))  # fmt: skip

    with open_with_retry(onboard, certs, "recorder") as rec:
        _sub = rec.declare_subscriber(keys.key("**"), on_sample)
        for ident, ep in (("recorder", onboard), ("recorder", ground), ("intruder", ground)):
            with open_with_retry(ep, certs, ident) as s:
                for _ in range(3):
                    s.put(cmd_key, cmd(ident))
                    s.put(gnss_key, fix(ident))
                # a forged hand-over state for the VDM (only GiiNav may publish nav/giinav/**)
                s.put(keys.key(keys.NAV_GIINAV_INIT), fix(ident))
                # through declared publishers too (refused; the core counts these once per key)
                s.declare_publisher(cmd_key).put(cmd(ident))
                s.declare_publisher(gnss_key).put(fix(ident))
                # the put of a permitted key from the same session arrives: the router has
                # handled the session's earlier puts by then
                s.put(keys.status_key(f"probe_{ident}"), encode(Status(t_ns=1, source=ident)))
                assert ident == "intruder" or wait_for(
                    lambda i=ident: (f"status/probe_{i}", i) in received, 10
                ), received
        with open_with_retry(ground, certs, "ground") as g:
            g.put(cmd_key, cmd("ground"))
            assert wait_for(lambda: ("cmd/gnss_outage", "ground") in received, 10), received
        with open_with_retry(onboard, certs, "ingest") as ing:
            ing.put(gnss_key, fix("ingest"))
            assert wait_for(lambda: ("sensor/gnss/pos", "ingest") in received, 10), received

        def counted() -> bool:
            c = statuses[-1].counters if statuses else {}
            return c.get("denied", 0) >= 12 and c.get("unknown_identity", 0) >= 1

        assert wait_for(counted, 10), statuses[-1:]
    with lock:
        legit = {("cmd/gnss_outage", "ground"), ("sensor/gnss/pos", "ingest")}
        guarded = ("cmd/gnss_outage", "sensor/gnss/pos", keys.NAV_GIINAV_INIT)
        forged = [r for r in received if r[0] in guarded and r not in legit]
        last = statuses[-1].counters
    assert forged == [], forged
    # 3 puts of each key from the recorder on two links (the intruder's go uncounted: its
    # session matches no subject and is refused whole, counted once as unknown_identity)
    assert last["denied_put"] >= 12, last


def test_the_router_allows_exactly_the_known_commands() -> None:
    """The deployed ACL's command keys are the commands the services know (one list)."""
    import json

    from services.router import DEPLOYED_CONFIG
    from shared.commands import COMMANDS

    rules = json.loads(zenoh.Config.from_file(str(DEPLOYED_CONFIG)).get_json("access_control"))
    (command,) = [r for r in rules["rules"] if r["id"] == "command"]
    assert set(command["key_exprs"]) == {f"vdmnav/*/{k}" for k in COMMANDS}
    (policy,) = [p for p in rules["policies"] if "command" in p["rules"]]
    assert policy["subjects"] == ["ground"]


def test_tls_settings_name_the_certificates(certs: Path) -> None:
    import argparse
    import json

    from shared.zenoh_session import ZenohSettingsError, add_zenoh_args, settings_from_args

    p = argparse.ArgumentParser()
    add_zenoh_args(p)
    args = p.parse_args(["--mode", "client", "--tls", str(certs), "--identity", "ingest"])
    tls = json.loads(settings_from_args(args).to_config().get_json("transport/link/tls"))
    assert tls["connect_certificate"] == str(certs / "ingest.pem") and tls["enable_mtls"]
    assert tls["root_ca_certificate"] == str(certs / "ca.pem")
    with pytest.raises(ZenohSettingsError, match="nobody.pem"):
        ZenohSettings(tls_dir=str(certs), identity="nobody").to_config()
    with pytest.raises(ZenohSettingsError, match="identity"):
        settings_from_args(p.parse_args(["--tls", str(certs)]))
