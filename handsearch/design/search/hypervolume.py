"""The exact hypervolume of a set of points, every objective minimised: :func:`hypervolume`.

The hypervolume of ``points`` is the volume of the region they dominate, bounded by the
``reference`` point: the union of the boxes ``[p, reference]``.  A point that does not
dominate the reference (a coordinate at or beyond the reference's) adds nothing and is
ignored, and so are dominated and repeated points.

How: one objective, the length ``reference - min``; two, a sweep over the points sorted by
the first objective (``O(n log n)``); three and more, slices of the front (the points no
other dominates) along the last objective, each the hypervolume of the points below it in
one dimension fewer (the HSO recursion: ``O(n^(d-1))`` slices for a front of ``n``, exact,
meant for the small fronts of a search).

Examples
--------
>>> hypervolume([[1, 2], [2, 1]], [3, 3])          # two 2 x 1 boxes overlapping in 1 x 1
3.0
>>> hypervolume([[1, 2], [2, 1], [4, 0], [2, 2]], [3, 3])   # beyond the reference; dominated
3.0
>>> hypervolume([[1, 1, 0], [0, 0, 2]], [2, 2, 3])  # 1 x 1 for z in [0, 2], 2 x 2 in [2, 3]
6.0
>>> hypervolume([[-2.0]], [1.0]), hypervolume([], [1.0, 1.0])
(3.0, 0.0)
"""

from __future__ import annotations

import numpy as np

__all__ = ["hypervolume"]


def hypervolume(points, reference) -> float:
    """The hypervolume that ``points`` (n, d) dominate up to ``reference`` (d,), minimising.

    Parameters
    ----------
    points : array_like, shape (n, d)
        The points, every objective in minimisation form (negate the maximised ones);
        ``n`` may be 0.  Points that do not dominate ``reference`` are ignored.
    reference : array_like, shape (d,)
        The reference point, ``d >= 1``.

    Returns
    -------
    float
        The volume, ``0.0`` when no point dominates the reference.

    Raises
    ------
    ValueError
        When ``reference`` is not a point or ``points`` are not of its dimension.
    """
    ref = np.asarray(reference, dtype=float)
    if ref.ndim != 1 or ref.size == 0:
        raise ValueError(f"hypervolume: reference must be a point of d >= 1 coordinates, got shape {ref.shape}")
    pts = np.asarray(points, dtype=float)
    if pts.size == 0:
        return 0.0
    if pts.ndim != 2 or pts.shape[1] != ref.size:
        raise ValueError(f"hypervolume: points must be an (n, {ref.size}) array, got shape {pts.shape}")
    inside = pts[(pts < ref).all(axis=1)]
    if not len(inside):
        return 0.0
    return float(_volume(_front(inside) if ref.size > 2 else inside, ref))


def _front(p: np.ndarray) -> np.ndarray:
    """The rows of ``p`` no other row weakly dominates, once each, in lexicographic order."""
    p = np.unique(p, axis=0)  # sorted lexicographically: a row's dominators all come before it
    front, m = np.empty_like(p), 0
    for x in p:
        if not (front[:m] <= x).all(axis=1).any():
            front[m], m = x, m + 1
    return front[:m]


def _volume(p: np.ndarray, ref: np.ndarray) -> float:
    """The hypervolume of ``p`` (every row dominating ``ref``; dominated rows allowed)."""
    d = ref.size
    if d == 1:
        return float(ref[0] - p[:, 0].min())
    if d == 2:
        return _area(p, ref)
    p = p[np.argsort(p[:, -1], kind="stable")]
    top = np.append(p[1:, -1], ref[-1])  # slice k: from p[k]'s last coordinate to the next point's
    total = 0.0
    for k in range(len(p)):
        height = top[k] - p[k, -1]
        if height > 0:
            below = p[: k + 1, :-1]
            total += height * _volume(below if d == 3 else _front(below), ref[:-1])
    return total


def _area(p: np.ndarray, ref: np.ndarray) -> float:
    """The two-objective hypervolume of ``p`` (any rows dominating ``ref``): a sweep along x."""
    p = p[np.lexsort((p[:, 1], p[:, 0]))]
    lowest = np.minimum.accumulate(p[:, 1])  # the lowest y of the points left of each x
    width = np.append(p[1:, 0], ref[0]) - p[:, 0]
    return float(width @ (ref[1] - lowest))
