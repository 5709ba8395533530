"""Budget actuation: per layout, the smallest actuated subset with the fewest uncontrollable DOF, from one factorization
per row (and the every-subset reference it equals).
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np

from handsearch.core import kernels, linalg
from handsearch.core.tolerances import (
    RANK_TOL,
)
from handsearch.design.screen._ranks import (
    GUARD,
    ROW_TOL,
    _ambiguous,
    _closure,
    _coupling_rank,
    _unc,
)

__all__ = ["QMAX"]


def _budget_exhaustive(J, actuable, kmax, rows=None, start=None):
    """Reference budget pick: every subset, smallest first (the pre-factorization path).

    Per row, the first subset in ``(size, itertools.combinations)`` order with the
    fewest uncontrollable DOF among subsets of the actuable columns of size ≤ ``kmax``.
    ``rows`` restricts the search (other rows come back empty); ``start`` ``(unc, mask,
    bound)``, arrays over ``rows``, seeds it with the best over the sizes ``≤ |mask|``
    (so only larger subsets are tried) and stops a row once it reaches ``bound``.
    """
    B, m, kc, _ = J.shape
    rows = np.arange(B) if rows is None else np.asarray(rows)
    flat = actuable.reshape(B, -1)
    best_unc = np.full(B, 10**6)
    best = np.zeros_like(flat)
    first = np.zeros(B, np.int64)
    bound = np.zeros(B, np.int64)
    if start is not None:
        best_unc[rows], best[rows], bound[rows] = start
        first[rows] = best[rows].sum(1) + 1
    pats, inv = np.unique(np.column_stack([flat[rows], first[rows]]), axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    for pi, pat in enumerate(pats):
        sub = rows[inv == pi]
        pos = np.flatnonzero(pat[:-1])
        Jr = J[sub]
        for size in range(int(pat[-1]), min(kmax, len(pos)) + 1):
            if (best_unc[sub] <= bound[sub]).all():
                break
            for comb in itertools.combinations(pos, size):
                act = np.zeros(m * kc, bool)
                act[list(comb)] = True
                locked = np.broadcast_to(act.reshape(m, kc), (len(sub), m, kc))
                u = _unc(Jr, locked)
                better = u < best_unc[sub]
                best_unc[sub[better]] = u[better]
                best[sub[better]] = act
    return best.reshape(B, m, kc)


QMAX = 3  #: idle dimensions a limb's actuable rows may see on the fast path


def _budget(J, actuable, kmax, rC=None):
    """Per row: the smallest actuated subset (≤ kmax) with least uncontrollable DOF.

    The pick of :func:`_budget_exhaustive` (first in ``(size, combinations)`` order
    with the fewest uncontrollable DOF) from one factorization per row.

    With ``x = (θ, δ)`` the closure coordinates, ``K`` the tangent space of the closure
    manifold, ``I ⊂ K`` the idle motions (``δ = 0``) and ``d = dim K − dim I`` the object
    DOF, locking the coordinates ``S`` leaves ``d − f(S)`` uncontrollable DOF, where
    ``f(S) = rank N_S − rank Nᴵ_S`` (``N``, ``Nᴵ`` bases of ``K`` and ``I``, rows by
    coordinate) is the dimension of the combinations of the functionals ``x_j``
    (``j ∈ S``) that vanish on ``I``.  Idle motions live in one limb each.  A subset
    splits uniquely into its *pivots* -- per limb, the rows whose idle components
    ``a_j = x_j|I`` are independent of those of earlier rows of the subset -- and the
    rest ``T``; then ``f(S)`` is the rank, in the linear matroid of the vectors
    ``b_j − Σ c_p b_p`` (``a_j = Σ c_p a_p`` over the earlier pivots of ``j``'s limb;
    ``b_j`` the functional ``x_j`` on ``K ⊖ I``), of ``T``.  For each pivot set the
    index-order greedy pass gives the Gale-minimal basis, so the best pivot set by
    ``(f, |S|, lexicographic)`` gives the exhaustive pick.  Pivot sets are tried only
    for rows the empty one leaves below the bound ``min(kmax, d)``.

    ``rC`` is :func:`_coupling_rank` of ``J`` when already known.  Returns the
    ``(B, m, kc)`` pick, ``ill`` (rows whose decisions rest on a singular value or residual
    within ``GUARD`` of its tolerance: decided, but flagged) and the rows whose limbs see
    more than ``QMAX`` idle dimensions (exhaustive path).
    """
    B, m, kc, _ = J.shape
    P = actuable.reshape(B, m * kc)
    cols = np.flatnonzero(P.any(0))  # only the columns some row can actuate
    Pc = P[:, cols]
    rJ, Ui, ill = _idle_motions(J)
    A, d, near = _tangent(J, rJ, rC)
    ill |= near
    a, b = _functionals(A, Ui, cols, Pc, kc)
    rows, near = _idle_rows(a, Pc, cols // kc, m)
    ill |= near
    kmax_d = np.minimum(kmax, d)
    f0, mask0 = _pivot_greedy(np.zeros((B, m, 1), np.int64) - 1, np.arange(B), b, a, rows.idle, rows.free,
                              rows.limb, kmax_d, ill)
    best_mask = mask0
    rest = np.flatnonzero((f0 < kmax_d) & ~rows.complex_ & (rows.hcount.sum(1) > 0))
    if len(rest):
        rb, piv, target = _pivot_sets(rows, rest, d, f0, kmax, m)
        f1, mask1 = _pivot_greedy(piv, rb, b, a, rows.idle, rows.free, rows.limb, target, ill)
        best_mask = _best(np.concatenate([np.arange(B), rb]), np.concatenate([f0, f1]),
                          np.concatenate([mask0, mask1]))
    out = np.zeros((B, m * kc), bool)
    out[:, cols] = best_mask
    out = out.reshape(B, m, kc)
    slow = np.flatnonzero(rows.complex_)
    if len(slow):
        out[slow] = _budget_exhaustive(J, actuable, kmax, slow)[slow]
    return out, ill, rows.complex_


def _idle_motions(J):
    """The limbs' ranks, their idle motions (left null space of each limb Jacobian: ``U``'s
    columns past the rank) and the rows whose limb ranks are near their tolerance."""
    kc = J.shape[2]
    U, sJ, _ = np.linalg.svd(J, full_matrices=True)  # (B, m, kc, kc), (B, m, min)
    tolJ = RANK_TOL * np.maximum(1.0, sJ[..., :1])
    rJ = (sJ > tolJ).sum(-1)
    Ui = U * (np.arange(kc)[None, None, :] >= rJ[..., None])[:, :, None, :]
    return rJ, Ui, _ambiguous(sJ, tolJ).any((1, 2))


def _tangent(J, rJ, rC):
    """The closure matrix ``A`` (its kernel: the tangent space ``K``), the object DOF ``d``,
    and the rows where ``A``'s rank is near its tolerance or the two rank routes to the
    object DOF disagree."""
    A = _closure(J)
    rA, near = linalg.batch_rank(A, GUARD)  # the SVD rule, by pivoted QR where its bounds prove it
    d = 6 + rJ.sum(1) - rA
    near |= d != rJ.sum(1) - (_coupling_rank(J) if rC is None else rC)
    return A, d, near


def _functionals(A, Ui, cols, Pc, kc):
    """Per actuable column ``j``: its idle components ``a_j`` ``(B, nc, kc)`` (in its limb's
    idle basis) and ``b_j`` ``(B, nc, r6)``, the functional ``x_j`` on ``K ⊖ I``."""
    B, n6 = A.shape[0], A.shape[2]
    n = n6 - 6
    limb = cols // kc
    # the functional x_j on K, as a vector: column j of the projector on K = ker A
    Q, _ = kernels.row_basis(A, RANK_TOL)
    X = np.eye(n6)[:, cols] - np.swapaxes(Q, 1, 2) @ Q[:, :, cols]  # (B, n+6, nc)
    a = Ui.reshape(B, n, kc)[:, cols]
    for i in np.unique(limb):  # minus its idle part: x_j on K ⊖ I
        c = cols[limb == i]
        Ub = Ui[:, i]
        X[:, i * kc : (i + 1) * kc, limb == i] -= Ub @ np.swapaxes(Ub[:, c - i * kc], -1, -2)
    X *= Pc[:, None, :]
    # in an orthonormal basis of X's columns (which one: nothing below depends on it but
    # through rounding); K ⊖ I has at most 6 dimensions
    Qx, _ = kernels.row_basis(np.ascontiguousarray(np.swapaxes(X, 1, 2)), RANK_TOL)
    r6 = min(6, len(cols))
    return a, np.swapaxes(X, 1, 2) @ np.swapaxes(Qx[:, :r6], 1, 2)


class _IdleRows(NamedTuple):
    limb: np.ndarray  #: (nc,) each column's limb
    idle: np.ndarray  #: (B, nc) the column has idle components
    free: np.ndarray  #: (B, nc) actuable and without
    hcount: np.ndarray  #: (B, m) idle rows per limb
    qa: np.ndarray  #: (B, m) the rank they see
    idx: np.ndarray  #: (B, m, nc) their column numbers, index order (-1 pads)
    complex_: np.ndarray  #: (B,) a limb sees more than QMAX idle dimensions (exhaustive path)


def _idle_rows(a, Pc, limb, m):
    """Which actuable columns see idle motions, per limb how many and of what rank; and the
    rows where one of those decisions is near :data:`ROW_TOL`."""
    B, nc = Pc.shape
    anorm = np.linalg.norm(a, axis=-1) * Pc
    near = _ambiguous(anorm, ROW_TOL).any(1)
    idle = anorm >= ROW_TOL
    hcount = np.zeros((B, m), np.int64)
    qa = np.zeros((B, m), np.int64)
    idx = np.full((B, m, nc), -1)
    for i in np.unique(limb):
        sel = np.flatnonzero(limb == i)
        hi = idle[:, sel]
        sa = np.linalg.svd(a[:, sel] * hi[..., None], compute_uv=False)
        near |= _ambiguous(sa, ROW_TOL).any(1)
        qa[:, i] = (sa >= ROW_TOL).sum(1)
        hcount[:, i] = hi.sum(1)
        srt = np.sort(np.where(hi, sel[None, :], nc), axis=1)
        idx[:, i, : len(sel)] = np.where(srt < nc, srt, -1)
    return _IdleRows(limb, idle, Pc & ~idle, hcount, qa, idx, (qa > QMAX).any(1)), near


def _pivot_sets(rows: _IdleRows, rest, d, f0, kmax, m):
    """The (row, pivot set) pairs worth a greedy pass: per limb up to ``min(qa, QMAX)`` of
    its idle rows, only sets that could beat the empty one.  Returns the pairs' rows, their
    pivot columns ``(R, m, q)`` and targets."""
    hmax, qmax = rows.hcount[rest].max(0), np.minimum(rows.qa[rest].max(0), QMAX)
    opts = [[c for q in range(int(qmax[i]) + 1) for c in itertools.combinations(range(int(hmax[i])), q)]
            for i in range(m)]
    qcap = max(1, int(qmax.max()))
    configs = np.full((int(np.prod([len(o) for o in opts])), m, qcap), -1, np.int64)
    for c, combo in enumerate(itertools.product(*opts)):
        for i, o in enumerate(combo):
            configs[c, i, : len(o)] = o
    csize = (configs >= 0).sum(2)  # (C, m)
    npiv = csize.sum(1)
    # which pivot sets fit a row depends on its counts, d and f0 only: once per pattern
    pat, inv = np.unique(np.column_stack([rows.hcount[rest], rows.qa[rest], d[rest], f0[rest]]), axis=0,
                         return_inverse=True)
    hc, qp, dp, fp = pat[:, :m], pat[:, m : 2 * m], pat[:, 2 * m], pat[:, 2 * m + 1]
    ok = ((configs.max(2)[None] < hc[:, None]) & (csize[None] <= qp[:, None])).all(-1)
    # a pivot set can only win with more f than the empty one
    ok &= (npiv[None, :] > 0) & (np.minimum(kmax - npiv[None, :], dp[:, None]) > fp[:, None])
    pi, rc = np.nonzero(ok[inv.reshape(-1)])
    rb = rest[pi]
    piv = np.where(configs[rc] >= 0,
                   rows.idx[rb[:, None, None], np.arange(m)[None, :, None], np.maximum(configs[rc], 0)], -1)
    return rb, piv, np.minimum(kmax - npiv[rc], d[rb])


def _best(rows, f, masks):
    """Per row, the best subset: most ``f``, then fewest coordinates, then lexicographically
    first (for equal sizes: the largest mask read with coordinate 0 as the top bit)."""
    nc = masks.shape[1]
    lexv = masks.astype(np.int64) @ (1 << np.arange(nc - 1, -1, -1, dtype=np.int64))
    order = np.lexsort((-lexv, masks.sum(1), -f, rows))
    first = np.ones(len(rows), bool)
    first[1:] = rows[order][1:] != rows[order][:-1]
    return masks[order[first]]


def _pivot_greedy(piv, rb, b, a, idle, free, limb, target, ill):
    """Greedy bases for (row, pivot set) pairs (:func:`handsearch.core.kernels.pivot_greedy`)."""
    return kernels.pivot_greedy(piv, rb, b, a, idle, free, limb, target, ill, ROW_TOL, GUARD)
