"""Ranks by Householder QR with column pivoting, each with its proof against the SVD rule."""

import numba as nb
import numpy as np

from handsearch.core._compiled.coupling import _coupling_row, _coupling_work
from handsearch.core._compiled.jit import jit


@jit
def _qr_one(Mb, rank_tol, guard, A, nrm, Rinv):
    """``(rank, sure, clear)`` of one matrix ``Mb`` ``(r, c)`` (see :func:`qr_ranks`);
    ``A`` ``(c, r)``, ``nrm`` ``(c,)`` and ``Rinv`` are scratch."""
    r, c = Mb.shape
    fro2 = 0.0
    for i in range(r):
        for j in range(c):
            A[j, i] = Mb[i, j]
            fro2 += A[j, i] * A[j, i]
    fro = np.sqrt(fro2)
    slack = 1e-12 * fro + 1e-300  # rounding in the factorization, with room to spare
    kmax = min(r, c)
    k = 0
    big = 0.0
    rest = 0.0
    while k < kmax:
        # the remaining columns' norms; pick the largest
        best, p, rest2 = -1.0, k, 0.0
        for j in range(k, c):
            s = 0.0
            for i in range(k, r):
                s += A[j, i] * A[j, i]
            nrm[j] = s
            rest2 += s
            if s > best:
                best, p = s, j
        if k == 0:
            big = np.sqrt(best)
        tol_lo = rank_tol * max(1.0, big)
        if np.sqrt(rest2) + slack < 0.5 * tol_lo:
            rest = np.sqrt(rest2) + slack
            break  # ‖R₂₂‖_F well below any tolerance the SVD could use: rank k
        if p != k:
            for i in range(r):
                A[k, i], A[p, i] = A[p, i], A[k, i]
        # Householder reflection of column k below the diagonal
        alpha = np.sqrt(best)
        if A[k, k] > 0:
            alpha = -alpha
        v0 = A[k, k] - alpha
        vn2 = v0 * v0
        for i in range(k + 1, r):
            vn2 += A[k, i] * A[k, i]
        if vn2 > 0.0:
            for j in range(k + 1, c):
                s = v0 * A[j, k]
                for i in range(k + 1, r):
                    s += A[k, i] * A[j, i]
                f = 2.0 * s / vn2
                A[j, k] -= f * v0
                for i in range(k + 1, r):
                    A[j, i] -= f * A[k, i]
        A[k, k] = alpha
        for i in range(k + 1, r):
            A[k, i] = 0.0
        k += 1
    # σ_k ≥ 1/‖R₁₁⁻¹‖_F, against the largest tolerance the SVD could use
    tol_hi = rank_tol * max(1.0, fro)
    ok = True
    lower = np.inf
    if k > 0:
        inv2 = 0.0
        for j in range(k):
            for i in range(k):
                Rinv[i, j] = 0.0
        for j in range(k):  # column j of R₁₁⁻¹ by back substitution
            for i in range(j, -1, -1):
                s = 1.0 if i == j else 0.0
                for q in range(i + 1, j + 1):
                    s -= A[q, i] * Rinv[q, j]
                if A[i, i] == 0.0:
                    ok = False
                    break
                Rinv[i, j] = s / A[i, i]
                inv2 += Rinv[i, j] * Rinv[i, j]
            if not ok:
                break
        if ok:
            lower = 1.0 / np.sqrt(inv2) - slack
            ok = lower > 2.0 * tol_hi
    return k, ok, ok and rest * guard < tol_lo and lower > guard * tol_hi


@jit
def _qr_work(r, c):  # scratch of _qr_one: A transposed (columns contiguous), norms, R₁₁⁻¹
    return np.empty((c, r)), np.empty(c), np.empty((min(r, c), min(r, c)))


@nb.njit(cache=True, nogil=True, error_model="numpy")
def qr_ranks(M, rank_tol, guard, out, sure, clear):
    """Ranks of stacked matrices ``M`` ``(B, r, c)`` by Householder QR with column pivoting,
    each with a proof that the SVD rule (singular values above ``rank_tol · max(1, σ₁)``)
    gives the same: with ``R₁₁`` the leading ``k × k`` block and ``R₂₂`` the rest,
    ``σ_{k+1} ≤ ‖R₂₂‖_F`` and ``σ_k ≥ 1 / ‖R₁₁⁻¹‖_F``, and ``|r₁₁| ≤ σ₁ ≤ ‖M‖_F`` bound the
    tolerance.  ``sure[b]`` is False where the bounds leave the decision open (the caller
    asks the SVD there); ``clear[b]`` where they put every singular value more than
    ``guard`` times away from the tolerance."""
    B, r, c = M.shape
    A, nrm, Rinv = _qr_work(r, c)
    for b in range(B):
        out[b], sure[b], clear[b] = _qr_one(M[b], rank_tol, guard, A, nrm, Rinv)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def coupling_qr_ranks(J, extra, has_extra, rank_tol, guard, out, sure, clear):
    """:func:`qr_ranks` of :func:`coupling` ``(J, extra, has_extra)``, each matrix built in
    turn (not the whole stack)."""
    B = J.shape[0]
    Mb = _coupling_work(J, extra, has_extra)
    A, nrm, Rinv = _qr_work(Mb.shape[0], Mb.shape[1])
    for b in range(B):
        _coupling_row(J, extra, has_extra, b, Mb)
        out[b], sure[b], clear[b] = _qr_one(Mb, rank_tol, guard, A, nrm, Rinv)
