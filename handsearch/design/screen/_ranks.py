"""Rank decisions of stacked limb Jacobians: the DOF figures, the couplings' ranks, the ill-conditioned guard, and the
dexterity at the reference.
"""

from __future__ import annotations

import numpy as np

from handsearch.core import kernels, linalg
from handsearch.core.tolerances import (
    RANK_TOL,
)

__all__ = ["GRAM_FLOOR", "GUARD", "ROW_TOL"]


def _limbs(tw: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Spatial Jacobians ``(B, m, KC, 6)`` and end displacements ``(B, m, 4, 4)``."""
    return kernels.limbs(tw, theta)


def _closure(J: np.ndarray) -> np.ndarray:
    return kernels.closure_matrix(J)


def _intersection(J: np.ndarray, rJ: np.ndarray, extra: np.ndarray | None = None, r_extra=0) -> np.ndarray:
    """``dim ∩ᵢ span Jᵢ`` (and ``∩ span extra`` when given), from ranks ``rJ`` (B, m)."""
    tot = rJ.sum(1)
    if extra is not None:
        tot = tot + r_extra
    return tot - _coupling_rank(J, extra)


def _coupling_rank(J: np.ndarray, extra: np.ndarray | None = None, guard: float | None = None):
    """``ρ`` of the coupling (:func:`handsearch.core.kernels.coupling`) of the limbs' column
    blocks (and ``extra``); 0 for one block.  With ``guard``: ``(ρ, near)``
    (:func:`handsearch.core.linalg.batch_rank`)."""
    if J.shape[1] + (extra is not None) == 1:
        r = np.zeros(len(J), np.int64)
        return r if guard is None else (r, np.zeros(len(J), bool))
    return linalg.coupling_rank(J, extra, guard)


def _dims(J, valid, locked, rC=None, guard=None):
    """(config, object, idle, uncontrollable) DOF, the limb ranks, the locked Jacobians and
    their ranks, from stacked Jacobians.  With ``guard`` also ``near``: the rows where one of
    these rank decisions (limbs, their coupling, both with the actuated columns locked) lies
    within ``guard`` of its tolerance.  ``rC``: what :func:`_coupling_rank` of ``J`` (with
    the same ``guard``) gives, when already known."""

    def pair(x):  # (ranks, near) with or without a guard
        return x if guard is not None else (x, np.zeros(x.shape, bool))

    rJ, nJ = pair(linalg.batch_rank(np.swapaxes(J, -1, -2), guard))
    cJ, nC = pair(_coupling_rank(J, guard=guard) if rC is None else rC)
    obj = rJ.sum(1) - cJ
    n = valid.sum((1, 2))
    idle = n - rJ.sum(1)
    F = J * (~locked)[..., None]
    rF, nF = pair(linalg.batch_rank(np.swapaxes(F, -1, -2), guard))
    cF, nCF = pair(_coupling_rank(F, guard=guard))
    out = (idle + obj, obj, idle, rF.sum(1) - cF, rJ, F, rF)
    return out if guard is None else (out, nJ.any(1) | nC | nF.any(1) | nCF)


def _unc(J, locked):
    F = J * (~locked)[..., None]
    rF = linalg.batch_rank(np.swapaxes(F, -1, -2))
    return _intersection(F, rF)


GUARD = 1e3  #: a figure within this factor of its tolerance is ill-conditioned


ROW_TOL = 1e-7  #: zero tolerance of rows of orthonormal bases (norms ≤ 1)


def _ambiguous(x: np.ndarray, tol) -> np.ndarray:
    """Values within ``GUARD`` of their tolerance ``tol`` (either side)."""
    return (x > tol / GUARD) & (x < tol * GUARD)


#: the Gram matrix's eigenvalues give the singular values to ``ε·σ_max² / σ`` (absolute):
#: where the smallest kept one, or one near the rank tolerance, is below this share of
#: ``σ_max`` the rows take the SVD (about 1e-9 relative error above it, far below 6 digits)
GRAM_FLOOR = 1e-3


def _dexterity(J0: np.ndarray) -> np.ndarray:
    """``σ_min⁺ / σ_max`` of the closure matrix ``A`` at the reference (0 where it is zero).

    From the eigenvalues of ``A Aᵀ`` (a symmetric eigensolver: half the SVD's time), the SVD
    where those lose the digits the table shows (:data:`GRAM_FLOOR`)."""
    A = _closure(J0)
    lam = np.linalg.eigvalsh(A @ np.swapaxes(A, 1, 2))[:, ::-1]
    s0 = np.sqrt(np.maximum(lam, 0.0))
    out, unsure = _dex_from(s0)
    floor = GRAM_FLOOR * np.maximum(s0[:, :1], 1e-300)
    unsure |= ((s0 > 0) & (s0 < floor)).any(-1)  # a small singular value: live or not, its digits are lost
    if unsure.any():
        out[unsure] = _dex_from(np.linalg.svd(A[unsure], compute_uv=False))[0]
    return out


def _dex_from(s0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Dexterity from singular values ``s0`` ``(B, k)`` (descending), and the rows without one."""
    tol0 = RANK_TOL * np.maximum(1.0, s0[:, :1])
    live = s0 > tol0
    smin = np.where(live, s0, np.inf).min(-1)
    out = np.where(live.any(-1), np.where(np.isfinite(smin), smin, 0.0) / np.maximum(s0[:, 0], 1e-300), 0.0)
    return out, ~live.any(-1)
