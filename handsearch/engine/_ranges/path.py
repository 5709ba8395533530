"""Following one object motion ``exp(t·ξ)`` along the closure manifold, in one sense, to its end.

Predictor–corrector continuation on the re-anchored chain (:mod:`.chain`): each step asks
every limb for the displacement ``exp(±h·ξ)`` from where it is; the predictor is the
minimal-norm solution of the linearised closure (plus, optionally, a null-space motion
away from the joint limits), the corrector Newton's method with minimal-norm steps.  A
step is accepted when Newton converges quickly, its correction is small beside the
predictor (so the path stays on one branch) and no joint turns more than
:data:`MAX_JOINT_STEP`; it then grows.  A step that fails, crosses a limit or loses control
is halved, and from then on the path advances by bisection: the end is located to
``tol`` (0.1° or 0.01 % of the length scale).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handsearch.core import linalg, screws
from handsearch.core.tolerances import RANK_TOL
from handsearch.engine._numeric.figures import Figures, figures_at
from handsearch.engine._numeric.model import Config
from handsearch.engine._ranges.chain import Chain, State, carry, current_model, newton, start, step_system

__all__ = ["MAX_JOINT_STEP", "Baseline", "Stop", "baseline", "conditioning", "figures_of", "follow"]

MAX_JOINT_STEP = 0.15  #: largest change of one coordinate in one step (radians, lengths / L)
CORRECTOR_RATIO = 0.25  #: Newton's correction may be at most this share of the predictor
FIRST_STEP = 0.02  #: first step (radians or lengths / L)
MAX_STEP = 0.1  #: largest step
GROW = 1.6  #: growth of the step after a quick success
DIP = 0.1  #: a local minimum of the conditioning below this is examined for a singular crossing


@dataclass(frozen=True, slots=True)
class Stop:
    """Why a path ended: ``reason`` and, for a limit, the coordinate (index in θ) and bound."""

    reason: str
    coordinate: int | None = None
    bound: str | None = None


@dataclass(frozen=True, slots=True)
class Baseline:
    """The generic dimensions along the path (the smallest met near the reference) and the
    generic ranks of the limbs' Jacobians and of the closure Jacobian (the largest)."""

    config_dof: int
    object_dof: int
    uncontrollable_dof: int
    ranks: tuple[int, ...] = ()  #: per limb, then the closure Jacobian's


def _jacobians(chain: Chain, state: State) -> list[np.ndarray]:
    """Each limb's Jacobian at ``state`` (its current twists, as columns), then the closure
    Jacobian over ``(θ, δ)``."""
    out = [state.twists[i, : len(t)].T for i, t in enumerate(chain.model.limbs)]
    A, _ = step_system(chain, state.twists, np.zeros(chain.n), np.eye(4))
    obj = np.zeros((A.shape[0], 6))
    for i in range(chain.m):
        obj[6 * i : 6 * i + 6] = -np.eye(6)
    out.append(np.hstack([A, obj]))
    return out


def _ranks(chain: Chain, state: State) -> tuple[int, ...]:
    out = []
    for J in _jacobians(chain, state):
        sv = np.linalg.svd(J, compute_uv=False) if J.size else np.zeros(0)
        out.append(int(np.sum(sv > RANK_TOL * max(1.0, sv[0] if sv.size else 0.0))))
    return tuple(out)


def baseline(chain: Chain, states) -> Baseline:
    """The generic figures over a few states near the reference (dimensions: the smallest;
    ranks: the largest)."""
    figs = [figures_of(chain, s) for s in states]
    ranks = np.max([_ranks(chain, s) for s in states], axis=0)
    return Baseline(min(f.config_dof for f in figs), min(f.object_dof for f in figs),
                    min(f.uncontrollable_dof for f in figs), tuple(int(r) for r in ranks))


def conditioning(chain: Chain, state: State, base: Baseline) -> float:
    """The smallest relative singular value ``σ_r / σ_1`` at the generic rank ``r`` of each
    limb's Jacobian and of the closure Jacobian: 0 where one loses rank (a finger straight
    or folded, limbs whose twists fall dependent)."""
    worst = 1.0
    for J, r in zip(_jacobians(chain, state), base.ranks):
        if r == 0 or not J.size:
            continue
        sv = np.linalg.svd(J, compute_uv=False)
        worst = min(worst, float(sv[r - 1] / max(sv[0], 1e-300)) if r <= len(sv) else 0.0)
    return worst


def figures_of(chain: Chain, state: State) -> Figures:
    """Figures (dimensions, object and uncontrollable twists) at a state of the path."""
    model = current_model(chain, state)
    return figures_at(model, Config(np.zeros(chain.n), np.eye(4)))


def control_stop(chain: Chain, state: State, xi: np.ndarray, base: Baseline) -> Stop | None:
    """``singular`` where the chain's rank changes, ``uncontrollable`` where the motion left
    with the actuators locked grows beyond ``base`` or comes to contain ``ξ`` (palm units)."""
    f = figures_of(chain, state)
    if f.config_dof > base.config_dof or f.object_dof > base.object_dof:
        return Stop("singular")
    if f.uncontrollable_dof > base.uncontrollable_dof:
        return Stop("uncontrollable")
    if f.uncontrollable_dof and linalg.overlap_dim(xi[None], f.uncontrollable_twists, chain.model.scale):
        return Stop("uncontrollable")
    return None


def _null_bias(chain: Chain, state: State, A: np.ndarray, dtheta: np.ndarray, gain: float) -> np.ndarray:
    """A null-space motion of the linearised closure away from the joint limits, of size
    ``gain·|dθ|`` (zero without limits or without a null space)."""
    if not len(chain.limited) or gain <= 0:
        return np.zeros(chain.n)
    mid = (chain.lower + chain.upper) / 2
    half = np.maximum((chain.upper - chain.lower) / 2, 1e-9)
    grad = np.zeros(chain.n)
    grad[chain.limited] = (state.theta[chain.limited] - mid) / half**2
    K = linalg.kernel(A)
    if not K.shape[1]:
        return np.zeros(chain.n)
    z = -K @ (K.T @ grad)
    nz = np.linalg.norm(z)
    if nz < 1e-14:
        return np.zeros(chain.n)
    return z * (gain * np.linalg.norm(dtheta) / nz)


def trial(chain: Chain, state: State, twist: np.ndarray, h: float, gain: float = 0.0) -> tuple[np.ndarray | None, int]:
    """The step ``θ`` taking the object ``h`` along ``twist`` (scaled) from ``state``, or None."""
    D = screws.exp6(h * twist)
    zero = np.zeros(chain.n)
    A, r = step_system(chain, state.twists, zero, D)
    pred = -np.linalg.lstsq(A, r, rcond=None)[0]
    pred = pred + _null_bias(chain, state, A, pred, gain)
    if np.abs(pred).max(initial=0.0) > MAX_JOINT_STEP:
        return None, 0
    theta, res, it = newton(chain, state.twists, pred, D)
    if not np.isfinite(res) or res >= 1e-11 * 10:
        return None, it
    if np.linalg.norm(theta - pred) > CORRECTOR_RATIO * np.linalg.norm(pred) + 1e-12:
        return None, it
    if np.abs(theta).max(initial=0.0) > MAX_JOINT_STEP:
        return None, it
    return theta, it


def _limit_stop(chain: Chain, theta: np.ndarray) -> Stop | None:
    """The most violated joint limit at values ``θ``, if any."""
    if not len(chain.limited):
        return None
    v = theta[chain.limited]
    below = chain.lower - v
    above = v - chain.upper
    worst = np.maximum(below, above)
    k = int(np.argmax(worst))
    if worst[k] <= 0:
        return None
    return Stop("limit", int(chain.limited[k]), "lower" if below[k] >= above[k] else "upper")


def _failure(chain: Chain, state: State, twist: np.ndarray, tol: float) -> Stop:
    """Why no step continues the path: ``reach`` when no closure configuration lies just
    beyond, ``singular`` when one does (the path cannot go on along one branch)."""
    for h in (2 * tol, 8 * tol):
        D = screws.exp6(h * twist)
        A, r = step_system(chain, state.twists, np.zeros(chain.n), D)
        _, res, _ = newton(chain, state.twists, -np.linalg.lstsq(A, r, rcond=None)[0], D, max_iter=40)
        if res < 1e-10:
            return Stop("singular")
    return Stop("reach")


def _advance(chain: Chain, s0: State, twist: np.ndarray, t: float, tol: float, gain: float) -> State | None:
    """The state at parameter ``t`` on the path from ``s0`` (no control checks), or None."""
    if t <= s0.t:
        return s0
    st, stop = follow(chain, twist, None, t, tol, None, gain, s0)
    return st if stop.reason == "cap" else None


def _crossing(chain: Chain, s0: State, t1: float, twist: np.ndarray, tol: float, gain: float,
              base: Baseline, mu0: float, mu1: float) -> float | None:
    """Where the path from ``s0`` crosses a singular configuration before ``t1``, or None
    (``mu0``, ``mu1``: the conditioning at both ends).

    A ternary search narrows the conditioning's minimum to a bracket of ``tol / 8``.  Where
    the path crosses (or touches) the singular set the conditioning is ``~ a·|t − t*|``, so
    the minimum found is below ``4·a·width`` (``a`` estimated from the ends); beside it, the
    minimum levels off at a positive value.
    """
    a, b = s0.t, t1
    best = (np.inf, a)
    while b - a > tol / 8:
        m1, m2 = a + (b - a) / 3, b - (b - a) / 3
        mu = []
        for m in (m1, m2):
            st = _advance(chain, s0, twist, m, tol / 64, gain)
            mu.append(np.inf if st is None else conditioning(chain, st, base))
        if not np.isfinite(min(mu)):
            return None
        if mu[0] <= mu[1]:
            b = m2
            best = min(best, (mu[0], m1))
        else:
            a = m1
            best = min(best, (mu[1], m2))
    slope = (mu0 + mu1) / max(t1 - s0.t, 1e-300)
    return best[1] if best[0] <= 4 * slope * (b - a) else None


def follow(chain: Chain, twist: np.ndarray, xi_palm: np.ndarray | None, cap: float, tol: float,
           base: Baseline | None, gain: float = 0.0, state: State | None = None) -> tuple[State, Stop]:
    """Follow ``exp(t·twist)`` (scaled, sense included) from ``state`` (default: the reference)
    while the path holds, up to parameter ``cap``: the last state on the path and why it ends.

    ``base`` None skips the control checks and the search for singular crossings;
    ``xi_palm`` is the twist in palm units (for the uncontrollable test).
    """
    state = start(chain) if state is None else state
    h = FIRST_STEP
    near = False  # an event was seen: advance by bisection from now on
    hist: list[tuple[State, float]] = []
    if base is not None:
        hist.append((state, conditioning(chain, state, base)))
    while True:
        left = cap - state.t
        if left <= 1e-12:
            return state, Stop("cap")
        hh = min(h, left)
        theta, it = trial(chain, state, twist, hh, gain)
        stop: Stop | None
        if theta is None:
            stop = None
            failed = True
        else:
            failed = False
            stop = _limit_stop(chain, state.theta + theta)
            if stop is None:
                cand = carry(chain, state, theta, state.t + hh)
                stop = None if base is None else control_stop(chain, cand, xi_palm, base)
        if not failed and stop is None:
            if base is not None:
                mu = conditioning(chain, cand, base)
                if len(hist) >= 2 and hist[-1][1] < min(hist[-2][1], mu) and hist[-1][1] < DIP:
                    s0 = hist[-2][0]
                    t_star = _crossing(chain, s0, cand.t, twist, tol, gain, base, hist[-2][1], mu)
                    if t_star is not None:
                        before = _advance(chain, s0, twist, max(s0.t, t_star - tol / 4), tol / 64, gain)
                        return (before or s0), Stop("singular")
                hist = [*hist[-1:], (cand, mu)]
            state = cand
            if not near and it <= 3:
                h = min(hh * GROW, MAX_STEP)
            continue
        if hh <= tol:
            return state, (_failure(chain, state, twist, tol) if failed else stop)
        near = near or not failed or hh < FIRST_STEP / 4
        h = hh / 2
