"""First-order primitives: each target primitive's tangent in every limb's twist span, and clear of the uncontrollable
twists.
"""

from __future__ import annotations

import numpy as np

from handsearch.core import linalg
from handsearch.design.screen._arrays import ChoiceArrays
from handsearch.design.screen._ranks import _intersection


def _first_order_primitives(ca: ChoiceArrays, scale, J0, rJ0, F, rF, keys=None) -> np.ndarray:
    """``(B, n_primitives)``: each primitive's tangent lies in every limb's twist span at the
    reference, and meets the uncontrollable twists ``F`` only in 0 (first order).

    ``keys`` ``(B, m)`` (optional): rows with the same key of a limb have the same reference
    Jacobian of that limb and the same scale (choice numbers of one scale), so its tangent
    test is factorised once per key.  The overlap with ``F`` is computed only where the
    tangent test passed (elsewhere the verdict is no).  Both give the same matrices to the
    same factorizations as testing every row.
    """
    B, m = J0.shape[:2]
    npr = len(ca.prim_basis)
    prims = np.zeros((B, npr), bool)
    if npr:
        kp = 6
        P = np.zeros((npr, kp, 6))
        rP = np.zeros(npr, np.int64)
        for k, b in enumerate(ca.prim_basis):
            P[k, : len(b)] = b
            rP[k] = linalg.batch_rank(b[None])[0] if len(b) else 0
        Ps = np.broadcast_to(P, (B, npr, kp, 6)).copy()
        Ps[..., 3:] /= scale[:, None, None, None]
        # tangent of P inside every limb's twist span at the reference
        # (limb by limb, only the pairs still in: a failed limb decides the pair)
        tangent = np.broadcast_to(rP > 0, (B, npr)).copy()
        if keys is not None:
            scales, scale_no = np.unique(scale, return_inverse=True)
        for i in range(m):
            bi, ki = np.nonzero(tangent)
            if not len(bi):
                break
            if keys is None:
                rep, inv = np.arange(len(bi)), np.arange(len(bi))
            else:
                # one integer per (key, scale, primitive): a 1-D unique, not a row-wise one
                code = (keys[bi, i] * (len(scales) + 1) + scale_no[bi]) * npr + ki
                _, rep, inv = np.unique(code, return_index=True, return_inverse=True)
            br, kr = bi[rep], ki[rep]
            stacked = np.concatenate([Ps[br, kr], J0[br, i]], 1)
            tangent[bi, ki] = (linalg.batch_rank(stacked) == rJ0[br, i])[inv]
        # dim(P ∩ uncontrollable twists) at the generic configuration, where it decides
        bi, ki = np.nonzero(tangent)
        if len(bi):
            ext = np.swapaxes(Ps[bi, ki], -1, -2)
            ov = _intersection(F[bi], rF[bi], ext, rP[ki])
            prims[bi, ki] = ov == 0

    return prims
