"""A small MCAP writer for JSON messages with JSON Schemas (what Foxglove and PlotJuggler open).

Used for solutions (:mod:`.mcap_json`) and flight-log exports (``vdmnav export``). Messages are
UTF-8 JSON objects; NaN and infinities, which JSON cannot hold, are written as ``null``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from types import TracebackType
from typing import Any

from mcap.writer import CompressionType, Writer

from vdm_estimator.solution import SolutionError

_NON_FINITE = re.compile(rb"-?\bInfinity\b|\bNaN\b")


def dumps(obj: Any, *, has_strings: bool = True) -> bytes:
    """Compact JSON bytes; non-finite floats become ``null``.

    With ``has_strings=False`` (numbers only) the fast path replaces the tokens in the text."""
    if has_strings:
        return json.dumps(_finite(obj), separators=(",", ":")).encode()
    text = json.dumps(obj, separators=(",", ":")).encode()
    return _NON_FINITE.sub(b"null", text) if b"N" in text or b"I" in text else text


def _finite(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if obj == obj and abs(obj) != float("inf") else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def stamp(t_ns: int) -> dict[str, int]:
    """``{"sec", "nsec"}`` of integer nanoseconds."""
    return {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000}


class JsonMcapWriter:
    """Context manager writing JSON messages on channels with JSON Schemas."""

    def __init__(self, path: str | Path, profile: str = "") -> None:
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(self.path, "wb")  # noqa: SIM115 - closed in close()
        except OSError as exc:
            raise SolutionError(f"{self.path}: cannot create: {exc.strerror}") from exc
        self._mcap = Writer(self._file, compression=CompressionType.ZSTD)
        self._mcap.start(profile=profile, library="vdmnav")
        self._schemas: dict[str, int] = {}
        self._seq = 0

    def metadata(self, name: str, data: dict[str, str]) -> None:
        """An MCAP metadata record (string values)."""
        self._mcap.add_metadata(name, data)

    def channel(
        self, topic: str, schema: dict[str, Any], metadata: dict[str, str] | None = None
    ) -> int:
        """Register ``topic`` with ``schema`` (schemas are shared by title + content)."""
        data = json.dumps(schema, separators=(",", ":"), sort_keys=True)
        key = schema.get("title", topic) + data
        sid = self._schemas.get(key)
        if sid is None:
            sid = self._mcap.register_schema(
                name=str(schema.get("title", topic)), encoding="jsonschema", data=data.encode()
            )
            self._schemas[key] = sid
        return self._mcap.register_channel(
            topic=topic, message_encoding="json", schema_id=sid, metadata=metadata or {}
        )

    def write(
        self, channel_id: int, log_time_ns: int, data: bytes, publish_time_ns: int | None = None
    ) -> None:
        """One message (already JSON-encoded, see :func:`dumps`)."""
        self._mcap.add_message(
            channel_id=channel_id,
            log_time=log_time_ns,
            publish_time=log_time_ns if publish_time_ns is None else publish_time_ns,
            data=data,
            sequence=self._seq,
        )
        self._seq += 1

    def close(self) -> None:
        self._mcap.finish()
        self._file.close()

    def __enter__(self) -> JsonMcapWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
