"""Compiled kernels of the screen's forward kinematics, with the numpy path they reproduce.

The batched screen spends much of its time in numpy calls on tiny arrays: the exponentials
of joint twists, their products along each limb, the limb Jacobians and the closure
residual.  :func:`limbs`, :func:`residual` and :func:`exp6_left` compute them in one
compiled loop per batch (numba) -- **the same floats as the numpy path, bit for bit, on
every CPU**: the numpy path writes its small products out (:func:`handsearch.core.batched.mm`,
:func:`~handsearch.core.batched.mv`: every sum in index order, one rounding per operation,
no BLAS, whose kernels sum in an order of their own that depends on the CPU), and the
compiled code performs the same operations in the same order.  So a table screened with
the kernels is byte-identical to one screened without them.

:func:`project` runs the screen's whole Newton projection (forward kinematics, residual,
:func:`newton_step`, the update) as three compiled stages per iteration, between which
numpy evaluates sin, cos, power, arctan2 and tan on the stage's whole batch: numpy's
vectorised versions round otherwise than the C library the compiled code would call.
:func:`coupling` and the ranks and kernels of couplings (:func:`coupling_ranks`,
:func:`coupling_kernel_projection`) build one matrix at a time instead of the stack.  The
linear algebra of :func:`newton_step`, :func:`row_basis` and :func:`kernel_projection` is
written twice, compiled and numpy, with every sum in index order and no BLAS.

The agreement is *checked, not assumed*: on first use, :func:`compiled` runs both paths
on a seeded random batch and uses the kernels only if every float agrees; otherwise (a
compiler that fused or reordered operations, numba missing or failing to compile, or
``HANDSEARCH_KERNELS=numpy`` in the environment) the numpy path runs, :func:`status`
says why, and :func:`fallback_notice` gives the one line the commands print.  The tests
compare the two paths on real screens, under several BLAS kernels.

Examples
--------
>>> import numpy as np
>>> tw = np.zeros((2, 1, 2, 6)); tw[..., 2] = 1.0; tw[..., 1, 3] = 1.0
>>> theta = np.array([[[0.3, 0.1]], [[-0.2, 0.05]]])
>>> J, gl = limbs(tw, theta)
>>> J0, gl0 = limbs_numpy(tw, theta)
>>> bool((J == J0).all() and (gl == gl0).all())
True
>>> status() in ("compiled", "numpy: HANDSEARCH_KERNELS=numpy") or status().startswith("numpy")
True
"""

from __future__ import annotations

import logging
import os
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from handsearch.core.batched import (
    adjoint_soa,
    exp6_batch,
    exp_soa,
    g_from_soa,
    g_to_soa,
    inv_soa,
    log_soa,
    mul_soa,
    to_soa,
)

__all__ = [
    "STEP_RCOND",
    "closure_matrix",
    "compiled",
    "coupling",
    "coupling_kernel_projection",
    "coupling_numpy",
    "coupling_ranks",
    "exp6_left",
    "fallback_notice",
    "kernel_projection",
    "kernel_projection_numpy",
    "limbs",
    "limbs_numpy",
    "max_distance",
    "max_distance_numpy",
    "newton_step",
    "newton_step_numpy",
    "path",
    "pivot_greedy",
    "pivot_greedy_numpy",
    "project",
    "project_numpy",
    "ranks",
    "residual",
    "residual_numpy",
    "row_basis",
    "row_basis_numpy",
    "status",
]

log = logging.getLogger(__name__)


# ----------------------------------------------------------------------------- numpy path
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
    the lowest number; a NaN entry first, which stops it) stops where the largest remaining pivot is at most ``rcond`` times
    ``G``'s largest diagonal entry; on the ``k`` pivot equations ``p`` (a maximal
    independent set: the others depend on them, as every overconstrained hand has)
    ``dx = −A_pᵀ y`` with ``A_p A_pᵀ y = r_p``: the minimal-norm step that zeroes them.
    Unlike a damped solve it does not amplify the residual's part outside the range of ``A``.

    Every sum runs in a stated order, one operation at a time (no BLAS), so the compiled
    kernel (:func:`handsearch.core._compiled._newton_one`) gives these floats bit for bit on
    any machine:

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
    """Batched Newton projection onto the closure manifold (see :func:`project`), by the
    numpy functions of this module."""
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


# ----------------------------------------------------------------------------- compiled path
_KERNELS = None  # (limbs, residual, exp6_left) once built
_STATUS: str | None = None


class _Kernels(NamedTuple):
    limbs: object
    residual: tuple  #: (rel, log6)
    exp6_left: object
    qr_ranks: object
    newton_step: object
    kernel_projection: object
    row_basis: object
    project: tuple  #: (angles, limbs, step)
    coupling: object
    coupling_qr_ranks: object
    coupling_kernel_projection: object
    max_distance: object
    pivot_greedy: object


def _build() -> _Kernels:
    """The numba kernels (compiled on first import of :mod:`handsearch.core._compiled`)."""
    from handsearch.core import _compiled as c

    return _Kernels(c.limbs, (c.rel, c.log6), c.exp6_left, c.qr_ranks, c.newton_step, c.kernel_projection,
                    c.row_basis, (c.project_angles, c.project_limbs, c.project_step), c.coupling,
                    c.coupling_qr_ranks, c.coupling_kernel_projection, c.max_distance, c.pivot_greedy)


def _exp_terms(xi: np.ndarray):
    """``|ω|`` of twists ``xi`` and its sine, cosine and cube, by numpy's own functions (its
    vectorised ``sin``/``power`` may round otherwise than the C library the kernels call)."""
    w = xi[..., :3]
    th = np.sqrt((w[..., 0] * w[..., 0] + w[..., 1] * w[..., 1]) + w[..., 2] * w[..., 2])
    t = np.where(th < 1e-3, 1.0, th)
    return th, np.sin(t), np.cos(t), t**3


def _limbs_compiled(k, tw, theta):
    xi = tw * theta[..., None]
    return k(tw, xi, *(a.reshape(len(tw), -1) for a in _exp_terms(xi)))


def _residual_compiled(k, gl, g):
    rel, log6 = k
    P, vee, cth = rel(gl, g)
    th = np.arctan2(np.sqrt((vee[..., 0] * vee[..., 0] + vee[..., 1] * vee[..., 1]) + vee[..., 2] * vee[..., 2]), cth)
    t = np.where(th < 1e-3, 1.0, th)
    return log6(P, vee, th, np.sin(t), np.tan(t / 2))


def _exp6_left_compiled(k, xi, g):
    return k(xi, *_exp_terms(xi), g)


def _project_compiled(k, tw, theta, g, iters, tol):
    """:func:`project_numpy` in three compiled stages per iteration (see
    :mod:`handsearch.core._compiled`); numpy evaluates sin, cos, power, arctan2 and tan."""
    angles, limbs_, step = k
    B, m, kc, _ = tw.shape
    n = m * kc
    theta = np.array(theta, dtype=np.float64, order="C")  # copies
    g = np.array(g, dtype=np.float64, order="C")
    res = np.full(B, np.inf)
    Jl = np.zeros(tw.shape)
    fresh = np.zeros(B, bool)
    TH, T = np.empty((B, n + 1)), np.empty((B, n + 1))
    J, P = np.empty((B, m, kc, 6)), np.empty((B, m, 4, 4))
    vee, VN, cth = np.empty((B, m, 3)), np.empty((B, m)), np.empty((B, m))
    out_dx, out_rows = np.empty((B, n + 6)), np.empty(B, np.int64)
    rows = np.arange(B)
    dx = out_dx[:0]

    def advance(rows, dx, do_limbs):  # θ and g stepped by dx; with do_limbs, the limbs there
        R = len(rows)
        angles(tw, theta, rows, dx, TH[:R], T[:R])
        t = T[:R]
        limbs_(tw, theta, g, rows, dx, TH[:R], np.sin(t), np.cos(t), t**3, J[:R], P[:R], vee[:R], VN[:R],
               cth[:R], do_limbs)
        return R

    for _ in range(iters):
        if len(rows) == 0:
            break
        R = advance(rows, dx, True)
        th2 = np.arctan2(VN[:R], cth[:R])
        t2 = np.where(th2 < 1e-3, 1.0, th2)
        cnt = step(rows, J[:R], P[:R], vee[:R], th2, np.sin(t2), np.tan(t2 / 2), res, Jl, fresh, tol,
                   STEP_RCOND, out_dx, out_rows)
        rows, dx = out_rows[:cnt].copy(), out_dx[:cnt].copy()
    if len(dx):  # the last iteration's step
        advance(rows, dx, False)
    return theta, g, res, Jl, fresh


def _probe(kernels) -> bool:
    """Both paths on a seeded random batch (angles from 1e-5 to 2 rad, every branch), for
    every kernel the screen calls (the others compile on first use; the tests compare them)."""
    k = kernels
    rng = np.random.default_rng(20261215)
    tw = rng.standard_normal((64, 3, 5, 6))
    tw[:, :, 1, :3] = 0.0  # a prismatic column
    theta = rng.standard_normal((64, 3, 5)) * np.logspace(-5, 0.3, 64)[:, None, None]
    J, gl = _limbs_compiled(k.limbs, tw, theta)
    J0, gl0 = limbs_numpy(tw, theta)
    g = exp6_batch(rng.standard_normal((64, 6)) * np.logspace(-5, 0, 64)[:, None])
    xi = rng.standard_normal((64, 6)) * np.logspace(-6, 0.2, 64)[:, None]
    Js = J0[:, :2].copy()
    Js[::5, 1] = Js[::5, 0]  # dependent closure equations
    return bool(np.array_equal(J, J0) and np.array_equal(gl, gl0)
                and all(np.array_equal(x, y) for x, y in zip(k.row_basis(Js[:, 0].copy(), 1e-7),
                                                             row_basis_numpy(Js[:, 0], 1e-7)))
                and np.array_equal(_exp6_left_compiled(k.exp6_left, xi, g), exp6_left_numpy(xi, g))
                and _probe_fused(k, rng, tw, Js))


def _probe_fused(k, rng, tw, Js) -> bool:
    """The fused kernels (projection, the ranks and kernels of couplings, distances)
    against the numpy path on the probe's batch."""
    theta = rng.standard_normal((64, 15)) * 0.2
    g = exp6_batch(rng.standard_normal((64, 6)) * 0.05)
    same = all(np.array_equal(a, b) for a, b in zip(_project_compiled(k.project, tw, theta, g, 12, 1e-12),
                                                      project_numpy(tw, theta, g, 12, 1e-12)))
    ext = rng.standard_normal((64, 6, 2))
    M, Me = coupling_numpy(Js), coupling_numpy(Js, ext)
    r, s, c = np.empty(64, np.int64), np.empty(64, np.bool_), np.empty(64, np.bool_)
    r2, s2, c2 = np.empty(64, np.int64), np.empty(64, np.bool_), np.empty(64, np.bool_)
    k.qr_ranks(Me, 1e-7, 1e3, r, s, c)
    k.coupling_qr_ranks(Js, ext, True, 1e-7, 1e3, r2, s2, c2)
    z = rng.standard_normal((64, Js.shape[1] * Js.shape[2]))
    P = rng.standard_normal((64, 7, 3))
    return bool(same and np.array_equal(r, r2) and np.array_equal(s, s2) and np.array_equal(c, c2)
                and np.array_equal(k.coupling_kernel_projection(Js, z, 1e-7), kernel_projection_numpy(M, z, 1e-7))
                and np.array_equal(k.max_distance(P), max_distance_numpy(P)))


def compiled():
    """The compiled kernels (a :class:`_Kernels`), or ``None`` where they would not
    give numpy's floats bit for bit (see :func:`status`)."""
    global _KERNELS, _STATUS
    if _STATUS is None:
        if os.environ.get("HANDSEARCH_KERNELS", "").lower() == "numpy":
            _STATUS = "numpy: HANDSEARCH_KERNELS=numpy"
        else:
            try:
                from numba.core.errors import NumbaError
            except ImportError as e:
                _STATUS = f"numpy: numba is not installed ({e})"
            else:
                try:
                    k = _build()
                    if _probe(k):
                        _KERNELS, _STATUS = k, "compiled"
                    else:
                        _STATUS = "numpy: the compiled kernels disagree with the numpy path on this machine (a bug: please report it)"
                except (NumbaError, RuntimeError, OSError) as e:  # cannot compile here
                    _STATUS = f"numpy: the kernels do not compile here ({type(e).__name__}: {e})"
        if _KERNELS is None:
            log.info("screen kernels: %s", _STATUS)
    return _KERNELS


def status() -> str:
    """``"compiled"``, or ``"numpy: <why>"``."""
    compiled()
    return _STATUS


def path() -> str:
    """``"compiled"`` or ``"numpy"``: the path the screen runs here (recorded in checkpoints,
    studies and manifests)."""
    return "compiled" if compiled() is not None else "numpy"


#: how much slower the numpy path screens than the compiled kernels, as ``handsearch bench``
#: measured it (two_finger, README's speed table); said by :func:`fallback_notice`
NUMPY_SLOWDOWN = "about 6x"


def fallback_notice() -> str | None:
    """The one line ``enumerate``, ``search`` and ``bench`` print when the numpy path runs
    (``None`` when the compiled kernels run): which path, why, the expected slowdown."""
    if compiled() is not None:
        return None
    why = _STATUS.partition(": ")[2]
    fix = ("unset HANDSEARCH_KERNELS to use them" if "HANDSEARCH_KERNELS" in why
           else "pip install numba to use them" if "not installed" in why else "the tables are the same")
    return (f"handsearch: screen kernels: the numpy path runs ({why}); screening is {NUMPY_SLOWDOWN} slower "
            f"than with the compiled kernels ({fix})")


def _c(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def limbs(tw: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`limbs_numpy`, compiled where that gives the same floats."""
    k = compiled()
    if k is None or tw.shape[2] == 0:
        return limbs_numpy(tw, theta)
    return _limbs_compiled(k.limbs, _c(tw), _c(theta))


def residual(gl: np.ndarray, g: np.ndarray) -> np.ndarray:
    """:func:`residual_numpy`, compiled where that gives the same floats."""
    k = compiled()
    if k is None:
        return residual_numpy(gl, g)
    return _residual_compiled(k.residual, _c(gl), _c(g))


def exp6_left(xi: np.ndarray, g: np.ndarray) -> np.ndarray:
    """:func:`exp6_left_numpy`, compiled where that gives the same floats."""
    k = compiled()
    if k is None:
        return exp6_left_numpy(xi, g)
    return _exp6_left_compiled(k.exp6_left, _c(xi), _c(g))


def ranks(M: np.ndarray, rank_tol: float, guard: float = 1e3):
    """Ranks of stacked matrices ``M`` ``(B, r, c)`` by pivoted QR, where each is *sure* to
    equal the SVD rule's (singular values above ``rank_tol · max(1, σ₁)``), and where it is
    *clear* (every singular value more than ``guard`` times away from the tolerance): bounds
    on the singular values from the factorization decide both, with room for rounding; the
    caller takes the SVD for the rest.  ``None`` without the compiled kernels."""
    k = compiled()
    if k is None:
        return None
    M = _c(M).reshape((-1,) + M.shape[-2:])
    out = np.empty(len(M), np.int64)
    sure = np.empty(len(M), np.bool_)
    clear = np.empty(len(M), np.bool_)
    k.qr_ranks(M, rank_tol, guard, out, sure, clear)
    return out, sure, clear


def newton_step(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """:func:`newton_step_numpy`, compiled where available (the same floats)."""
    k = compiled()
    if k is None:
        return newton_step_numpy(J, r)
    return k.newton_step(_c(J), _c(r), STEP_RCOND)


def kernel_projection(M: np.ndarray, z: np.ndarray, rank_tol: float) -> np.ndarray:
    """:func:`kernel_projection_numpy`, compiled where available (the same floats)."""
    k = compiled()
    if k is None:
        return kernel_projection_numpy(M, z, rank_tol)
    return k.kernel_projection(_c(M), _c(z), rank_tol)


def row_basis(M: np.ndarray, rank_tol: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`row_basis_numpy`, compiled where available (the same floats)."""
    k = compiled()
    if k is None:
        return row_basis_numpy(M, rank_tol)
    return k.row_basis(_c(M), rank_tol)


def project(tw: np.ndarray, theta: np.ndarray, g: np.ndarray, iters: int, tol: float):
    """Batched Newton projection onto the closure manifold of limbs with twists ``tw``
    ``(B, m, KC, 6)`` from coordinates ``theta`` ``(B, m·KC)`` and object displacements
    ``g`` ``(B, 4, 4)``: at most ``iters`` steps of :func:`newton_step`.  Returns ``θ``,
    ``g``, the residuals (largest entry of the last ``log(gᵢ g⁻¹)`` evaluated), the limb
    Jacobians at the returned ``θ`` and the rows where they are that (``fresh``: rows that
    stopped iterating; a row still stepping after the last iteration is not).

    A row whose residual is below ``tol`` takes no step, so its residual cannot change: only
    the rows still iterating are recomputed (every operation is row by row, so the figures
    are those of recomputing the whole batch).  Compiled where available (the same floats
    as :func:`project_numpy`).
    """
    k = compiled()
    if k is None or tw.shape[2] == 0:
        return project_numpy(tw, theta, g, iters, tol)
    return _project_compiled(k.project, _c(tw), theta, g, iters, tol)


def coupling(J: np.ndarray, extra: np.ndarray | None = None) -> np.ndarray:
    """:func:`coupling_numpy`, compiled where available (the same floats: copies and negations)."""
    k = compiled()
    if k is None:
        return coupling_numpy(J, extra)
    return k.coupling(_c(J), *_extra(J, extra))


def _extra(J: np.ndarray, extra: np.ndarray | None):
    return (_c(extra), True) if extra is not None else (np.zeros((len(J), 6, 0)), False)


def coupling_ranks(J: np.ndarray, extra: np.ndarray | None, rank_tol: float, guard: float = 1e3):
    """:func:`ranks` of :func:`coupling` ``(J, extra)``, each matrix built in turn; ``None``
    without the compiled kernels."""
    k = compiled()
    if k is None:
        return None
    out = np.empty(len(J), np.int64)
    sure = np.empty(len(J), np.bool_)
    clear = np.empty(len(J), np.bool_)
    k.coupling_qr_ranks(_c(J), *_extra(J, extra), rank_tol, guard, out, sure, clear)
    return out, sure, clear


def coupling_kernel_projection(J: np.ndarray, z: np.ndarray, rank_tol: float) -> np.ndarray:
    """:func:`kernel_projection` of :func:`coupling` ``(J)`` (compiled: each matrix built in turn)."""
    k = compiled()
    if k is None:
        return kernel_projection_numpy(coupling_numpy(J), z, rank_tol)
    return k.coupling_kernel_projection(_c(J), _c(z), rank_tol)


def max_distance(P: np.ndarray) -> np.ndarray:
    """:func:`max_distance_numpy`, compiled where available (the same floats)."""
    k = compiled()
    if k is None or P.shape[1] == 0:
        return max_distance_numpy(P)
    return k.max_distance(_c(P))


def pivot_greedy(piv, rb, b, a, idle, free, limb, target, ill, row_tol: float, guard: float):
    """:func:`pivot_greedy_numpy`, compiled where available (the same decisions and floats)."""
    k = compiled()
    if k is None or not len(piv):
        return pivot_greedy_numpy(piv, rb, b, a, idle, free, limb, target, ill, row_tol, guard)
    f = np.empty(len(piv), np.int64)
    mask = np.empty((len(piv), a.shape[1]), np.bool_)
    k.pivot_greedy(np.ascontiguousarray(piv, dtype=np.int64), np.ascontiguousarray(rb, dtype=np.int64), _c(b), _c(a),
                   np.ascontiguousarray(idle), np.ascontiguousarray(free), np.ascontiguousarray(limb, dtype=np.int64),
                   np.ascontiguousarray(target, dtype=np.int64), ill, row_tol, guard, f, mask)
    return f, mask
