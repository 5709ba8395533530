"""Budget actuation: per layout, the smallest actuated subset with the fewest uncontrollable DOF, from one factorization per row (and the every-subset reference it equals).
"""

from __future__ import annotations

import itertools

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
    n = m * kc
    P = actuable.reshape(B, n)
    # limb ranks and idle motions (left null space of each limb Jacobian)
    U, sJ, _ = np.linalg.svd(J, full_matrices=True)  # (B, m, kc, kc), (B, m, min)
    tolJ = RANK_TOL * np.maximum(1.0, sJ[..., :1])
    rJ = (sJ > tolJ).sum(-1)
    ill = _ambiguous(sJ, tolJ).any((1, 2))
    Ui = U * (np.arange(kc)[None, None, :] >= rJ[..., None])[:, :, None, :]
    # tangent space of the closure manifold
    A = _closure(J)
    rA, nearA = linalg.batch_rank(A, GUARD)  # the SVD rule, by pivoted QR where its bounds prove it
    ill |= nearA
    d = 6 + rJ.sum(1) - rA
    # the two rank routes to the object DOF disagree
    ill |= d != rJ.sum(1) - (_coupling_rank(J) if rC is None else rC)
    # only the columns some row can actuate
    cols = np.flatnonzero(P.any(0))
    nc = len(cols)
    limb = cols // kc
    Pc = P[:, cols]
    # the functional x_j on K, as a vector: column j of the projector on K = ker A
    Q, _ = kernels.row_basis(A, RANK_TOL)
    X = np.eye(n + 6)[:, cols] - np.swapaxes(Q, 1, 2) @ Q[:, :, cols]  # (B, n+6, nc)
    a = Ui.reshape(B, n, kc)[:, cols]  # idle components (in the limb's idle basis)
    for i in np.unique(limb):
        c = cols[limb == i]
        Ub = Ui[:, i]
        X[:, i * kc : (i + 1) * kc, limb == i] -= Ub @ np.swapaxes(Ub[:, c - i * kc], -1, -2)
    X *= Pc[:, None, :]
    # x_j on K ⊖ I in an orthonormal basis of X's columns (which one: nothing below depends
    # on it but through rounding); K ⊖ I has at most 6 dimensions
    Qx, _ = kernels.row_basis(np.ascontiguousarray(np.swapaxes(X, 1, 2)), RANK_TOL)
    r6 = min(6, nc)
    b = np.swapaxes(X, 1, 2) @ np.swapaxes(Qx[:, :r6], 1, 2)  # (B, nc, r6)
    anorm = np.linalg.norm(a, axis=-1) * Pc
    ill |= _ambiguous(anorm, ROW_TOL).any(1)
    idle = anorm >= ROW_TOL
    free = Pc & ~idle
    # per limb: its idle rows (column numbers, index order) and the rank they see
    limbs = np.unique(limb)
    hcount = np.zeros((B, m), np.int64)
    qa = np.zeros((B, m), np.int64)
    idx = np.full((B, m, nc), -1)
    for i in limbs:
        sel = np.flatnonzero(limb == i)
        hi = idle[:, sel]
        sa = np.linalg.svd(a[:, sel] * hi[..., None], compute_uv=False)
        ill |= _ambiguous(sa, ROW_TOL).any(1)
        qa[:, i] = (sa >= ROW_TOL).sum(1)
        hcount[:, i] = hi.sum(1)
        srt = np.sort(np.where(hi, sel[None, :], nc), axis=1)
        idx[:, i, : len(sel)] = np.where(srt < nc, srt, -1)
    complex_ = (qa > QMAX).any(1)
    f0, mask0 = _pivot_greedy(np.zeros((B, m, 1), np.int64) - 1, np.arange(B), b, a, idle, free,
                              limb, np.minimum(kmax, d), ill)
    best_mask = mask0
    rest = np.flatnonzero((f0 < np.minimum(kmax, d)) & ~complex_ & (hcount.sum(1) > 0))
    if len(rest):
        hmax, qmax = hcount[rest].max(0), np.minimum(qa[rest].max(0), QMAX)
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
        pat, inv = np.unique(np.column_stack([hcount[rest], qa[rest], d[rest], f0[rest]]), axis=0,
                             return_inverse=True)
        hc, qp, dp, fp = pat[:, :m], pat[:, m : 2 * m], pat[:, 2 * m], pat[:, 2 * m + 1]
        ok = ((configs.max(2)[None] < hc[:, None]) & (csize[None] <= qp[:, None])).all(-1)
        # a pivot set can only win with more f than the empty one
        ok &= (npiv[None, :] > 0) & (np.minimum(kmax - npiv[None, :], dp[:, None]) > fp[:, None])
        pi, rc = np.nonzero(ok[inv.reshape(-1)])
        rb = rest[pi]
        piv = np.where(configs[rc] >= 0,
                       idx[rb[:, None, None], np.arange(m)[None, :, None], np.maximum(configs[rc], 0)], -1)
        f1, mask1 = _pivot_greedy(piv, rb, b, a, idle, free, limb, np.minimum(kmax - npiv[rc], d[rb]), ill)
        # the best per row: most f, then fewest coordinates, then lexicographically first
        # (for equal sizes: the largest mask read with coordinate 0 as the top bit)
        rows = np.concatenate([np.arange(B), rb])
        f = np.concatenate([f0, f1])
        masks = np.concatenate([mask0, mask1])
        lexv = masks.astype(np.int64) @ (1 << np.arange(nc - 1, -1, -1, dtype=np.int64))
        order = np.lexsort((-lexv, masks.sum(1), -f, rows))
        first = np.ones(len(rows), bool)
        first[1:] = rows[order][1:] != rows[order][:-1]
        win = order[first]
        best_mask = masks[win]
    out = np.zeros((B, n), bool)
    out[:, cols] = best_mask
    out = out.reshape(B, m, kc)
    slow = np.flatnonzero(complex_)
    if len(slow):
        out[slow] = _budget_exhaustive(J, actuable, kmax, slow)[slow]
    return out, ill, complex_


def _pivot_greedy(piv, rb, b, a, idle, free, limb, target, ill):
    """Greedy bases for (row, pivot set) pairs (:func:`handsearch.core.kernels.pivot_greedy`)."""
    return kernels.pivot_greedy(piv, rb, b, a, idle, free, limb, target, ill, ROW_TOL, GUARD)
