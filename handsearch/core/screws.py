"""Screw maths: small pure functions over numpy arrays, ``(ω, v)`` ordering.

Conventions (Lynch & Park, *Modern Robotics*): a twist is a 6-vector
``ξ = (ω, v)`` in the palm (spatial) frame; a rotation about the line through
point ``q`` with unit direction ``ω`` has ``v = -ω × q = q × ω``; a translation
along unit ``u`` is ``(0, u)``; a screw of pitch ``h`` adds ``h ω`` to ``v``.
Displacements are 4x4 homogeneous matrices acting on points as ``g @ [p, 1]``.

Examples
--------
>>> import numpy as np
>>> xi = rotation_twist([0, 0, 1], [1, 0, 0])
>>> g = exp6(xi * np.pi)
>>> np.round(g[:3, 3], 12)   # rotating the origin half a turn about the line x=1
array([2., 0., 0.])
>>> np.allclose(log6(g), xi * np.pi)
True
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "act",
    "adjoint",
    "bracket",
    "exp6",
    "hat3",
    "inv",
    "log6",
    "point_velocity",
    "rotation_twist",
    "screw_twist",
    "translation_twist",
]


_I3 = np.eye(3)
_I3.flags.writeable = False


def hat3(w) -> np.ndarray:
    """Skew matrix ``[w]`` with ``[w] p = w × p``."""
    x, y, z = np.asarray(w, dtype=float)[:3].tolist()  # Python floats: a faster build, the same values
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _unit(u) -> np.ndarray:
    u = np.asarray(u, dtype=float)
    n = np.linalg.norm(u)
    if not np.isfinite(n) or n == 0.0:
        raise ValueError(f"direction must be a non-zero finite 3-vector, got {u.tolist()}")
    return u / n


def rotation_twist(axis, point) -> np.ndarray:
    """Unit twist of a rotation about the line through ``point`` along ``axis``."""
    w = _unit(axis)
    q = np.asarray(point, dtype=float)
    return np.concatenate([w, np.cross(q, w)])


def translation_twist(axis) -> np.ndarray:
    """Unit twist of a translation along ``axis``."""
    return np.concatenate([np.zeros(3), _unit(axis)])


def screw_twist(axis, point, pitch: float) -> np.ndarray:
    """Twist of a screw motion of ``pitch`` (length per radian) about a line."""
    xi = rotation_twist(axis, point)
    xi[3:] += float(pitch) * xi[:3]
    return xi


def exp6(xi) -> np.ndarray:
    """Matrix exponential of a twist (any magnitude): the displacement ``e^[ξ]``."""
    xi = np.asarray(xi, dtype=float)
    w, v = xi[:3], xi[3:]
    th = np.sqrt(w.dot(w))  # np.linalg.norm's own expression for a vector, without its checks
    g = np.zeros((4, 4))
    g[3, 3] = 1.0
    W = hat3(w)
    if th < 1e-12:
        g[:3, :3] = _I3 + W
        g[:3, 3] = v + 0.5 * W @ v
        return g
    a = np.sin(th) / th
    b = (1.0 - np.cos(th)) / th**2
    c = (th - np.sin(th)) / th**3
    W2 = W @ W
    g[:3, :3] = _I3 + a * W + b * W2
    g[:3, 3] = (_I3 + b * W + c * W2) @ v
    return g


def log6(g) -> np.ndarray:
    """Twist ``ξ`` with ``exp6(ξ) = g`` (rotation angle in ``[0, π)``)."""
    g = np.asarray(g, dtype=float)
    R, p = g[:3, :3], g[:3, 3]
    cos = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    th = np.arccos(cos)
    if th < 1e-9:
        wv = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
        W = hat3(wv)
        return np.concatenate([wv, (np.eye(3) - 0.5 * W) @ p])
    if np.pi - th < 1e-6:
        # near a half turn: take the axis from the symmetric part
        B = (R + np.eye(3)) / 2.0
        k = int(np.argmax(np.diag(B)))
        w = B[:, k] / np.sqrt(max(B[k, k], 1e-300))
        w = _unit(w) * th
    else:
        w = th / (2.0 * np.sin(th)) * np.array(
            [R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]
        )
    W = hat3(w)
    Ginv = np.eye(3) - 0.5 * W + (1.0 / th**2) * (1.0 - (th / 2.0) / np.tan(th / 2.0)) * (W @ W)
    return np.concatenate([w, Ginv @ p])


def inv(g) -> np.ndarray:
    """Inverse of a rigid displacement."""
    g = np.asarray(g, dtype=float)
    out = np.eye(4)
    out[:3, :3] = g[:3, :3].T
    out[:3, 3] = -g[:3, :3].T @ g[:3, 3]
    return out


def adjoint(g) -> np.ndarray:
    """6x6 adjoint ``Ad_g`` mapping twists: ``Ad_g ξ`` is ``g ξ g⁻¹`` in ``(ω, v)`` form."""
    g = np.asarray(g, dtype=float)
    R, p = g[:3, :3], g[:3, 3]
    A = np.zeros((6, 6))
    A[:3, :3] = R
    A[3:, 3:] = R
    A[3:, :3] = hat3(p) @ R
    return A


def bracket(a, b) -> np.ndarray:
    """Lie bracket of two twists, ``[a, b] = (ωa × ωb, ωa × vb − ωb × va)``."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return np.concatenate(
        [np.cross(a[:3], b[:3]), np.cross(a[:3], b[3:]) - np.cross(b[:3], a[3:])]
    )


def act(g, p) -> np.ndarray:
    """Image ``g(p)`` of a point (or an ``(n, 3)`` array of points)."""
    g = np.asarray(g, dtype=float)
    p = np.asarray(p, dtype=float)
    return p @ g[:3, :3].T + g[:3, 3]


def point_velocity(xi, p) -> np.ndarray:
    """Velocity ``ω × p + v`` of a point moved by the spatial twist ``ξ``."""
    xi = np.asarray(xi, dtype=float)
    return np.cross(xi[:3], np.asarray(p, dtype=float)) + xi[3:]
