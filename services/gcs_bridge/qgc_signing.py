"""The MAVLink 2 signing key of the QGC link (``--qgc-signing-key FILE``)."""

from __future__ import annotations

import hashlib
import re
from pathlib import Path


def load_signing_key(path: str | Path) -> bytes:
    """The 32-byte MAVLink 2 signing key in a file: 64 hex digits, or else a passphrase whose
    SHA-256 is the key (as MAVProxy's ``signing setup`` derives it). Raises naming the file."""
    p = Path(path)
    try:
        text = p.read_text().strip()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"qgc signing key {p}: cannot read ({exc})") from exc
    if not text:
        raise ValueError(f"qgc signing key {p}: empty")
    if re.fullmatch(r"[0-9a-fA-F]{64}", text):
        return bytes.fromhex(text)
    return hashlib.sha256(text.encode()).digest()
