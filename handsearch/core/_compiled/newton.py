"""The Newton step of the closure equations: pivoted Cholesky of ``A Aᵀ``, row by row."""

import numba as nb
import numpy as np

from handsearch.core._compiled.jit import jit


@jit
def _newton_one(Jb, rb, rcond, w, out):
    """One row of ``newton_step``: ``out`` ``(N,)`` from ``Jb`` ``(m, KC, 6)`` and ``rb`` ``(6m,)``
    (``w``: the scratch of :func:`_newton_work`).

    The operations of ``kernels.newton_step_numpy`` in its order.  ``A = [blockdiag(Jᵢᵀ) |
    −I …]`` is sparse: every product with a zero factor of ``A`` is skipped (the numpy
    path's sums add ±0 for them, which leaves a sum unchanged, or +0); factor columns are
    computed for the equations not yet pivots only (the others are never read)."""
    G, Lc, diag, dk, y, ye, order, used = w
    m, kc = Jb.shape[0], Jb.shape[1]
    n = m * kc
    M = 6 * m
    # G = A Aᵀ: within a limb's block its columns, then 1 on the diagonal of every block
    for bi in range(m):
        for a in range(6):
            i = 6 * bi + a
            for bj in range(m):
                if bj != bi:
                    for c in range(6):
                        G[i, 6 * bj + c] = 1.0 if a == c else 0.0
            for c in range(a + 1):
                s = 0.0
                for k in range(kc):
                    s += Jb[bi, k, a] * Jb[bi, k, c]
                if a == c:
                    s += 1.0
                G[i, 6 * bi + c] = s
                G[6 * bi + c, i] = s
    dmax = 0.0
    for i in range(M):
        diag[i] = G[i, i]
        used[i] = False
        if G[i, i] > dmax:  # noqa: PLR1730 - NaN-blind, as numpy's fmax (max() is not)
            dmax = G[i, i]
    tol = rcond * dmax
    k = 0
    while k < M:  # Cholesky with diagonal pivoting, a column at a time (left-looking)
        p = -1  # the largest remaining diagonal entry, ties to the lowest equation; NaN first
        best = -np.inf
        for i in range(M):
            if not used[i]:
                v = diag[i]
                if np.isnan(v):
                    best = v
                    p = i
                    break
                if p < 0 or v > best:
                    best = v
                    p = i
        if not (best > tol):
            break
        used[p] = True
        order[k] = p
        d = np.sqrt(best)
        dk[k] = d
        for i in range(M):
            if not used[i]:
                s = 0.0
                for q in range(k):
                    s += Lc[q, i] * Lc[q, p]
                Lc[k, i] = (G[i, p] - s) / d
                diag[i] = diag[i] - Lc[k, i] * Lc[k, i]
        k += 1
    for i in range(k):  # L y = r_p, row by row
        e = order[i]
        s = rb[e]
        for q in range(i):
            s = s - Lc[q, e] * y[q]
        y[i] = s / dk[i]
    for i in range(k - 1, -1, -1):  # Lᵀ y = y, column by column: y[i], then its terms out of the rows above
        e = order[i]
        y[i] = y[i] / dk[i]
        for q in range(i):
            y[q] = y[q] - Lc[q, e] * y[i]
    # −A_pᵀ y over the equations in their numbers' order (y = 0 off the pivots: as the numpy
    # path, which adds those products too): a limb's columns meet its block's rows, column
    # n + q the rows ≡ q (mod 6)
    for e in range(M):
        ye[e] = 0.0
    for i in range(k):
        ye[order[i]] = y[i]
    for c in range(n + 6):
        out[c] = 0.0
    for e in range(M):
        yi = ye[e]
        blk = e // 6
        q = e - 6 * blk
        for j in range(kc):
            out[blk * kc + j] += Jb[blk, j, q] * yi
        out[n + q] += -1.0 * yi
    for c in range(n + 6):
        out[c] = -out[c]


@jit
def _newton_work(m):
    """Scratch of :func:`_newton_one`: G, the factor's columns, the remaining diagonal, the
    factor's diagonal, y by position and by equation, the pivot order, the pivots."""
    M = 6 * m
    return (np.empty((M, M)), np.empty((M, M)), np.empty(M), np.empty(M), np.empty(M), np.empty(M),
            np.empty(M, np.int64), np.empty(M, np.bool_))


@nb.njit(cache=True, nogil=True, error_model="numpy")
def newton_step(J, r, rcond):
    """``kernels.newton_step_numpy``, row by row (the same floats; see :func:`_newton_one`)."""
    R, m, kc = J.shape[0], J.shape[1], J.shape[2]
    out = np.empty((R, m * kc + 6))
    w = _newton_work(m)
    for b in range(R):
        _newton_one(J[b], r[b], rcond, w, out[b])
    return out
