"""The `vdmnav` command registers every subcommand the issues name."""

from __future__ import annotations

import pytest

from vdm_estimator.cli import build_parser, main

NAMED = (
    "demo", "codegen", "simulate", "import", "navigate", "evaluate", "bench", "report",
    "identify", "ingest", "time_sync", "giinav", "vdm", "gcs_bridge", "record", "outage", "up",
)  # fmt: skip


def test_every_named_subcommand_is_registered() -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    missing = [n for n in NAMED if n not in sub.choices]  # type: ignore[operator]
    assert not missing


def test_no_command_prints_help_and_fails(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().out


def test_config_check_reports_a_bad_file(
    tmp_path: object, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["config-check", "tp2", "concordes"]) == 0
    assert main(["config-check", "/nonexistent/x.yaml"]) == 1
    assert "cannot read" in capsys.readouterr().err
