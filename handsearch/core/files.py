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
from pathlib import Path

__all__ = ["atomic_parquet", "atomic_write"]


def atomic_write(path: Path, data: str | bytes) -> None:
    """Write a file via a temporary name and ``os.replace`` (no half-written files)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    if isinstance(data, str):
        tmp.write_text(data, encoding="utf-8")
    else:
        tmp.write_bytes(data)
    os.replace(tmp, path)


def atomic_parquet(df, path: Path) -> None:
    """Write a pandas DataFrame to ``path`` as Parquet, atomically (as :func:`atomic_write`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    df.to_parquet(tmp, index=False)
    os.replace(tmp, path)
