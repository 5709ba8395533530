"""The CLI's guarded runner: a :class:`~handsearch.errors.HandsearchError` becomes one line."""

from __future__ import annotations

import sys

from handsearch.errors import HandsearchError, one_line

__all__ = ["run_guarded"]


def run_guarded(fn, *args) -> int:
    """Run a command function; a :class:`HandsearchError` becomes one stderr line and exit 2."""
    try:
        return int(fn(*args) or 0)
    except HandsearchError as exc:
        print(f"handsearch: error: {one_line(str(exc))}", file=sys.stderr)
        return 2
