"""Where the GCS bridge serves the live rerun view: ``[HOST:]PORT`` (light: no rerun import).

The rerun SDK (0.46-0.47, ``rr.GrpcServerSink`` / ``rr.RelayServerSink(bind_ip, port)``) listens
exactly on the IP address it is given: ``127.0.0.1`` (the default here) on loopback only,
another local address on that interface only, ``0.0.0.0`` / ``::`` on every interface. It takes
IP literals only (a host name is refused with "invalid IP address syntax"), so ``HOST`` is an
IPv4 address, an IPv6 address in brackets (``[::1]:9876``) or ``localhost`` (taken as
``127.0.0.1``). The server has no access control: anyone who reaches a non-loopback address sees
the flight.

A viewer connects with ``rerun --connect rerun+http://HOST:PORT/proxy`` (:attr:`ServeAddress.url`;
for an all-interfaces address the URL names loopback, other machines use this host's address).
"""

from __future__ import annotations

import argparse
import ipaddress
import socket
from dataclasses import dataclass

DEFAULT_HOST = "127.0.0.1"
FORMAT = "[HOST:]PORT (HOST an IP address or localhost, IPv6 in brackets; default 127.0.0.1)"


@dataclass(frozen=True)
class ServeAddress:
    """An IP address (literal, no brackets) and a TCP port (1-65535) to serve rerun on."""

    host: str
    port: int

    @property
    def ip(self) -> ipaddress.IPv4Address | ipaddress.IPv6Address:
        """The host as an address object."""
        return ipaddress.ip_address(self.host)

    @property
    def everywhere(self) -> bool:
        """Whether it listens on every interface (``0.0.0.0`` or ``::``)."""
        return self.ip.is_unspecified

    @property
    def loopback(self) -> bool:
        """Whether only this machine can connect (127.0.0.0/8 or ``::1``)."""
        return self.ip.is_loopback

    def __str__(self) -> str:
        """``HOST:PORT``, IPv6 in brackets (what :func:`parse_serve_address` reads back)."""
        return f"{_bracketed(self.ip)}:{self.port}"

    @property
    def url(self) -> str:
        """The URL a viewer connects to (``rerun --connect URL``); loopback for every-interface."""
        ip = self.ip
        if ip.is_unspecified:
            ip = ipaddress.ip_address("::1" if ip.version == 6 else DEFAULT_HOST)
        return f"rerun+http://{_bracketed(ip)}:{self.port}/proxy"

    def hint(self) -> str:
        """One line for the user: where it listens and how a viewer connects."""
        where = "every interface" if self.everywhere else str(self)
        note = "" if self.loopback else " (no access control: anyone reaching it sees the flight)"
        return f"rerun live view on {where}{note}: rerun --connect {self.url}"

    def check_free(self) -> None:
        """Raise ``OSError`` (with the address in the text) unless a TCP server could listen
        there now (the host is an address of this machine and the port is free)."""
        family = socket.AF_INET6 if self.ip.version == 6 else socket.AF_INET
        with socket.socket(family, socket.SOCK_STREAM) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the SDK's server
            try:
                s.bind((self.host, self.port))
            except OSError as exc:
                raise OSError(f"cannot serve rerun on {self}: {exc.strerror or exc}") from exc


def _bracketed(ip: ipaddress.IPv4Address | ipaddress.IPv6Address) -> str:
    return f"[{ip}]" if ip.version == 6 else str(ip)


def parse_serve_address(text: str) -> ServeAddress:
    """``PORT``, ``HOST:PORT`` or ``[IPv6]:PORT`` -> :class:`ServeAddress`; ``ValueError`` with
    the reason otherwise."""
    text = text.strip()
    host, port = _split(text)
    if not port.isdigit() or not 1 <= int(port) <= 65535:
        raise ValueError(f"{text!r}: the port must be a number 1-65535; expected {FORMAT}")
    if host == "localhost":
        host = DEFAULT_HOST
    try:
        ip = ipaddress.ip_address(host)
    except ValueError:
        raise ValueError(f"{text!r}: {host!r} is not an IP address (the rerun SDK binds IP "
                         f"addresses only); expected {FORMAT}") from None  # fmt: skip
    return ServeAddress(str(ip), int(port))


def _split(text: str) -> tuple[str, str]:
    """(host, port) of ``text``; the host is the default for a bare port."""
    if text.startswith("["):
        host, sep, port = text[1:].partition("]:")
        if not sep:
            raise ValueError(f"{text!r}: an IPv6 address is written [ADDRESS]:PORT")
        return host, port
    if text.count(":") > 1:
        raise ValueError(f"{text!r}: write an IPv6 address in brackets, [ADDRESS]:PORT")
    host, _, port = text.rpartition(":")
    return host or DEFAULT_HOST, port


def serve_address_arg(text: str) -> ServeAddress:
    """:func:`parse_serve_address` as an argparse ``type`` (its reason in argparse's error)."""
    try:
        return parse_serve_address(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_rerun_serve(p: argparse.ArgumentParser) -> None:
    """``--rerun-serve [HOST:]PORT`` of ``vdmnav up`` and ``vdmnav demo`` (dest ``rerun_serve``,
    a :class:`ServeAddress` or None)."""
    p.add_argument("--rerun-serve", dest="rerun_serve", metavar="[HOST:]PORT",
                   type=serve_address_arg,
                   help="the GCS bridge also serves the live rerun view on this address (an IP "
                        "address, IPv6 in brackets; default host 127.0.0.1; 0.0.0.0: every "
                        "interface, no access control)")  # fmt: skip


def announce(at: ServeAddress | None, prog: str) -> None:
    """Fail early (``OSError``) when the live view's address cannot be listened on (not this
    machine's, or the port is taken); else print how a viewer connects (``prog: ...``)."""
    if at is None:
        return
    at.check_free()
    print(f"{prog}: {at.hint()}", flush=True)
