"""The one top-level error handler of every entry point (``vdmnav``, ``python -m services.*``).

A missing or unwritable file, a bad configuration, a bad Zenoh configuration or a damaged log
ends the process with one line on stderr naming what went wrong and where (the exception's text
names the file and key: every validator here raises with that text) and exit code 1, never a
traceback. An unexpected exception (a bug) is also one line, with its type; the traceback is
logged at DEBUG level (``-v`` / ``--log-level DEBUG``).
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable

log = logging.getLogger(__name__)

EXIT_ERROR = 1


def describe(exc: BaseException) -> str:
    """One line for an exception: its text (with the file name for an OS error)."""
    if isinstance(exc, OSError) and exc.filename is not None:
        what = exc.strerror or str(exc)
        return f"{exc.filename}: {what}"
    text = " ".join(str(exc).split()) or type(exc).__name__
    if isinstance(exc, ValueError | OSError | LookupError):
        return text
    return f"{type(exc).__name__}: {text}"


def run_guarded(prog: str, fn: Callable[[], int]) -> int:
    """``fn()``'s exit code, or :data:`EXIT_ERROR` after one line ``prog: error: ...``."""
    try:
        return fn()
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # the top level: everything becomes one line and exit 1
        log.debug("%s: traceback", prog, exc_info=True)
        print(f"{prog}: error: {describe(exc)}", file=sys.stderr)
        return EXIT_ERROR
