"""The batched screen itself: a batch of layouts to its figures (reference and generic configurations, budget pick,
primitives, dexterity).
"""

from __future__ import annotations

import numpy as np

from handsearch.core import linalg
from handsearch.design.layouts import Catalog
from handsearch.design.screen._arrays import ScreenResult, choice_arrays, scaled_twists
from handsearch.design.screen._budget import _budget
from handsearch.design.screen._primitives import _first_order_primitives
from handsearch.design.screen._range_estimate import estimate
from handsearch.design.screen._ranks import GUARD, _coupling_rank, _dexterity, _dims
from handsearch.design.screen._walk import _noise, _walk

__all__ = ["SCREEN_VERSION", "screen"]


#: bumped by every change that moves screen figures (2: Newton steps by pivoted Cholesky,
#: walk directions by projection; 3: small products summed in index order without BLAS or
#: fused multiply-adds, the same floats on every CPU): an enumerate checkpoint or a search
#: study screened by another version is not resumed with this one (its rows would be mixed
#: with other figures)
SCREEN_VERSION = 3


def screen(cat: Catalog, L: np.ndarray, seed: int = 0, perturb: bool = True, row_seeds=None,
           ranges: bool = True) -> ScreenResult:
    """Screen figures of layouts ``L`` ``(B, m)`` (choice numbers) of catalog ``cat``.

    ``ranges``: estimate the ranges the space asks for (``range_<p>`` columns, see
    :mod:`~handsearch.design.screen._range_estimate`) and take away a primitive whose
    estimate misses its ``min_range`` (``False``: leave them out, as for a space asking none).

    ``seed`` seeds the generic-configuration steps (one generator per call: screen a
    fixed chunk with a fixed seed for reproducible rows); ``row_seeds`` (``B`` seeds, any
    :func:`numpy.random.default_rng` seed each) gives each row its own generator instead,
    so that a row's figures depend on its layout and seed only (the search's use).
    """
    L = np.asarray(L, dtype=np.int64)
    ca = choice_arrays(cat)
    B, m = L.shape
    kc = ca.kc
    tw, scale, valid = scaled_twists(cat, ca, L)
    pol = cat.space.actuation

    # reference pose: the Jacobians are the twists themselves
    J0 = tw
    dexterity = _dexterity(J0)
    # generic configuration
    if perturb:
        theta, g, converged, J = _walk(tw, valid, J0, _noise(seed, row_seeds, B), m, kc)
    else:
        theta = np.zeros((B, m * kc))
        g = np.broadcast_to(np.eye(4), (B, 4, 4)).copy()
        converged, J = np.ones(B, bool), J0.copy()
    rC = _coupling_rank(J, guard=GUARD)
    if pol.policy == "budget":
        act, ill, _ = _budget(J, ca.actuable[L], pol.max, rC[0])
    else:
        act, ill = ca.actuated[L], np.zeros(B, bool)
    (cfg, obj, idle, unc, _, F, rF), near = _dims(J, valid, act, rC, GUARD)
    ill = ill | near
    if perturb:
        rcfg, robj, ridle, runc, rJ0, F0, rF0 = _dims(J0, valid, act)
    else:
        rcfg, robj, ridle, runc = cfg, obj, idle, unc
        rJ0, F0, rF0 = linalg.batch_rank(np.swapaxes(J0, -1, -2)), F, rF
    ref_sing = (cfg != rcfg) | (obj != robj) | (idle != ridle) | (unc != runc)
    # uncontrollable twists for the primitives: at the reference when it is regular
    F = np.where(ref_sing[:, None, None, None], F, F0)
    rF = np.where(ref_sing[:, None], rF, rF0)

    prims = _first_order_primitives(ca, scale, J0, rJ0, F, rF, L)
    est = None
    one = cat.space.range_needs()[0] if ranges else ()
    if one:
        est = estimate(cat, L, one, met=prims, arrays=(tw, scale, valid))
        prims = prims.copy()
        for k, p in enumerate(cat.space.primitives):
            if p.min_range is not None and f"range_{p.name}" in est:
                prims[:, k] &= est[f"range_{p.name}"] >= p.min_range
    return ScreenResult(
        object_dof=obj, uncontrollable_dof=unc, idle_dof=idle, config_dof=cfg,
        ref_object_dof=robj, ref_uncontrollable_dof=runc, ref_idle_dof=ridle,
        reference_singular=ref_sing & converged, converged=converged, dexterity=dexterity,
        n_joints=ca.n_joints[L].sum(1), n_coordinates=valid.sum((1, 2)),
        actuated=act.reshape(B, -1), primitives=prims, ill_conditioned=ill,
        theta=theta, g=g, scale=scale, ranges=est,
    )
