"""Atomic file writes: write to a temporary name, then rename (no half-written files).

A reader (or a resumed run) never sees a partial file under the final name.

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> atomic_write(d / "a" / "x.txt", "hello")
>>> (d / "a" / "x.txt").read_text(), sorted(p.name for p in (d / "a").iterdir())
('hello', ['x.txt'])
"""

from __future__ import annotations

import errno
import os
import re
import secrets
from collections.abc import Callable
from pathlib import Path

from handsearch.errors import OutputError

__all__ = ["DISK_FULL_ADVICE", "atomic_parquet", "atomic_savefig", "atomic_write", "disk_full", "ensure_dir"]


#: how every command ends on a full disk or quota (one line, exit 2): the files written so far
#: are whole (each is written under a temporary name and renamed), so the same command resumes
DISK_FULL_ADVICE = "free some space and run the same command again: it resumes"
_DISK_FULL = {errno.ENOSPC: "no space left on device", getattr(errno, "EDQUOT", -1): "disk quota exceeded"}


def disk_full(exc: OSError) -> str | None:
    """``"no space left on device"`` (or ``"disk quota exceeded"``) when ``exc`` says so, else None;
    also pyarrow's errors, which carry the errno only in their text (``[errno 28] …``).

    >>> disk_full(OSError(errno.ENOSPC, "No space left on device")), disk_full(OSError("detail: [errno 28] x"))
    ('no space left on device', 'no space left on device')
    >>> disk_full(OSError(errno.EACCES, "Permission denied")) is None
    True
    """
    if exc.errno in _DISK_FULL:
        return _DISK_FULL[exc.errno]
    m = re.search(r"\[errno (\d+)\]", str(exc), re.IGNORECASE)
    return _DISK_FULL.get(int(m.group(1))) if m else None


def _reason(exc: OSError) -> str:
    return (exc.strerror or str(exc)).lower()


def ensure_dir(path: Path) -> Path:
    """``path`` as a folder (created with its parents); an :class:`OutputError` if it cannot be."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{path}: cannot create the folder: {_reason(exc)}") from None
    return path


def _atomic(path: Path, write: Callable[[Path], object]) -> None:
    """``write(tmp)`` then rename ``tmp`` to ``path``; on any OS error the temporary file is
    removed, ``path`` keeps its old content, and an :class:`OutputError` says why.  Of two
    processes writing ``path`` at once, the last rename wins; neither fails."""
    path = Path(path)
    ensure_dir(path.parent)
    # a temporary name of this writer's own: two processes writing the same file (workers
    # of one shared study) must not rename each other's half-written file
    tmp = path.with_name(f"{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    except OSError as exc:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
        full = disk_full(exc)
        if full:
            raise OutputError(f"{path}: cannot write: {full}; {DISK_FULL_ADVICE}") from None
        raise OutputError(
            f"{path}: cannot write: {_reason(exc)} (files already written are intact; run again to resume)"
        ) from None


def atomic_write(path: Path, data: str | bytes) -> None:
    """Write a file via a temporary name and ``os.replace`` (no half-written files)."""
    if isinstance(data, str):
        _atomic(path, lambda tmp: tmp.write_text(data, encoding="utf-8"))
    else:
        _atomic(path, lambda tmp: tmp.write_bytes(data))


def atomic_parquet(df, path: Path) -> None:
    """Write a pandas DataFrame to ``path`` as Parquet, atomically (as :func:`atomic_write`)."""
    _atomic(path, lambda tmp: df.to_parquet(tmp, index=False))


def atomic_savefig(fig, path: Path, **kwargs) -> None:
    """Save a matplotlib figure atomically (the format from ``path``'s suffix)."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    _atomic(path, lambda tmp: fig.savefig(tmp, format=fmt, **kwargs))
