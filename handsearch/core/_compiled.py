"""The numba kernels of :mod:`handsearch.core.kernels` (imported only by it, on first use).

Each performs the numpy path's operations in its order: the small products as
:func:`handsearch.core.batched.mm` and :func:`~handsearch.core.batched.mv` write them
(every sum in index order, one rounding per multiplication and per addition, no fused
multiply-add), so the floats are the same on every CPU; :mod:`handsearch.core.kernels`
checks that before it uses them.  Without ``fastmath`` LLVM neither reorders nor fuses
floating-point operations.  Compiled once and cached beside this file (``__pycache__``).

The small helpers of the row loops (3×3 and 4×4 products, exp, norms) are inlined
(``inline``): called, each passed its arrays as reference-counted structures, which took
about half the time of the forward kinematics.  Array slices are copied by loops, not by
slice assignment, whose error messages compile numba's string machinery (seconds at first
use).
``error_model="numpy"``: a division by zero gives IEEE's inf or NaN, as numpy does, instead
of a check before every division.
"""

import numba as nb
import numpy as np

jit = nb.njit(cache=True, nogil=True, error_model="numpy")
inline = nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")  # helpers of the row loops


@inline
def mm4(A, B, C):  # C = A B of displacements (4×4), as batched.mul_soa: R_A R_B, R_A p_B + p_A
    for i in range(3):
        for j in range(3):
            C[i, j] = (A[i, 0] * B[0, j] + A[i, 1] * B[1, j]) + A[i, 2] * B[2, j]
        C[i, 3] = ((A[i, 0] * B[0, 3] + A[i, 1] * B[1, 3]) + A[i, 2] * B[2, 3]) + A[i, 3]
    C[3, 0] = 0.0
    C[3, 1] = 0.0
    C[3, 2] = 0.0
    C[3, 3] = 1.0


@inline
def mv3(A, x0, x1, x2, i):  # (A @ x)[i], as batched.mv
    return (A[i, 0] * x0 + A[i, 1] * x1) + A[i, 2] * x2


@inline
def hat(w0, w1, w2, W):
    W[0, 0] = 0.0
    W[0, 1] = -w2
    W[0, 2] = w1
    W[1, 0] = w2
    W[1, 1] = 0.0
    W[1, 2] = -w0
    W[2, 0] = -w1
    W[2, 1] = w0
    W[2, 2] = 0.0


@inline
def hat2(w0, w1, w2, W2):  # hat(w) @ hat(w), written out as batched.exp_soa
    q01, q02, q12 = w0 * w1, w0 * w2, w1 * w2
    W2[0, 0] = -(w2 * w2) + -(w1 * w1)
    W2[0, 1] = q01
    W2[0, 2] = q02
    W2[1, 0] = q01
    W2[1, 1] = -(w2 * w2) + -(w0 * w0)
    W2[1, 2] = q12
    W2[2, 0] = q02
    W2[2, 1] = q12
    W2[2, 2] = -(w1 * w1) + -(w0 * w0)


@inline
def exp6(x, th, st, ct, t3, g, W, W2, V):
    # batched.exp_soa of one twist x; |ω| and its sin, cos and cube come from numpy
    t2 = th * th
    if th < 1e-3:
        a = 1 - t2 / 6 + t2 * t2 / 120
        b = 0.5 - t2 / 24 + t2 * t2 / 720
        c = 1 / 6 - t2 / 120 + t2 * t2 / 5040
    else:
        a = st / th
        b = (1 - ct) / t2
        c = (th - st) / t3
    hat(x[0], x[1], x[2], W)
    hat2(x[0], x[1], x[2], W2)
    for i in range(3):
        for j in range(3):
            e = 1.0 if i == j else 0.0
            g[i, j] = (e + a * W[i, j]) + b * W2[i, j]
            V[i, j] = (e + b * W[i, j]) + c * W2[i, j]
    for i in range(3):
        g[i, 3] = mv3(V, x[3], x[4], x[5], i)
    g[3, 0] = 0.0
    g[3, 1] = 0.0
    g[3, 2] = 0.0
    g[3, 3] = 1.0


@inline
def _identity_step(x, G):
    """``exp(x) = I`` and ``G I`` gives ``G``'s values (the numpy path multiplies anyway:
    the same floats but for the sign of a zero): ``x`` is exactly zero and ``G`` finite."""
    for c in range(6):
        if x[c] != 0.0:
            return False
    for r in range(3):
        for c in range(4):
            if not np.isfinite(G[r, c]):
                return False
    return True


@jit
def _limb_row(tw, xi, th, st, ct, t3, J, gl, G, G2, E, W, W2, V):
    """One layout of ``limbs``: ``J`` ``(m, KC, 6)`` and ``gl`` ``(m, 4, 4)``; ``th, st, ct,
    t3`` flat ``(m·KC,)`` (or longer)."""
    m, kc = tw.shape[0], tw.shape[1]
    for i in range(m):
        for r in range(4):
            for c in range(4):
                G[r, c] = 1.0 if r == c else 0.0
        for j in range(kc):
            x = tw[i, j]
            # Ad(G) ξ: rotate both parts, then add p × w (batched.adjoint_apply_batch)
            w0 = mv3(G, x[0], x[1], x[2], 0)
            w1 = mv3(G, x[0], x[1], x[2], 1)
            w2 = mv3(G, x[0], x[1], x[2], 2)
            p0, p1, p2 = G[0, 3], G[1, 3], G[2, 3]
            J[i, j, 0] = w0
            J[i, j, 1] = w1
            J[i, j, 2] = w2
            J[i, j, 3] = mv3(G, x[3], x[4], x[5], 0) + (p1 * w2 - p2 * w1)
            J[i, j, 4] = mv3(G, x[3], x[4], x[5], 1) + (p2 * w0 - p0 * w2)
            J[i, j, 5] = mv3(G, x[3], x[4], x[5], 2) + (p0 * w1 - p1 * w0)
            if _identity_step(xi[i, j], G):  # a padding column: exp(0) = I, G I = G
                continue
            q = i * kc + j
            exp6(xi[i, j], th[q], st[q], ct[q], t3[q], E, W, W2, V)
            mm4(G, E, G2)
            G, G2 = G2, G
        for r in range(4):
            for c in range(4):
                gl[i, r, c] = G[r, c]


@jit
def _work():  # scratch matrices of the row kernels
    return np.empty((4, 4)), np.empty((4, 4)), np.empty((4, 4)), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))


@jit
def limbs(tw, xi, th, st, ct, t3):
    B, m, kc = tw.shape[0], tw.shape[1], tw.shape[2]
    J = np.empty((B, m, kc, 6))
    gl = np.empty((B, m, 4, 4))
    G, G2, E, W, W2, V = _work()
    for b in range(B):
        _limb_row(tw[b], xi[b], th[b], st[b], ct[b], t3[b], J[b], gl[b], G, G2, E, W, W2, V)
    return J, gl


@jit
def _rel_row(gl, g, P, vee, cth, gi):
    """One layout of ``rel``: ``gᵢ g⁻¹`` into ``P`` ``(m, 4, 4)``, ``vee`` ``(m, 3)``, ``cth`` ``(m,)``."""
    # g⁻¹ (batched.inv_batch: Rᵀ, −Rᵀp)
    for r in range(3):
        for c in range(3):
            gi[r, c] = g[c, r]
        gi[r, 3] = -((g[0, r] * g[0, 3] + g[1, r] * g[1, 3]) + g[2, r] * g[2, 3])
        gi[3, r] = 0.0
    gi[3, 3] = 1.0
    for i in range(gl.shape[0]):
        R = P[i]
        mm4(gl[i], gi, R)
        vee[i, 0] = 0.5 * (R[2, 1] - R[1, 2])
        vee[i, 1] = 0.5 * (R[0, 2] - R[2, 0])
        vee[i, 2] = 0.5 * (R[1, 0] - R[0, 1])
        cth[i] = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)


@jit
def rel(gl, g):  # gᵢ g⁻¹ per limb, and log6's start: the rotation's axis vector and cos
    B, m = gl.shape[0], gl.shape[1]
    P = np.empty((B, m, 4, 4))
    vee = np.empty((B, m, 3))
    cth = np.empty((B, m))
    gi = np.empty((4, 4))
    for b in range(B):
        _rel_row(gl[b], g[b], P[b], vee[b], cth[b], gi)
    return P, vee, cth


@jit
def _log6_row(P, vee, th, sn, tn, out, W, W2):
    """One layout of ``log6``: ``out`` ``(6m,)``."""
    for i in range(P.shape[0]):
        t = th[i]
        t2 = t * t
        if t < 1e-3:
            f = 1 + t2 / 6 + 7 * t2 * t2 / 360
            k = 1 / 12 + t2 / 720
        else:
            f = t / sn[i]
            k = (1 - (t / 2) / tn[i]) / t2
        w0, w1, w2 = f * vee[i, 0], f * vee[i, 1], f * vee[i, 2]
        hat(w0, w1, w2, W)
        hat2(w0, w1, w2, W2)
        for r in range(3):
            for c in range(3):
                e = 1.0 if r == c else 0.0
                W2[r, c] = (e - 0.5 * W[r, c]) + k * W2[r, c]
        o = 6 * i
        out[o] = w0
        out[o + 1] = w1
        out[o + 2] = w2
        R = P[i]
        for r in range(3):
            out[o + 3 + r] = mv3(W2, R[0, 3], R[1, 3], R[2, 3], r)


@jit
def log6(P, vee, th, sn, tn):  # the rest of batched.log6_batch; atan2, sin, tan from numpy
    B, m = P.shape[0], P.shape[1]
    out = np.empty((B, 6 * m))
    W = np.empty((3, 3))
    W2 = np.empty((3, 3))
    for b in range(B):
        _log6_row(P[b], vee[b], th[b], sn[b], tn[b], out[b], W, W2)
    return out


@jit
def exp6_left(xi, th, st, ct, t3, g):
    B = xi.shape[0]
    out = np.empty((B, 4, 4))
    E = np.empty((4, 4))
    W = np.empty((3, 3))
    W2 = np.empty((3, 3))
    V = np.empty((3, 3))
    for b in range(B):
        exp6(xi[b], th[b], st[b], ct[b], t3[b], E, W, W2, V)
        mm4(E, g[b], out[b])
    return out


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


@jit
def _coupling_work(J, extra, has_extra):  # one matrix of coupling()
    m, kc = J.shape[1], J.shape[2]
    nb = m + 1 if has_extra else m
    return np.empty((6 * (nb - 1), m * kc + (extra.shape[2] if has_extra else 0)))


@jit
def _coupling_row(J, extra, has_extra, b, Mb):
    """Row ``b`` of :func:`coupling` into ``Mb``."""
    m, kc = J.shape[1], J.shape[2]
    ke = extra.shape[2]
    for r in range(Mb.shape[0]):
        for c in range(Mb.shape[1]):
            Mb[r, c] = 0.0
    for i in range(1, Mb.shape[0] // 6 + 1):
        o = 6 * (i - 1)
        for q in range(6):
            for j in range(kc):
                Mb[o + q, j] = J[b, 0, j, q]
            if i < m:
                for j in range(kc):
                    Mb[o + q, i * kc + j] = -J[b, i, j, q]
            else:
                for j in range(ke):
                    Mb[o + q, m * kc + j] = -extra[b, q, j]


@jit
def coupling(J, extra, has_extra):
    """``kernels.coupling_numpy`` of ``J`` ``(B, m, KC, 6)`` and, with ``has_extra``,
    ``extra`` ``(B, 6, k)``."""
    B = J.shape[0]
    Mb = _coupling_work(J, extra, has_extra)
    M = np.empty((B, Mb.shape[0], Mb.shape[1]))
    for b in range(B):
        _coupling_row(J, extra, has_extra, b, M[b])
    return M


@jit
def max_distance(P):
    """``kernels.max_distance_numpy``: each squared difference summed (x² + y²) + z², as
    numpy's reduction; NaN wins the maximum, as there."""
    B, p = P.shape[0], P.shape[1]
    out = np.empty(B)
    for b in range(B):
        big = -np.inf
        for i in range(p):
            for j in range(p):
                dx = P[b, i, 0] - P[b, j, 0]
                dy = P[b, i, 1] - P[b, j, 1]
                dz = P[b, i, 2] - P[b, j, 2]
                d = np.sqrt((dx * dx + dy * dy) + dz * dz)
                if np.isnan(d) or np.isnan(big):
                    big = np.nan
                else:
                    big = max(big, d)
        out[b] = big
    return out


# ------------------------------------------------- the Newton projection, fused per stage
# ``kernels.project`` runs screen._project's loop as three compiled stages per iteration,
# between which numpy evaluates the transcendental functions (sin, cos, power, arctan2,
# tan: its vectorised versions round otherwise than the C library).  Every other operation
# is the one the numpy path performs, in its order.


@inline
def norm3(a, b, c):  # numpy.linalg.norm of a 3-vector: (a² + b²) + c², then √
    return np.sqrt((a * a + b * b) + c * c)


@inline
def _clamp(th):  # where(th < 1e-3, 1, th): the argument numpy's sin/cos/power get
    return 1.0 if th < 1e-3 else th


@jit
def project_angles(tw, theta, rows, dx, TH, T):
    """``θ[rows] += dx[:, :n]`` (when ``dx`` has rows), then ``|ω|`` of every joint's
    exponential twist ``tw θ`` (``TH[:, :n]``) and of ``dx``'s rotation (``TH[:, n]``), and
    the arguments ``T`` numpy's functions get for them."""
    m, kc = tw.shape[1], tw.shape[2]
    n = m * kc
    step = dx.shape[0] > 0
    for i in range(rows.shape[0]):
        b = rows[i]
        if step:
            for j in range(n):
                theta[b, j] = theta[b, j] + dx[i, j]
        for l in range(m):
            for j in range(kc):
                x = theta[b, l * kc + j]
                v = norm3(tw[b, l, j, 0] * x, tw[b, l, j, 1] * x, tw[b, l, j, 2] * x)
                TH[i, l * kc + j] = v
                T[i, l * kc + j] = _clamp(v)
        v = norm3(dx[i, n], dx[i, n + 1], dx[i, n + 2]) if step else 0.0
        TH[i, n] = v
        T[i, n] = _clamp(v)


@jit
def project_limbs(tw, theta, g, rows, dx, TH, S, C, P3, J, P, vee, VN, cth, do_limbs):
    """``g[rows] = exp(dx[:, n:]) g[rows]`` (when ``dx`` has rows); then, with ``do_limbs``,
    the limbs at ``θ[rows]`` (``J``) and the start of the residual's logarithm (``P``,
    ``vee`` and its norm ``VN``, ``cth``).  ``S, C, P3``: sin, cos and cube of ``T``."""
    m, kc = tw.shape[1], tw.shape[2]
    n = m * kc
    step = dx.shape[0] > 0
    G, G2, E, W, W2, V = _work()
    xi = np.empty((m, kc, 6))
    gl = np.empty((m, 4, 4))
    for i in range(rows.shape[0]):
        b = rows[i]
        if step:
            exp6(dx[i, n:], TH[i, n], S[i, n], C[i, n], P3[i, n], E, W, W2, V)
            mm4(E, g[b], G2)
            for r in range(4):
                for c in range(4):
                    g[b, r, c] = G2[r, c]
        if not do_limbs:
            continue
        for l in range(m):
            for j in range(kc):
                x = theta[b, l * kc + j]
                for q in range(6):
                    xi[l, j, q] = tw[b, l, j, q] * x
        _limb_row(tw[b], xi, TH[i], S[i], C[i], P3[i], J[i], gl, G, G2, E, W, W2, V)
        _rel_row(gl, g[b], P[i], vee[i], cth[i], G)
        for l in range(m):
            VN[i, l] = norm3(vee[i, l, 0], vee[i, l, 1], vee[i, l, 2])


@jit
def project_step(rows, J, P, vee, TH2, SN, TN, res, Jl, fresh, tol, rcond, dx, out_rows):
    """The residuals ``log(gᵢ g⁻¹)`` of ``rows`` (``TH2 = arctan2(VN, cth)``, ``SN, TN``: sin
    of its clamp and tan of half that), their largest entries into ``res``; the rows below
    ``tol`` keep their limbs (``Jl``, ``fresh``), the others get Newton steps ``dx``.
    Returns how many rows step (their numbers in ``out_rows``)."""
    m = J.shape[1]
    r = np.empty(6 * m)
    W = np.empty((3, 3))
    W2 = np.empty((3, 3))
    w = _newton_work(m)
    cnt = 0
    for i in range(rows.shape[0]):
        b = rows[i]
        _log6_row(P[i], vee[i], TH2[i], SN[i], TN[i], r, W, W2)
        big = 0.0  # numpy's abs(r).max(): NaN wins
        for q in range(6 * m):
            a = abs(r[q])
            if np.isnan(a):
                big = a
                break
            big = max(big, a)
        res[b] = big
        if not (big >= tol):
            for q in range(J.shape[1]):
                for j in range(J.shape[2]):
                    for c in range(6):
                        Jl[b, q, j, c] = J[i, q, j, c]
            fresh[b] = True
            continue
        _newton_one(J[i], r, rcond, w, dx[cnt])
        out_rows[cnt] = b
        cnt += 1
    return cnt


# ------------------------------------------------------------ the budget's greedy bases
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
