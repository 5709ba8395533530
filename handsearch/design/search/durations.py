"""Durations of the command line and the API: ``8h``, ``30m``, ``90s``, ``1h30m`` or seconds."""

from __future__ import annotations

import math
import re

from handsearch.errors import HandsearchError

__all__ = ["parse_duration"]


def parse_duration(text: str | float | None, key: str = "--timeout") -> float | None:
    """Seconds of ``8h``, ``30m``, ``90s``, ``1h30m`` or a plain number of seconds (``None``:
    none); a broken one raises a one-line error naming the option ``key``.

    >>> parse_duration("1h30m"), parse_duration("90"), parse_duration(None)
    (5400.0, 90.0, None)
    """
    if text is None:
        return None
    s = str(text).strip().lower()
    try:
        v = float(s)
    except ValueError:
        parts = re.fullmatch(r"(?:(\d+(?:\.\d+)?)h)?(?:(\d+(?:\.\d+)?)m)?(?:(\d+(?:\.\d+)?)s)?", s)
        if not s or parts is None or not any(parts.groups()):
            raise HandsearchError(f"{key}: must be a duration such as 8h, 30m, 90s or 1h30m, "
                                  f"got {text!r}") from None
        h, m, sec = (float(x) if x else 0.0 for x in parts.groups())
        v = 3600 * h + 60 * m + sec
    if not v > 0 or not math.isfinite(v):
        raise HandsearchError(f"{key}: must be positive, got {text!r}")
    return v
