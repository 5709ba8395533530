"""The CLI's guarded runner: a :class:`~handsearch.errors.HandsearchError` becomes one line."""

from __future__ import annotations

import argparse
import logging
import sys

from handsearch.errors import HandsearchError, one_line

__all__ = ["run_guarded", "standalone"]


def run_guarded(fn, *args) -> int:
    """Run a command function; a :class:`HandsearchError` becomes one stderr line and exit 2."""
    try:
        return int(fn(*args) or 0)
    except HandsearchError as exc:
        print(f"handsearch: error: {one_line(str(exc))}", file=sys.stderr)
        return 2


def standalone(prog: str, add_arguments, run, argv=None) -> int:
    """A command run on its own (``python -m handsearch.cli.NAME``): parse, log warnings, guard."""
    p = argparse.ArgumentParser(prog=prog)
    add_arguments(p)
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(message)s")
    return run_guarded(run, args)
