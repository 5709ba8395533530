"""Compiled kernels of the screen's forward kinematics, with the numpy path they reproduce.

The batched screen spends much of its time in numpy calls on tiny arrays: the exponentials
of joint twists, their products along each limb, the limb Jacobians and the closure
residual.  :func:`limbs`, :func:`residual` and :func:`exp6_left` compute them in one
compiled loop per batch (numba) -- **the same floats as the numpy path, bit for bit**: the
compiled code performs numpy's operations in numpy's order, including the order in which
this machine's BLAS sums the 3×3 and 4×4 products (a fused multiply-add chain; for a
matrix--vector product it depends on the matrix's memory layout).  So a table screened
with the kernels is byte-identical to one screened without them.

That order is a property of the BLAS build, not of numpy, so it is *checked, not
assumed*: on first use, :func:`compiled` runs both paths on a seeded random batch and
uses the kernels only if every float agrees; otherwise (another BLAS, a CPU without FMA,
numba missing, or ``HANDSEARCH_KERNELS=numpy`` in the environment) the numpy path runs,
and :func:`status` says why.  The tests compare the two paths on real screens.

Examples
--------
>>> import numpy as np
>>> tw = np.zeros((2, 1, 2, 6)); tw[..., 2] = 1.0; tw[..., 1, 3] = 1.0
>>> theta = np.array([[[0.3, 0.1]], [[-0.2, 0.05]]])
>>> J, gl = limbs(tw, theta)
>>> J0, gl0 = limbs_numpy(tw, theta)
>>> bool((J == J0).all() and (gl == gl0).all())
True
>>> status() in ("compiled", "numpy: HANDSEARCH_KERNELS=numpy") or status().startswith("numpy")
True
"""

from __future__ import annotations

import logging
import os

import numpy as np

from handsearch.core.batched import adjoint_apply_batch, exp6_batch, inv_batch, log6_batch

__all__ = ["compiled", "exp6_left", "limbs", "limbs_numpy", "ranks", "residual", "residual_numpy", "status"]

log = logging.getLogger(__name__)


# ----------------------------------------------------------------------------- numpy path
def limbs_numpy(tw: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Spatial Jacobians ``(B, m, KC, 6)`` and end displacements ``(B, m, 4, 4)`` of limbs
    with twists ``tw`` ``(B, m, KC, 6)`` at coordinates ``theta`` ``(B, m, KC)``."""
    B, m, kc, _ = tw.shape
    E = exp6_batch(tw * theta[..., None])
    G = np.empty((B, m, kc, 4, 4))  # G[..., j]: the displacement before coordinate j
    G[:, :, 0] = np.eye(4)
    for j in range(kc - 1):
        np.matmul(G[:, :, j], E[:, :, j], out=G[:, :, j + 1])
    return adjoint_apply_batch(G, tw), G[:, :, kc - 1] @ E[:, :, kc - 1]


def residual_numpy(gl: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``log(gᵢ g⁻¹)`` of every limb end ``gl`` ``(B, m, 4, 4)`` against the object's ``g``
    ``(B, 4, 4)``, as ``(B, 6m)``."""
    B, m = gl.shape[:2]
    return log6_batch(gl @ inv_batch(g)[:, None]).reshape(B, 6 * m)


def exp6_left_numpy(xi: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``exp(ξ) g`` for twists ``xi`` ``(B, 6)`` and displacements ``g`` ``(B, 4, 4)``."""
    return exp6_batch(xi) @ g


# ----------------------------------------------------------------------------- compiled path
_KERNELS = None  # (limbs, residual, exp6_left) once built
_STATUS: str | None = None


def _build():
    """The numba kernels ``(limbs, (rel, log6), exp6_left)`` (compiled on first import)."""
    from handsearch.core import _compiled as c

    return c.limbs, (c.rel, c.log6), c.exp6_left, c.qr_ranks


def _exp_terms(xi: np.ndarray):
    """``|ω|`` of twists ``xi`` and its sine, cosine and cube, by numpy's own functions (its
    vectorised ``sin``/``power`` may round otherwise than the C library the kernels call)."""
    th = np.linalg.norm(xi[..., :3], axis=-1)
    t = np.where(th < 1e-3, 1.0, th)
    return th, np.sin(t), np.cos(t), t**3


def _limbs_compiled(k, tw, theta):
    xi = tw * theta[..., None]
    return k(tw, xi, *_exp_terms(xi))


def _residual_compiled(k, gl, g):
    rel, log6 = k
    P, vee, cth = rel(gl, g)
    th = np.arctan2(np.linalg.norm(vee, axis=-1), cth)
    t = np.where(th < 1e-3, 1.0, th)
    return log6(P, vee, th, np.sin(t), np.tan(t / 2))


def _exp6_left_compiled(k, xi, g):
    return k(xi, *_exp_terms(xi), g)


def _probe(kernels) -> bool:
    """Both paths on a seeded random batch (angles from 1e-5 to 2 rad, every branch)."""
    k_limbs, k_residual, k_exp6_left, _ = kernels
    rng = np.random.default_rng(20261215)
    tw = rng.standard_normal((64, 3, 5, 6))
    tw[:, :, 1, :3] = 0.0  # a prismatic column
    theta = rng.standard_normal((64, 3, 5)) * np.logspace(-5, 0.3, 64)[:, None, None]
    J, gl = _limbs_compiled(k_limbs, tw, theta)
    J0, gl0 = limbs_numpy(tw, theta)
    g = exp6_batch(rng.standard_normal((64, 6)) * np.logspace(-5, 0, 64)[:, None])
    xi = rng.standard_normal((64, 6)) * np.logspace(-6, 0.2, 64)[:, None]
    return bool(np.array_equal(J, J0) and np.array_equal(gl, gl0)
                and np.array_equal(_residual_compiled(k_residual, gl, g), residual_numpy(gl, g))
                and np.array_equal(_exp6_left_compiled(k_exp6_left, xi, g), exp6_left_numpy(xi, g)))


def compiled():
    """The compiled kernels ``(limbs, residual, exp6_left)``, or ``None`` where they would not
    give numpy's floats bit for bit (see :func:`status`)."""
    global _KERNELS, _STATUS
    if _STATUS is None:
        if os.environ.get("HANDSEARCH_KERNELS", "").lower() == "numpy":
            _STATUS = "numpy: HANDSEARCH_KERNELS=numpy"
        else:
            try:
                from numba.core.errors import NumbaError
            except ImportError as e:
                _STATUS = f"numpy: numba is not installed ({e})"
            else:
                try:
                    k = _build()
                    if _probe(k):
                        _KERNELS, _STATUS = k, "compiled"
                    else:
                        _STATUS = "numpy: this machine's BLAS sums small products in another order"
                except (NumbaError, RuntimeError, OSError) as e:  # cannot compile here
                    _STATUS = f"numpy: the kernels do not compile here ({type(e).__name__}: {e})"
        if _KERNELS is None:
            log.info("screen kernels: %s", _STATUS)
    return _KERNELS


def status() -> str:
    """``"compiled"``, or ``"numpy: <why>"``."""
    compiled()
    return _STATUS


def _c(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def limbs(tw: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`limbs_numpy`, compiled where that gives the same floats."""
    k = compiled()
    if k is None or tw.shape[2] == 0:
        return limbs_numpy(tw, theta)
    return _limbs_compiled(k[0], _c(tw), _c(theta))


def residual(gl: np.ndarray, g: np.ndarray) -> np.ndarray:
    """:func:`residual_numpy`, compiled where that gives the same floats."""
    k = compiled()
    if k is None:
        return residual_numpy(gl, g)
    return _residual_compiled(k[1], _c(gl), _c(g))


def exp6_left(xi: np.ndarray, g: np.ndarray) -> np.ndarray:
    """:func:`exp6_left_numpy`, compiled where that gives the same floats."""
    k = compiled()
    if k is None:
        return exp6_left_numpy(xi, g)
    return _exp6_left_compiled(k[2], _c(xi), _c(g))


def ranks(M: np.ndarray, rank_tol: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Ranks of stacked matrices ``M`` ``(B, r, c)`` by pivoted QR, and where each is *sure*
    to equal the SVD rule's (singular values above ``rank_tol · max(1, σ₁)``): bounds on
    the singular values from the factorization decide it, with room for rounding; the
    caller takes the SVD for the rest.  ``None`` without the compiled kernels."""
    k = compiled()
    if k is None:
        return None
    M = _c(M).reshape((-1,) + M.shape[-2:])
    out = np.empty(len(M), np.int64)
    sure = np.empty(len(M), np.bool_)
    k[3](M, rank_tol, out, sure)
    return out, sure
