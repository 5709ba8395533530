"""The closure equations ``F_i(θ_i) = g`` of a model, and Newton's projection onto them."""

from __future__ import annotations

import numpy as np

from handsearch.core import kernels, screws
from handsearch.core.tolerances import NEWTON_TOL
from handsearch.engine._numeric.model import Config, Model
from handsearch.errors import NumericError


def closure_matrix(model: Model, cfg: Config) -> tuple[np.ndarray, np.ndarray]:
    """Jacobian ``A`` (6m × (n+6)) of the closure equations and their residual ``r``.

    Columns: θ, then the object's spatial twist δ.  Row block i: ``J_i dθ_i − δ``; then
    the linkage couplings' rows ``C dθ`` (residual ``C θ``: the couplings are linear).
    """
    m = len(model.limbs)
    C = model.couplings
    A = np.zeros((6 * m + len(C), model.n + 6))
    r = np.zeros(6 * m + len(C))
    if len(C):
        A[6 * m :, : model.n] = C
        r[6 * m :] = C @ cfg.theta
    if not m:
        return A, r
    # every limb at once, padded with zero twists (the screen's kernels: compiled where
    # numba runs, the same floats in numpy elsewhere; limb_jacobian is the one-limb reference)
    kc = max(max(len(tw) for tw in model.limbs), 1)
    tw = np.zeros((1, m, kc, 6))
    th = np.zeros((1, m, kc))
    for i, t in enumerate(model.limbs):
        a, b = model.offsets[i], model.offsets[i + 1]
        tw[0, i, : len(t)] = t
        th[0, i, : len(t)] = cfg.theta[a:b]
    J, gl = kernels.limbs(tw, th)
    r[: 6 * m] = kernels.residual(gl, np.asarray(cfg.g, dtype=float)[None])[0]
    for i, t in enumerate(model.limbs):
        a, b = model.offsets[i], model.offsets[i + 1]
        A[6 * i : 6 * i + 6, a:b] = J[0, i, : len(t)].T
        A[6 * i : 6 * i + 6, model.n :] = -np.eye(6)
    return A, r


def advance(model: Model, cfg: Config, dx: np.ndarray) -> Config:
    """The configuration moved by ``dx`` (joint steps, then the object's twist, scaled units)."""
    theta = cfg.theta + dx[: model.n]
    g = screws.exp6(dx[model.n :]) @ cfg.g
    return Config(theta, g)


def project(model: Model, cfg: Config, max_iter: int = 60) -> Config:
    """Newton projection onto the closure manifold (minimal-norm corrections)."""
    for _ in range(max_iter):
        A, r = closure_matrix(model, cfg)
        res = float(np.abs(r).max()) if r.size else 0.0
        if res < NEWTON_TOL:
            return Config(cfg.theta, cfg.g, res)
        dx = -np.linalg.lstsq(A, r, rcond=None)[0]
        cfg = advance(model, cfg, dx)
    A, r = closure_matrix(model, cfg)
    res = float(np.abs(r).max()) if r.size else 0.0
    if res < 1e3 * NEWTON_TOL:
        return Config(cfg.theta, cfg.g, res)
    raise NumericError(f"{model.hand.source}: Newton did not reach the closure manifold (residual {res:.2e})")


def reference_config(model: Model) -> Config:
    return Config(np.zeros(model.n), np.eye(4), 0.0)
