"""Batched finite test of the target primitives: clear first-order false positives in bulk.

The screen (:mod:`handsearch.design.screen`) says a layout meets a primitive ``P`` when the
tangent of ``P`` lies in every limb's twist span at the reference -- a first-order test,
an upper bound of the finite one the judge applies
(:func:`handsearch.design.space.primitives.meets`, via :func:`handsearch.engine.check.contained_in_motion`).
Many layouts pass it and fail the finite test (their limbs follow ``P`` only to first
order), and the judge costs about a second per layout, so :func:`finite_refuted` runs
the finite test's core on many layouts in a few numpy calls:

* the judge's own samples: elements ``p = Π exp(t·c_i ξ_i)`` of every primitive for the
  ``DIRECTIONS`` directions ``c`` that :func:`handsearch.engine.check.contained_in_motion`
  draws from the seed (the same for every layout, so a row's answer never depends on the
  batch it is in), at its largest sample size ``t`` (:func:`handsearch.engine.check.adapted_scales`,
  shrunk for badly conditioned layouts as there);
* every limb's local inverse kinematics ``Π exp(ξ_j θ_j) = p`` from the reference, by the
  judge's own batched Levenberg--Marquardt solver (:func:`handsearch.engine.numeric.solve_limbs`).

A primitive is **refuted** when some sample's residual exceeds ``REFUTE_FACTOR`` times
the judge's zero threshold at that size: the judge computes the same residual for the same
sample and so cannot call the containment ``finite``.  Residuals below that are left to the
judge, so the test only ever lowers the screen's bound where the judge would too:
refuted ⊆ not met.  ``tests/design/screen/test_finite.py`` checks this against
:func:`handsearch.engine.check.contained_in_motion` layout by layout.

Examples
--------
>>> from handsearch.design.space import loads
>>> from handsearch.design import layouts
>>> sp = loads('''
... name: s
... fingers: 2
... palm: {bases: {pattern: opposed, radius: 30}}
... finger: {topologies: [RR], axes: [tangential], length: 40, contact: {radius: 15, height: 60}}
... primitives: [writing, lift, twist]
... ''')
>>> cat = layouts.catalog(sp)
>>> L = layouts.chunk_layouts(cat, layouts.chunks(cat)[0])
>>> finite_refuted(cat, L).tolist()   # the paper's 2F-2RR: {G(y)}·{R(C1, c1c2)}
[[True, False, True]]

``writing`` ``{G(z)}`` and ``twist`` ``{R(O, z)}`` are not in its motion (refuted);
``lift`` ``{T(z)}`` is, finitely (not refuted: the judge confirms it).
"""

from __future__ import annotations

import numpy as np

from handsearch.core.batched import exp6_batch
from handsearch.core.tolerances import RANK_TOL, ZERO_ROTATION
from handsearch.design.layouts import Catalog
from handsearch.design.screen._arrays import choice_arrays, scaled_twists
from handsearch.engine import check, numeric

__all__ = ["DIRECTIONS", "REFUTE_FACTOR", "finite_refuted"]

DIRECTIONS = 4  #: sample directions per primitive, as check.contained_in_motion
REFUTE_FACTOR = 100  #: a residual this many times the judge's zero threshold refutes


def _scaled_basis(b: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Primitive generators ``(n, 6)`` palm units → ``(B, n, 6)`` scaled as
    :func:`handsearch.core.linalg.scaled_twist` scales one."""
    out = np.broadcast_to(b, (len(scale),) + b.shape).copy()
    if not len(b):
        return out
    rot = np.linalg.norm(b[:, :3], axis=1) > ZERO_ROTATION
    nv = np.linalg.norm(b[:, 3:], axis=1)
    out[:, rot, 3:] /= scale[:, None, None]
    out[:, ~rot, 3:] /= np.where(nv[~rot] > 0, nv[~rot], 1.0)[None, :, None]
    return out


def _fk(tw: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Stacked products of exponentials: twists ``(..., k, 6)``, θ ``(..., k)``."""
    E = exp6_batch(tw * theta[..., None])
    g = E[..., 0, :, :]
    for j in range(1, tw.shape[-2]):
        g = g @ E[..., j, :, :]
    return g


def _conditioning(tw: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Per row: smallest ``σ_min/σ_max`` of the limbs' Jacobians at the reference (:func:`check.conditioning`)."""
    s = np.linalg.svd(tw * valid[..., None], compute_uv=False)  # (B, m, min(kc, 6))
    live = s > RANK_TOL * np.maximum(1.0, s[..., :1])
    smin = np.where(live, s, np.inf).min(-1)
    ratio = np.where(live.any(-1), smin / np.maximum(s[..., 0], 1e-300), 1.0)
    return ratio.min(-1)


def finite_refuted(
    cat: Catalog, L: np.ndarray, seed: int = 0, mask: np.ndarray | None = None, directions: int = DIRECTIONS
) -> np.ndarray:
    """``(B, n_primitives)``: finite containment of each target primitive refuted (module docstring).

    ``L`` ``(B, m)`` are layouts (choice numbers) of ``cat``; ``seed`` the judge's seed (the
    samples are the judge's); ``mask`` ``(B, n_primitives)`` the pairs to test (default
    all; the screen's first-order ``primitives`` is the useful one: the others are not met
    anyway).  Rows are independent of each other (a row's answer does not depend on the
    batch).  ``False`` means "not refuted", not "met": the judge decides those.
    """
    L = np.asarray(L, dtype=np.int64)
    ca = choice_arrays(cat)
    npr = len(ca.prim_basis)
    B = len(L)
    out = np.zeros((B, npr), bool)
    if B == 0 or npr == 0:
        return out
    m, kc = L.shape[1], ca.kc
    tw, scale, valid = scaled_twists(cat, ca, L)
    tw *= valid[..., None]
    t0 = check.SCALES[0] * np.clip(3.0 * _conditioning(tw, valid), check.MIN_FACTOR, 1.0)
    tol = REFUTE_FACTOR * np.array([check._tol(t) for t in t0])
    todo = np.ones((B, npr), bool) if mask is None else np.asarray(mask, bool)
    todo &= np.array([len(b) > 0 for b in ca.prim_basis])[None, :]
    # the judge's sample directions of each primitive (check.contained_in_motion draws them so)
    dirs = {}
    for k, basis in enumerate(ca.prim_basis):
        rng = np.random.default_rng(seed)
        dirs[k] = [c / np.linalg.norm(c) for c in (rng.standard_normal(len(basis)) for _ in range(directions))]
    # one solver call per direction for every (row, primitive) pair still standing: rows are
    # independent in the solver, and a pair once refuted needs no further direction
    for d in range(directions):
        pairs = [(np.flatnonzero(todo[:, k] & ~out[:, k]), k) for k in range(npr)]
        pairs = [(rows, k) for rows, k in pairs if len(rows)]
        if not pairs:
            break
        g = np.concatenate([_fk(_scaled_basis(ca.prim_basis[k], scale[rows]), t0[rows, None] * dirs[k][d])
                            for rows, k in pairs])
        rows_all = np.concatenate([rows for rows, _ in pairs])
        res = numeric.solve_limbs(tw[rows_all].reshape(-1, kc, 6), np.repeat(g, m, axis=0))[1]
        hit = res.reshape(len(rows_all), m).max(1) > tol[rows_all]
        at = 0
        for rows, k in pairs:
            out[rows[hit[at:at + len(rows)]], k] = True
            at += len(rows)
    return out
