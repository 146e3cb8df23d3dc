"""Typed reading of a parsed platform YAML: leaves, units, bounds and unknown keys.

A leaf is a mapping ``{value, unit, description, source}`` with optional ``min``/``max``
(coefficients also carry ``sigma`` and ``sign``). Every read names the unit the code expects
(SI, ``docs/conventions.md``); a leaf written in another unit (``ft^2`` for ``m^2``) is an
error naming the key. The reader records every key it was asked for, so that after a whole
configuration has been read :meth:`Reader.check_unknown` can reject the keys nobody asked for
(a typo such as ``horizontal_sigmaa`` must not silently leave the default in force).
"""

from __future__ import annotations

import math
from typing import Any

#: meta keys every leaf may carry besides ``value``
LEAF_META = frozenset({"value", "unit", "description", "source", "min", "max"})


class ConfigError(ValueError):
    """A configuration file that is missing a key, has a mistyped or out-of-range value."""


def _same_unit(a: str, b: str) -> bool:
    return " ".join(a.split()) == " ".join(b.split())


class Reader:
    """Reads typed leaves below ``prefix`` of a parsed YAML tree, naming file and key on error.

    ``used`` (shared by the readers of one file) collects the dotted paths read; ``extra_meta``
    maps a leaf path to the meta keys it may carry besides :data:`LEAF_META`."""

    def __init__(
        self,
        path: str,
        root: Any,
        prefix: str = "",
        used: set[str] | None = None,
        extra_meta: dict[str, frozenset[str]] | None = None,
    ) -> None:
        self.path = path
        self.root = root
        self.prefix = prefix
        self.used: set[str] = set() if used is None else used
        self.extra_meta: dict[str, frozenset[str]] = {} if extra_meta is None else extra_meta

    def full(self, key: str) -> str:
        """The dotted path of ``key`` from the file's top level."""
        return f"{self.prefix}.{key}" if self.prefix else key

    def sub(self, key: str, node: Any) -> Reader:
        """A reader of ``node`` (found at ``key``, e.g. ``actuators[2]``) sharing the record."""
        return Reader(self.path, node, self.full(key), self.used, self.extra_meta)

    def err(self, key: str, what: str) -> ConfigError:
        return ConfigError(f"{self.path}: {self.full(key)}: {what}")

    def node(self, key: str) -> Any:
        cur = self.root
        for part in key.split("."):
            if not isinstance(cur, dict) or part not in cur:
                raise self.err(key, "missing key")
            cur = cur[part]
        parts = key.split(".")
        for i in range(1, len(parts) + 1):
            self.used.add(self.full(".".join(parts[:i])))
        return cur

    def has(self, key: str) -> bool:
        cur = self.root
        for part in key.split("."):
            if not isinstance(cur, dict) or part not in cur:
                return False
            cur = cur[part]
        return True

    def leaf(self, key: str, unit: str | tuple[str, ...]) -> tuple[Any, dict[str, Any]]:
        """``(value, leaf mapping)`` of ``key``, whose ``unit`` must be ``unit`` (or one of)."""
        n = self.node(key)
        if not isinstance(n, dict) or "value" not in n:
            raise self.err(key, "expected a mapping with 'value', 'unit', 'description'")
        for meta in ("unit", "description"):
            if meta not in n:
                raise self.err(key, f"missing '{meta}'")
        units = (unit,) if isinstance(unit, str) else unit
        if not any(_same_unit(str(n["unit"]), u) for u in units):
            want = " or ".join(repr(u) for u in units)
            raise self.err(
                key, f"unit {n['unit']!r} is not the expected {want} (SI, docs/conventions.md)"
            )
        return n["value"], n

    def _bounded(self, key: str, x: float, n: dict[str, Any]) -> float:
        if not math.isfinite(x):
            raise self.err(key, f"non-finite value {x}")
        lo, hi = n.get("min"), n.get("max")
        if lo is not None and x < float(lo):
            raise self.err(key, f"value {x} below minimum {lo}")
        if hi is not None and x > float(hi):
            raise self.err(key, f"value {x} above maximum {hi}")
        return x

    def number(self, key: str, unit: str | tuple[str, ...]) -> float:
        v, n = self.leaf(key, unit)
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.err(key, f"expected a number, got {type(v).__name__} {v!r}")
        return self._bounded(key, float(v), n)

    def integer(self, key: str, unit: str) -> int:
        v, n = self.leaf(key, unit)
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.err(key, f"expected an integer, got {v!r}")
        return int(self._bounded(key, float(v), n))

    def boolean(self, key: str) -> bool:
        v, _ = self.leaf(key, "-")
        if not isinstance(v, bool):
            raise self.err(key, f"expected true/false, got {v!r}")
        return v

    def numbers(self, key: str, unit: str, size: int | None = 3) -> tuple[float, ...]:
        """A number or a list of numbers (``size`` of them when given)."""
        v, n = self.leaf(key, unit)
        if not isinstance(v, list):
            if size is None:
                return (self.number(key, unit),)
            raise self.err(key, f"expected a list of {size} numbers, got {v!r}")
        if size is not None and len(v) != size:
            raise self.err(key, f"expected a list of {size} numbers, got {v!r}")
        out = []
        for i, x in enumerate(v):
            if isinstance(x, bool) or not isinstance(x, int | float):
                raise self.err(f"{key}[{i}]", f"expected a number, got {x!r}")
            out.append(self._bounded(f"{key}[{i}]", float(x), n))
        return tuple(out)

    def string(self, key: str, choices: tuple[str, ...] | None = None) -> str:
        v = self.node(key)
        if not isinstance(v, str):
            raise self.err(key, f"expected a string, got {v!r}")
        if choices and v not in choices:
            raise self.err(key, f"must be one of {choices}, got {v!r}")
        return v

    def check_unknown(self) -> None:
        """ConfigError naming the first key of the tree that no read asked for."""
        _walk(self, self.root, "")


def _walk(r: Reader, node: Any, at: str) -> None:
    if isinstance(node, list):
        for i, item in enumerate(node):
            _walk(r, item, f"{at}[{i}]")
        return
    if not isinstance(node, dict):
        return
    if "value" in node and at in r.used:
        allowed = LEAF_META | r.extra_meta.get(at, frozenset())
        bad = sorted(str(k) for k in node if k not in allowed)
        if bad:
            raise ConfigError(
                f"{r.path}: {at}: unknown field(s) {bad} (a leaf has {sorted(allowed)})"
            )
        return
    for k, v in node.items():
        key = f"{at}.{k}" if at else str(k)
        if key not in r.used:
            parent = at or "the top level"
            raise ConfigError(
                f"{r.path}: {key}: unknown key (not read by the loader; a typo? "
                f"see docs/new-platform.md for the keys of {parent})"
            )
        _walk(r, v, key)
