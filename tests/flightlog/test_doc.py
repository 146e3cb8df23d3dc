"""docs/log-format.md holds the generated message tables and every field is described."""

from __future__ import annotations

from pathlib import Path

from shared.flightlog_doc import render_message_tables, undocumented

DOC = Path(__file__).resolve().parents[2] / "docs" / "log-format.md"


def test_every_field_is_described() -> None:
    assert undocumented() == []


def test_doc_tables_are_current() -> None:
    # Regenerate with: python -m shared.flightlog_doc (replace the block in docs/log-format.md)
    assert render_message_tables() in DOC.read_text()


def test_doc_mentions_csv_columns() -> None:
    from vdm_estimator.importers.csv import GNSS_COLS, IMU_COLS, PLATFORM_ACTUATORS, REF_COLS

    text = DOC.read_text()
    names = [c.name for c in IMU_COLS + GNSS_COLS + REF_COLS]
    names += [a for acts in PLATFORM_ACTUATORS.values() for a in acts]
    assert [n for n in names if f"`{n}" not in text and f" {n}" not in text] == []
