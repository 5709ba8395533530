"""The CLI's guarded runner: a :class:`~handsearch.errors.HandsearchError` becomes one line,
and so does a full disk (or quota) wherever it is met.

Examples
--------
>>> import errno
>>> def full():
...     raise OSError(errno.ENOSPC, "No space left on device", "results/x/ranked.csv")
>>> import contextlib, io
>>> with contextlib.redirect_stderr(io.StringIO()) as err:
...     code = run_guarded(full)
>>> code, err.getvalue().strip()
(2, 'handsearch: error: results/x/ranked.csv: no space left on device; free some space and run the same command again: it resumes')
"""  # noqa: E501

from __future__ import annotations

import argparse
import logging
import sys

from handsearch.core.files import DISK_FULL_ADVICE, disk_full
from handsearch.errors import HandsearchError, one_line

__all__ = ["run_guarded", "standalone"]


def run_guarded(fn, *args) -> int:
    """Run a command function; a :class:`HandsearchError` becomes one stderr line and its
    exit code (2; 3 for :class:`~handsearch.errors.StorageUnavailable`); so does an
    ``OSError`` of a full disk or quota (:func:`~handsearch.core.files.disk_full`, exit 2), naming
    the file."""
    try:
        return int(fn(*args) or 0)
    except HandsearchError as exc:
        print(f"handsearch: error: {one_line(str(exc))}", file=sys.stderr)
        return exc.exit_code
    except OSError as exc:
        what = disk_full(exc)
        if what is None:
            raise
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"handsearch: error: {one_line(where + what)}; {DISK_FULL_ADVICE}", file=sys.stderr)
        return 2


def standalone(prog: str, add_arguments, run, argv=None) -> int:
    """A command run on its own (``python -m handsearch.cli.NAME``): parse, log warnings, guard."""
    p = argparse.ArgumentParser(prog=prog)
    add_arguments(p)
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(message)s")
    return run_guarded(run, args)
