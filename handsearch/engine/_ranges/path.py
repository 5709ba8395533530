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
from handsearch.engine._numeric.figures import Figures, figures_at
from handsearch.engine._numeric.model import Config
from handsearch.engine._ranges.chain import Chain, State, carry, current_model, newton, start, step_system

__all__ = ["MAX_JOINT_STEP", "Baseline", "Stop", "figures_of", "follow"]

MAX_JOINT_STEP = 0.15  #: largest change of one coordinate in one step (radians, lengths / L)
CORRECTOR_RATIO = 0.25  #: Newton's correction may be at most this share of the predictor
FIRST_STEP = 0.02  #: first step (radians or lengths / L)
MAX_STEP = 0.1  #: largest step
GROW = 1.6  #: growth of the step after a quick success


@dataclass(frozen=True, slots=True)
class Stop:
    """Why a path ended: ``reason`` and, for a limit, the coordinate (index in θ) and bound."""

    reason: str
    coordinate: int | None = None
    bound: str | None = None


@dataclass(frozen=True, slots=True)
class Baseline:
    """The generic dimensions along the path (the smallest met near the reference)."""

    config_dof: int
    object_dof: int
    uncontrollable_dof: int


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


def follow(chain: Chain, twist: np.ndarray, xi_palm: np.ndarray, cap: float, tol: float, base: Baseline | None,
           gain: float = 0.0, state: State | None = None) -> tuple[State, Stop]:
    """Follow ``exp(t·twist)`` (scaled, sense included) from ``state`` (default: the reference)
    while the path holds, up to ``cap``: the last state on the path and why it ends.

    ``base`` None skips the control checks; ``xi_palm`` is the twist in palm units (for the
    uncontrollable test).
    """
    state = start(chain) if state is None else state
    h = FIRST_STEP
    near = False  # an event was seen: advance by bisection from now on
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
            state = cand
            if not near and it <= 3:
                h = min(hh * GROW, MAX_STEP)
            continue
        if hh <= tol:
            return state, (_failure(chain, state, twist, tol) if failed else stop)
        near = near or not failed or hh < FIRST_STEP / 4
        h = hh / 2
