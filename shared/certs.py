"""``vdmnav certs DIR``: the certificate authority and the identities of the Zenoh TLS links.

Writes into DIR (PEM, keys ``0600``)::

    ca.pem ca.key                 the VDMNav CA (self-signed, signs every identity below)
    <identity>.pem <identity>.key one certificate per identity of ``IDENTITIES``

Each identity's certificate has the identity as its common name (CN): the onboard router's
access control (``deploy/zenoh/onboard-router.json5``, ``shared.zenoh_acl``) matches Zenoh
sessions by that CN (``cert_common_names``). The router's own certificate (``router``) also
carries the subject-alternative names ``localhost``, ``127.0.0.1`` and the vehicle host
names given with ``--host`` (the name a client connects to must be one of them). Keys are
ECDSA P-256; certificates are valid for ``--days`` days (default 825). An existing CA in DIR
is reused (new identities are signed by it) unless ``--force``.
"""

from __future__ import annotations

import argparse
import datetime as dt
import ipaddress
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

CA_NAME = "vdmnav-ca"
#: identities (certificate CNs): the router, the ground station, onboard services
IDENTITIES = ("router", "ground", "ingest", "time_sync", "giinav", "vdm", "recorder")
DEFAULT_DAYS = 825


class CertError(ValueError):
    """A certificate directory that cannot be used (names the file)."""


@dataclass(frozen=True)
class Identity:
    """Paths of one identity's certificate and key."""

    cert: Path
    key: Path


def identity(directory: str | Path, name: str) -> Identity:
    """The certificate and key paths of ``name`` in ``directory`` (checked to exist)."""
    d = Path(directory)
    ident = Identity(d / f"{name}.pem", d / f"{name}.key")
    for p in (d / "ca.pem", ident.cert, ident.key):
        if not p.is_file():
            raise CertError(f"certificate file {p} missing (make it with 'vdmnav certs {d}')")
    return ident


def _write_key(path: Path, key: ec.EllipticCurvePrivateKey) -> None:
    pem = key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.NoEncryption(),
    )
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "wb") as f:
        f.write(pem)


def _name(cn: str) -> x509.Name:
    return x509.Name(
        [
            x509.NameAttribute(NameOID.ORGANIZATION_NAME, "VDMNav"),
            x509.NameAttribute(NameOID.COMMON_NAME, cn),
        ]
    )


def _load_ca(d: Path) -> tuple[x509.Certificate, ec.EllipticCurvePrivateKey] | None:
    cert_p, key_p = d / "ca.pem", d / "ca.key"
    if not (cert_p.is_file() and key_p.is_file()):
        return None
    try:
        cert = x509.load_pem_x509_certificate(cert_p.read_bytes())
        key = serialization.load_pem_private_key(key_p.read_bytes(), password=None)
    except ValueError as exc:
        raise CertError(f"{cert_p} / {key_p}: not a PEM certificate and key ({exc})") from exc
    if not isinstance(key, ec.EllipticCurvePrivateKey):
        raise CertError(f"{key_p}: expected an EC private key")
    return cert, key


def _make_ca(d: Path, days: int) -> tuple[x509.Certificate, ec.EllipticCurvePrivateKey]:
    key = ec.generate_private_key(ec.SECP256R1())
    now = dt.datetime.now(dt.UTC)
    cert = (
        x509.CertificateBuilder()
        .subject_name(_name(CA_NAME))
        .issuer_name(_name(CA_NAME))
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - dt.timedelta(minutes=5))
        .not_valid_after(now + dt.timedelta(days=days))
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(
            x509.KeyUsage(
                digital_signature=True,
                key_cert_sign=True,
                crl_sign=True,
                content_commitment=False,
                key_encipherment=False,
                data_encipherment=False,
                key_agreement=False,
                encipher_only=False,
                decipher_only=False,
            ),  # fmt: skip
            critical=True,
        )
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()), critical=False)
        .sign(key, hashes.SHA256())
    )
    _write_key(d / "ca.key", key)
    (d / "ca.pem").write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    return cert, key


def _sans(cn: str, hosts: Sequence[str]) -> list[x509.GeneralName]:
    names: list[x509.GeneralName] = [x509.DNSName(cn.replace("_", "-"))]
    for h in ("localhost", "127.0.0.1", *hosts):
        try:
            names.append(x509.IPAddress(ipaddress.ip_address(h)))
        except ValueError:
            names.append(x509.DNSName(h))
    return names


def issue(
    directory: str | Path,
    cn: str,
    ca: tuple[x509.Certificate, ec.EllipticCurvePrivateKey],
    hosts: Sequence[str] = (),
    days: int = DEFAULT_DAYS,
) -> Identity:
    """Write ``<cn>.pem`` / ``<cn>.key`` signed by ``ca`` (server and client use)."""
    d = Path(directory)
    ca_cert, ca_key = ca
    key = ec.generate_private_key(ec.SECP256R1())
    now = dt.datetime.now(dt.UTC)
    cert = (
        x509.CertificateBuilder()
        .subject_name(_name(cn))
        .issuer_name(ca_cert.subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - dt.timedelta(minutes=5))
        .not_valid_after(now + dt.timedelta(days=days))
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(
            x509.ExtendedKeyUsage(
                [ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]
            ),
            critical=False,
        )
        .add_extension(x509.SubjectAlternativeName(_sans(cn, hosts)), critical=False)
        .add_extension(
            x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_key.public_key()), critical=False
        )
        .sign(ca_key, hashes.SHA256())
    )
    ident = Identity(d / f"{cn}.pem", d / f"{cn}.key")
    _write_key(ident.key, key)
    ident.cert.write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    return ident


def make_all(
    directory: str | Path,
    names: Sequence[str] = IDENTITIES,
    hosts: Sequence[str] = (),
    days: int = DEFAULT_DAYS,
    force: bool = False,
) -> dict[str, Identity]:
    """The CA (reused if present and not ``force``) and one certificate per name."""
    if days <= 0:
        raise CertError(f"certificate validity must be > 0 days, got {days}")
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    ca = None if force else _load_ca(d)
    if ca is None:
        ca = _make_ca(d, days)
    return {n: issue(d, n, ca, hosts if n == "router" else (), days) for n in names}


def add_parser(subparsers: Any) -> None:
    """``vdmnav certs``."""
    p = subparsers.add_parser("certs", help="make the CA and the Zenoh TLS certificates")
    p.add_argument("directory", help="output directory (created)")
    p.add_argument(
        "--name", action="append", help=f"identity to issue (repeatable; default {IDENTITIES})"
    )
    p.add_argument("--host", action="append", default=[], help="extra router host name / IP")
    p.add_argument("--days", type=int, default=DEFAULT_DAYS, help="validity [days]")
    p.add_argument("--force", action="store_true", help="make a new CA even if DIR has one")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Make the certificates; print what was written."""
    try:
        made = make_all(args.directory, tuple(args.name or IDENTITIES), args.host, args.days,
                        args.force)  # fmt: skip
    except (OSError, CertError) as exc:
        print(f"vdmnav certs: {exc}")
        return 1
    print(f"CA: {Path(args.directory) / 'ca.pem'}")
    for name, ident in made.items():
        print(f"{name}: {ident.cert} {ident.key}")
    return 0
