"""The search's objectives and constraints: one score from ``rank_by`` or several columns,
and the space's constraints as optuna's (``<= 0`` feasible); the ``--timeout`` parser."""

from __future__ import annotations

import math
import re

from handsearch.design.space import Space
from handsearch.errors import HandsearchError

__all__ = ["constraint_values", "constraints_ok", "directions", "objective_names", "objective_values", "parse_duration"]


# --------------------------------------------------------------------- small parsers
def parse_duration(text: str | float | None) -> float | None:
    """Seconds of ``8h``, ``30m``, ``90s``, ``1h30m`` or a plain number of seconds.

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
            raise HandsearchError(f"--timeout: must be a duration such as 8h, 30m, 90s or 1h30m, got {text!r}") from None
        h, m, sec = (float(x) if x else 0.0 for x in parts.groups())
        v = 3600 * h + 60 * m + sec
    if not v > 0 or not math.isfinite(v):
        raise HandsearchError(f"--timeout: must be positive, got {text!r}")
    return v


def objective_names(space: Space) -> list[str]:
    """Printable objectives: ``score(rank_by)`` or the columns (``-col``: maximised)."""
    if not space.objectives:
        return ["score(" + ",".join(str(k) for k in space.rank_by) + ")"]
    return [str(k) for k in space.objectives]


def directions(space: Space) -> list[str]:
    """optuna's direction of each objective."""
    if not space.objectives:
        return ["maximize"]
    return ["maximize" if k.descending else "minimize" for k in space.objectives]


def objective_values(space: Space, row: dict) -> list[float]:
    """Objective values of a row: the ``rank_by`` score or the objective columns.

    The score reads the ``rank_by`` columns as the digits of one number in base 100
    (largest-first columns count up, others down), so a larger score ranks first.
    """
    if space.objectives:
        return [float(row[k.column]) for k in space.objectives]
    n = len(space.rank_by)
    return [float(sum((1 if k.descending else -1) * float(row[k.column]) * 100.0 ** (n - 1 - i)
                      for i, k in enumerate(space.rank_by)))]


def constraint_values(space: Space, row: dict) -> dict[str, float]:
    """The space's constraints on a row as optuna's (``<= 0``: feasible), from the one table
    of bounds (:meth:`~handsearch.design.space.Constraints.bounds`)."""
    return {b.name: b.excess(row) for b in space.constraints.bounds()}


def constraints_ok(sp: Space, row: dict) -> bool:
    return all(v <= 0 for v in constraint_values(sp, row).values())
