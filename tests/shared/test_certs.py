"""``vdmnav certs``: the CA is reused, keys are private, names are where the ACL looks."""

from __future__ import annotations

import argparse
import stat
from pathlib import Path

import pytest
from cryptography import x509
from cryptography.x509.oid import NameOID

from shared.certs import CertError, add_parser, identity, make_all


def main(argv: list[str]) -> int:
    """``vdmnav certs ...`` (its parser alone: the whole CLI imports every command)."""
    p = argparse.ArgumentParser()
    add_parser(p.add_subparsers())
    args = p.parse_args(argv)
    return int(args.func(args))


def test_certs_command_makes_a_ca_and_one_identity_each(tmp_path: Path) -> None:
    assert main(["certs", str(tmp_path), "--host", "uav1.local"]) == 0
    ca = (tmp_path / "ca.pem").read_bytes()
    router = x509.load_pem_x509_certificate((tmp_path / "router.pem").read_bytes())
    cn = router.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value
    sans = router.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    assert cn == "router" and "uav1.local" in sans.get_values_for_type(x509.DNSName)
    for name in ("ca", "ground", "ingest", "vdm"):
        assert stat.S_IMODE((tmp_path / f"{name}.key").stat().st_mode) == 0o600, name
    # a second run issues again with the same CA (certificates already handed out stay valid)
    make_all(tmp_path, ("ground",))
    assert (tmp_path / "ca.pem").read_bytes() == ca
    ground = x509.load_pem_x509_certificate((tmp_path / "ground.pem").read_bytes())
    ca_cert = x509.load_pem_x509_certificate(ca)
    ground.verify_directly_issued_by(ca_cert)
    with pytest.raises(CertError, match="nobody.pem"):
        identity(tmp_path, "nobody")
