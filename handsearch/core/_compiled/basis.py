"""Row bases (pivoted Gram--Schmidt) and projections onto kernels, of stacks and of couplings."""

import numba as nb
import numpy as np

from handsearch.core._compiled.coupling import _coupling_row, _coupling_work
from handsearch.core._compiled.jit import jit


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _row_basis_one(Mb, rank_tol, W, Q, nrm, used):
    """Orthonormal rows ``Q[:k]`` spanning the rows of ``Mb``; returns ``k``."""
    q, n = Mb.shape
    for i in range(q):
        for j in range(n):
            W[i, j] = Mb[i, j]
            Q[i, j] = 0.0
        used[i] = False
    big = 0.0
    for i in range(q):
        s = 0.0
        for j in range(n):
            s += W[i, j] * W[i, j]
        nrm[i] = s
        big = max(big, s)
    tol = rank_tol * max(1.0, np.sqrt(big))
    k = 0
    while k < q:
        p = -1
        best = 0.0
        for i in range(q):
            if not used[i] and (p < 0 or nrm[i] > best):
                best = nrm[i]
                p = i
        if p < 0 or not (np.sqrt(best) > tol):
            break
        used[p] = True
        d = np.sqrt(best)
        for j in range(n):
            Q[k, j] = W[p, j] / d
        for i in range(q):
            if not used[i]:
                s = 0.0
                for j in range(n):
                    s += Q[k, j] * W[i, j]
                t = 0.0
                for j in range(n):
                    W[i, j] = W[i, j] - s * Q[k, j]
                    t += W[i, j] * W[i, j]
                nrm[i] = t
        k += 1
    return k


@nb.njit(cache=True, nogil=True, error_model="numpy")
def row_basis(M, rank_tol):
    """``kernels.row_basis_numpy``, row by row (the same operations in the same order)."""
    R, q, n = M.shape
    Q = np.empty((R, q, n))
    rank = np.empty(R, np.int64)
    W = np.empty((q, n))
    nrm = np.empty(q)
    used = np.empty(q, np.bool_)
    for b in range(R):
        rank[b] = _row_basis_one(M[b], rank_tol, W, Q[b], nrm, used)
    return Q, rank


@jit
def _basis_work(q, n):  # scratch of _row_basis_one
    return np.empty((q, n)), np.empty((q, n)), np.empty(q), np.empty(q, np.bool_)


@jit
def _kernel_projection_one(Mb, z, rank_tol, W, Q, nrm, used, out):
    """One row of :func:`kernel_projection`: ``out`` ``(n,)``."""
    n = Mb.shape[1]
    k = _row_basis_one(Mb, rank_tol, W, Q, nrm, used)
    for j in range(n):
        out[j] = z[j]
    for _ in range(2):
        for c in range(k):
            s = 0.0
            for j in range(n):
                s += Q[c, j] * out[j]
            for j in range(n):
                out[j] = out[j] - s * Q[c, j]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def kernel_projection(M, z, rank_tol):
    """``kernels.kernel_projection_numpy``, row by row (the same operations in the same order)."""
    R, q, n = M.shape
    out = np.empty((R, n))
    W, Q, nrm, used = _basis_work(q, n)
    for b in range(R):
        _kernel_projection_one(M[b], z[b], rank_tol, W, Q, nrm, used, out[b])
    return out


@nb.njit(cache=True, nogil=True, error_model="numpy")
def coupling_kernel_projection(J, z, rank_tol):
    """:func:`kernel_projection` of :func:`coupling` ``(J)``, each matrix built in turn."""
    R = J.shape[0]
    extra = np.empty((R, 6, 0))
    has = extra.shape[2] > 0  # False, typed as a bool (a literal would compile the helpers again)
    Mb = _coupling_work(J, extra, has)
    q, n = Mb.shape
    out = np.empty((R, n))
    W, Q, nrm, used = _basis_work(q, n)
    for b in range(R):
        _coupling_row(J, extra, has, b, Mb)
        _kernel_projection_one(Mb, z[b], rank_tol, W, Q, nrm, used, out[b])
    return out
