"""The closed chain as a path follower sees it: limbs re-anchored at the current pose.

A configuration on the path is kept as the limbs' *current* unit twists (scaled units) and
the joint values reached so far.  A step asks every limb for the same small object
displacement ``D = exp(h·ξ)`` from where it is, ``Π exp(ξ'_j θ_j) = D``, solved from
``θ = 0``; the twists are then carried by the step (:func:`carry`).  One-DOF coordinates
add up exactly (``exp(ξ'θ)`` of a re-anchored twist is the same joint turning further),
and the three rotations of a spherical pair (a point contact, an S joint) are taken about
the palm-aligned axes through its current centre at every step, so they never lock up
the way three Euler-like revolutes do at 90°.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from handsearch.core import kernels, screws
from handsearch.core.tolerances import NEWTON_TOL
from handsearch.engine._numeric.model import Model
from handsearch.model.pairs import Move

__all__ = ["Chain", "State", "carry", "chain_of", "closure_error", "jacobian", "min_norm", "newton", "start",
           "step_system"]


@dataclass(frozen=True, slots=True, eq=False)
class Chain:
    """What the path follower needs of a model, built once per hand."""

    model: Model
    kc: int  #: the longest limb's coordinate count (twists padded to it)
    rows: np.ndarray  #: per padded (limb, slot): its index in θ, or -1
    #: per θ coordinate: the first coordinate of its spherical block (itself outside blocks)
    anchor: np.ndarray
    limited: np.ndarray  #: indices in θ of limited joint coordinates
    lower: np.ndarray  #: their bounds (scaled units: radians, lengths / L)
    upper: np.ndarray
    rotation: np.ndarray  #: per θ coordinate: True where it turns (a witness in degrees)
    joints: tuple[int, ...] = field(default=())  #: indices in θ of joint coordinates
    #: where each limb Jacobian entry goes in the step system: (limb, slot) of the padded
    #: twists, and the row and column of ``A``
    scatter: tuple[np.ndarray, ...] = field(default=())
    blocks: tuple[tuple[int, int], ...] = field(default=())  #: (limb, slot) where a spherical block starts

    @property
    def n(self) -> int:
        return self.model.n

    @property
    def m(self) -> int:
        return len(self.model.limbs)


@dataclass(frozen=True, slots=True, eq=False)
class State:
    """A configuration on the path: current twists ``(m, kc, 6)`` and values reached ``θ``."""

    twists: np.ndarray
    theta: np.ndarray
    t: float = 0.0
    held: tuple[int, ...] = ()  #: coordinates held where they are (joints at a limit)


def _blocks(kinds) -> list[bool]:
    """Per coordinate of a limb: does a spherical block (three rotations about x, y, z) start here."""
    out: list[bool] = []
    for kind in kinds:
        ms = kind.motions
        for k in range(len(ms)):
            trio = ms[k : k + 3]
            out.append(len(trio) == 3 and all(m.move is Move.ROTATION for m in trio)
                       and [m.axis for m in trio] == ["x", "y", "z"])
    return out


def chain_of(model: Model) -> Chain:
    """The path follower's view of ``model`` (``build(hand)``, nothing locked; limits in scaled units)."""
    hand = model.hand
    m = len(model.limbs)
    kc = max([len(t) for t in model.limbs] + [1])
    rows = -np.ones((m, kc), dtype=int)
    anchor = np.arange(model.n)
    names = model.names
    lim: dict[str, tuple[float, float]] = {}
    turns: dict[str, bool] = {}
    for j in hand.joints:
        for c, mo, jl in zip(j.coordinates, j.kind.motions, j.coordinate_limits()):
            turns[c] = mo.move is not Move.TRANSLATION
            if jl is not None:
                f = 1.0 if turns[c] else model.scale
                lim[c] = (float(jl[0]) / f, float(jl[1]) / f)
    for i, f in enumerate(hand.fingers):
        a = model.offsets[i]
        starts = _blocks([j.kind for j in f.joints] + [f.contact.kind])
        for k in range(model.offsets[i + 1] - a):
            rows[i, k] = a + k
            if starts[k]:
                anchor[a + k + 1] = anchor[a + k + 2] = a + k
    limited = np.array([k for k, c in enumerate(names) if c in lim], dtype=int)
    lower = np.array([lim[names[k]][0] for k in limited])
    upper = np.array([lim[names[k]][1] for k in limited])
    rotation = np.array([turns.get(c, True) for c in names], dtype=bool)
    joints = tuple(int(k) for k in np.flatnonzero(model.is_joint))
    blocks = tuple((i, k) for i in range(m) for k in range(kc)
                   if rows[i, k] >= 0 and anchor[rows[i, k]] == rows[i, k] and k + 1 < kc
                   and rows[i, k + 1] >= 0 and anchor[rows[i, k + 1]] == rows[i, k])
    li, sl = np.nonzero(rows >= 0)
    li6, sl6, comp = np.repeat(li, 6), np.repeat(sl, 6), np.tile(np.arange(6), len(li))
    scatter = (li6, sl6, comp, 6 * li6 + comp, rows[li6, sl6])
    return Chain(model, kc, rows, anchor, limited, lower, upper, rotation, joints, scatter, blocks)


def start(chain: Chain) -> State:
    """The reference configuration: the model's twists, every value 0."""
    tw = np.zeros((chain.m, chain.kc, 6))
    for i, t in enumerate(chain.model.limbs):
        tw[i, : len(t)] = t
    return State(tw, np.zeros(chain.n), 0.0)


def jacobian(chain: Chain, J: np.ndarray) -> np.ndarray:
    """The step system's Jacobian ``(6m + c, n)`` from the limbs' Jacobians ``J`` ``(m, kc, 6)``
    (rows: each limb's six closure equations, then the couplings ``C``)."""
    C = chain.model.couplings
    A = np.zeros((6 * chain.m + len(C), chain.n))
    li, sl, comp, row, col = chain.scatter
    A[row, col] = J[li, sl, comp]
    if len(C):
        A[6 * chain.m :] = C
    return A


def closure_error(gl: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Each limb's error ``E = F_i D⁻¹`` as a twist ``(vee((R − Rᵀ)/2), p)`` of ``E = (R, p)``,
    stacked ``(6m,)``: ``log(E)`` to first order, so Newton on it converges as on ``log``,
    and 0 exactly where ``F_i = D`` (a few array operations instead of a logarithm a limb)."""
    Dinv = np.eye(4)
    Dinv[:3, :3] = D[:3, :3].T
    Dinv[:3, 3] = -D[:3, :3].T @ D[:3, 3]
    E = gl @ Dinv
    out = np.empty((len(gl), 6))
    out[:, 0] = 0.5 * (E[:, 2, 1] - E[:, 1, 2])
    out[:, 1] = 0.5 * (E[:, 0, 2] - E[:, 2, 0])
    out[:, 2] = 0.5 * (E[:, 1, 0] - E[:, 0, 1])
    out[:, 3:] = E[:, :3, 3]
    return out.reshape(-1)


def step_system(chain: Chain, twists: np.ndarray, theta: np.ndarray, D: np.ndarray,
                held: tuple[int, ...] = ()) -> tuple[np.ndarray, np.ndarray]:
    """Jacobian ``(6m + c + h, n)`` and residual of ``Π exp(ξ'_j θ_j) = D`` for every limb (and
    ``C θ = 0``, and ``θ_j = 0`` for the ``held`` coordinates)."""
    A, r, _ = _system(chain, twists, theta, D, held)
    return A, r


def _system(chain: Chain, twists: np.ndarray, theta: np.ndarray, D: np.ndarray, held: tuple[int, ...] = ()):
    m = chain.m
    C = chain.model.couplings
    th = np.zeros((1, m, chain.kc))
    ok = chain.rows >= 0
    th[0][ok] = theta[chain.rows[ok]]
    J, gl = kernels.limbs(twists[None], th)
    r = np.empty(6 * m + len(C))
    r[: 6 * m] = closure_error(gl[0], D)
    A = jacobian(chain, J[0])
    if len(C):
        r[6 * m :] = C @ theta
    if held:
        H = np.zeros((len(held), chain.n))
        H[np.arange(len(held)), list(held)] = 1.0
        A = np.vstack([A, H])
        r = np.concatenate([r, theta[list(held)]])
    return A, r, J[0]


def newton(chain: Chain, twists: np.ndarray, theta: np.ndarray, D: np.ndarray, max_iter: int = 8,
           give_up: bool = True, held: tuple[int, ...] = ()) -> tuple[np.ndarray, float, int, np.ndarray]:
    """Newton's method (minimal-norm steps) on :func:`step_system`: ``θ``, residual, iterations
    and the limbs' Jacobians at ``θ``.  ``give_up``: stop once the residual stays above
    ``1e-9`` after four iterations (Newton from a good predictor is quadratic by then)."""
    res = prev = np.inf
    J = np.zeros((chain.m, chain.kc, 6))
    for it in range(max_iter + 1):
        A, r, J = _system(chain, twists, theta, D, held)
        res = float(np.abs(r).max()) if r.size else 0.0
        stuck = it >= 3 and res > 0.5 * prev  # no longer converging (not even linearly)
        if res < NEWTON_TOL or it == max_iter or not np.isfinite(res) or stuck or (give_up and it >= 4 and res > 1e-9):
            return theta, res, it, J
        prev = res
        theta = theta - min_norm(A, r)
    return theta, res, max_iter, J


def min_norm(A: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The (nearly) minimal-norm solution of ``A x = r``: ``Aᵀ (A Aᵀ + εI)⁻¹ r`` with ``ε``
    a ``1e-14`` share of the largest diagonal entry (dependent equations, as overconstrained
    hands have, add nothing)."""
    G = A @ A.T
    d = G.diagonal()
    G.flat[:: len(G) + 1] += 1e-14 * max(float(d.max()) if d.size else 0.0, 1e-300)
    return A.T @ np.linalg.solve(G, r)


def carry(chain: Chain, state: State, theta: np.ndarray, t: float, J: np.ndarray) -> State:
    """The state after a step ``θ``: every twist carried to the new pose, values added up.

    ``J`` are the limbs' Jacobians at ``θ``: a coordinate's new twist is its old one moved by
    the step of the coordinates before it (its column of ``J``).  The axes of a spherical
    block are then made orthonormal again about their common centre (the block turns about
    its own axes within a step), so they never fall dependent.
    """
    tw = np.array(J)
    for b in chain.blocks:
        i, k = b
        w = tw[i, k : k + 3, :3]
        v = tw[i, k : k + 3, 3:]
        # the centre c on every (unit) axis, v = c × ω: least squares Σ (I − ωωᵀ) c = Σ ω × v
        c = np.linalg.solve(3 * np.eye(3) - w.T @ w, np.cross(w, v).sum(0))
        e1 = w[0] / np.linalg.norm(w[0])
        e2 = w[1] - (w[1] @ e1) * e1
        e2 /= np.linalg.norm(e2)
        E = np.array([e1, e2, screws.hat3(e1) @ e2])
        tw[i, k : k + 3, :3] = E
        tw[i, k : k + 3, 3:] = E @ screws.hat3(c).T  # rows c × e
    return State(tw, state.theta + theta, t, state.held)


def current_model(chain: Chain, state: State) -> Model:
    """The model re-posed at ``state`` (its twists the current ones): figures at ``θ = 0`` of it
    are the figures at the state."""
    limbs = tuple(state.twists[i, : len(t)].copy() for i, t in enumerate(chain.model.limbs))
    return replace(chain.model, limbs=limbs)
