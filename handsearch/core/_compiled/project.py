"""The screen's Newton projection, fused into three compiled stages per iteration.

``kernels.project`` runs screen._project's loop as three compiled stages per iteration,
between which numpy evaluates the transcendental functions (sin, cos, power, arctan2,
tan: its vectorised versions round otherwise than the C library).  Every other operation
is the one the numpy path performs, in its order.
"""

import numpy as np

from handsearch.core._compiled.fk import _limb_row, _log6_row, _rel_row, _work, exp6, mm4
from handsearch.core._compiled.jit import inline, jit
from handsearch.core._compiled.newton import _newton_one, _newton_work


@inline
def norm3(a, b, c):  # numpy.linalg.norm of a 3-vector: (a² + b²) + c², then √
    return np.sqrt((a * a + b * b) + c * c)


@inline
def _clamp(th):  # where(th < 1e-3, 1, th): the argument numpy's sin/cos/power get
    return 1.0 if th < 1e-3 else th


@jit
def project_angles(tw, theta, rows, dx, TH, T):
    """``θ[rows] += dx[:, :n]`` (when ``dx`` has rows), then ``|ω|`` of every joint's
    exponential twist ``tw θ`` (``TH[:, :n]``) and of ``dx``'s rotation (``TH[:, n]``), and
    the arguments ``T`` numpy's functions get for them."""
    m, kc = tw.shape[1], tw.shape[2]
    n = m * kc
    step = dx.shape[0] > 0
    for i in range(rows.shape[0]):
        b = rows[i]
        if step:
            for j in range(n):
                theta[b, j] = theta[b, j] + dx[i, j]
        for l in range(m):
            for j in range(kc):
                x = theta[b, l * kc + j]
                v = norm3(tw[b, l, j, 0] * x, tw[b, l, j, 1] * x, tw[b, l, j, 2] * x)
                TH[i, l * kc + j] = v
                T[i, l * kc + j] = _clamp(v)
        v = norm3(dx[i, n], dx[i, n + 1], dx[i, n + 2]) if step else 0.0
        TH[i, n] = v
        T[i, n] = _clamp(v)


@jit
def project_limbs(tw, theta, g, rows, dx, TH, S, C, P3, J, P, vee, VN, cth, do_limbs):
    """``g[rows] = exp(dx[:, n:]) g[rows]`` (when ``dx`` has rows); then, with ``do_limbs``,
    the limbs at ``θ[rows]`` (``J``) and the start of the residual's logarithm (``P``,
    ``vee`` and its norm ``VN``, ``cth``).  ``S, C, P3``: sin, cos and cube of ``T``."""
    m, kc = tw.shape[1], tw.shape[2]
    n = m * kc
    step = dx.shape[0] > 0
    G, G2, E, W, W2, V = _work()
    xi = np.empty((m, kc, 6))
    gl = np.empty((m, 4, 4))
    for i in range(rows.shape[0]):
        b = rows[i]
        if step:
            exp6(dx[i, n:], TH[i, n], S[i, n], C[i, n], P3[i, n], E, W, W2, V)
            mm4(E, g[b], G2)
            for r in range(4):
                for c in range(4):
                    g[b, r, c] = G2[r, c]
        if not do_limbs:
            continue
        for l in range(m):
            for j in range(kc):
                x = theta[b, l * kc + j]
                for q in range(6):
                    xi[l, j, q] = tw[b, l, j, q] * x
        _limb_row(tw[b], xi, TH[i], S[i], C[i], P3[i], J[i], gl, G, G2, E, W, W2, V)
        _rel_row(gl, g[b], P[i], vee[i], cth[i], G)
        for l in range(m):
            VN[i, l] = norm3(vee[i, l, 0], vee[i, l, 1], vee[i, l, 2])


@jit
def project_step(rows, J, P, vee, TH2, SN, TN, res, Jl, fresh, tol, rcond, dx, out_rows):
    """The residuals ``log(gᵢ g⁻¹)`` of ``rows`` (``TH2 = arctan2(VN, cth)``, ``SN, TN``: sin
    of its clamp and tan of half that), their largest entries into ``res``; the rows below
    ``tol`` keep their limbs (``Jl``, ``fresh``), the others get Newton steps ``dx``.
    Returns how many rows step (their numbers in ``out_rows``)."""
    m = J.shape[1]
    r = np.empty(6 * m)
    W = np.empty((3, 3))
    W2 = np.empty((3, 3))
    w = _newton_work(m)
    cnt = 0
    for i in range(rows.shape[0]):
        b = rows[i]
        _log6_row(P[i], vee[i], TH2[i], SN[i], TN[i], r, W, W2)
        big = 0.0  # numpy's abs(r).max(): NaN wins
        for q in range(6 * m):
            a = abs(r[q])
            if np.isnan(a):
                big = a
                break
            big = max(big, a)
        res[b] = big
        if not (big >= tol):
            for q in range(J.shape[1]):
                for j in range(J.shape[2]):
                    for c in range(6):
                        Jl[b, q, j, c] = J[i, q, j, c]
            fresh[b] = True
            continue
        _newton_one(J[i], r, rcond, w, dx[cnt])
        out_rows[cnt] = b
        cnt += 1
    return cnt
