"""The budget actuation's greedy bases (``kernels.pivot_greedy``), pair by pair."""

import numba as nb
import numpy as np

from handsearch.core._compiled.jit import inline


@inline
def _ambig(x, tol, guard):  # screen._ambiguous: within ``guard`` of ``tol``, either side
    return x > tol / guard and x < tol * guard


@inline
def _norm_seq(v, n):  # sqrt of the squares summed in index order
    s = v[0] * v[0]
    for c in range(1, n):
        s = s + v[c] * v[c]
    return np.sqrt(s)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def pivot_greedy(piv, rb, b, a, idle, free, limb, target, ill, row_tol, guard, f, mask):
    """``kernels.pivot_greedy_numpy`` pair by pair (the same operations in its order): per
    (row, pivot set) pair, the limbs' pivots orthonormalised (their ``b`` carried along),
    then the index-order greedy basis of the ``b`` vectors.  Writes ``f``, ``mask`` and
    ``ill`` (rows: ``rb``)."""
    R, m, q = piv.shape
    nc, kc, r6 = a.shape[1], a.shape[2], b.shape[2]
    qa = np.zeros((m, q, kc))
    qb = np.zeros((m, q, r6))
    Q = np.zeros((r6, r6))
    va = np.empty(kc)
    vb = np.empty(r6)
    v = np.empty(r6)
    co = np.empty(max(q, r6))
    for r in range(R):
        row = rb[r]
        for i in range(m):
            for k in range(q):
                for c in range(kc):
                    qa[i, k, c] = 0.0
                for c in range(r6):
                    qb[i, k, c] = 0.0
        for j in range(nc):
            mask[r, j] = False
        npiv = 0
        for i in range(m):
            for k in range(q):
                p = piv[r, i, k]
                if p < 0:
                    continue
                npiv += 1
                for c in range(kc):
                    va[c] = a[row, p, c]
                for c in range(r6):
                    vb[c] = b[row, p, c]
                for kk in range(q):
                    s = qa[i, kk, 0] * va[0]
                    for c in range(1, kc):
                        s = s + qa[i, kk, c] * va[c]
                    co[kk] = s
                for c in range(kc):
                    s = co[0] * qa[i, 0, c]
                    for kk in range(1, q):
                        s = s + co[kk] * qa[i, kk, c]
                    va[c] = va[c] - s
                for c in range(r6):
                    s = co[0] * qb[i, 0, c]
                    for kk in range(1, q):
                        s = s + co[kk] * qb[i, kk, c]
                    vb[c] = vb[c] - s
                nr = _norm_seq(va, kc)
                if _ambig(nr, row_tol, guard):
                    ill[row] = True
                if nr >= row_tol:
                    inv = 1.0 / max(nr, 1e-300)
                    for c in range(kc):
                        qa[i, k, c] = va[c] * inv
                    for c in range(r6):
                        qb[i, k, c] = vb[c] * inv
                    mask[r, p] = True
        taken = 0
        for j in range(nc):
            taken += mask[r, j]
        ok = taken == npiv
        tgt = target[r] if ok else 0
        cnt = 0
        for kk in range(r6):
            for c in range(r6):
                Q[kk, c] = 0.0
        for j in range(nc):
            i = limb[j]
            for c in range(r6):
                v[c] = b[row, j, c]
            isidle = idle[row, j] and not mask[r, j]
            if isidle:
                for k in range(q):
                    s = qa[i, k, 0] * a[row, j, 0]
                    for c in range(1, kc):
                        s = s + qa[i, k, c] * a[row, j, c]
                    pk = piv[r, i, k]
                    co[k] = s * (1.0 if (pk >= 0 and pk < j) else 0.0)
                for c in range(kc):
                    s = co[0] * qa[i, 0, c]
                    for k in range(1, q):
                        s = s + co[k] * qa[i, k, c]
                    va[c] = a[row, j, c] - s
                res = _norm_seq(va, kc)
                if _ambig(res, row_tol, guard):
                    ill[row] = True
                isidle = res < row_tol
                w = 1.0 if isidle else 0.0
                for c in range(r6):
                    s = co[0] * qb[i, 0, c]
                    for k in range(1, q):
                        s = s + co[k] * qb[i, k, c]
                    v[c] = v[c] - s * w
            if not ((free[row, j] or isidle) and cnt < tgt):
                continue
            for _ in range(2):  # Gram-Schmidt, twice (reorthogonalisation)
                for kk in range(r6):
                    s = Q[kk, 0] * v[0]
                    for c in range(1, r6):
                        s = s + Q[kk, c] * v[c]
                    co[kk] = s
                for c in range(r6):
                    s = co[0] * Q[0, c]
                    for kk in range(1, r6):
                        s = s + co[kk] * Q[kk, c]
                    v[c] = v[c] - s
            nr = _norm_seq(v, r6)
            if _ambig(nr, row_tol, guard):
                ill[row] = True
            if nr >= row_tol:
                for c in range(r6):
                    Q[cnt, c] = v[c] / nr
                mask[r, j] = True
                cnt += 1
        f[r] = cnt if ok else -1
