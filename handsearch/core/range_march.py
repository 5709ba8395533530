"""Batched range estimate: how far the object follows ``exp(t·ξ)`` before a limb cannot.

The screen's estimate of a primitive's range (issue "primitive ranges within joint limits");
the judge verifies it with :mod:`handsearch.engine.ranges`.  With the object's pose given,
the closure equations ``F_i(θ_i) = g`` fall apart into one system per limb, so a batch of
layouts is a batch of limbs: every limb follows the object's pose ``g(t) = exp(s·t·ξ)``
(``s`` = ±1, the sense), each by Newton's method from where it was, with the minimal-norm
step of :func:`limb_step` (no null-space motion: the path is the minimal-norm one, so the
range found is a lower bound of the range of the best path).

The march, per row and sense:

* a step of ``h`` (first :data:`FIRST`·cap) is *accepted* when every limb converges within
  :data:`ITERS` iterations, no coordinate moves more than :data:`MAX_MOVE` (one branch),
  and every coordinate stays inside its limits; the step then grows (×1.5, at most
  :data:`MAX_STEP`·cap);
* a refused step is halved, :data:`HALVINGS` times in a row at most; then the range ends at
  the last accepted ``t``, located to ``tol`` by bisection between it and the nearest
  refused one;
* at ``cap`` the range ends with reason ``cap``.

Each end carries its reason: ``limit`` (with the coordinate that crossed it and which
bound), ``reach`` (a limb could not follow: no closure configuration on the path, or a
jump to another branch), ``cap``.  Singular crossings and loss of control are not told
apart here (they end as ``reach`` or pass): the judge's engine tells them.

Every sum runs in a stated order with no BLAS call (the screen's rule, see
:mod:`handsearch.core.batched`), so the estimate is the same on every CPU.

Examples
--------
A planar two-link finger (joints about z at the origin and at (1, 0, 0)) touching the
object at c = (1.5, 0.3, 0) by a point contact: pushed along x, the object goes until the
finger is straight, ``|c + t·x| = 1 + |c − (1, 0, 0)|``; pulled back, as far as the cap.

>>> import numpy as np
>>> z = np.array([0.0, 0.0, 1.0])
>>> def rev(p):  # a revolute joint about z through p
...     return np.concatenate([z, -np.cross(z, p)])
>>> # one limb: R at 0, R at (1,0,0), then a point contact (three rotations at (1.5,0,0))
>>> c = np.array([1.5, 0.3, 0.0])
>>> tw = np.array([[rev(np.zeros(3)), rev(np.array([1.0, 0, 0])),
...                 [1, 0, 0, *(-np.cross([1, 0, 0], c))], [0, 1, 0, *(-np.cross([0, 1, 0], c))],
...                 [0, 0, 1, *(-np.cross([0, 0, 1], c))]]])[None]        # (B=1, m=1, kc=5, 6)
>>> xi = np.array([[0, 0, 0, 1.0, 0, 0]])                               # translate along x
>>> lo = np.full((1, 1, 5), -np.inf); hi = -lo
>>> est = march(tw, lo, hi, xi, cap=1.0, tol=1e-4)
>>> reach = np.sqrt((1 + np.sqrt(0.5**2 + 0.3**2))**2 - 0.3**2) - 1.5
>>> bool(abs(est.plus[0] - reach) < 2e-4), est.reason_plus[0], float(est.minus[0]), est.reason_minus[0]
(True, 'reach', -1.0, 'cap')
>>> hi[0, 0, 1] = 0.5                     # the second joint may bend by 0.5 rad at most
>>> est = march(tw, lo, hi, xi, cap=1.0, tol=1e-4)
>>> est.reason_minus[0], int(est.coordinate_minus[0]), est.bound_minus[0]
('limit', 1, 'upper')
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handsearch.core import kernels

__all__ = ["FIRST", "HALVINGS", "ITERS", "MAX_MOVE", "MAX_STEP", "RangeEstimate", "follows", "limb_step", "march"]

FIRST = 1 / 16  #: first step, a share of the cap
MAX_STEP = 1 / 8  #: largest step, a share of the cap
HALVINGS = 5  #: halvings of a refused step before the range ends there
ITERS = 8  #: Newton iterations per step
STALL = 0.25  #: a step whose residual falls by less than this per iteration is refused
MAX_MOVE = 0.5  #: largest change of one coordinate in one step (radians; lengths / L): one branch
TOL = 1e-11  #: Newton's tolerance on the residual (scaled units; the screen's NEWTON_TOL)
RCOND = 1e-12  #: pivots of the Gram matrix below this share of its largest diagonal entry end it
REASONS = ("cap", "limit", "reach")


@dataclass(frozen=True)
class RangeEstimate:
    """Per row: the range ``[minus, plus]`` (``t``, the units of ``ξ``), each end's reason,
    and for a ``limit`` the coordinate (index in the row's ``m·KC`` coordinates, limb-major)
    and the bound (``'lower'``/``'upper'``; ``''`` otherwise, coordinate ``-1``); ``theta_*``
    the coordinates at each end (the witness)."""

    minus: np.ndarray
    plus: np.ndarray
    reason_minus: np.ndarray
    reason_plus: np.ndarray
    coordinate_minus: np.ndarray
    coordinate_plus: np.ndarray
    bound_minus: np.ndarray
    bound_plus: np.ndarray
    theta_minus: np.ndarray
    theta_plus: np.ndarray


def limb_step(J: np.ndarray, r: np.ndarray, rcond: float = RCOND) -> np.ndarray:
    """Minimal-norm Newton steps ``dθ`` ``(R, KC)`` of single limbs with a *given* end pose:
    ``Σ_j dθ_j J_j = −r`` for limb Jacobians ``J`` ``(R, KC, 6)`` (twists as rows) and
    residuals ``r`` ``(R, 6)``.

    A Cholesky factorization of ``G = Σ_j J_j J_jᵀ`` with diagonal pivoting (as
    :func:`handsearch.core.kernels.newton_step`, without the object's columns) keeps the
    independent equations ``p``; ``dθ = −A_pᵀ y`` with ``G_pp y = r_p``.  Sums in index
    order, no BLAS.

    >>> import numpy as np
    >>> J = np.array([[[1.0, 0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0, 0]]])       # two columns
    >>> limb_step(J, np.array([[0.5, -0.25, 0, 0, 0, 0]])).round(12).tolist()
    [[-0.5, 0.25]]
    """
    R, kc, _ = J.shape
    Jb = np.ascontiguousarray(J.transpose(1, 2, 0))  # (kc, 6, R)
    G = np.zeros((6, 6, R))
    for j in range(kc):
        G = G + Jb[j, :, None] * Jb[j, None, :]
    diag = np.array([G[i, i] for i in range(6)])  # (6, R)
    tol = rcond * np.fmax.reduce(diag, axis=0, initial=0.0)
    rows = np.arange(R)
    order = np.zeros((6, R), np.int64)
    used = np.zeros((6, R), bool)
    Lc = np.zeros((6, 6, R))  # Lc[k, e]: the factor's column k at equation e
    d = np.ones((6, R))
    rank = np.full(R, 6)
    live = np.ones(R, bool)
    with np.errstate(invalid="ignore", divide="ignore"):
        for k in range(6):
            cand = np.where(used, -np.inf, diag)
            p = np.argmax(cand, axis=0)
            best = cand[p, rows]
            ok = best > np.maximum(tol, 1e-300)
            rank[live & ~ok] = k
            live &= ok
            if not live.any():
                break
            used[p, rows] |= live
            order[k] = p
            d[k] = dk = np.sqrt(best)
            col = G[:, p, rows]  # (6, R): G[:, p]
            for q in range(k):
                col = col - Lc[q] * Lc[q, p, rows]
            Lc[k] = col = col / dk
            diag = diag - col * col
        valid = np.arange(6)[:, None] < rank[None]
        order = np.where(valid, order, np.argsort(~used, axis=0, kind="stable"))
        Lp = np.zeros((6, 6, R))  # Lp[q, i] = L[position i, column q]
        for q in range(6):
            Lp[q] = np.where(valid, Lc[q][order, rows], 0.0)
        d = np.where(valid, d, 1.0)
        y = np.take_along_axis(r.T, order, axis=0)
        for q in range(6):
            y[q] /= d[q]
            y[q + 1 :] -= Lp[q, q + 1 :] * y[q]
        y = np.where(valid, y, 0.0)
        for i in range(5, -1, -1):
            y[i] /= d[i]
            y[:i] -= Lp[:i, i] * y[i]
    ye = np.zeros((6, R))
    np.put_along_axis(ye, order, y, axis=0)
    s = np.zeros((kc, R))
    for q in range(6):
        s = s + Jb[:, q] * ye[q]
    return -np.where(np.isfinite(s), s, np.nan).T


def _solve(tw, theta, g, rows):
    """Newton on the limbs of ``rows`` towards poses ``g`` ``(len(rows), 4, 4)`` from ``theta``
    ``(len(rows), m, KC)``: the coordinates reached, converged, and the largest move."""
    th = theta.copy()
    B, m, kc = th.shape
    ok = np.zeros(B, bool)
    todo = np.arange(B)
    prev = np.full(B, np.inf)
    for it in range(ITERS):
        J, gl = kernels.limbs(tw[rows[todo]], th[todo])
        r = kernels.residual(gl, g[todo])
        res = np.abs(r).max(-1)
        done = res < TOL
        ok[todo[done]] = True
        # Newton converges quadratically on a path that goes on: a residual that does not
        # fall by STALL per iteration (after the first) marks a step that will not converge
        keep = ~done & np.isfinite(res) & ((it < 2) | (res < STALL * prev[todo]))
        prev[todo] = res
        todo = todo[keep]
        if not len(todo):
            break
        dx = limb_step(J[keep].reshape(-1, kc, 6), r[keep].reshape(-1, 6))
        th[todo] += dx.reshape(len(todo), m, kc)
    else:
        if len(todo):  # the last step's result, checked
            _, gl = kernels.limbs(tw[rows[todo]], th[todo])
            res = np.abs(kernels.residual(gl, g[todo])).max(-1)
            ok[todo[res < 1e3 * TOL]] = True
    move = np.abs(th - theta).reshape(B, -1).max(-1)
    return th, ok & (move <= MAX_MOVE) & np.isfinite(move), move


def _sense(tw, lo, hi, xi, s: float, cap: float, tol: float):
    B, m, kc, _ = tw.shape
    n = m * kc
    theta = np.zeros((B, m, kc))
    t_ok = np.zeros(B)
    h = np.full(B, FIRST * cap)
    halved = np.zeros(B, np.int64)
    bad_t = np.full(B, np.inf)  # first refused t (bisection's upper end)
    reason = np.full(B, "", dtype=object)
    coord = np.full(B, -1, np.int64)
    bound = np.full(B, "", dtype=object)
    live = np.arange(B)
    lo_f, hi_f = lo.reshape(B, n), hi.reshape(B, n)

    def attempt(rows, t):
        g = kernels.exp6_left((s * t)[:, None] * xi[rows], np.broadcast_to(np.eye(4), (len(rows), 4, 4)).copy())
        th, ok, _ = _solve(tw, theta[rows], g, rows)
        flat = th.reshape(len(rows), n)
        below = flat < lo_f[rows]
        above = flat > hi_f[rows]
        out = (below | above).any(-1)
        return th, ok, out, below, above

    def refused(rows, ok, out, below, above):
        """Record why the step to ``t`` was refused (the latest refusal names the end)."""
        lim = ok & out
        reason[rows] = np.where(lim, "limit", "reach")
        crossing = np.where(below | above, 1, 0).argmax(-1)
        coord[rows] = np.where(lim, crossing, -1)
        bound[rows] = np.where(lim, np.where(below[np.arange(len(rows)), crossing], "lower", "upper"), "")

    # march: grow on success, halve on refusal
    while len(live):
        t = np.minimum(t_ok[live] + h[live], cap)
        th, ok, out, below, above = attempt(live, t)
        good = ok & ~out
        acc = live[good]
        theta[acc], t_ok[acc] = th[good], t[good]
        h[acc] = np.minimum(h[acc] * 1.5, MAX_STEP * cap)
        halved[acc], bad_t[acc] = 0, np.inf  # refusals count from the last accepted step
        at_cap = good & (t >= cap)
        reason[live[at_cap]] = "cap"
        nb = ~good
        rej = live[nb]
        refused(rej, ok[nb], out[nb], below[nb], above[nb])
        bad_t[rej] = np.minimum(bad_t[rej], t[nb])
        halved[rej] += 1
        h[rej] /= 2
        # a refused step already below the tolerance locates the end (no Zeno march into a fold)
        stop = at_cap | (~good & ((halved[live] > HALVINGS) | (h[live] < tol)))
        live = live[~stop]
    # bisection between the last accepted t and the first refused one
    rows = np.flatnonzero((reason != "cap") & np.isfinite(bad_t))
    hi_t = bad_t.copy()
    while len(rows):
        gap = hi_t[rows] - t_ok[rows]
        rows = rows[gap > tol]
        if not len(rows):
            break
        mid = 0.5 * (t_ok[rows] + hi_t[rows])
        th, ok, out, below, above = attempt(rows, mid)
        good = ok & ~out
        acc = rows[good]
        theta[acc], t_ok[acc] = th[good], mid[good]
        nb = ~good
        refused(rows[nb], ok[nb], out[nb], below[nb], above[nb])
        hi_t[rows[nb]] = mid[nb]
    return s * t_ok, reason, coord, bound, theta.reshape(B, n)


def march(tw: np.ndarray, lo: np.ndarray, hi: np.ndarray, xi: np.ndarray, cap: float, tol: float) -> RangeEstimate:
    """The range of ``exp(t·ξ)`` for a batch of layouts (see the module's text).

    ``tw`` ``(B, m, KC, 6)``: the limbs' twists at the reference (scaled units, padding
    zero); ``lo``, ``hi`` ``(B, m, KC)``: each coordinate's limits as travel from the
    reference (``∓inf`` for none: contacts, padding); ``xi`` ``(B, 6)``: the motion's twist
    in the palm's frame (scaled units); ``cap`` and ``tol`` in the units of ``t``.
    """
    tw, lo, hi, xi = (np.asarray(a, dtype=float) for a in (tw, lo, hi, xi))
    B, m, kc, _ = tw.shape
    moves = np.flatnonzero(follows(tw, xi))  # the others cannot start: their range is 0
    out = [np.zeros(B), np.zeros(B), np.full(B, "reach", dtype=object), np.full(B, "reach", dtype=object),
           np.full(B, -1, np.int64), np.full(B, -1, np.int64), np.full(B, "", dtype=object),
           np.full(B, "", dtype=object), np.zeros((B, m * kc)), np.zeros((B, m * kc))]
    if len(moves):
        mn = _sense(tw[moves], lo[moves], hi[moves], xi[moves], -1.0, cap, tol)
        pl = _sense(tw[moves], lo[moves], hi[moves], xi[moves], 1.0, cap, tol)
        for k, v in enumerate((mn[0], pl[0], mn[1], pl[1], mn[2], pl[2], mn[3], pl[3], mn[4], pl[4])):
            out[k][moves] = v
    return RangeEstimate(*out)


def follows(tw: np.ndarray, xi: np.ndarray, rtol: float = 1e-7) -> np.ndarray:
    """Rows whose every limb can start along ``ξ`` at the reference: ``ξ`` lies in the span
    of each limb's twists (to ``rtol`` of its norm).  The others' range is 0 (``reach``)."""
    B, m, kc, _ = tw.shape
    target = np.repeat(xi, m, axis=0)  # (B·m, 6)
    J = tw.reshape(B * m, kc, 6)
    dth = limb_step(J, -target)
    got = np.zeros_like(target)
    for j in range(kc):
        got = got + J[:, j] * dth[:, j, None]
    err = np.abs(got - target).max(-1).reshape(B, m).max(-1)
    return np.isfinite(err) & (err <= rtol * np.maximum(np.abs(xi).max(-1), 1e-300))
