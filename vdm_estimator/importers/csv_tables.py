"""Reading and checking the CSV tables of the generic import layout (``docs/log-format.md``).

Every problem raises :class:`DataImportError` naming the file, the column and the (1-based data)
row: a missing column, a non-number, NaN/inf, a value outside its physical range, a time column
that does not strictly increase.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class DataImportError(ValueError):
    """Bad input to an importer; the text names file, column and row."""


@dataclass(frozen=True)
class Col:
    """A column: name, whether required, and the accepted closed range [lo, hi]."""

    name: str
    lo: float = -math.inf
    hi: float = math.inf
    required: bool = True


def read_table(path: Path, cols: list[Col]) -> dict[str, np.ndarray]:
    """Read ``path`` into float64 columns (N,); optional columns absent from the file are omitted.

    The first column listed must be the time ``t_s``; it must strictly increase."""
    try:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    except OSError as exc:
        raise DataImportError(f"{path}: cannot read: {exc.strerror}") from exc
    if not rows:
        raise DataImportError(f"{path}: empty file (no header row)")
    header = [h.strip() for h in rows[0]]
    for c in cols:
        if c.required and c.name not in header:
            raise DataImportError(f"{path}: missing column {c.name!r} (has {', '.join(header)})")
    data = [r for r in rows[1:] if any(x.strip() for x in r)]
    if not data:
        raise DataImportError(f"{path}: no data rows")
    out: dict[str, np.ndarray] = {}
    for c in cols:
        if c.name in header:
            out[c.name] = _column(path, header.index(c.name), c, data)
    _check_time(path, out[cols[0].name], cols[0].name)
    return out


def _column(path: Path, j: int, c: Col, data: list[list[str]]) -> np.ndarray:
    vals = np.empty(len(data))
    for i, row in enumerate(data):
        where = f"{path}: column {c.name!r}, row {i + 1}"
        if j >= len(row):
            raise DataImportError(f"{where}: missing value (row has {len(row)} fields)")
        try:
            x = float(row[j])
        except ValueError as exc:
            raise DataImportError(f"{where}: not a number: {row[j]!r}") from exc
        if not math.isfinite(x):
            raise DataImportError(f"{where}: non-finite value {row[j]!r}")
        if not c.lo <= x <= c.hi:
            raise DataImportError(f"{where}: value {x} outside the physical range [{c.lo}, {c.hi}]")
        vals[i] = x
    return vals


def _check_time(path: Path, t: np.ndarray, name: str) -> None:
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        i = int(bad[0]) + 2
        raise DataImportError(
            f"{path}: column {name!r}, row {i}: time {t[i - 1]} does not increase "
            f"(previous {t[i - 2]})"
        )
