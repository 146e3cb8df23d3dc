"""Zenoh session helper: one place that turns YAML / command-line settings into a session.

Defaults are chosen for the facts measured on this system (see ``docs/services.md``):

- a peer without ``listen`` listens on every interface, so the default listener is loopback with
  an OS-chosen port (``tcp/127.0.0.1:0``); a router does not relay between peers that have no
  listener of their own, so every peer keeps one;
- multicast scouting is off by default (endpoints are explicit);
- the default ``connect`` endpoint is the onboard router at ``tcp/127.0.0.1:7447``.

YAML layout (all keys optional)::

    zenoh:
      mode: peer            # peer | client | router
      listen: [tcp/127.0.0.1:0]
      connect: [tcp/127.0.0.1:7447]
      multicast_scouting: false
      tls: {dir: /etc/vdmnav/certs, identity: ingest}   # mutual TLS (below)
      cfg: {"transport/shared_memory/enabled": "false"}   # raw json5 inserts

TLS (``--tls DIR --identity NAME``, certificates made by ``vdmnav certs DIR``): the session
trusts only ``DIR/ca.pem``, presents ``DIR/NAME.pem`` / ``DIR/NAME.key`` when it connects (and
when it listens on a ``tls/`` endpoint) and requires the other side's certificate (mTLS). The
onboard router's access control knows each session by that certificate's common name, ``NAME``
(``deploy/zenoh/onboard-router.json5``). Connect to ``tls/localhost:PORT`` (the router's
certificate names ``localhost``, ``127.0.0.1`` and the hosts given to ``vdmnav certs --host``).
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml
import zenoh

MODES = ("peer", "client", "router")
DEFAULT_ROUTER = "tcp/127.0.0.1:7447"
DEFAULT_LISTEN = "tcp/127.0.0.1:0"


class ZenohSettingsError(ValueError):
    """Invalid Zenoh settings (names the offending key or argument)."""


@dataclass(frozen=True)
class ZenohSettings:
    """Everything needed to open a session.

    ``extra`` maps a Zenoh config path (``a/b/c``) to a json5 value text, applied last."""

    mode: str = "peer"
    listen: tuple[str, ...] = (DEFAULT_LISTEN,)
    connect: tuple[str, ...] = (DEFAULT_ROUTER,)
    multicast_scouting: bool = False
    extra: tuple[tuple[str, str], ...] = field(default_factory=tuple)
    file: str | None = None  # a zenoh json5 config file used as the base
    tls_dir: str | None = None  # certificate directory (``vdmnav certs``): mutual TLS on
    identity: str | None = None  # certificate name in ``tls_dir`` (the ACL's common name)

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ZenohSettingsError(f"zenoh mode {self.mode!r} is not one of {MODES}")
        for ep in (*self.listen, *self.connect):
            if "/" not in ep:
                raise ZenohSettingsError(f"zenoh endpoint {ep!r} must look like tcp/HOST:PORT")
        if self.tls_dir is not None and not self.identity:
            raise ZenohSettingsError(f"zenoh TLS ({self.tls_dir}): give the identity (--identity)")

    def to_config(self) -> zenoh.Config:
        """Build a :class:`zenoh.Config` from these settings."""
        try:
            cfg = zenoh.Config.from_file(self.file) if self.file else zenoh.Config()
        except Exception as exc:  # zenoh raises ZError with the parser's text
            raise ZenohSettingsError(f"zenoh config file {self.file}: {exc}") from exc
        # with a file as the base, only settings that differ from the defaults override it
        base = ZenohSettings() if self.file else None
        if base is None or self.mode != base.mode:
            cfg.insert_json5("mode", json.dumps(self.mode))
        # a client has no listener; routers and peers always get explicit ones
        if self.mode != "client" and (base is None or self.listen != base.listen):
            cfg.insert_json5("listen/endpoints", json.dumps(list(self.listen)))
        if base is None or self.connect != base.connect:
            cfg.insert_json5("connect/endpoints", json.dumps(list(self.connect)))
        if base is None or self.multicast_scouting != base.multicast_scouting:
            cfg.insert_json5("scouting/multicast/enabled", json.dumps(self.multicast_scouting))
        if self.tls_dir is not None and self.identity is not None:
            cfg.insert_json5(
                "transport/link/tls", json.dumps(tls_block(self.tls_dir, self.identity))
            )
        for path, value in self.extra:
            try:
                cfg.insert_json5(path, value)
            except Exception as exc:  # zenoh raises ZError with the parser's text
                raise ZenohSettingsError(f"zenoh --cfg {path}:{value}: {exc}") from exc
        return cfg


def tls_block(directory: str, identity: str) -> dict[str, Any]:
    """The ``transport/link/tls`` section of a session with identity ``identity`` (mutual TLS,
    the same certificate for connecting and listening). Raises if a file is missing."""
    from shared.certs import CertError
    from shared.certs import identity as cert_paths

    try:
        ident = cert_paths(directory, identity)
    except CertError as exc:
        raise ZenohSettingsError(str(exc)) from exc
    ca = str(Path(directory) / "ca.pem")
    return {
        "root_ca_certificate": ca,
        "listen_certificate": str(ident.cert),
        "listen_private_key": str(ident.key),
        "connect_certificate": str(ident.cert),
        "connect_private_key": str(ident.key),
        "enable_mtls": True,
        "verify_name_on_connect": True,
    }


def _as_endpoints(name: str, value: Any) -> tuple[str, ...]:
    if isinstance(value, str):
        return (value,)
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ZenohSettingsError(f"zenoh.{name}: expected a list of endpoint strings")
    return tuple(value)


def settings_from_mapping(
    data: Mapping[str, Any], base: ZenohSettings | None = None
) -> ZenohSettings:
    """Settings from a ``zenoh:`` YAML mapping, overriding ``base`` (default settings)."""
    s = base or ZenohSettings()
    unknown = set(data) - {"mode", "listen", "connect", "multicast_scouting", "cfg", "file", "tls"}
    if unknown:
        raise ZenohSettingsError(f"zenoh: unknown keys {sorted(unknown)}")
    if "file" in data:
        s = replace(s, file=str(data["file"]))
    if "mode" in data:
        s = replace(s, mode=str(data["mode"]))
    if "listen" in data:
        s = replace(s, listen=_as_endpoints("listen", data["listen"]))
    if "connect" in data:
        s = replace(s, connect=_as_endpoints("connect", data["connect"]))
    if "multicast_scouting" in data:
        if not isinstance(data["multicast_scouting"], bool):
            raise ZenohSettingsError("zenoh.multicast_scouting: expected true or false")
        s = replace(s, multicast_scouting=data["multicast_scouting"])
    if "tls" in data:
        tls = data["tls"]
        if not isinstance(tls, dict) or set(tls) != {"dir", "identity"}:
            raise ZenohSettingsError("zenoh.tls: expected a mapping with 'dir' and 'identity'")
        s = replace(s, tls_dir=str(tls["dir"]), identity=str(tls["identity"]))
    if "cfg" in data:
        cfg = data["cfg"]
        if not isinstance(cfg, dict):
            raise ZenohSettingsError("zenoh.cfg: expected a mapping of config path -> json5 value")
        extra = tuple((str(k), v if isinstance(v, str) else json.dumps(v)) for k, v in cfg.items())
        s = replace(s, extra=s.extra + extra)
    return s


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML file into a mapping (empty file -> ``{}``)."""
    try:
        data = yaml.safe_load(Path(path).read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ZenohSettingsError(f"cannot read config {path}: {exc}") from exc
    if not isinstance(data, dict):
        raise ZenohSettingsError(f"config {path}: top level must be a mapping")
    return data


def add_zenoh_args(parser: argparse.ArgumentParser) -> None:
    """Add ``--config --mode --listen --connect --multicast-scouting --cfg`` to a parser."""
    g = parser.add_argument_group("zenoh")
    g.add_argument("--config", help="YAML file with a 'zenoh:' section (and service options)")
    g.add_argument(
        "--zenoh-config", metavar="JSON5", help="zenoh json5 config file (base; flags override)"
    )
    g.add_argument("--mode", choices=MODES, help="zenoh mode (default peer)")
    g.add_argument("--listen", action="append", metavar="ENDPOINT", help="listen endpoint")
    g.add_argument("--connect", action="append", metavar="ENDPOINT", help="connect endpoint")
    g.add_argument(
        "--multicast-scouting",
        choices=("on", "off"),
        help="multicast scouting (default off)",
    )
    g.add_argument(
        "--cfg", action="append", metavar="KEY:VALUE", help="raw zenoh config insert (json5)"
    )
    g.add_argument("--tls", metavar="DIR", help="mutual TLS with the certificates in DIR")
    g.add_argument("--identity", metavar="NAME", help="certificate (identity) in the --tls DIR")


def settings_from_args(args: argparse.Namespace) -> ZenohSettings:
    """YAML (``--config``) first, then command-line overrides."""
    s = ZenohSettings()
    if getattr(args, "config", None):
        s = settings_from_mapping(load_yaml(args.config).get("zenoh") or {}, s)
    if getattr(args, "zenoh_config", None):
        s = replace(s, file=args.zenoh_config)
    if getattr(args, "mode", None):
        s = replace(s, mode=args.mode)
    if getattr(args, "listen", None):
        s = replace(s, listen=tuple(args.listen))
    if getattr(args, "connect", None):
        s = replace(s, connect=tuple(args.connect))
    if getattr(args, "multicast_scouting", None):
        s = replace(s, multicast_scouting=args.multicast_scouting == "on")
    if getattr(args, "tls", None):
        s = replace(s, tls_dir=args.tls, identity=getattr(args, "identity", None) or s.identity)
    elif getattr(args, "identity", None):
        s = replace(s, identity=args.identity)
    for item in getattr(args, "cfg", None) or []:
        path, sep, value = item.partition(":")
        if not sep or not path:
            raise ZenohSettingsError(f"--cfg {item!r}: expected KEY:VALUE")
        s = replace(s, extra=(*s.extra, (path, value)))
    return s


@contextmanager
def open_session(settings: ZenohSettings) -> Iterator[zenoh.Session]:
    """Open a session and always close it (a session with Python callbacks otherwise hangs
    the interpreter at exit)."""
    session = zenoh.open(settings.to_config())
    try:
        yield session
    finally:
        session.close()
