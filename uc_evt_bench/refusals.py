"""Refusals: input a command cannot go on with, reported as what was expected, with exit status 2 and no traceback.

The collector, the trainer, the runner, and the table and video commands raise :class:`Refused` (or a subclass)
for what they will not do, and report only those as bad input (the runner also its MKL branch mismatch): any other
exception is a failure and keeps its traceback, so a bug is never reported as bad input.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import NoReturn

EXIT_REFUSED = 2  # argparse's status for bad arguments: one code for every kind of bad input


class Refused(ValueError):
    """The command cannot go on as asked; the message says what was expected."""


def refuse_a_file_for_a_folder(path: str | Path, expected: str, named: str | None = None) -> None:
    """Refuse ``path`` if it is a file where a folder (made if missing) is expected, before any work: the
    folder's first use would fail with a traceback, late. ``named``: how the message names it (default: the path)."""
    if Path(path).exists() and not Path(path).is_dir():
        raise Refused(f"{named or path} is a file; expected {expected} (made if missing)")


def report_refused(e: Exception) -> int:
    """Print ``error: <message>`` on stderr; returns :data:`EXIT_REFUSED`, for a ``main`` that returns its status."""
    print(f"error: {e}", file=sys.stderr)
    return EXIT_REFUSED


def exit_refused(e: Exception) -> NoReturn:
    """:func:`report_refused`, then exit with its status."""
    raise SystemExit(report_refused(e)) from None
