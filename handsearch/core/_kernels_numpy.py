"""The numpy path of :mod:`handsearch.core.kernels`: every kernel written with numpy alone.

The reference the compiled kernels (:mod:`handsearch.core._compiled`) reproduce bit for
bit: the small products as :mod:`handsearch.core.batched` writes them, every sum of the
linear algebra in index order, one operation at a time, no BLAS.  Run where numba is
missing or its kernels would give other floats; :mod:`handsearch.core.kernels` exposes
them (``*_numpy``) beside its dispatchers.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from handsearch.core.batched import (
    adjoint_soa,
    exp_soa,
    g_from_soa,
    g_to_soa,
    inv_soa,
    log_soa,
    mul_soa,
    to_soa,
)


def limbs_numpy(tw: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Spatial Jacobians ``(B, m, KC, 6)`` and end displacements ``(B, m, 4, 4)`` of limbs
    with twists ``tw`` ``(B, m, KC, 6)`` at coordinates ``theta`` ``(B, m, KC)``.

    Computed batch-last (:mod:`handsearch.core.batched`): ``J_j = Ad(G_j) ξ_j`` and
    ``G_{j+1} = G_j exp(ξ_j θ_j)`` from ``G_0 = I``."""
    B, m, kc, _ = tw.shape
    N = B * m
    T = np.ascontiguousarray(tw.reshape(N, kc, 6).transpose(1, 2, 0))  # (kc, 6, N)
    X = T * np.ascontiguousarray(theta.reshape(N, kc).T)[:, None, :]
    ER, Ep = exp_soa(X.transpose(1, 0, 2).reshape(6, kc * N))  # every joint's exponential at once
    ER, Ep = ER.reshape(3, 3, kc, N), Ep.reshape(3, kc, N)
    g = (np.broadcast_to(np.eye(3)[:, :, None], (3, 3, N)), np.zeros((3, N)))
    J = np.empty((kc, 6, N))
    for j in range(kc):
        J[j] = adjoint_soa(g, T[j])
        g = mul_soa(g, (ER[:, :, j], Ep[:, j]))
    return J.transpose(2, 0, 1).reshape(B, m, kc, 6), g_from_soa(g, (B, m))


def residual_numpy(gl: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``log(gᵢ g⁻¹)`` of every limb end ``gl`` ``(B, m, 4, 4)`` against the object's ``g``
    ``(B, 4, 4)``, as ``(B, 6m)``."""
    B, m = gl.shape[:2]
    Ri, pi = inv_soa(g_to_soa(g))
    gi = (np.repeat(Ri, m, axis=-1), np.repeat(pi, m, axis=-1))
    return log_soa(mul_soa(g_to_soa(gl), gi)).T.reshape(B, 6 * m)


def exp6_left_numpy(xi: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``exp(ξ) g`` for twists ``xi`` ``(B, 6)`` and displacements ``g`` ``(B, 4, 4)``."""
    return g_from_soa(mul_soa(exp_soa(to_soa(xi, 6)), g_to_soa(g)), xi.shape[:-1])


#: pivots whose Schur complement falls to this share of the Gram matrix's largest diagonal
#: entry end the factorization (dependent closure equations)
STEP_RCOND = 1e-12


def closure_matrix(J: np.ndarray) -> np.ndarray:
    """``A = [blockdiag(Jᵢᵀ) | −I …]`` ``(B, 6m, m·KC + 6)`` of limb Jacobians ``J``
    ``(B, m, KC, 6)``: the closure equations' matrix in the limbs' coordinates and the
    object's twist."""
    B, m, kc, _ = J.shape
    A = np.zeros((B, 6 * m, m * kc + 6))
    for i in range(m):
        A[:, 6 * i : 6 * i + 6, i * kc : (i + 1) * kc] = np.swapaxes(J[:, i], -1, -2)
        A[:, 6 * i : 6 * i + 6, m * kc :] = -np.eye(6)
    return A


@lru_cache(maxsize=8)
def _gram_template(m: int) -> np.ndarray:
    """``G = A Aᵀ`` off the limbs' diagonal blocks: the identity in every other block."""
    return np.kron(np.ones((m, m)) - np.eye(m), np.eye(6))


def newton_step_numpy(J: np.ndarray, r: np.ndarray, rcond: float = STEP_RCOND) -> np.ndarray:
    """Newton steps ``dx`` ``(R, n + 6)`` of the closure equations from limb Jacobians ``J``
    ``(R, m, KC, 6)`` and residuals ``r`` ``(R, 6m)``.

    With ``A = [blockdiag(Jᵢᵀ) | −I …]`` and ``G = A Aᵀ``, a Cholesky factorization of ``G``
    with diagonal pivoting (the remaining equation with the largest diagonal entry, ties to
    the lowest number; a NaN entry first, which stops it) stops where the largest remaining
    pivot is at most ``rcond`` times
    ``G``'s largest diagonal entry; on the ``k`` pivot equations ``p`` (a maximal
    independent set: the others depend on them, as every overconstrained hand has)
    ``dx = −A_pᵀ y`` with ``A_p A_pᵀ y = r_p``: the minimal-norm step that zeroes them.
    Unlike a damped solve it does not amplify the residual's part outside the range of ``A``.

    Every sum runs in a stated order, one operation at a time (no BLAS), so the compiled
    kernel (:func:`handsearch.core._compiled.newton._newton_one`) gives these floats bit for
    bit on any machine:

    * ``G``'s entries over the limbs' own columns in order, then the identity (the products
      with a zero factor of ``A`` add nothing);
    * the factorization a column at a time (left-looking): column ``k`` is
      ``(G[:, p] − Σ_{q<k} L_q L_q[p]) / d_k``, the sum in ``q`` order; the remaining
      diagonal entries lose ``L_k²`` at each step; ``d_k`` is the root of the pivot's;
    * the forward solve row by row (here column by column: the same order), the backward
      one column by column;
    * ``Aᵀ y`` over the pivot equations in their numbers' order.

    Rows past their rank compute on harmlessly here (their values are masked out).
    """
    R, m, kc, _ = J.shape
    n = m * kc
    M = 6 * m
    # batch last (rows along the last axis): numpy's inner loops run over the rows
    Jb = np.ascontiguousarray(J.transpose(1, 2, 3, 0))  # (m, kc, 6, R)
    blk = np.zeros((m, 6, 6, R))
    tmp = np.empty((m, 6, 6, R))
    for j in range(kc):
        blk += np.multiply(Jb[:, j, :, None], Jb[:, j, None, :], out=tmp)
    G = np.broadcast_to(_gram_template(m)[:, :, None], (M, M, R)).copy()
    for i in range(m):
        G[6 * i : 6 * i + 6, 6 * i : 6 * i + 6] = blk[i] + np.eye(6)[:, :, None]
    diag = np.diagonal(G, axis1=0, axis2=1).T.copy()  # (M, R)
    tol = rcond * np.fmax.reduce(diag, axis=0, initial=0.0)
    rows = np.arange(R)
    eq = np.arange(M)[:, None]
    order = np.zeros((M, R), np.int64)  # pivot position -> equation
    used = np.zeros((M, R), bool)
    Lc = np.zeros((M, M, R))  # Lc[k]: the factor's column k, by equation
    d = np.ones((M, R))  # the factor's diagonal, by position
    rank = np.full(R, M)
    live = np.ones(R, bool)
    Gf, Lf = G.reshape(-1), Lc.reshape(-1)
    base = eq * (M * R) + rows  # flat index of [e, 0, r] in an (M, M, R) array
    with np.errstate(invalid="ignore", divide="ignore"):
        for k in range(M):
            cand = np.where(used, -np.inf, diag)
            p = np.argmax(cand, axis=0)  # the first NaN, else the first largest
            best = cand[p, rows]
            ok = best > tol
            rank[live & ~ok] = k
            live &= ok
            if not live.any():
                break
            used[p, rows] |= live  # rows past their rank compute on: their pivots are not marked
            order[k] = p
            d[k] = dk = np.sqrt(best)
            col = Gf[base + p * R]  # G[:, p] (G is symmetric)
            if k:  # Σ_{q<k} L_q L_q[p], in q order (a reduction over the first axis adds its slices in order)
                w = Lf[base[:k] + p * R]  # (k, R): Lc[q, p]
                col = col - np.add.reduce(Lc[:k] * w[:, None, :], axis=0)
            Lc[k] = col = col / dk
            diag = diag - col * col
        valid = np.arange(M)[:, None] < rank[None]
        # positions past the rank: the other equations (a permutation: the pivots sort first)
        order = np.where(valid, order, np.argsort(~used, axis=0, kind="stable"))
        # Lp[q, i]: L[position i, q]
        Lp = np.where(valid[:, None, :], Lf[base[:, None] + order[None] * R], 0.0)
        d = np.where(valid, d, 1.0)
        y = np.take_along_axis(r.T, order, axis=0)  # r_p (by position)
        for q in range(M):  # L y = r_p, column by column
            y[q] /= d[q]
            y[q + 1 :] -= Lp[q, q + 1 :] * y[q]
        y = np.where(valid, y, 0.0)
        for i in range(M - 1, -1, -1):  # Lᵀ y = y, column by column
            y[i] /= d[i]
            y[:i] -= Lp[:i, i] * y[i]
    ye = np.zeros((M, R))
    np.put_along_axis(ye, order, y, axis=0)  # by equation (0 off the pivots)
    ye = ye.reshape(m, 6, R)
    s = np.zeros((m, kc, R))
    for q in range(6):
        s = s + Jb[:, :, q] * ye[:, None, q]
    t = np.zeros((6, R))
    for i in range(m):
        t = t + -1.0 * ye[i]
    return -np.concatenate([s.reshape(n, R), t]).T


def coupling_numpy(J: np.ndarray, extra: np.ndarray | None = None) -> np.ndarray:
    """``[X₁, −X₂, 0 …; X₁, 0, −X₃ …]`` of the column blocks ``Xᵢ = Jᵢᵀ`` ``(B, 6, KC)`` of
    limb Jacobians ``J`` ``(B, m, KC, 6)`` (and ``extra`` ``(B, 6, k)`` as a last block): its
    kernel is ``{(θᵢ): X₁θ₁ = Xᵢθᵢ ∀i}``, so ``dim ∩ᵢ span Xᵢ = Σ ρ(Xᵢ) − ρ(M)``."""
    blocks = [np.swapaxes(J[:, i], -1, -2) for i in range(J.shape[1])]
    if extra is not None:
        blocks.append(extra)
    B = blocks[0].shape[0]
    ks = [b.shape[2] for b in blocks]
    off = np.concatenate([[0], np.cumsum(ks)])
    M = np.zeros((B, 6 * (len(blocks) - 1), int(off[-1])))
    for i in range(1, len(blocks)):
        M[:, 6 * (i - 1) : 6 * i, : ks[0]] = blocks[0]
        M[:, 6 * (i - 1) : 6 * i, off[i] : off[i + 1]] = -blocks[i]
    return M


def max_distance_numpy(P: np.ndarray) -> np.ndarray:
    """The largest distance between two of the points ``P`` ``(B, p, 3)`` of each row."""
    return np.sqrt(((P[:, :, None, :] - P[:, None, :, :]) ** 2).sum(-1)).max((1, 2))


def project_numpy(tw: np.ndarray, theta: np.ndarray, g: np.ndarray, iters: int, tol: float):
    """Batched Newton projection onto the closure manifold (see
    :func:`handsearch.core.kernels.project`), by the numpy functions of this module."""
    B, m, kc, _ = tw.shape
    n = m * kc
    res = np.full(B, np.inf)
    theta = theta.copy()
    g = g.copy()
    rows = np.arange(B)  # rows still iterating
    Jl = np.zeros(tw.shape)
    fresh = np.zeros(B, bool)
    for _ in range(iters):
        if rows.size == 0:
            break
        J, gl = limbs_numpy(tw[rows], theta[rows].reshape(len(rows), m, kc))
        r = residual_numpy(gl, g[rows])
        res[rows] = np.abs(r).max(-1)
        act = res[rows] >= tol
        Jl[rows[~act]] = J[~act]
        fresh[rows[~act]] = True
        if not act.any():
            break
        dx = newton_step_numpy(J[act], r[act])
        rows = rows[act]
        theta[rows] += dx[:, :n]
        g[rows] = exp6_left_numpy(dx[:, n:], g[rows])
    return theta, g, res, Jl, fresh


def row_basis_numpy(M: np.ndarray, rank_tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal bases of the row spaces of ``M`` ``(R, q, n)``: ``Q`` ``(R, q, n)`` (rows
    past each rank zero) and the ranks ``(R,)``.

    Modified Gram--Schmidt with pivoting (the row with the largest remaining norm first), up
    to the first remaining norm at most ``rank_tol · max(1, the largest row norm)``.  Sums in
    index order, one operation at a time.
    """
    R, q, n = M.shape
    W = M.astype(float, copy=True)
    nrm = np.zeros((R, q))
    for j in range(n):
        nrm = nrm + W[:, :, j] * W[:, :, j]
    big = np.zeros(R)
    for i in range(q):
        big = np.where(nrm[:, i] > big, nrm[:, i], big)
    tol = rank_tol * np.maximum(1.0, np.sqrt(big))
    used = np.zeros((R, q), bool)
    Q = np.zeros((R, q, n))
    rank = np.full(R, q)
    live = np.ones(R, bool)
    rows = np.arange(R)
    for k in range(q):
        masked = np.where(used, -np.inf, nrm)
        p = np.argmax(masked, axis=1)
        best = nrm[rows, p]
        stop = live & (used.all(1) | ~(np.sqrt(best) > tol))
        rank[stop] = k
        live &= ~stop
        if not live.any():
            break
        used[rows[live], p[live]] = True
        Q[:, k] = np.where(live[:, None], W[rows, p] / np.sqrt(np.where(live, best, 1.0))[:, None], 0.0)
        upd = live[:, None] & ~used
        sdot = np.zeros((R, q))
        for j in range(n):
            sdot = sdot + Q[:, k, None, j] * W[:, :, j]
        W = np.where(upd[..., None], W - sdot[..., None] * Q[:, k, None, :], W)
        t = np.zeros((R, q))
        for j in range(n):
            t = t + W[:, :, j] * W[:, :, j]
        nrm = np.where(upd, t, nrm)
    return Q, rank


def kernel_projection_numpy(M: np.ndarray, z: np.ndarray, rank_tol: float) -> np.ndarray:
    """Orthogonal projections of vectors ``z`` ``(R, n)`` onto the kernels of ``M`` ``(R, q, n)``:
    ``z`` minus its components along :func:`row_basis_numpy`'s basis, twice.  The projection
    depends on the kernel only, not on the basis a factorization picks inside it, so
    rounding moves it by rounding."""
    R, q, n = M.shape
    Q, rank = row_basis_numpy(M, rank_tol)
    out = z.astype(float, copy=True)
    for _ in range(2):
        for c in range(q):
            on = c < rank
            sdot = np.zeros(R)
            for j in range(n):
                sdot = sdot + Q[:, c, j] * out[:, j]
            out = np.where(on[:, None], out - sdot[:, None] * Q[:, c], out)
    return out


def _dots(Q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``Q[:, k] · v`` of stacked ``Q`` ``(R, K, C)`` and ``v`` ``(R, C)``: ``(R, K)``, each sum in index order."""
    s = Q[:, :, 0] * v[:, 0, None]
    for c in range(1, Q.shape[2]):
        s = s + Q[:, :, c] * v[:, c, None]
    return s


def _combine(co: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """``Σ_k co[:, k] Q[:, k]``: ``(R, C)``, each sum in index order."""
    s = co[:, 0, None] * Q[:, 0]
    for k in range(1, Q.shape[1]):
        s = s + co[:, k, None] * Q[:, k]
    return s


def _norms(v: np.ndarray) -> np.ndarray:
    """Euclidean norms of the rows of ``v``, the squares summed in index order."""
    s = v[:, 0] * v[:, 0]
    for c in range(1, v.shape[1]):
        s = s + v[:, c] * v[:, c]
    return np.sqrt(s)


def _ambig(x: np.ndarray, tol: float, guard: float) -> np.ndarray:
    return (x > tol / guard) & (x < tol * guard)


def pivot_greedy_numpy(piv, rb, b, a, idle, free, limb, target, ill, row_tol: float, guard: float):
    """Greedy bases for (row, pivot set) pairs of the budget actuation
    (:func:`handsearch.design.screen._budget`): ``f`` and the subsets (pivots ∪ ``T``).

    ``piv`` ``(R, m, q)``: per pair and limb its pivot columns (ascending, ``-1`` padded),
    ``rb`` ``(R,)`` the pair's row of ``b`` ``(B, nc, r6)`` (the functionals on ``K ⊖ I``),
    ``a`` ``(B, nc, kc)`` (their idle components), ``idle`` and ``free`` ``(B, nc)``;
    ``limb`` ``(nc,)`` each column's limb; ``target`` ``(R,)``.  Each limb's pivots are
    orthonormalised (their ``b`` carried along with the same combinations); pairs whose
    pivots turn out dependent get ``f = -1``.  Then the columns in index order: an idle
    column whose idle part the earlier pivots of its limb span, or a free one, joins while
    its ``b`` is independent of those taken (Gram--Schmidt, twice).  Sets ``ill`` for rows
    whose decisions fall within ``guard`` of ``row_tol``.  Every sum runs in index order
    (no einsum, no BLAS): the compiled kernel gives these decisions and floats.
    """
    R, m, q = piv.shape
    rr = np.arange(R)
    nc, kc, r6 = a.shape[1], a.shape[2], b.shape[2]
    br, ar = b[rb], a[rb]
    mask = np.zeros((R, nc), bool)
    qa_v = np.zeros((R, m, q, kc))
    qb_v = np.zeros((R, m, q, r6))
    npiv = (piv >= 0).sum((1, 2))
    for i in range(m):
        for k in range(q):
            p = piv[:, i, k]
            has = p >= 0
            if not has.any():
                continue
            ps = np.maximum(p, 0)
            va, vb = ar[rr, ps], br[rr, ps]
            c = _dots(qa_v[:, i], va)
            va = va - _combine(c, qa_v[:, i])
            vb = vb - _combine(c, qb_v[:, i])
            nr = _norms(va)
            ill[rb[has & _ambig(nr, row_tol, guard)]] = True
            has &= nr >= row_tol
            inv = np.where(has, 1.0 / np.maximum(nr, 1e-300), 0.0)[:, None]
            qa_v[:, i, k], qb_v[:, i, k] = va * inv, vb * inv
            mask[rr[has], p[has]] = True
    pair_ok = mask.sum(1) == npiv
    target = np.where(pair_ok, target, 0)
    cnt = np.zeros(R, np.int64)
    Q = np.zeros((R, r6, r6))
    for j in range(nc):
        i = limb[j]
        v = br[:, j].copy()
        isidle = idle[rb, j] & ~mask[:, j]
        if isidle.any():
            before = (piv[:, i] >= 0) & (piv[:, i] < j)  # a prefix of the pivots
            c = _dots(qa_v[:, i], ar[:, j]) * before
            res = _norms(ar[:, j] - _combine(c, qa_v[:, i]))
            ill[rb[isidle & _ambig(res, row_tol, guard)]] = True
            isidle &= res < row_tol
            v = np.where(idle[rb, j, None] & ~mask[:, j, None], v - _combine(c, qb_v[:, i]) * isidle[:, None], v)
        cand = (free[rb, j] | isidle) & (cnt < target)
        if not cand.any():
            continue
        for _ in range(2):  # Gram-Schmidt, twice (reorthogonalisation)
            v = v - _combine(_dots(Q, v), Q)
        nr = _norms(v)
        ill[rb[cand & _ambig(nr, row_tol, guard)]] = True
        take = cand & (nr >= row_tol)
        t_idx = np.flatnonzero(take)
        Q[t_idx, cnt[take]] = v[take] / nr[take, None]
        mask[t_idx, j] = True
        cnt += take
    return np.where(pair_ok, cnt, -1), mask
