"""Linear algebra of twists: numerical ranks, kernels, row bases, span tests.

Ranks follow one rule everywhere (judge, screen, primitive tests): singular values below
``RANK_TOL · max(1, σ_max)`` count as zero, in scaled units (twists' linear parts divided
by the hand's length scale ``L``; see :mod:`handsearch.core.tolerances`).

Examples
--------
>>> import numpy as np
>>> A = np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
>>> kernel(A).shape, row_basis(A).shape
((3, 2), (1, 3))
>>> batch_rank(np.stack([A, np.eye(2, 3)])).tolist()
[1, 2]
>>> xi = np.array([0, 0, 0, 0, 0, 40.0])   # a translation: normalised, not scaled
>>> scaled_twist(xi, 20.0).tolist()
[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
"""

from __future__ import annotations

import numpy as np

from handsearch.core import kernels
from handsearch.core.tolerances import RANK_TOL, ZERO_ROTATION

__all__ = [
    "batch_rank",
    "kernel",
    "overlap_dim",
    "row_basis",
    "scaled_rank",
    "scaled_twist",
    "tangent_contained",
]


def scaled_twist(xi: np.ndarray, L: float) -> np.ndarray:
    """A twist in scaled units: linear part divided by ``L`` (a pure translation: normalised)."""
    out = np.array(xi, dtype=float)
    if np.linalg.norm(out[:3]) > ZERO_ROTATION:
        out[3:] /= L
    else:
        out[3:] /= np.linalg.norm(out[3:])
    return out


def kernel(A: np.ndarray) -> np.ndarray:
    """Orthonormal basis (columns) of the null space of ``A``."""
    n = A.shape[1]
    if A.shape[0] == 0:
        return np.eye(n)
    _, s, Vt = np.linalg.svd(A, full_matrices=True)
    rank = int(np.sum(s > RANK_TOL * max(1.0, s[0] if s.size else 0.0)))
    return Vt[rank:].T


def row_basis(M: np.ndarray) -> np.ndarray:
    """Orthonormal basis (rows) of the row space of ``M``."""
    if M.size == 0:
        return np.zeros((0, M.shape[1] if M.ndim == 2 else 6))
    _, s, Vt = np.linalg.svd(M, full_matrices=False)
    rank = int(np.sum(s > RANK_TOL * max(1.0, s[0])))
    return Vt[:rank]


def scaled_rank(M: np.ndarray, L: float) -> int:
    """Rank of twist rows in palm units, linear parts scaled by ``L``."""
    if M.size == 0:
        return 0
    S = np.array(M, dtype=float)
    S[:, 3:] /= L
    s = np.linalg.svd(S, compute_uv=False)
    return int(np.sum(s > RANK_TOL * max(1.0, s[0])))


def overlap_dim(a: np.ndarray, b: np.ndarray, L: float) -> int:
    """``dim(span a ∩ span b)`` for twist rows in palm units, lengths scaled by ``L``."""
    return scaled_rank(a, L) + scaled_rank(b, L) - scaled_rank(np.vstack([a, b]), L)


def tangent_contained(p: np.ndarray, twists: np.ndarray, L: float) -> bool:
    """Every row of ``p`` lies in the span of ``twists`` (palm units, scaled by ``L``)."""
    return scaled_rank(np.vstack([twists, p]), L) == scaled_rank(twists, L)


def batch_rank(M: np.ndarray, guard: float | None = None):
    """Numerical ranks of stacked matrices (the ``RANK_TOL`` rule).

    With ``guard``, also where a rank is *near* its tolerance: a singular value within
    ``guard`` times of it (either side), so that rounding, or a configuration a hair away,
    could decide it; returns ``(ranks, near)``.
    """
    if M.shape[-1] == 0 or M.shape[-2] == 0:
        r = np.zeros(M.shape[:-2], np.int64)
        return r if guard is None else (r, np.zeros(M.shape[:-2], bool))
    flat = M.reshape((-1,) + M.shape[-2:])
    got = kernels.ranks(M, RANK_TOL, 1.0 if guard is None else guard)
    r = _settle(got, lambda rows: flat[rows], len(flat), guard)
    return r.reshape(M.shape[:-2]) if guard is None else (r[0].reshape(M.shape[:-2]), r[1].reshape(M.shape[:-2]))


def coupling_rank(J: np.ndarray, extra: np.ndarray | None = None, guard: float | None = None):
    """:func:`batch_rank` of the coupling matrices of limb Jacobians ``J`` ``(B, m, KC, 6)``
    (and ``extra``; :func:`handsearch.core.kernels.coupling`), without building the whole
    stack where the compiled kernels run."""
    got = kernels.coupling_ranks(J, extra, RANK_TOL, 1.0 if guard is None else guard)
    return _settle(got, lambda rows: kernels.coupling(J[rows], None if extra is None else extra[rows]),
                   len(J), guard)


def _settle(got, matrices, n: int, guard: float | None):
    """Ranks (and ``near``, with ``guard``) of ``n`` matrices from pivoted QR's answer ``got``
    (``(ranks, sure, clear)``; ``None``: the SVD for all) and the SVD of ``matrices(rows)``
    where QR's bounds do not prove its answer, or with ``guard`` are too loose to say how
    clearly it holds."""
    g = 1.0 if guard is None else guard
    if got is None:
        r, near = _svd_rank_near(matrices(np.arange(n)), g)
    else:  # pivoted QR where its bounds prove the SVD's answer, the SVD elsewhere
        r, sure, clear = got
        near = np.zeros(n, bool)
        if not sure.all():
            r[~sure], near[~sure] = _svd_rank_near(matrices(~sure), g)
        loose = sure & ~clear  # decided, but the bounds are too loose to say how clearly
        if guard is not None and loose.any():
            near[loose] = _svd_rank_near(matrices(loose), g)[1]
    return r if guard is None else (r, near)


def _svd_rank(M: np.ndarray) -> np.ndarray:
    return _svd_rank_near(M, 1.0)[0]


def _svd_rank_near(M: np.ndarray, guard: float) -> tuple[np.ndarray, np.ndarray]:
    s = np.linalg.svd(M, compute_uv=False)
    tol = RANK_TOL * np.maximum(1.0, s[..., :1])
    return (s > tol).sum(-1), ((s > tol / guard) & (s < tol * guard)).any(-1)
