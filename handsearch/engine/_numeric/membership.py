"""Finite membership: can the object reach a displacement (inverse kinematics of every limb)."""

from __future__ import annotations

import numpy as np

from handsearch.core import batched, kernels, screws
from handsearch.core.tolerances import FINITE_TOL
from handsearch.engine._numeric.model import Model, build, limb_jacobian
from handsearch.model.spec import HandSpec


def _levenberg_marquardt(f, theta: np.ndarray, max_iter: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Minimise ``|r(θ)|²`` from ``θ``; ``f(θ) -> (J, r)``.  Returns ``θ`` and its residual vector."""
    k = len(theta)
    lam = 1e-6
    J, r = f(theta)
    cost = float(r @ r)
    for _ in range(max_iter):
        if cost < 1e-28:
            break
        H = J.T @ J
        gvec = J.T @ r
        dtheta = -np.linalg.solve(H + lam * (np.eye(k) + np.diag(np.diag(H))), gvec)
        J2, r2 = f(theta + dtheta)
        c2 = float(r2 @ r2)
        if c2 < cost:
            theta, J, r, cost = theta + dtheta, J2, r2, c2
            lam = max(lam / 10, 1e-12)
            if np.linalg.norm(dtheta) < 1e-15:
                break
        else:
            lam *= 10
            if lam > 1e8:
                break
    return theta, r


def solve_limb(
    twists: np.ndarray, g: np.ndarray, theta0=None, max_iter: int = 200
) -> tuple[np.ndarray, float]:
    """Local inverse kinematics ``Π exp(ξ_j θ_j) = g`` by Levenberg–Marquardt.

    Returns the parameters found and the residual ``|log(F(θ) g⁻¹)|`` (scaled units).
    """
    k = len(twists)
    theta = np.zeros(k) if theta0 is None else np.array(theta0, dtype=float)
    ginv = screws.inv(g)
    if k == 0:
        return theta, float(np.linalg.norm(screws.log6(ginv)))

    def f(th):
        J, gi = limb_jacobian(twists, th)
        return J, screws.log6(gi @ ginv)

    theta, r = _levenberg_marquardt(f, theta, max_iter)
    return theta, float(np.linalg.norm(r))


def solve_coupled(model: Model, g: np.ndarray, max_iter: int = 200) -> tuple[np.ndarray, float]:
    """Inverse kinematics of every limb at once, with the linkage couplings ``C θ = 0``.

    The limbs share the coupled joints' motion, so they cannot be solved one by one.
    Returns ``θ`` and the largest residual: a limb's ``|log(F_i(θ_i) g⁻¹)|`` or ``|C θ|``.
    """
    ginv = screws.inv(g)
    m = len(model.limbs)
    C = model.couplings

    def f(th):
        J = np.zeros((6 * m + len(C), model.n))
        r = np.zeros(6 * m + len(C))
        for i, tw in enumerate(model.limbs):
            a, b = model.offsets[i], model.offsets[i + 1]
            Ji, gi = limb_jacobian(tw, th[a:b])
            J[6 * i : 6 * i + 6, a:b] = Ji
            r[6 * i : 6 * i + 6] = screws.log6(gi @ ginv)
        J[6 * m :] = C
        r[6 * m :] = C @ th
        return J, r

    theta, r = _levenberg_marquardt(f, np.zeros(model.n), max_iter)
    parts = [r[6 * i : 6 * i + 6] for i in range(m)] + [r[6 * m :]]
    return theta, max(float(np.linalg.norm(p)) for p in parts)


def _limb_jacobians(tw: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`limb_jacobian` over rows: twists ``(R, k, 6)``, values ``(R, k)``."""
    J, g = kernels.limbs(tw[:, None], theta[:, None])  # the screen's kernels (one limb each)
    return np.swapaxes(J[:, 0], 1, 2), g[:, 0]


def solve_limbs(twists: np.ndarray, G: np.ndarray, max_iter: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """:func:`solve_limb` for many problems at once, one Levenberg–Marquardt per row.

    ``twists`` ``(R, k, 6)`` (limbs padded with zero twists: a zero column only adds a
    decoupled, damped coordinate that stays 0) and targets ``G`` ``(R, 4, 4)``, every
    row solved from ``θ = 0`` with its own damping and stopping rules, as the scalar
    solver.  Returns ``θ`` ``(R, k)`` and the residuals ``(R,)`` (scaled units).

    Examples
    --------
    >>> from handsearch.engine.numeric import fk
    >>> tw = np.array([[[0, 0, 1, 0, 0, 0], [0, 0, 1, 0, -1, 0]]], dtype=float)
    >>> G = fk(tw[0], [0.2, 0.1])[None]
    >>> theta, res = solve_limbs(tw, G)
    >>> bool(res[0] < 1e-12), np.round(theta, 6).tolist()
    (True, [[0.2, 0.1]])
    """
    tw = np.asarray(twists, dtype=float)
    G = np.asarray(G, dtype=float)
    R, k, _ = tw.shape
    theta = np.zeros((R, k))
    Ginv = batched.inv_batch(G)
    if k == 0 or R == 0:
        return theta, np.linalg.norm(batched.log6_batch(Ginv), axis=-1) if R else np.zeros(0)
    lam = np.full(R, 1e-6)
    J, gi = _limb_jacobians(tw, theta)
    r = kernels.residual(gi[:, None], G)
    cost = (r * r).sum(-1)
    active = np.ones(R, bool)
    eye = np.eye(k)
    for _ in range(max_iter):
        active &= cost >= 1e-28
        idx = np.flatnonzero(active)
        if not len(idx):
            break
        Ja = J[idx]
        Jt = np.swapaxes(Ja, 1, 2)
        H = Jt @ Ja
        gvec = (Jt @ r[idx][..., None])[..., 0]
        diag = np.einsum("rkk->rk", H)
        M = H + lam[idx, None, None] * (eye + diag[:, :, None] * eye)
        dtheta = -np.linalg.solve(M, gvec[..., None])[..., 0]
        th2 = theta[idx] + dtheta
        J2, gi2 = _limb_jacobians(tw[idx], th2)
        r2 = kernels.residual(gi2[:, None], G[idx])
        c2 = (r2 * r2).sum(-1)
        better = c2 < cost[idx]
        b = idx[better]
        theta[b], J[b], r[b], cost[b] = th2[better], J2[better], r2[better], c2[better]
        lam[b] = np.maximum(lam[b] / 10, 1e-12)
        active[idx[better & (np.linalg.norm(dtheta, axis=1) < 1e-15)]] = False
        w = idx[~better]
        lam[w] *= 10
        active[w[lam[w] > 1e8]] = False
    return theta, np.sqrt(cost)


def member_residual(model: Model, g: np.ndarray):
    """Largest limb residual of reaching object displacement ``g`` (scaled units).

    ``g`` ``(4, 4)`` gives a float (scalar solver); a stack ``(N, 4, 4)`` gives the ``(N,)``
    residuals, every limb and displacement solved in one batch (:func:`solve_limbs`).
    Limbs tied by linkage couplings are solved all at once (:func:`solve_coupled`).
    """
    g = np.asarray(g, dtype=float)
    if len(model.couplings):  # linkage couplings tie the limbs: solved together
        if g.ndim == 2:
            return solve_coupled(model, g)[1]
        return np.array([solve_coupled(model, x)[1] for x in g])
    if g.ndim == 2:
        return max(solve_limb(tw, g)[1] for tw in model.limbs)
    N, m = len(g), len(model.limbs)
    if m == 0 or N == 0:
        return np.zeros(N)
    k = max(len(tw) for tw in model.limbs)
    tw = np.zeros((m, k, 6))
    for i, t in enumerate(model.limbs):
        tw[i, : len(t)] = t
    _, res = solve_limbs(np.repeat(tw, N, axis=0), np.tile(g, (m, 1, 1)))
    return res.reshape(m, N).max(0)


def to_scaled_displacement(model: Model, g) -> np.ndarray:
    out = np.array(g, dtype=float)
    out[:3, 3] = out[:3, 3] / model.scale
    return out


def contains(hand: HandSpec, g, tol: float = FINITE_TOL) -> tuple[bool, float]:
    """Finite membership: can the object reach displacement ``g`` (4x4, palm units)?

    A local test near the reference (every limb solved from its reference pose).
    """
    model = build(hand)
    res = member_residual(model, to_scaled_displacement(model, g))
    return res < tol, res
