"""The numba kernels of :mod:`handsearch.core.kernels` (imported only by it, on first use).

Each performs numpy's operations in numpy's order, the 3×3 and 4×4 products in the order
this machine's BLAS sums them; :mod:`handsearch.core.kernels` checks that before it uses
them.  Compiled once and cached beside this file (``__pycache__``).
"""

import numba as nb
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic


@intrinsic
def fma(typingctx, a, b, c):  # one rounding, as BLAS's fused multiply-add
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, args)

    return sig, codegen


jit = nb.njit(cache=True, nogil=True)


@jit
def mm4(A, B, C):  # C = A @ B (4×4): BLAS sums k = 0..3 in one FMA chain
    for i in range(4):
        for j in range(4):
            s = A[i, 0] * B[0, j]
            s = fma(A[i, 1], B[1, j], s)
            s = fma(A[i, 2], B[2, j], s)
            C[i, j] = fma(A[i, 3], B[3, j], s)


@jit
def mm3(A, B, C):  # C = A @ B (3×3)
    for i in range(3):
        for j in range(3):
            s = A[i, 0] * B[0, j]
            s = fma(A[i, 1], B[1, j], s)
            C[i, j] = fma(A[i, 2], B[2, j], s)


@jit
def mv3(A, x0, x1, x2, i):  # (A @ x)[i], A row-major: BLAS's order 1, 0, 2
    return fma(A[i, 2], x2, fma(A[i, 0], x0, A[i, 1] * x1))


@jit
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


@jit
def exp6(x, th, st, ct, t3, g, W, W2, V):
    # batched.exp6_batch of one twist x; |ω| and its sin, cos and cube come from numpy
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
    mm3(W, W, W2)
    for i in range(3):
        for j in range(3):
            e = 1.0 if i == j else 0.0
            g[i, j] = e + a * W[i, j] + b * W2[i, j]
            V[i, j] = e + b * W[i, j] + c * W2[i, j]
    for i in range(3):
        g[i, 3] = mv3(V, x[3], x[4], x[5], i)
    g[3, 0] = 0.0
    g[3, 1] = 0.0
    g[3, 2] = 0.0
    g[3, 3] = 1.0


@jit
def limbs(tw, xi, th, st, ct, t3):
    B, m, kc = tw.shape[0], tw.shape[1], tw.shape[2]
    J = np.empty((B, m, kc, 6))
    gl = np.empty((B, m, 4, 4))
    G = np.empty((4, 4))
    G2 = np.empty((4, 4))
    E = np.empty((4, 4))
    W = np.empty((3, 3))
    W2 = np.empty((3, 3))
    V = np.empty((3, 3))
    for b in range(B):
        for i in range(m):
            for r in range(4):
                for c in range(4):
                    G[r, c] = 1.0 if r == c else 0.0
            for j in range(kc):
                x = tw[b, i, j]
                # Ad(G) ξ: rotate both parts, then add p × w (batched.adjoint_apply_batch)
                w0 = mv3(G, x[0], x[1], x[2], 0)
                w1 = mv3(G, x[0], x[1], x[2], 1)
                w2 = mv3(G, x[0], x[1], x[2], 2)
                p0, p1, p2 = G[0, 3], G[1, 3], G[2, 3]
                J[b, i, j, 0] = w0
                J[b, i, j, 1] = w1
                J[b, i, j, 2] = w2
                J[b, i, j, 3] = mv3(G, x[3], x[4], x[5], 0) + (p1 * w2 - p2 * w1)
                J[b, i, j, 4] = mv3(G, x[3], x[4], x[5], 1) + (p2 * w0 - p0 * w2)
                J[b, i, j, 5] = mv3(G, x[3], x[4], x[5], 2) + (p0 * w1 - p1 * w0)
                exp6(xi[b, i, j], th[b, i, j], st[b, i, j], ct[b, i, j], t3[b, i, j], E, W, W2, V)
                mm4(G, E, G2)
                G[:, :] = G2
            gl[b, i] = G
    return J, gl


@jit
def rel(gl, g):  # gᵢ g⁻¹ per limb, and log6's start: the rotation's axis vector and cos
    B, m = gl.shape[0], gl.shape[1]
    P = np.empty((B, m, 4, 4))
    vee = np.empty((B, m, 3))
    cth = np.empty((B, m))
    gi = np.empty((4, 4))
    for b in range(B):
        # g⁻¹ (batched.inv_batch: Rᵀ, −Rᵀp; the transposed product sums in index order)
        for r in range(3):
            for c in range(3):
                gi[r, c] = g[b, c, r]
            s = g[b, 0, r] * g[b, 0, 3]
            s = fma(g[b, 1, r], g[b, 1, 3], s)
            gi[r, 3] = -fma(g[b, 2, r], g[b, 2, 3], s)
            gi[3, r] = 0.0
        gi[3, 3] = 1.0
        for i in range(m):
            R = P[b, i]
            mm4(gl[b, i], gi, R)
            vee[b, i, 0] = 0.5 * (R[2, 1] - R[1, 2])
            vee[b, i, 1] = 0.5 * (R[0, 2] - R[2, 0])
            vee[b, i, 2] = 0.5 * (R[1, 0] - R[0, 1])
            cth[b, i] = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    return P, vee, cth


@jit
def log6(P, vee, th, sn, tn):  # the rest of batched.log6_batch; atan2, sin, tan from numpy
    B, m = P.shape[0], P.shape[1]
    out = np.empty((B, 6 * m))
    W = np.empty((3, 3))
    W2 = np.empty((3, 3))
    for b in range(B):
        for i in range(m):
            t = th[b, i]
            t2 = t * t
            if t < 1e-3:
                f = 1 + t2 / 6 + 7 * t2 * t2 / 360
                k = 1 / 12 + t2 / 720
            else:
                f = t / sn[b, i]
                k = (1 - (t / 2) / tn[b, i]) / t2
            w0, w1, w2 = f * vee[b, i, 0], f * vee[b, i, 1], f * vee[b, i, 2]
            hat(w0, w1, w2, W)
            mm3(W, W, W2)
            for r in range(3):
                for c in range(3):
                    e = 1.0 if r == c else 0.0
                    W2[r, c] = e - 0.5 * W[r, c] + k * W2[r, c]
            o = 6 * i
            out[b, o] = w0
            out[b, o + 1] = w1
            out[b, o + 2] = w2
            R = P[b, i]
            for r in range(3):
                out[b, o + 3 + r] = mv3(W2, R[0, 3], R[1, 3], R[2, 3], r)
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


@nb.njit(cache=True, nogil=True)
def qr_ranks(M, rank_tol, guard, out, sure, clear):
    """Ranks of stacked matrices ``M`` ``(B, r, c)`` by Householder QR with column pivoting,
    each with a proof that the SVD rule (singular values above ``rank_tol · max(1, σ₁)``)
    gives the same: with ``R₁₁`` the leading ``k × k`` block and ``R₂₂`` the rest,
    ``σ_{k+1} ≤ ‖R₂₂‖_F`` and ``σ_k ≥ 1 / ‖R₁₁⁻¹‖_F``, and ``|r₁₁| ≤ σ₁ ≤ ‖M‖_F`` bound the
    tolerance.  ``sure[b]`` is False where the bounds leave the decision open (the caller
    asks the SVD there); ``clear[b]`` where they put every singular value more than
    ``guard`` times away from the tolerance."""
    B, r, c = M.shape
    A = np.empty((r, c))
    nrm = np.empty(c)
    Rinv = np.empty((min(r, c), min(r, c)))
    for b in range(B):
        fro2 = 0.0
        for i in range(r):
            for j in range(c):
                A[i, j] = M[b, i, j]
                fro2 += A[i, j] * A[i, j]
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
                    s += A[i, j] * A[i, j]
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
                    A[i, k], A[i, p] = A[i, p], A[i, k]
            # Householder reflection of column k below the diagonal
            alpha = np.sqrt(best)
            if A[k, k] > 0:
                alpha = -alpha
            v0 = A[k, k] - alpha
            vn2 = v0 * v0
            for i in range(k + 1, r):
                vn2 += A[i, k] * A[i, k]
            if vn2 > 0.0:
                for j in range(k + 1, c):
                    s = v0 * A[k, j]
                    for i in range(k + 1, r):
                        s += A[i, k] * A[i, j]
                    f = 2.0 * s / vn2
                    A[k, j] -= f * v0
                    for i in range(k + 1, r):
                        A[i, j] -= f * A[i, k]
            A[k, k] = alpha
            for i in range(k + 1, r):
                A[i, k] = 0.0
            k += 1
        out[b] = k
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
                        s -= A[i, q] * Rinv[q, j]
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
        sure[b] = ok
        clear[b] = ok and rest * guard < tol_lo and lower > guard * tol_hi


@nb.njit(cache=True, nogil=True)
def newton_step(J, r, rcond):
    """``kernels.newton_step_numpy``, row by row (the same operations in the same order)."""
    R, m, kc = J.shape[0], J.shape[1], J.shape[2]
    n = m * kc
    N = n + 6
    M = 6 * m
    out = np.empty((R, N))
    A = np.empty((M, N))
    G = np.empty((M, M))
    piv = np.empty(M, np.int64)
    y = np.empty(M)
    for b in range(R):
        A[:, :] = 0.0
        for i in range(m):
            for j in range(kc):
                for q in range(6):
                    A[6 * i + q, i * kc + j] = J[b, i, j, q]
            for q in range(6):
                A[6 * i + q, n + q] = -1.0
        for i in range(M):
            for j in range(M):
                s = 0.0
                for k in range(N):
                    s += A[i, k] * A[j, k]
                G[i, j] = s
            piv[i] = i
        dmax = 0.0
        for i in range(M):
            dmax = max(dmax, G[i, i])
        tol = rcond * dmax
        k = 0
        while k < M:  # Cholesky with diagonal pivoting, in place
            p = k
            best = G[k, k]
            for i in range(k + 1, M):
                if G[i, i] > best:
                    best = G[i, i]
                    p = i
            if best <= tol:
                break
            if p != k:
                for c in range(M):
                    t = G[k, c]
                    G[k, c] = G[p, c]
                    G[p, c] = t
                for c in range(M):
                    t = G[c, k]
                    G[c, k] = G[c, p]
                    G[c, p] = t
                t = piv[k]
                piv[k] = piv[p]
                piv[p] = t
            d = np.sqrt(G[k, k])
            G[k, k] = d
            for i in range(k + 1, M):
                G[i, k] = G[i, k] / d
            for j in range(k + 1, M):
                for i in range(k + 1, M):
                    G[i, j] = G[i, j] - G[i, k] * G[j, k]
            k += 1
        for i in range(k):  # L y = r_p, then Lᵀ y = y
            s = r[b, piv[i]]
            for q in range(i):
                s = s - G[i, q] * y[q]
            y[i] = s / G[i, i]
        for i in range(k - 1, -1, -1):
            s = y[i]
            for q in range(i + 1, k):
                s = s - G[q, i] * y[q]
            y[i] = s / G[i, i]
        for c in range(N):
            s = 0.0
            for i in range(k):
                s += A[piv[i], c] * y[i]
            out[b, c] = -s
    return out


@nb.njit(cache=True, nogil=True)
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


@nb.njit(cache=True, nogil=True)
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


@nb.njit(cache=True, nogil=True)
def kernel_projection(M, z, rank_tol):
    """``kernels.kernel_projection_numpy``, row by row (the same operations in the same order)."""
    R, q, n = M.shape
    out = np.empty((R, n))
    W = np.empty((q, n))
    Q = np.empty((q, n))
    nrm = np.empty(q)
    used = np.empty(q, np.bool_)
    for b in range(R):
        k = _row_basis_one(M[b], rank_tol, W, Q, nrm, used)
        for j in range(n):
            out[b, j] = z[b, j]
        for _ in range(2):
            for c in range(k):
                s = 0.0
                for j in range(n):
                    s += Q[c, j] * out[b, j]
                for j in range(n):
                    out[b, j] = out[b, j] - s * Q[c, j]
    return out
