"""The compiled path's Python side: the numba kernels built, and fed between their stages.

:func:`_build` imports :mod:`handsearch.core._compiled` (numba compiles or loads its cache
then, not at import time) and gathers its kernels; the ``_*_compiled`` adapters give them
what numpy computes for them (``|ω|`` and its sine, cosine and cube; arctan2, sin and tan
of the residual's angles: numpy's vectorised versions round otherwise than the C library
the kernels would call) and run :func:`~handsearch.core.kernels.project`'s three stages.
:mod:`handsearch.core.kernels` decides whether they run.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from handsearch.core._kernels_numpy import STEP_RCOND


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
    """The numba kernels (compiled, or loaded from numba's cache, on first import of the
    modules of :mod:`handsearch.core._compiled`)."""
    from handsearch.core._compiled import basis, budget, coupling, fk, newton, project, qr

    return _Kernels(fk.limbs, (fk.rel, fk.log6), fk.exp6_left, qr.qr_ranks, newton.newton_step,
                    basis.kernel_projection, basis.row_basis,
                    (project.project_angles, project.project_limbs, project.project_step),
                    coupling.coupling, qr.coupling_qr_ranks, basis.coupling_kernel_projection,
                    coupling.max_distance, budget.pivot_greedy)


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
