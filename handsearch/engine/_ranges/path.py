"""Following one object motion ``exp(t·ξ)`` along the closure manifold, in one sense, to its end.

Predictor–corrector continuation on the re-anchored chain (:mod:`.chain`): each step asks
every limb for the displacement ``exp(±h·ξ)`` from where it is; the predictor is the
minimal-norm solution of the linearised closure (plus, optionally, a null-space motion
away from the joint limits), the corrector Newton's method with minimal-norm steps.  A
step is accepted when Newton converges quickly, its correction is small beside the
predictor (so the path stays on one branch) and no coordinate moves more than
:data:`MAX_JOINT_STEP`; it then grows.  A step that fails, crosses a limit or loses control
is halved, and the path advances by bisection until it is past the failed step's end: the
end is located to ``tol`` (0.1° or 0.01 % of the length scale).

At every accepted state the figures are taken (:func:`look`): the chain's dimensions and
the uncontrollable motion (control lost: ``uncontrollable``; a dimension grown:
``singular``), and the conditioning of the limbs' and the closure Jacobians.  A singular
configuration crossed *between* two states (a finger passing its straight or folded pose
while the object goes on) shows as a dip of the conditioning, which :func:`_crossing`
examines.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handsearch.core import linalg, screws
from handsearch.core.tolerances import NEWTON_TOL, RANK_TOL
from handsearch.engine._numeric.figures import Figures, figures_at
from handsearch.engine._numeric.model import Config
from handsearch.engine._ranges.chain import (
    Chain,
    State,
    carry,
    current_model,
    jacobian,
    min_norm,
    newton,
    start,
    step_system,
)

__all__ = ["MAX_JOINT_STEP", "Baseline", "Look", "Stop", "baseline", "conditioning", "figures_of", "follow",
           "look", "trial"]

MAX_JOINT_STEP = 0.15  #: largest change of one coordinate in one step (radians, lengths / L)
CORRECTOR_RATIO = 0.25  #: Newton's correction may be at most this share of the predictor
#: ... and this share while bisecting towards an end: near a fold (a finger straightening)
#: the path goes as ``√(t* − t)``, the correction is ``h / 4δ`` of the predictor at ``δ`` from it
CORRECTOR_RATIO_NEAR = 0.75
FIRST_STEP = 0.03  #: first step (radians or lengths / L)
MAX_STEP = 0.15  #: largest step
GROW = 1.6  #: growth of the step after a quick success
INSIDE_TOL = 1e-6  #: a twist within this share of its length of a space lies in it
END_STEPS = 8  #: a trial of at most this many tolerances that fails is examined for the end itself
#: a local minimum of the conditioning below this, or below half its neighbours, is examined
#: for a singular crossing
DIP = 0.1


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


@dataclass(frozen=True, slots=True, eq=False)
class Look:
    """What a state of the path shows: its dimensions, the uncontrollable twists (orthonormal
    rows, scaled units),
    the ranks of the limbs' Jacobians and of the closure Jacobian, and their singular values."""

    config_dof: int
    object_dof: int
    uncontrollable_dof: int
    uncontrollable: np.ndarray
    ranks: tuple[int, ...]
    singular: tuple[np.ndarray, ...]


def _rank(sv: np.ndarray) -> int:
    return int(np.sum(sv > RANK_TOL * max(1.0, sv[0] if sv.size else 0.0)))


def look(chain: Chain, state: State) -> Look:
    """:class:`Look` at ``state``, from its twists: the figures :func:`figures_of` gives
    (``figures_at`` of the re-posed model), in a few small SVDs."""
    n, m = chain.n, chain.m
    A = jacobian(chain, state.twists)
    full = np.zeros((A.shape[0], n + 6))
    full[:, :n] = A
    full[: 6 * m, n:] = -np.tile(np.eye(6), (m, 1))
    _, sv, Vt = np.linalg.svd(full)
    K = Vt[_rank(sv):].T
    obj = linalg.row_basis(K[n:].T)
    rows = chain.model.actuated_rows
    N = linalg.kernel(rows @ K[:n]) if len(rows) else np.eye(K.shape[1])
    unc = linalg.row_basis((K[n:] @ N).T)  # orthonormal rows, scaled units
    limbs = [np.linalg.svd(state.twists[i, : len(t)], compute_uv=False) if len(t) else np.zeros(0)
             for i, t in enumerate(chain.model.limbs)]
    sing = (*limbs, sv)
    return Look(K.shape[1], obj.shape[0], unc.shape[0], unc, tuple(_rank(x) for x in sing), sing)


def figures_of(chain: Chain, state: State) -> Figures:
    """Figures (dimensions, object and uncontrollable twists) at a state of the path."""
    return figures_at(current_model(chain, state), Config(np.zeros(chain.n), np.eye(4)))


def baseline(chain: Chain, states) -> Baseline:
    """The generic figures over a few states near the reference (dimensions: the smallest;
    ranks: the largest)."""
    looks = [look(chain, s) for s in states]
    ranks = np.max([lk.ranks for lk in looks], axis=0)
    return Baseline(min(x.config_dof for x in looks), min(x.object_dof for x in looks),
                    min(x.uncontrollable_dof for x in looks), tuple(int(r) for r in ranks))


def conditioning(lk: Look, base: Baseline) -> float:
    """The smallest relative singular value ``σ_r / σ_1`` at the generic rank ``r`` of each
    limb's Jacobian and of the closure Jacobian: 0 where one loses rank (a finger straight
    or folded, limbs whose twists fall dependent)."""
    worst = 1.0
    for sv, r in zip(lk.singular, base.ranks):
        if r == 0 or not sv.size:
            continue
        worst = min(worst, float(sv[r - 1] / max(sv[0], 1e-300)) if r <= len(sv) else 0.0)
    return worst


def contains(rows: np.ndarray, xi: np.ndarray) -> bool:
    """Does the span of orthonormal ``rows`` contain ``xi`` (scaled units, to ``INSIDE_TOL``)?"""
    if not len(rows):
        return False
    off = xi - rows.T @ (rows @ xi)
    return bool(np.linalg.norm(off) <= INSIDE_TOL * np.linalg.norm(xi))


def control_stop(chain: Chain, lk: Look, xi: np.ndarray, base: Baseline) -> Stop | None:
    """``singular`` where the chain's dimensions grow, ``uncontrollable`` where the motion left
    with the actuators locked grows beyond ``base`` or comes to contain ``ξ`` (scaled units)."""
    if lk.config_dof > base.config_dof or lk.object_dof > base.object_dof:
        return Stop("singular")
    if lk.uncontrollable_dof > base.uncontrollable_dof:
        return Stop("uncontrollable")
    if lk.uncontrollable_dof and contains(lk.uncontrollable, xi):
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


def trial(chain: Chain, state: State, twist: np.ndarray, h: float, gain: float = 0.0,
          ratio: float = CORRECTOR_RATIO) -> tuple[np.ndarray | None, int, np.ndarray | None]:
    """The step ``θ`` taking the object ``h`` along ``twist`` (scaled) from ``state``, or None;
    Newton's iterations; the limbs' Jacobians at ``θ`` (for :func:`~.chain.carry`)."""
    D = screws.exp6(h * twist)
    A, r = step_system(chain, state.twists, np.zeros(chain.n), D, state.held)
    pred = -min_norm(A, r)
    pred = pred + _null_bias(chain, state, A, pred, gain)
    if np.abs(pred).max(initial=0.0) > MAX_JOINT_STEP:
        return None, 0, None
    theta, res, it, J = newton(chain, state.twists, pred, D, held=state.held)
    if not np.isfinite(res) or res >= 10 * NEWTON_TOL:
        return None, it, None
    if np.linalg.norm(theta - pred) > ratio * np.linalg.norm(pred) + 1e-12:
        return None, it, None
    if np.abs(theta).max(initial=0.0) > MAX_JOINT_STEP:
        return None, it, None
    return theta, it, J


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


def _closes(chain: Chain, state: State, twist: np.ndarray, h: float, held: tuple[int, ...]) -> bool:
    """Does Newton close the chain ``h`` further along ``twist``, ``held`` coordinates held?"""
    D = screws.exp6(h * twist)
    A, r = step_system(chain, state.twists, np.zeros(chain.n), D, held)
    th, res, _, _ = newton(chain, state.twists, -min_norm(A, r), D, max_iter=12, give_up=False, held=held)
    return bool(res < 10 * NEWTON_TOL and np.abs(th).max(initial=0.0) <= MAX_JOINT_STEP)


def _end(chain: Chain, state: State, twist: np.ndarray, tol: float, base: Baseline | None,
         failed: float | None = None) -> tuple[State, Stop] | None:
    """Where no step continues the path (every trial down to ``tol`` failed): ``reach`` when
    no closure configuration lies just beyond -- the end then pushed to the fold, the
    longest step (to ``tol / 8``) that Newton still closes within the limits and in control,
    without the corrector test (near a fold the path goes as a square root and the
    predictor is poor) -- or ``singular`` when one still does ``4·tol`` further (the path
    cannot go on along one branch)."""
    def solve(h: float) -> State | None:
        D = screws.exp6(h * twist)
        A, r = step_system(chain, state.twists, np.zeros(chain.n), D, state.held)
        th, res, _, J = newton(chain, state.twists, -min_norm(A, r), D, max_iter=12, give_up=False,
                               held=state.held)
        if not res < 10 * NEWTON_TOL or np.abs(th).max(initial=0.0) > MAX_JOINT_STEP:
            return None
        if _limit_stop(chain, state.theta + th) is not None:
            return None
        cand = carry(chain, state, th, state.t + h, J)
        if base is not None and control_stop(chain, look(chain, cand), twist, base) is not None:
            return None
        return cand

    def bisect(lo, best, hi):
        """The last state that closes, ``solve`` bisected between ``lo`` (closes: ``best``) and
        ``hi`` (does not) to ``tol / 8``."""
        while hi - lo > tol / 8:
            mid = (lo + hi) / 2
            got = solve(mid)
            if got is None:
                hi = mid
            else:
                lo, best = mid, got
        return best

    if failed is not None:  # a trial of this size failed: is it the end, and where in it?
        if solve(failed) is not None:
            return None  # Newton closes it: the step was only too long for the predictor
        return bisect(0.0, state, failed), Stop("reach")
    lo, best, hi = 0.0, state, tol / 8
    while True:
        got = solve(hi)
        if got is None:
            break
        lo, best = hi, got
        if hi >= 4 * tol:
            return state, Stop("singular")
        hi *= 2
    return bisect(lo, best, hi), Stop("reach")


def _advance(chain: Chain, s0: State, twist: np.ndarray, t: float, tol: float, gain: float) -> State | None:
    """The state at parameter ``t`` on the path from ``s0`` (no control checks), or None."""
    if t <= s0.t:
        return s0
    st, stop = follow(chain, twist, t, tol, None, gain, s0)
    return st if stop.reason == "cap" else None


def _crossing(chain: Chain, s0: State, t1: float, twist: np.ndarray, tol: float, gain: float,
              base: Baseline, mu0: float, mu1: float) -> float | None:
    """Where the path from ``s0`` crosses a singular configuration before ``t1``, or None
    (``mu0``, ``mu1``: the conditioning at both ends).

    A golden-section search narrows the conditioning's minimum to a bracket of ``tol / 4``.  Where
    the path crosses (or touches) the singular set the conditioning is ``~ a·|t − t*|``
    (``a`` estimated from the ends); a minimum below ``2·a·tol`` is a crossing at the
    resolution the ends are located to (a path passing that close to the singular set is
    one a change of the reference by far less than ``tol`` makes cross it); beside it, the
    minimum levels off higher.
    """
    g = (np.sqrt(5.0) - 1) / 2  # golden section: one new point a step, the bracket × 0.618
    a, b = s0.t, t1
    left = s0  # the path's state at a

    def at(t: float, s_from: State) -> tuple[float, State | None]:
        st = _advance(chain, s_from, twist, t, tol / 64, gain)
        return (np.inf, None) if st is None else (conditioning(look(chain, st), base), st)

    m1, m2 = b - g * (b - a), a + g * (b - a)
    (f1, s1), (f2, s2) = at(m1, left), at(m2, left)
    best = min((f1, m1), (f2, m2))
    while b - a > tol / 4:
        if s1 is None or s2 is None:
            return None
        if f1 <= f2:  # the minimum is in [a, m2]
            b, m2, f2, s2 = m2, m1, f1, s1
            m1 = b - g * (b - a)
            f1, s1 = at(m1, left)
            best = min(best, (f1, m1))
        else:  # in [m1, b]
            a, left, m1, f1, s1 = m1, s1, m2, f2, s2
            m2 = a + g * (b - a)
            f2, s2 = at(m2, s1)
            best = min(best, (f2, m2))
    slope = (mu0 + mu1) / max(t1 - s0.t, 1e-300)
    return best[1] if best[0] <= 2 * slope * tol else None


def follow(chain: Chain, twist: np.ndarray, cap: float, tol: float,
           base: Baseline | None, gain: float = 0.0, state: State | None = None,
           hold: bool = False, quick: bool = False) -> tuple[State, Stop]:
    """Follow ``exp(t·twist)`` (scaled, sense included) from ``state`` (default: the reference)
    while the path holds, up to parameter ``cap``: the last state on the path and why it ends.

    ``base`` None skips the control checks and the search for singular crossings;
    ``hold`` (a chain
    with idle DOF): a joint that reaches a limit is held there and the path goes on with the
    others while it can; where it cannot, or where it ends for want of the held joints' motion
    (the chain would close further with them free), the end is that joint's limit.  ``quick``
    (does the path get to ``cap`` at all?): the first limit or loss of control ends it, and a
    failed step is halved down to ``tol`` only, the end not located.
    """
    limits: list[Stop] = []  # the joints held at a limit, in order
    while True:
        state, stop = _follow(chain, twist, cap, tol, base, gain, state, quick)
        if stop.reason == "limit" and hold and stop.coordinate not in state.held:
            held = (*state.held, stop.coordinate)
            if _closes(chain, State(state.twists, state.theta, state.t, held), twist, 2 * tol, held):
                limits.append(stop)
                state = State(state.twists, state.theta, state.t, held)
                continue
        if limits and stop.reason in ("reach", "singular") and _closes(chain, state, twist, 2 * tol, ()):
            return state, limits[-1]  # the held joints, free, would have gone on
        return state, stop


def _follow(chain: Chain, twist: np.ndarray, cap: float, tol: float, base: Baseline | None, gain: float,
            state: State | None, quick: bool = False) -> tuple[State, Stop]:
    """:func:`follow` without holding joints at their limits."""
    state = start(chain) if state is None else state
    h = FIRST_STEP
    near = np.inf  # a step to here failed: advance by bisection until past it
    hist: list[tuple[State, float]] = []
    if base is not None:
        hist.append((state, conditioning(look(chain, state), base)))
    while True:
        left = cap - state.t
        if left <= 1e-12:
            return state, Stop("cap")
        hh = min(h, left)
        theta, it, J = trial(chain, state, twist, hh, gain, CORRECTOR_RATIO if near == np.inf else CORRECTOR_RATIO_NEAR)
        stop: Stop | None = None
        lk: Look | None = None
        if theta is not None:
            stop = _limit_stop(chain, state.theta + theta)
            if stop is None:
                cand = carry(chain, state, theta, state.t + hh, J)
                if base is not None:
                    lk = look(chain, cand)
                    stop = control_stop(chain, lk, twist, base)
        if quick and stop is not None:
            return state, stop
        if theta is not None and stop is None:
            if lk is not None:
                mu = conditioning(lk, base)
                low = min(hist[-2][1], mu) if len(hist) >= 2 else 0.0
                if len(hist) >= 2 and hist[-1][1] < low and (hist[-1][1] < DIP or hist[-1][1] < low / 2):
                    s0 = hist[-2][0]
                    t_star = _crossing(chain, s0, cand.t, twist, tol, gain, base, hist[-2][1], mu)
                    if t_star is not None:
                        before = _advance(chain, s0, twist, max(s0.t, t_star - tol / 4), tol / 64, gain)
                        return (before or s0), Stop("singular")
                hist = [*hist[-1:], (cand, mu)]
            state = cand
            if state.t >= near:
                near = np.inf
            if near == np.inf and it <= 4:
                h = min(hh * GROW, MAX_STEP)
            continue
        if hh <= tol:
            if theta is not None or quick:
                return state, stop or Stop("reach")
            return _end(chain, state, twist, tol, base)
        if theta is None and hh <= END_STEPS * tol and not quick:
            got = _end(chain, state, twist, tol, base, failed=hh)
            if got is not None:
                return got
        near = min(near, state.t + hh)
        h = hh / 2
