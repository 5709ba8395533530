"""Batched SE(3) maths: the screws of :mod:`handsearch.core.screws` over stacked arrays.

Every function takes arrays with any leading batch shape ``(...)``: twists ``(..., 6)``
in ``(ω, v)`` order, displacements ``(..., 4, 4)``.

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

__all__ = ["adjoint_apply_batch", "exp6_batch", "inv_batch", "log6_batch"]


def _hat(w: np.ndarray) -> np.ndarray:
    W = np.zeros(w.shape[:-1] + (3, 3))
    W[..., 0, 1] = -w[..., 2]
    W[..., 0, 2] = w[..., 1]
    W[..., 1, 0] = w[..., 2]
    W[..., 1, 2] = -w[..., 0]
    W[..., 2, 0] = -w[..., 1]
    W[..., 2, 1] = w[..., 0]
    return W


def exp6_batch(xi: np.ndarray) -> np.ndarray:
    """Stacked ``exp6``: twists ``(..., 6)`` to displacements ``(..., 4, 4)``."""
    w, v = xi[..., :3], xi[..., 3:]
    th = np.linalg.norm(w, axis=-1)
    small = th < 1e-3
    t = np.where(small, 1.0, th)
    t2 = th * th
    st = np.sin(t)
    a = np.where(small, 1 - t2 / 6 + t2 * t2 / 120, st / t)
    b = np.where(small, 0.5 - t2 / 24 + t2 * t2 / 720, (1 - np.cos(t)) / t**2)
    c = np.where(small, 1 / 6 - t2 / 120 + t2 * t2 / 5040, (t - st) / t**3)
    W = _hat(w)
    W2 = W @ W
    eye = np.eye(3)
    g = np.zeros(xi.shape[:-1] + (4, 4))
    g[..., :3, :3] = eye + a[..., None, None] * W + b[..., None, None] * W2
    V = eye + b[..., None, None] * W + c[..., None, None] * W2
    g[..., :3, 3] = (V @ v[..., None])[..., 0]
    g[..., 3, 3] = 1.0
    return g


def log6_batch(g: np.ndarray) -> np.ndarray:
    """Stacked ``log6`` for rotations well below a half turn."""
    R, p = g[..., :3, :3], g[..., :3, 3]
    vee = 0.5 * np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    s = np.linalg.norm(vee, axis=-1)
    cth = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0)
    th = np.arctan2(s, cth)
    small = th < 1e-3
    t = np.where(small, 1.0, th)
    t2 = th * th
    f = np.where(small, 1 + t2 / 6 + 7 * t2 * t2 / 360, t / np.where(small, 1.0, np.sin(t)))
    w = f[..., None] * vee
    k = np.where(small, 1 / 12 + t2 / 720, (1 - (t / 2) / np.tan(t / 2)) / t**2)
    W = _hat(w)
    Ginv = np.eye(3) - 0.5 * W + k[..., None, None] * (W @ W)
    return np.concatenate([w, (Ginv @ p[..., None])[..., 0]], -1)


def inv_batch(g: np.ndarray) -> np.ndarray:
    out = np.zeros_like(g)
    Rt = np.swapaxes(g[..., :3, :3], -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -(Rt @ g[..., :3, 3:])[..., 0]
    out[..., 3, 3] = 1.0
    return out


def adjoint_apply_batch(g: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """Stacked ``Ad(g) ξ``."""
    R, p = g[..., :3, :3], g[..., :3, 3]
    out = np.empty(np.broadcast_shapes(g.shape[:-2], xi.shape[:-1]) + (6,))
    w = out[..., :3]
    w[...] = (R @ xi[..., :3, None])[..., 0]
    out[..., 3:] = (R @ xi[..., 3:, None])[..., 0]
    # p × w, component by component (the products and differences of np.cross)
    p0, p1, p2, w0, w1, w2 = p[..., 0], p[..., 1], p[..., 2], w[..., 0], w[..., 1], w[..., 2]
    out[..., 3] += p1 * w2 - p2 * w1
    out[..., 4] += p2 * w0 - p0 * w2
    out[..., 5] += p0 * w1 - p1 * w0
    return out
