"""What every importer shares: the platform's commands, the atomic output file, the error line.

- ``--platform`` is a platform config (a name under ``configs/`` or a YAML path): its actuators'
  commands, checked against the generated model of its kind (``config_model.check_model``),
  give the order of ``u`` in ``autopilot/cc`` (``docs/conventions.md``), so any airframe of a
  supported kind imports with its own config.
- The log is written to ``OUT.part`` and renamed to ``OUT`` once complete; a failed import
  removes the ``.part`` file (no half-written log is left behind).
- A failed import prints one ``error: ...`` line on stderr and returns exit code 1.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from shared import keys
from shared.flightlog import FlightInfo, FlightLogWriter
from shared.messages import Message
from shared.progress import ProgressFactory, silent
from vdm_estimator.config import ConfigError, load_platform_config
from vdm_estimator.config_model import check_model
from vdm_estimator.importers.csv_tables import DataImportError

PLATFORM_HELP = (
    "platform config, a name under configs/ or a YAML path (default tp2); its actuators give "
    "the command order (its kind: conventional throttle, aileron, elevator, rudder; delta "
    "throttle, elevon_left, elevon_right)"
)


def platform_commands(platform: str) -> tuple[str, ...]:
    """Command names of platform config ``platform`` in ``u`` order (DataImportError if the
    config is bad or does not fit its kind's model)."""
    try:
        return check_model(load_platform_config(platform)).command_names
    except ConfigError as exc:
        raise DataImportError(f"--platform {platform}: {exc}") from None


@contextmanager
def part_file(out: str | Path) -> Iterator[Path]:
    """``OUT.part`` to write into; renamed to ``out`` on success, removed on any error."""
    final = Path(out)
    tmp = final.with_suffix(final.suffix + ".part")
    try:
        yield tmp
        tmp.replace(final)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_log(
    out: str | Path,
    info: FlightInfo,
    items: Sequence[tuple[str, Message, int]],
    progress: ProgressFactory | None = None,
) -> None:
    """Write ``(suffix, message, log_time_ns)`` items as a flight log at ``out`` (atomically);
    ``progress`` makes the progress report (the items come stream by stream, so the flight
    time done is the flight's duration times the fraction of the items written)."""
    n = max(len(items), 1)
    with (progress or silent)(f"import {Path(out).name}", info.duration_s) as bar, \
            part_file(out) as tmp, FlightLogWriter(tmp, info) as w:  # fmt: skip
        for i, (suffix, msg, t) in enumerate(items):
            w.write(suffix, msg, log_time_ns=t)
            if bar.enabled:
                bar.update(info.duration_s * (i + 1) / n)


def write_imported(
    out: str | Path,
    scenario: str,
    platform: str,
    items: list[tuple[str, Message, int]],
    outages: tuple[tuple[float, float], ...],
    source: Path,
    progress: ProgressFactory | None = None,
) -> FlightInfo:
    """The flight info of an imported log (t0 and duration from its IMU samples), written with
    ``items`` to ``out`` (:func:`write_log`); the caller checks there are IMU samples."""
    imu_t = [t for sfx, _, t in items if sfx == keys.IMU]
    info = FlightInfo(scenario, platform, min(imu_t), (max(imu_t) - min(imu_t)) * 1e-9, outages,
                      extra={"source": str(source.resolve())})  # fmt: skip
    write_log(out, info, items, progress)
    return info


def fail(exc: Exception) -> int:
    """Print the import error on stderr; the exit code 1."""
    print(f"error: {exc}", file=sys.stderr)
    return 1
