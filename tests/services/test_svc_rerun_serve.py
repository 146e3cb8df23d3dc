"""The live rerun view: ``[HOST:]PORT`` parsing, ``vdmnav up`` / ``demo --rerun-serve``, and a
GCS bridge subprocess serving on the address given, read by a real rerun client (the rerun
CLI saving what it receives to an .rrd)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path

import pytest
import rerun_cli
import zenoh
from rerun.chunk import RrdReader
from svc_helpers import REPO, free_port, matching, spawn_service, stop_service, wait_for
from synth import T0, nav, ref

from services.gcs_bridge.serve_address import ServeAddress, parse_serve_address
from services.up import GraphOptions, commands
from shared import keys
from shared.messages import encode
from vdm_estimator.cli import build_parser

RERUN = Path(rerun_cli.__file__).parent / "rerun"  # the CLI binary itself (the script forks it)
N = 40


@pytest.mark.parametrize(
    ("text", "host", "port", "url"),
    [
        ("9876", "127.0.0.1", 9876, "rerun+http://127.0.0.1:9876/proxy"),
        ("localhost:80", "127.0.0.1", 80, "rerun+http://127.0.0.1:80/proxy"),
        ("192.0.2.7:9000", "192.0.2.7", 9000, "rerun+http://192.0.2.7:9000/proxy"),
        ("0.0.0.0:9876", "0.0.0.0", 9876, "rerun+http://127.0.0.1:9876/proxy"),
        ("[::1]:9876", "::1", 9876, "rerun+http://[::1]:9876/proxy"),
        ("[::]:1", "::", 1, "rerun+http://[::1]:1/proxy"),
    ],
)
def test_serve_address_parses(text: str, host: str, port: int, url: str) -> None:
    at = parse_serve_address(text)
    assert at == ServeAddress(host, port) and at.url == url
    assert parse_serve_address(str(at)) == at  # what up hands the bridge reads back the same


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("", "port must be a number 1-65535"),
        ("127.0.0.1:0", "port must be a number 1-65535"),
        ("127.0.0.1:65536", "port must be a number 1-65535"),
        ("127.0.0.1:http", "port must be a number 1-65535"),
        ("ground.example:9876", "'ground.example' is not an IP address"),
        ("300.1.2.3:9876", "'300.1.2.3' is not an IP address"),
        ("::1:9876", "IPv6 address in brackets"),
        ("[::1]9876", "[ADDRESS]:PORT"),
    ],
)
def test_serve_address_rejects(text: str, why: str) -> None:
    with pytest.raises(ValueError, match="expected|IPv6") as exc:
        parse_serve_address(text)
    assert why in str(exc.value)


@pytest.mark.parametrize(
    "argv",
    [
        ["up", "f.mcap", "--rerun-serve", "ground.example:9876"],
        ["demo", "--rerun-serve", "ground.example:9876"],
        ["gcs_bridge", "--serve", "ground.example:9876"],
    ],
)
def test_cli_names_a_bad_serve_address(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert f"argument {argv[-2]}: 'ground.example:9876': 'ground.example' is not an IP" in err


def test_up_hands_the_address_to_the_bridge(tmp_path: Path) -> None:
    at = parse_serve_address("[::1]:9876")
    o = GraphOptions(Path("f.mcap"), tmp_path, tls=False, rerun_serve=at)
    bridge = dict(commands(o))["gcs_bridge"]
    assert bridge[bridge.index("--serve") + 1] == "[::1]:9876"
    assert (
        "--serve"
        not in dict(commands(GraphOptions(Path("f.mcap"), tmp_path, tls=False)))["gcs_bridge"]
    )


@pytest.fixture()
def taken_port() -> Iterator[int]:
    """A port something listens on (127.0.0.1)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        yield int(s.getsockname()[1])


def test_up_refuses_an_address_it_cannot_listen_on(taken_port: int, tmp_path: Path) -> None:
    """Before starting anything: exit 2 and one line naming the address and the reason."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    for addr, why in ((f"127.0.0.1:{taken_port}", "Address already in use"),
                      ("203.0.113.7:9876", "Cannot assign requested address")):  # fmt: skip
        p = subprocess.run(
            [sys.executable, "-m", "services.up", "f.mcap", "--no-tls", "-o", str(tmp_path / "o"),
             "--rerun-serve", addr],
            cwd=REPO, env=env, capture_output=True, text=True, timeout=60,
        )  # fmt: skip
        assert p.returncode == 2, p.stderr
        assert p.stderr.strip() == f"vdmnav up: cannot serve rerun on {addr}: {why}"
        assert not (tmp_path / "o").exists()  # nothing started


def _rows(rrd: Path, entity: str) -> int:
    """Rows of ``entity`` in a recording being written (0 while unreadable)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # no footer yet: the client is still writing
            return sum(c.num_rows for c in RrdReader(rrd).stream() if c.entity_path == entity)
    except Exception:  # noqa: BLE001 (not written yet, or mid-chunk)
        return 0


def _refused(host: str, port: int) -> bool:
    try:
        socket.create_connection((host, port), timeout=2).close()
    except ConnectionRefusedError:
        return True
    return False


def test_bridge_serves_the_live_view_on_the_address_given(
    session: zenoh.Session, router_endpoint: str, tmp_path: Path
) -> None:
    """``--serve 127.0.0.2:P``: listening there and not on 127.0.0.1; a rerun client connecting
    to the URL the bridge logs gets what was logged before it came and what comes after."""
    port = free_port()
    at = f"127.0.0.2:{port}"
    url = f"rerun+http://{at}/proxy"
    proc = spawn_service("gcs_bridge", router_endpoint, "--rrd", str(tmp_path / "b.rrd"),
                         "--serve", at)  # fmt: skip
    client: subprocess.Popen[bytes] | None = None
    got = tmp_path / "client.rrd"
    try:
        pubs = {
            s: session.declare_publisher(
                keys.key(s), congestion_control=zenoh.CongestionControl.BLOCK
            )
            for s in (keys.REFERENCE_TRUTH, keys.NAV_VDM)
        }
        assert wait_for(lambda: all(matching(p) for p in pubs.values()), 20)

        def publish(i: int) -> None:
            t = T0 + i * 100_000_000
            pubs[keys.REFERENCE_TRUTH].put(encode(ref(t, [2.0 * i, 0.0, -50.0])))
            pubs[keys.NAV_VDM].put(encode(nav(t, [2.0 * i + 3.0, 0.0, -50.0], "vdm")))

        for i in range(N // 2):
            publish(i)
        assert wait_for(lambda: not _refused("127.0.0.2", port), 20)
        assert _refused("127.0.0.1", port)  # bound to 127.0.0.2 only
        client = subprocess.Popen(
            [str(RERUN), "--connect", url, "--save", str(got), "--bind", "127.0.0.1"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        assert wait_for(lambda: _rows(got, "/world/vdm") == N // 2, 30)  # buffered for it
        for i in range(N // 2, N):
            publish(i)
        assert wait_for(lambda: _rows(got, "/world/vdm") == N, 30)  # then live
    finally:
        if client is not None:
            client.send_signal(signal.SIGINT)
            try:
                client.wait(10)
            except subprocess.TimeoutExpired:
                client.kill()
                client.wait()
        rc, err = stop_service(proc)
    assert rc == 0, err
    assert f"rerun live view on {at}: rerun --connect {url}" in err
    assert _rows(got, "/world/reference") == N


def test_bridge_config_serve_or_serve_port() -> None:
    """``serve`` from the YAML section (a string) or the command line, ``serve_port`` as
    127.0.0.1; both at once is an error."""
    import argparse

    from services.gcs_bridge.service import serve_address
    from shared.service import ServiceConfig

    def cfg(options: dict[str, object], **args: object) -> ServiceConfig:
        return ServiceConfig(name="gcs_bridge", options=options, args=argparse.Namespace(**args))

    assert serve_address(cfg({"serve": "0.0.0.0:9876"})) == ServeAddress("0.0.0.0", 9876)
    assert serve_address(cfg({}, serve_port=5)) == ServeAddress("127.0.0.1", 5)
    assert serve_address(cfg({})) is None
    with pytest.raises(ValueError, match="not both"):
        serve_address(cfg({"serve_port": 5}, serve=ServeAddress("::1", 6)))


def test_bridge_names_a_taken_port(taken_port: int) -> None:
    from services.gcs_bridge.rerun_log import RerunLog

    with pytest.raises(OSError, match=f"serving on 127.0.0.1:{taken_port}.*Address already in use"):
        RerunLog(None, ServeAddress("127.0.0.1", taken_port))


def test_demo_offline_has_no_live_view(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    args = build_parser().parse_args(
        ["demo", "--offline", "--rerun-serve", "9876", "--out", str(tmp_path / "d")]
    )
    assert args.func(args) == 2
    assert (
        "--rerun-serve serves the graph's GCS bridge: not with --offline" in capsys.readouterr().out
    )
    assert not (tmp_path / "d").exists()
