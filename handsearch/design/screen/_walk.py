"""Generic configurations: seeded kernel steps on the closure manifold, projected back by batched Newton, and the
regularity probe that walks on from singular loci.
"""

from __future__ import annotations

import numpy as np

from handsearch.core import batched, kernels
from handsearch.core.tolerances import (
    NEWTON_TOL,
    RANK_TOL,
    REG_RATIO,
    REG_STEP,
    SCREEN_WALK,
)
from handsearch.design.screen._ranks import _limbs

__all__ = ["EXTRA", "NEWTON_ITERS", "SHRINK", "STEP", "WALK"]


STEP = SCREEN_WALK.step  #: tangent step (scaled units); the judge's is the same


WALK = SCREEN_WALK.steps  #: tangent steps per generic sample (the judge walks more)


EXTRA = SCREEN_WALK.extra  #: further steps at most, for rows whose walk ended on a singular locus


NEWTON_ITERS = 12


SHRINK = 6  #: step halvings tried when Newton fails


def _project(tw, theta, g, iters=NEWTON_ITERS):
    """Batched Newton projection onto the closure manifold (:func:`handsearch.core.kernels.project`):
    θ, g, residual, and the limb Jacobians at the returned θ with the rows where they are
    that (``fresh``).

    Steps are minimal-norm solutions ``dx = −A_pᵀ (A_p A_pᵀ)⁻¹ r_p`` on the equations ``p``
    a pivoted Cholesky factorization of the ``6m × 6m`` Gram matrix keeps
    (:func:`handsearch.core.kernels.newton_step`): a plain damped solve amplifies the
    residual's component outside the range of ``A`` (dependent equations, as every
    overconstrained hand has) and can drag Newton onto another branch.
    """
    return kernels.project(tw, theta, g, iters, NEWTON_TOL)


def _irregular(tw, theta, g, J, valid, z, m, kc) -> np.ndarray:
    """Rows whose configuration is a singular point of the closure manifold (batched).

    One random kernel direction per row, both senses: at a regular point Newton's
    projection of a step ``t·k`` moves ``θ`` by ``O(t²)``; along a direction that does
    not extend to finite motion (a random one, almost surely, at a singular point) it
    moves by ``O(t)`` (:func:`handsearch.engine.numeric.regular` tests every direction).
    """
    d = _kernel_step(J, valid, z, m, kc)
    d *= REG_STEP / STEP
    B = len(theta)
    # both senses in one projection (rows are projected independently)
    th1 = np.concatenate([theta + 1.0 * d[:, : m * kc], theta + -1.0 * d[:, : m * kc]])
    g1 = kernels.exp6_left(np.concatenate([1.0 * d[:, m * kc :], -1.0 * d[:, m * kc :]]), np.concatenate([g, g]))
    th2, _, res, _, _ = _project(np.concatenate([tw, tw]), th1, g1)
    moved = np.linalg.norm(th2 - th1, axis=1)
    bad = (moved > REG_RATIO * REG_STEP) | ~(res < 1e3 * NEWTON_TOL)
    return bad[:B] | bad[B:]


def _kernel_step(J, valid, z, m, kc):
    """A random unit-free step along the closure manifold's tangent (θ and δ parts): the
    row's standard normal draws ``z`` ``(B, m·kc)`` projected on the kernel of the limbs'
    coupling, scaled to length ``STEP``."""
    B = len(J)
    n = m * kc
    # z projected on the kernel: the step depends on the kernel only, not on the basis a
    # factorization would pick inside it (arbitrary within a repeated singular value)
    th = z if m == 1 else kernels.coupling_kernel_projection(J, z, RANK_TOL)
    th = th * valid.reshape(B, n)
    delta = batched.mv(np.swapaxes(J[:, 0], -1, -2), th[:, :kc])  # X₁ θ₁ (no BLAS: the same floats on any CPU)
    d = np.concatenate([th, delta], 1)
    nrm = np.linalg.norm(d, axis=1)
    return d * np.where(nrm > 1e-300, STEP / np.maximum(nrm, 1e-300), 0.0)[:, None]


def _noise(seed, row_seeds, B: int):
    """``draw(rows, n)``: standard normals ``(len(rows), n)`` for the walk's ``rows``.

    One generator for the call (``seed``), or one per row (``row_seeds``): then a row's
    draws, and so its figures, do not depend on the rows screened with it.
    """
    if row_seeds is None:
        rng = np.random.default_rng(seed)
        return lambda rows, n: rng.standard_normal((len(rows), n))
    if len(row_seeds) != B:
        raise ValueError(f"screen: {len(row_seeds)} row seeds for {B} layouts")
    gens = [np.random.default_rng(s) for s in row_seeds]
    return lambda rows, n: np.array([gens[r].standard_normal(n) for r in rows]).reshape(len(rows), n)


def _walk(tw, valid, J0, draw, m: int, kc: int):
    """Generic configurations: ``WALK`` seeded kernel steps projected back by Newton (halved
    on failure), then up to ``EXTRA`` more where the walk ended on a singular locus.
    ``draw`` gives the random numbers (:func:`_noise`).  Returns θ, g, converged and the
    limb Jacobians there."""
    B = len(tw)
    theta = np.zeros((B, m * kc))
    g = np.broadcast_to(np.eye(4), (B, 4, 4)).copy()
    converged = np.ones(B, bool)
    J = J0.copy()
    rows = np.arange(B)
    for step in range(WALK + EXTRA):
        if step >= WALK:
            # walk on only where the walk ended on a singular locus of the closure
            # manifold (as numeric.sample_configs does): Newton is drawn to those
            z = draw(rows, m * kc)
            rows = rows[_irregular(tw[rows], theta[rows], g[rows], J[rows], valid[rows], z, m, kc)]
            if not len(rows):
                break
        d = _kernel_step(J[rows], valid[rows], draw(rows, m * kc), m, kc)
        pending = np.arange(len(rows))
        stale = np.ones(B, bool)  # rows whose J is not yet the one at their θ
        for _shrink in range(SHRINK):  # as numeric.sample_configs: halve the step on failure
            idx = rows[pending]
            th1 = theta[idx] + d[pending, : m * kc]
            g1 = kernels.exp6_left(d[pending, m * kc :], g[idx])
            th1, g1, res, J1, fresh = _project(tw[idx], th1, g1)
            ok = res < 1e3 * NEWTON_TOL
            theta[idx[ok]] = th1[ok]
            g[idx[ok]] = g1[ok]
            J[idx[ok & fresh]] = J1[ok & fresh]  # Newton's last evaluation was at this θ
            stale[idx[ok & fresh]] = False
            pending = pending[~ok]
            if not len(pending):
                break
            d[pending] /= 2
        if step < WALK:  # an extra step that fails keeps the configuration reached
            converged[rows[pending]] = False
        redo = rows[stale[rows]]
        if len(redo):
            J[redo], _ = _limbs(tw[redo], theta[redo].reshape(len(redo), m, kc))
    return theta, g, converged, J
