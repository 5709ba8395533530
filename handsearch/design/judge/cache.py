"""One cache of judged rows on disk, for ``enumerate``'s checkpoint and a search's run folder.

``ROOT/STAGE/<sha1 of "seed:key">.json``: ``STAGE`` is ``judge`` (the judge's figures,
``stage = 'verified'``) or ``full`` (the full analysis); each file holds the row's values as
:func:`normalise` gives them, written atomically (a killed run never leaves half a file).
Delete a cache freely: its rows are computed again, to the same values.

Examples
--------
>>> import tempfile
>>> import numpy as np
>>> with tempfile.TemporaryDirectory() as d:
...     c = JudgeCache(Path(d))
...     _ = c.put("full", 0, "0:R(z)/40/point", {"object_dof": np.int64(3), "motion": "{R(A1, z)}"})
...     c.get("full", 0, "0:R(z)/40/point"), c.get("full", 1, "0:R(z)/40/point")
({'motion': '{R(A1, z)}', 'object_dof': 3}, None)
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from handsearch.core.files import atomic_write

__all__ = ["STAGES", "JudgeCache", "normalise"]

STAGES = ("judge", "full")


def _plain(v):
    if isinstance(v, np.generic):
        return v.item()
    return str(v)


def normalise(vals: dict) -> dict:
    """``vals`` as plain JSON values (numpy scalars to Python, anything else to text, keys
    sorted): what a cached row reads back as, and what a worker's result is made of."""
    return json.loads(json.dumps(vals, sort_keys=True, default=_plain))


@dataclass(frozen=True, slots=True)
class JudgeCache:
    """Judged rows under ``root`` (see the module docstring)."""

    root: Path

    def path(self, stage: str, seed: int, key: str) -> Path:
        if stage not in STAGES:
            raise ValueError(f"cache stage must be one of {STAGES}, got {stage!r}")
        return Path(self.root) / stage / (hashlib.sha1(f"{seed}:{key}".encode()).hexdigest() + ".json")

    def get(self, stage: str, seed: int, key: str) -> dict | None:
        p = self.path(stage, seed, key)
        return json.loads(p.read_text(encoding="utf-8")) if p.exists() else None

    def put(self, stage: str, seed: int, key: str, vals: dict) -> dict:
        """Store ``vals``; returns them normalised (as :meth:`get` will)."""
        out = normalise(vals)
        atomic_write(self.path(stage, seed, key), json.dumps(out, sort_keys=True))
        return out
