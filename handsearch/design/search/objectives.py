"""The search's objectives and constraints: one score from ``rank_by`` or several columns,
and the space's constraints as optuna's (``<= 0`` feasible)."""

from __future__ import annotations

from handsearch.design.space import Space

__all__ = ["constraint_values", "constraints_ok", "directions", "objective_names", "objective_values"]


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
