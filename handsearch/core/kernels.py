"""Compiled kernels of the screen's forward kinematics, with the numpy path they reproduce.

The batched screen spends much of its time in numpy calls on tiny arrays: the exponentials
of joint twists, their products along each limb, the limb Jacobians and the closure
residual.  :func:`limbs`, :func:`residual` and :func:`exp6_left` compute them in one
compiled loop per batch (numba) -- **the same floats as the numpy path, bit for bit, on
every CPU**: the numpy path writes its small products out (:func:`handsearch.core.batched.mm`,
:func:`~handsearch.core.batched.mv`: every sum in index order, one rounding per operation,
no BLAS, whose kernels sum in an order of their own that depends on the CPU), and the
compiled code performs the same operations in the same order.  So a table screened with
the kernels is byte-identical to one screened without them.

:func:`project` runs the screen's whole Newton projection (forward kinematics, residual,
:func:`newton_step`, the update) as three compiled stages per iteration, between which
numpy evaluates sin, cos, power, arctan2 and tan on the stage's whole batch: numpy's
vectorised versions round otherwise than the C library the compiled code would call.
:func:`coupling` and the ranks and kernels of couplings (:func:`coupling_ranks`,
:func:`coupling_kernel_projection`) build one matrix at a time instead of the stack.  The
linear algebra of :func:`newton_step`, :func:`row_basis` and :func:`kernel_projection` is
written twice, compiled and numpy, with every sum in index order and no BLAS.

The agreement is *checked, not assumed*: on first use, :func:`compiled` runs both paths
on a seeded random batch and uses the kernels only if every float agrees; otherwise (a
compiler that fused or reordered operations, numba missing or failing to compile, or
``HANDSEARCH_KERNELS=numpy`` in the environment) the numpy path runs, :func:`status`
says why, and :func:`fallback_notice` gives the one line the commands print.  The tests
compare the two paths on real screens, under several BLAS kernels.

This module decides the path and dispatches; the numpy path lives in
:mod:`handsearch.core._kernels_numpy` (its functions are this module's ``*_numpy``), the
numba kernels in :mod:`handsearch.core._compiled`, built and fed between their stages by
:mod:`handsearch.core._kernels_compiled`.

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

from handsearch.core._kernels_compiled import (
    _build,
    _exp6_left_compiled,
    _limbs_compiled,
    _project_compiled,
    _residual_compiled,
)
from handsearch.core._kernels_numpy import (
    STEP_RCOND,
    closure_matrix,
    coupling_numpy,
    exp6_left_numpy,
    kernel_projection_numpy,
    limbs_numpy,
    max_distance_numpy,
    newton_step_numpy,
    pivot_greedy_numpy,
    project_numpy,
    residual_numpy,
    row_basis_numpy,
)
from handsearch.core.batched import exp6_batch

__all__ = [
    "STEP_RCOND",
    "closure_matrix",
    "compiled",
    "coupling",
    "coupling_kernel_projection",
    "coupling_numpy",
    "coupling_ranks",
    "exp6_left",
    "fallback_notice",
    "kernel_projection",
    "kernel_projection_numpy",
    "limbs",
    "limbs_numpy",
    "max_distance",
    "max_distance_numpy",
    "newton_step",
    "newton_step_numpy",
    "path",
    "pivot_greedy",
    "pivot_greedy_numpy",
    "project",
    "project_numpy",
    "ranks",
    "residual",
    "residual_numpy",
    "row_basis",
    "row_basis_numpy",
    "status",
]

log = logging.getLogger(__name__)


# ------------------------------------------------------------------------- which path runs
_KERNELS = None  # (limbs, residual, exp6_left) once built
_STATUS: str | None = None


def _probe(kernels) -> bool:
    """Both paths on a seeded random batch (angles from 1e-5 to 2 rad, every branch), for
    every kernel the screen calls (the others compile on first use; the tests compare them)."""
    k = kernels
    rng = np.random.default_rng(20261215)
    tw = rng.standard_normal((64, 3, 5, 6))
    tw[:, :, 1, :3] = 0.0  # a prismatic column
    theta = rng.standard_normal((64, 3, 5)) * np.logspace(-5, 0.3, 64)[:, None, None]
    J, gl = _limbs_compiled(k.limbs, tw, theta)
    J0, gl0 = limbs_numpy(tw, theta)
    g = exp6_batch(rng.standard_normal((64, 6)) * np.logspace(-5, 0, 64)[:, None])
    xi = rng.standard_normal((64, 6)) * np.logspace(-6, 0.2, 64)[:, None]
    Js = J0[:, :2].copy()
    Js[::5, 1] = Js[::5, 0]  # dependent closure equations
    return bool(np.array_equal(J, J0) and np.array_equal(gl, gl0)
                and all(np.array_equal(x, y) for x, y in zip(k.row_basis(Js[:, 0].copy(), 1e-7),
                                                             row_basis_numpy(Js[:, 0], 1e-7)))
                and np.array_equal(_exp6_left_compiled(k.exp6_left, xi, g), exp6_left_numpy(xi, g))
                and _probe_fused(k, rng, tw, Js))


def _probe_fused(k, rng, tw, Js) -> bool:
    """The fused kernels (projection, the ranks and kernels of couplings, distances)
    against the numpy path on the probe's batch."""
    theta = rng.standard_normal((64, 15)) * 0.2
    g = exp6_batch(rng.standard_normal((64, 6)) * 0.05)
    same = all(np.array_equal(a, b) for a, b in zip(_project_compiled(k.project, tw, theta, g, 12, 1e-12),
                                                      project_numpy(tw, theta, g, 12, 1e-12)))
    ext = rng.standard_normal((64, 6, 2))
    M, Me = coupling_numpy(Js), coupling_numpy(Js, ext)
    r, s, c = np.empty(64, np.int64), np.empty(64, np.bool_), np.empty(64, np.bool_)
    r2, s2, c2 = np.empty(64, np.int64), np.empty(64, np.bool_), np.empty(64, np.bool_)
    k.qr_ranks(Me, 1e-7, 1e3, r, s, c)
    k.coupling_qr_ranks(Js, ext, True, 1e-7, 1e3, r2, s2, c2)
    z = rng.standard_normal((64, Js.shape[1] * Js.shape[2]))
    P = rng.standard_normal((64, 7, 3))
    return bool(same and np.array_equal(r, r2) and np.array_equal(s, s2) and np.array_equal(c, c2)
                and np.array_equal(k.coupling_kernel_projection(Js, z, 1e-7), kernel_projection_numpy(M, z, 1e-7))
                and np.array_equal(k.max_distance(P), max_distance_numpy(P)))


def compiled():
    """The compiled kernels (a :class:`~handsearch.core._kernels_compiled._Kernels`), or
    ``None`` where they would not give numpy's floats bit for bit (see :func:`status`)."""
    global _KERNELS, _STATUS
    if _STATUS is None:
        if os.environ.get("HANDSEARCH_KERNELS", "").lower() == "numpy":
            _STATUS = "numpy: HANDSEARCH_KERNELS=numpy"
        else:
            try:
                from numba.core.errors import NumbaError
            except ImportError as e:
                _STATUS = (f"numpy: numba is not installed ({e}); it is a dependency of handsearch: "
                           "pip install 'numba>=0.60' (or reinstall handsearch) for the compiled screen")
            else:
                try:
                    k = _build()
                    if _probe(k):
                        _KERNELS, _STATUS = k, "compiled"
                    else:
                        _STATUS = ("numpy: the compiled kernels disagree with the numpy path on this machine "
                                   "(a bug: please report it)")
                except (NumbaError, RuntimeError, OSError) as e:  # cannot compile here
                    _STATUS = f"numpy: the kernels do not compile here ({type(e).__name__}: {e})"
        if _KERNELS is None:
            log.info("screen kernels: %s", _STATUS)
    return _KERNELS


def status() -> str:
    """``"compiled"``, or ``"numpy: <why>"``."""
    compiled()
    return _STATUS


def path() -> str:
    """``"compiled"`` or ``"numpy"``: the path the screen runs here (recorded in checkpoints,
    studies and manifests)."""
    return "compiled" if compiled() is not None else "numpy"


#: how much slower the numpy path screens than the compiled kernels, as ``handsearch bench``
#: measured it (two_finger, README's speed table); said by :func:`fallback_notice`
NUMPY_SLOWDOWN = "about 6x"


def fallback_notice() -> str | None:
    """The one line ``enumerate``, ``search`` and ``bench`` print when the numpy path runs
    (``None`` when the compiled kernels run): which path, why, the expected slowdown."""
    if compiled() is not None:
        return None
    why = _STATUS.partition(": ")[2]
    fix = ("unset HANDSEARCH_KERNELS to use them" if "HANDSEARCH_KERNELS" in why
           else "pip install numba to use them" if "not installed" in why else "the tables are the same")
    return (f"handsearch: screen kernels: the numpy path runs ({why}); screening is {NUMPY_SLOWDOWN} slower "
            f"than with the compiled kernels ({fix})")


def _c(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def limbs(tw: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`limbs_numpy`, compiled where that gives the same floats."""
    k = compiled()
    if k is None or tw.shape[2] == 0:
        return limbs_numpy(tw, theta)
    return _limbs_compiled(k.limbs, _c(tw), _c(theta))


def residual(gl: np.ndarray, g: np.ndarray) -> np.ndarray:
    """:func:`residual_numpy`, compiled where that gives the same floats."""
    k = compiled()
    if k is None:
        return residual_numpy(gl, g)
    return _residual_compiled(k.residual, _c(gl), _c(g))


def exp6_left(xi: np.ndarray, g: np.ndarray) -> np.ndarray:
    """:func:`exp6_left_numpy`, compiled where that gives the same floats."""
    k = compiled()
    if k is None:
        return exp6_left_numpy(xi, g)
    return _exp6_left_compiled(k.exp6_left, _c(xi), _c(g))


def ranks(M: np.ndarray, rank_tol: float, guard: float = 1e3):
    """Ranks of stacked matrices ``M`` ``(B, r, c)`` by pivoted QR, where each is *sure* to
    equal the SVD rule's (singular values above ``rank_tol · max(1, σ₁)``), and where it is
    *clear* (every singular value more than ``guard`` times away from the tolerance): bounds
    on the singular values from the factorization decide both, with room for rounding; the
    caller takes the SVD for the rest.  ``None`` without the compiled kernels."""
    k = compiled()
    if k is None:
        return None
    M = _c(M).reshape((-1,) + M.shape[-2:])
    out = np.empty(len(M), np.int64)
    sure = np.empty(len(M), np.bool_)
    clear = np.empty(len(M), np.bool_)
    k.qr_ranks(M, rank_tol, guard, out, sure, clear)
    return out, sure, clear


def newton_step(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """:func:`newton_step_numpy`, compiled where available (the same floats)."""
    k = compiled()
    if k is None:
        return newton_step_numpy(J, r)
    return k.newton_step(_c(J), _c(r), STEP_RCOND)


def kernel_projection(M: np.ndarray, z: np.ndarray, rank_tol: float) -> np.ndarray:
    """:func:`kernel_projection_numpy`, compiled where available (the same floats)."""
    k = compiled()
    if k is None:
        return kernel_projection_numpy(M, z, rank_tol)
    return k.kernel_projection(_c(M), _c(z), rank_tol)


def row_basis(M: np.ndarray, rank_tol: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`row_basis_numpy`, compiled where available (the same floats)."""
    k = compiled()
    if k is None:
        return row_basis_numpy(M, rank_tol)
    return k.row_basis(_c(M), rank_tol)


def project(tw: np.ndarray, theta: np.ndarray, g: np.ndarray, iters: int, tol: float):
    """Batched Newton projection onto the closure manifold of limbs with twists ``tw``
    ``(B, m, KC, 6)`` from coordinates ``theta`` ``(B, m·KC)`` and object displacements
    ``g`` ``(B, 4, 4)``: at most ``iters`` steps of :func:`newton_step`.  Returns ``θ``,
    ``g``, the residuals (largest entry of the last ``log(gᵢ g⁻¹)`` evaluated), the limb
    Jacobians at the returned ``θ`` and the rows where they are that (``fresh``: rows that
    stopped iterating; a row still stepping after the last iteration is not).

    A row whose residual is below ``tol`` takes no step, so its residual cannot change: only
    the rows still iterating are recomputed (every operation is row by row, so the figures
    are those of recomputing the whole batch).  Compiled where available (the same floats
    as :func:`project_numpy`).
    """
    k = compiled()
    if k is None or tw.shape[2] == 0:
        return project_numpy(tw, theta, g, iters, tol)
    return _project_compiled(k.project, _c(tw), theta, g, iters, tol)


def coupling(J: np.ndarray, extra: np.ndarray | None = None) -> np.ndarray:
    """:func:`coupling_numpy`, compiled where available (the same floats: copies and negations)."""
    k = compiled()
    if k is None:
        return coupling_numpy(J, extra)
    return k.coupling(_c(J), *_extra(J, extra))


def _extra(J: np.ndarray, extra: np.ndarray | None):
    return (_c(extra), True) if extra is not None else (np.zeros((len(J), 6, 0)), False)


def coupling_ranks(J: np.ndarray, extra: np.ndarray | None, rank_tol: float, guard: float = 1e3):
    """:func:`ranks` of :func:`coupling` ``(J, extra)``, each matrix built in turn; ``None``
    without the compiled kernels."""
    k = compiled()
    if k is None:
        return None
    out = np.empty(len(J), np.int64)
    sure = np.empty(len(J), np.bool_)
    clear = np.empty(len(J), np.bool_)
    k.coupling_qr_ranks(_c(J), *_extra(J, extra), rank_tol, guard, out, sure, clear)
    return out, sure, clear


def coupling_kernel_projection(J: np.ndarray, z: np.ndarray, rank_tol: float) -> np.ndarray:
    """:func:`kernel_projection` of :func:`coupling` ``(J)`` (compiled: each matrix built in turn)."""
    k = compiled()
    if k is None:
        return kernel_projection_numpy(coupling_numpy(J), z, rank_tol)
    return k.coupling_kernel_projection(_c(J), _c(z), rank_tol)


def max_distance(P: np.ndarray) -> np.ndarray:
    """:func:`max_distance_numpy`, compiled where available (the same floats)."""
    k = compiled()
    if k is None or P.shape[1] == 0:
        return max_distance_numpy(P)
    return k.max_distance(_c(P))


def pivot_greedy(piv, rb, b, a, idle, free, limb, target, ill, row_tol: float, guard: float):
    """:func:`pivot_greedy_numpy`, compiled where available (the same decisions and floats)."""
    k = compiled()
    if k is None or not len(piv):
        return pivot_greedy_numpy(piv, rb, b, a, idle, free, limb, target, ill, row_tol, guard)
    f = np.empty(len(piv), np.int64)
    mask = np.empty((len(piv), a.shape[1]), np.bool_)
    k.pivot_greedy(np.ascontiguousarray(piv, dtype=np.int64), np.ascontiguousarray(rb, dtype=np.int64), _c(b), _c(a),
                   np.ascontiguousarray(idle), np.ascontiguousarray(free), np.ascontiguousarray(limb, dtype=np.int64),
                   np.ascontiguousarray(target, dtype=np.int64), ill, row_tol, guard, f, mask)
    return f, mask
