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

import os
import secrets
from collections.abc import Callable
from pathlib import Path

from handsearch.errors import OutputError

__all__ = ["atomic_parquet", "atomic_savefig", "atomic_write", "ensure_dir"]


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
