"""Batched SE(3) maths: the screws of :mod:`handsearch.core.screws` over stacked arrays.

Every function takes arrays with any leading batch shape ``(...)``: twists ``(..., 6)``
in ``(ω, v)`` order, displacements ``(..., 4, 4)``.

The small products (3×3, 4×4, matrix--vector) are written out, :func:`mm` and :func:`mv`:
each entry is summed in index order, one rounding per multiplication and per addition,
with no BLAS call.  So their floats are the same on every CPU (a BLAS picks its kernel,
and with it the order and fusion of the sums, per CPU), and the compiled kernels of
:mod:`handsearch.core.kernels` reproduce them bit for bit by doing the same operations.

Examples
--------
>>> import numpy as np
>>> from handsearch.core import screws
>>> xi = np.array([[0, 0, 1, 0, -1, 0], [0, 0, 0, 1, 0, 0]], dtype=float)
>>> g = exp6_batch(0.3 * xi)
>>> bool(np.allclose(g[0], screws.exp6(0.3 * xi[0])))
True
>>> bool(np.allclose(log6_batch(g), 0.3 * xi))
True
"""

from __future__ import annotations

import numpy as np

__all__ = ["adjoint_apply_batch", "adjoint_soa", "exp6_batch", "exp_soa", "g_from_soa", "g_to_soa", "inv_batch",
           "inv_soa", "log6_batch", "log_soa", "mm", "mul_soa", "mv", "to_soa"]


def mm(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A @ B`` for stacked small matrices ``(..., n, k) @ (..., k, p)`` (batch shapes
    broadcast), without BLAS: ``C[i, j] = ((A[i, 0] B[0, j] + A[i, 1] B[1, j]) + …)``.

    >>> A = np.arange(8.0).reshape(2, 2, 2)
    >>> bool(np.array_equal(mm(A, A), A @ A))
    True
    """
    s = A[..., :, 0, None] * B[..., None, 0, :]
    for k in range(1, A.shape[-1]):
        s = s + A[..., :, k, None] * B[..., None, k, :]
    return s


def mv(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``(A @ x[..., None])[..., 0]`` for stacked ``A`` ``(..., n, k)`` and ``x`` ``(..., k)``,
    summed in index order as :func:`mm`, without BLAS."""
    s = A[..., :, 0] * x[..., 0, None]
    for k in range(1, A.shape[-1]):
        s = s + A[..., :, k] * x[..., k, None]
    return s


def _hat(w: np.ndarray) -> np.ndarray:
    W = np.zeros(w.shape[:-1] + (3, 3))
    W[..., 0, 1] = -w[..., 2]
    W[..., 0, 2] = w[..., 1]
    W[..., 1, 0] = w[..., 2]
    W[..., 1, 2] = -w[..., 0]
    W[..., 2, 0] = -w[..., 1]
    W[..., 2, 1] = w[..., 0]
    return W


# ------------------------------------------------------------------ batch-last layout
# A twist is an array (6, N), a displacement a pair (R, p) of arrays (3, 3, N) and (3, N):
# every operation below runs over the batch as one long vector, instead of over many rows
# of length 3 or 4 (numpy's inner loops then do the work: about 20x faster on tiny
# matrices).  The sums are those of mm and mv, in index order.
def _mv3(R: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``R x`` for ``R`` ``(3, 3, N)`` and ``x`` ``(3, N)``."""
    return (R[:, 0] * x[0] + R[:, 1] * x[1]) + R[:, 2] * x[2]


def _hats(w0: np.ndarray, w1: np.ndarray, w2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``hat(ω)`` and ``hat(ω)²`` ``(3, 3, N)``, the square written out (the products of
    ``hat(ω) @ hat(ω)`` in index order, without its zero terms)."""
    z = np.zeros_like(w0)
    W = np.array([[z, -w2, w1], [w2, z, -w0], [-w1, w0, z]])
    q01, q02, q12 = w0 * w1, w0 * w2, w1 * w2
    W2 = np.array([[-(w2 * w2) + -(w1 * w1), q01, q02], [q01, -(w2 * w2) + -(w0 * w0), q12],
                   [q02, q12, -(w1 * w1) + -(w0 * w0)]])
    return W, W2


def exp_soa(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``exp`` of twists ``x`` ``(6, N)``: ``(R, p)``."""
    w0, w1, w2 = x[0], x[1], x[2]
    th = np.sqrt((w0 * w0 + w1 * w1) + w2 * w2)
    small = th < 1e-3
    t = np.where(small, 1.0, th)
    t2 = th * th
    st = np.sin(t)
    a = np.where(small, 1 - t2 / 6 + t2 * t2 / 120, st / t)
    b = np.where(small, 0.5 - t2 / 24 + t2 * t2 / 720, (1 - np.cos(t)) / t**2)
    c = np.where(small, 1 / 6 - t2 / 120 + t2 * t2 / 5040, (t - st) / t**3)
    W, W2 = _hats(w0, w1, w2)
    eye = np.eye(3)[:, :, None]
    R = (eye + a * W) + b * W2
    V = (eye + b * W) + c * W2
    return R, _mv3(V, x[3:])


def mul_soa(A: tuple, B: tuple) -> tuple[np.ndarray, np.ndarray]:
    """The product ``A B`` of displacements ``(R, p)``: ``(R_A R_B, R_A p_B + p_A)``."""
    RA, pA = A
    RB, pB = B
    R = (RA[:, 0, None] * RB[None, 0] + RA[:, 1, None] * RB[None, 1]) + RA[:, 2, None] * RB[None, 2]
    return R, _mv3(RA, pB) + pA


def inv_soa(g: tuple) -> tuple[np.ndarray, np.ndarray]:
    """``g⁻¹ = (Rᵀ, −Rᵀ p)``."""
    R, p = g
    Rt = R.transpose(1, 0, 2)
    return Rt, -_mv3(Rt, p)


def adjoint_soa(g: tuple, x: np.ndarray) -> np.ndarray:
    """``Ad(g) ξ`` of twists ``x`` ``(6, N)``: ``(R ω, R v + p × R ω)``."""
    R, p = g
    w = _mv3(R, x[:3])
    v = _mv3(R, x[3:])
    return np.concatenate([w, v + np.array([p[1] * w[2] - p[2] * w[1], p[2] * w[0] - p[0] * w[2],
                                            p[0] * w[1] - p[1] * w[0]])])


def log_soa(g: tuple) -> np.ndarray:
    """``log`` of displacements ``(R, p)`` (rotations well below a half turn): ``(6, N)``."""
    R, p = g
    vee = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = np.sqrt((vee[0] * vee[0] + vee[1] * vee[1]) + vee[2] * vee[2])
    cth = 0.5 * (((R[0, 0] + R[1, 1]) + R[2, 2]) - 1.0)
    th = np.arctan2(s, cth)
    small = th < 1e-3
    t = np.where(small, 1.0, th)
    t2 = th * th
    f = np.where(small, 1 + t2 / 6 + 7 * t2 * t2 / 360, t / np.where(small, 1.0, np.sin(t)))
    k = np.where(small, 1 / 12 + t2 / 720, (1 - (t / 2) / np.tan(t / 2)) / t**2)
    w0, w1, w2 = f * vee[0], f * vee[1], f * vee[2]
    W, W2 = _hats(w0, w1, w2)
    Ginv = (np.eye(3)[:, :, None] - 0.5 * W) + k * W2
    return np.concatenate([np.array([w0, w1, w2]), _mv3(Ginv, p)])


def to_soa(x: np.ndarray, k: int) -> np.ndarray:
    """Stacked ``(..., k)`` (or ``(..., k, k)`` with ``k`` a tuple) to batch-last ``(k…, N)``."""
    shape = (k,) if isinstance(k, int) else k
    flat = x.reshape((-1,) + shape)
    return np.ascontiguousarray(np.moveaxis(flat, 0, -1))


def g_to_soa(g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stacked displacements ``(..., 4, 4)`` to ``(R, p)``."""
    f = to_soa(g, (4, 4))
    return f[:3, :3], f[:3, 3]


def g_from_soa(g: tuple, shape: tuple) -> np.ndarray:
    """``(R, p)`` to stacked displacements ``shape + (4, 4)``."""
    R, p = g
    out = np.zeros((R.shape[-1], 4, 4))
    out[:, :3, :3] = np.moveaxis(R, -1, 0)
    out[:, :3, 3] = p.T
    out[:, 3, 3] = 1.0
    return out.reshape(tuple(shape) + (4, 4))


# ------------------------------------------------------------------ stacked (batch first)
def exp6_batch(xi: np.ndarray) -> np.ndarray:
    """Stacked ``exp6``: twists ``(..., 6)`` to displacements ``(..., 4, 4)``."""
    return g_from_soa(exp_soa(to_soa(xi, 6)), xi.shape[:-1])


def log6_batch(g: np.ndarray) -> np.ndarray:
    """Stacked ``log6`` for rotations well below a half turn."""
    return log_soa(g_to_soa(g)).T.reshape(g.shape[:-2] + (6,))


def inv_batch(g: np.ndarray) -> np.ndarray:
    return g_from_soa(inv_soa(g_to_soa(g)), g.shape[:-2])


def adjoint_apply_batch(g: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """Stacked ``Ad(g) ξ``."""
    shape = np.broadcast_shapes(g.shape[:-2], xi.shape[:-1])
    g = np.broadcast_to(g, shape + (4, 4))
    xi = np.broadcast_to(xi, shape + (6,))
    return adjoint_soa(g_to_soa(g), to_soa(xi, 6)).T.reshape(shape + (6,))
