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

__all__ = ["Chain", "State", "carry", "chain_of", "start", "step_system"]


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
    return Chain(model, kc, rows, anchor, limited, lower, upper, rotation, joints)


def start(chain: Chain) -> State:
    """The reference configuration: the model's twists, every value 0."""
    tw = np.zeros((chain.m, chain.kc, 6))
    for i, t in enumerate(chain.model.limbs):
        tw[i, : len(t)] = t
    return State(tw, np.zeros(chain.n), 0.0)


def step_system(chain: Chain, twists: np.ndarray, theta: np.ndarray, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Jacobian ``(6m + c, n)`` and residual of ``Π exp(ξ'_j θ_j) = D`` for every limb (and ``C θ = 0``)."""
    m, n = chain.m, chain.n
    C = chain.model.couplings
    th = np.zeros((1, m, chain.kc))
    ok = chain.rows >= 0
    th[0][ok] = theta[chain.rows[ok]]
    J, gl = kernels.limbs(twists[None], th)
    r = np.empty(6 * m + len(C))
    r[: 6 * m] = kernels.residual(gl, D[None])[0]
    A = np.zeros((6 * m + len(C), n))
    for i in range(m):
        sel = chain.rows[i][ok[i]]
        A[6 * i : 6 * i + 6, sel] = J[0, i, : len(sel)].T
    if len(C):
        A[6 * m :] = C
        r[6 * m :] = C @ theta
    return A, r


def newton(chain: Chain, twists: np.ndarray, theta: np.ndarray, D: np.ndarray,
           max_iter: int = 8) -> tuple[np.ndarray, float, int]:
    """Newton's method (minimal-norm steps) on :func:`step_system`: ``θ``, residual, iterations."""
    res = np.inf
    for it in range(max_iter + 1):
        A, r = step_system(chain, twists, theta, D)
        res = float(np.abs(r).max()) if r.size else 0.0
        if res < NEWTON_TOL or it == max_iter or not np.isfinite(res):
            return theta, res, it
        theta = theta - np.linalg.lstsq(A, r, rcond=None)[0]
    return theta, res, max_iter


def carry(chain: Chain, state: State, theta: np.ndarray, t: float) -> State:
    """The state after a step ``θ``: every twist carried to the new pose, values added up.

    A coordinate's new twist is its old one moved by the step of the coordinates before it;
    inside a spherical block, by the step before the block (its axes stay palm-aligned).
    """
    tw = state.twists.copy()
    for i, t_i in enumerate(chain.model.limbs):
        g = np.eye(4)
        gb = g
        a = chain.model.offsets[i]
        for k in range(len(t_i)):
            j = a + k
            if chain.anchor[j] == j:
                gb = g
            if k:
                tw[i, k] = screws.adjoint(gb if chain.anchor[j] != j else g) @ state.twists[i, k]
            g = g @ screws.exp6(state.twists[i, k] * theta[j])
    return State(tw, state.theta + theta, t)


def current_model(chain: Chain, state: State) -> Model:
    """The model re-posed at ``state`` (its twists the current ones): figures at ``θ = 0`` of it
    are the figures at the state."""
    limbs = tuple(state.twists[i, : len(t)].copy() for i, t in enumerate(chain.model.limbs))
    return replace(chain.model, limbs=limbs)
