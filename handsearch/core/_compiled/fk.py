"""Forward kinematics compiled: the small products, exp of a twist, limbs, residuals.

The inline helpers of the row loops (:func:`mm4`, :func:`mv3`, :func:`hat`, :func:`hat2`,
:func:`exp6`) and the row kernels (``_limb_row``, ``_rel_row``, ``_log6_row``) serve the
fused projection (:mod:`handsearch.core._compiled.project`) too; :func:`limbs`, :func:`rel`,
:func:`log6` and :func:`exp6_left` are the batch kernels of :mod:`handsearch.core.kernels`.
"""

import numpy as np

from handsearch.core._compiled.jit import inline, jit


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
