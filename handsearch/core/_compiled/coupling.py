"""Coupling matrices of limb Jacobians (one at a time or the stack), and point-set diameters."""

import numpy as np

from handsearch.core._compiled.jit import jit


@jit
def _coupling_work(J, extra, has_extra):  # one matrix of coupling()
    m, kc = J.shape[1], J.shape[2]
    nb = m + 1 if has_extra else m
    return np.empty((6 * (nb - 1), m * kc + (extra.shape[2] if has_extra else 0)))


@jit
def _coupling_row(J, extra, has_extra, b, Mb):
    """Row ``b`` of :func:`coupling` into ``Mb``."""
    m, kc = J.shape[1], J.shape[2]
    ke = extra.shape[2]
    for r in range(Mb.shape[0]):
        for c in range(Mb.shape[1]):
            Mb[r, c] = 0.0
    for i in range(1, Mb.shape[0] // 6 + 1):
        o = 6 * (i - 1)
        for q in range(6):
            for j in range(kc):
                Mb[o + q, j] = J[b, 0, j, q]
            if i < m:
                for j in range(kc):
                    Mb[o + q, i * kc + j] = -J[b, i, j, q]
            else:
                for j in range(ke):
                    Mb[o + q, m * kc + j] = -extra[b, q, j]


@jit
def coupling(J, extra, has_extra):
    """``kernels.coupling_numpy`` of ``J`` ``(B, m, KC, 6)`` and, with ``has_extra``,
    ``extra`` ``(B, 6, k)``."""
    B = J.shape[0]
    Mb = _coupling_work(J, extra, has_extra)
    M = np.empty((B, Mb.shape[0], Mb.shape[1]))
    for b in range(B):
        _coupling_row(J, extra, has_extra, b, M[b])
    return M


@jit
def max_distance(P):
    """``kernels.max_distance_numpy``: each squared difference summed (x² + y²) + z², as
    numpy's reduction; NaN wins the maximum, as there."""
    B, p = P.shape[0], P.shape[1]
    out = np.empty(B)
    for b in range(B):
        big = -np.inf
        for i in range(p):
            for j in range(p):
                dx = P[b, i, 0] - P[b, j, 0]
                dy = P[b, i, 1] - P[b, j, 1]
                dz = P[b, i, 2] - P[b, j, 2]
                d = np.sqrt((dx * dx + dy * dy) + dz * dz)
                if np.isnan(d) or np.isnan(big):
                    big = np.nan
                else:
                    big = max(big, d)
        out[b] = big
    return out
