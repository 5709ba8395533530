"""How far it goes: the finite range of each manipulation primitive within the joint limits.

The **range** of a one-parameter motion ``ξ`` (a primitive's generator: ``lift`` = T(z),
``twist`` = R(O, z), ...) is the interval ``[t₋, t₊] ∋ 0`` such that for every ``t`` in it
the object pose ``exp(t·ξ)·g₀`` is reached by one continuous motion of the closed chain
from the reference that keeps every contact, keeps every joint inside its limits and never
loses control of the primitive (the motion left with the actuators locked grows beyond its
generic dimension, or comes to contain ``ξ``).  Each end carries its reason
(:class:`End`): ``limit`` (a joint and its bound), ``reach`` (no closure configuration
beyond), ``singular`` (the chain's rank changes), ``uncontrollable`` or ``cap`` (±180°,
± the hand's length scale).  Every end comes with its witness: the joint values there
(degrees for rotations, the hand's length unit for slides), which any forward kinematics
can check.  Where the path is not unique (idle DOF) the range is the one of the path
computed, a lower bound proven by its witness: the minimum-norm path, and where the hand
has limits and idle DOF also a path biased away from the limits in the null space, the
longer kept.  See ``docs/ranges.md``.

Multi-dimensional primitives (``writing``, ``reorient``, ``translate`` ...) give the range
along each generator and a workspace measure (:mod:`handsearch.engine._ranges.workspace`).

Examples
--------
>>> from handsearch.model.handfile import load_hand
>>> hand = load_hand("search_spaces/hands/2F-2RR.yaml")
>>> r = primitive_ranges(hand, ["lift"])["lift"]
>>> g = r.generators[0]
>>> g.generator, g.unit, g.minus < 0 < g.plus, g.ends["plus"].reason
('T(z)', 'mm', True, 'reach')
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from handsearch.algebra.expr import parse
from handsearch.algebra.library import LIBRARY
from handsearch.core import linalg, screws
from handsearch.core.tolerances import ZERO_ROTATION
from handsearch.engine._numeric.model import build
from handsearch.engine._ranges.chain import Chain, State, carry, chain_of, start
from handsearch.engine._ranges.path import Baseline, Stop, baseline, contains, figures_of, follow, look, trial
from handsearch.engine._ranges.types import End, PrimitiveRange, Range, Workspace
from handsearch.engine._ranges.workspace import workspace_of
from handsearch.errors import HandsearchError
from handsearch.model.spec import ContactType, HandSpec

__all__ = [
    "ANGLE_TOL",
    "LENGTH_TOL",
    "LIMIT_BIAS",
    "End",
    "PrimitiveRange",
    "Range",
    "Workspace",
    "basic_generators",
    "pose_at",
    "primitive_ranges",
    "range_of",
    "to_json",
    "trace",
    "witness_residual",
]

ANGLE_TOL = np.radians(0.1)  #: an end of a rotation is located to 0.1°
LENGTH_TOL = 1e-4  #: an end of a translation is located to 0.01 % of the length scale
LIMIT_BIAS = 0.5  #: size of the null-space motion away from the limits, per unit of step


# ------------------------------------------------------------------------ generators
_AXES = {"x": np.eye(3)[0], "y": np.eye(3)[1], "z": np.eye(3)[2]}


def basic_generators(hand: HandSpec) -> dict[str, np.ndarray]:
    """The six basic motions of the object (palm units): ``T(x) T(y) T(z) R(O, x) R(O, y) R(O, z)``.

    >>> from handsearch.model.handfile import load_hand
    >>> g = basic_generators(load_hand("search_spaces/hands/2F-2RR.yaml"))
    >>> g["R(O, y)"].tolist()
    [0.0, 1.0, 0.0, -60.0, 0.0, 0.0]
    """
    O = np.array([float(x) for x in hand.reference])
    out = {f"T({a})": screws.translation_twist(v) for a, v in _AXES.items()}
    out.update({f"R(O, {a})": screws.rotation_twist(v, O) for a, v in _AXES.items()})
    return out


def _primitive_generators(hand: HandSpec, name: str) -> dict[str, np.ndarray]:
    """The basic motions (:func:`basic_generators`) spanned by a library primitive's algebra."""
    p = parse(LIBRARY[name].motion, hand)
    blocks = [b for b in p.generators() if len(b)]
    alg = np.concatenate(blocks) if blocks else np.zeros((0, 6))
    L = hand.length_scale()
    out = {}
    for label, xi in basic_generators(hand).items():
        if linalg.overlap_dim(xi[None], alg, L) == 1:
            out[label] = xi
    return out


# ----------------------------------------------------------------------------- engine
@dataclass(frozen=True, slots=True, eq=False)
class _Context:
    hand: HandSpec
    chain: Chain
    idle: bool  #: the chain has idle DOF (a null space for the limit bias)
    base: Baseline | None = None


def _context(hand: HandSpec) -> _Context:
    model = build(hand)
    chain = chain_of(model)
    f = figures_of(chain, start(chain))
    return _Context(hand, chain, f.config_dof > f.object_dof)


def _normalised(hand: HandSpec, twist) -> tuple[np.ndarray, np.ndarray, bool]:
    """``(palm twist, scaled twist, is rotation)`` with a unit rotation or unit translation."""
    xi = np.asarray(twist, dtype=float).reshape(6)
    w = np.linalg.norm(xi[:3])
    if w > ZERO_ROTATION:
        palm = xi / w
        scaled = palm.copy()
        scaled[3:] /= hand.length_scale()
        return palm, scaled, True
    v = np.linalg.norm(xi[3:])
    if v <= ZERO_ROTATION:
        raise HandsearchError(f"{hand.source}: a range needs a non-zero twist, got {xi.tolist()}")
    palm = xi / v
    return palm, palm.copy(), False


def _baseline(ctx: _Context, scaled: np.ndarray) -> Baseline:
    """The generic figures: over the reference and one short step each way."""
    chain = ctx.chain
    s0 = start(chain)
    states = [s0]
    for sense in (1.0, -1.0):
        th, _, J = trial(chain, s0, sense * scaled, 1e-3)
        if th is not None:
            states.append(carry(chain, s0, th, 1e-3, J))
    return baseline(chain, states)


def _witness(chain: Chain, state: State) -> dict[str, float]:
    """Joint values at a state: degrees for rotations, the hand's length unit for slides
    (coordinates inside a spherical joint are left out)."""
    out = {}
    names = chain.model.names
    for k in chain.joints:
        if chain.anchor[k] != k or (k + 1 < chain.n and chain.anchor[k + 1] == k):
            continue
        v = state.theta[k]
        out[names[k]] = float(np.degrees(v)) if chain.rotation[k] else float(v * chain.model.scale)
    return out


def _one_sense(ctx: _Context, palm: np.ndarray, scaled: np.ndarray, sense: float, cap: float, tol: float,
               base: Baseline) -> tuple[State, Stop]:
    chain = ctx.chain
    out = follow(chain, sense * scaled, cap, tol, base, hold=ctx.idle)
    if ctx.idle and len(chain.limited):  # never worse than minimum norm: keep the longer
        other = follow(chain, sense * scaled, cap, tol, base, gain=LIMIT_BIAS, hold=True)
        if other[0].t > out[0].t:
            out = other
    return out


def _range(ctx: _Context, twist, label: str, cap: float | None) -> Range:
    hand, chain = ctx.hand, ctx.chain
    palm, scaled, rot = _normalised(hand, twist)
    L = chain.model.scale
    if cap is None:
        cap_s = np.pi if rot else 1.0
    else:
        cap_s = np.radians(cap) if rot else cap / L
    tol = ANGLE_TOL if rot else LENGTH_TOL
    base = _baseline(ctx, scaled)
    ends, wit, val = {}, {}, {}
    # control lost at the reference itself: its uncontrollable motion contains ξ (also where
    # that motion is larger there than generically, as between two frictionless planes)
    unc0 = contains(look(chain, start(chain)).uncontrollable, scaled)
    for key, sense in (("minus", -1.0), ("plus", 1.0)):
        if unc0:
            st, stop = start(chain), Stop("uncontrollable")
        else:
            st, stop = _one_sense(ctx, palm, scaled, sense, cap_s, tol, base)
        joint = None if stop.coordinate is None else chain.model.names[stop.coordinate]
        ends[key] = End(stop.reason, joint, stop.bound)
        wit[key] = _witness(chain, st)
        t = st.t if rot is False else np.degrees(st.t)
        val[key] = sense * (t * L if not rot else t)
    unit = "deg" if rot else hand.units
    return Range(label, unit, float(min(val["minus"], 0.0)) + 0.0, float(max(val["plus"], 0.0)), ends, wit)


def range_of(hand: HandSpec, twist, *, cap: float | None = None, label: str = "ξ") -> Range:
    """The range of the object motion ``exp(t·twist)`` (palm frame and units, ``(ω, v)``).

    ``twist`` is normalised (unit rotation, or unit translation); ``cap`` bounds ``|t|``
    (degrees for a rotation, the hand's length unit for a translation; default 180° or
    the hand's length scale).

    >>> from handsearch.model.handfile import load_hand
    >>> hand = load_hand("search_spaces/hands/2F-2RR.yaml")
    >>> r = range_of(hand, [0, 0, 0, 0, 0, 1], cap=5, label="T(z)")
    >>> round(r.minus, 6), str(r.ends["minus"]), str(r.ends["plus"])
    (-5.0, 'cap', 'reach')
    """
    return _range(_context(hand), twist, label, cap)


def primitive_ranges(hand: HandSpec, names: Iterable[str] | None = None, *, seed: int = 0,
                     workspace: bool = True) -> dict[str, PrimitiveRange]:
    """The ranges of library primitives: ``names`` (each always reported; where the object
    cannot move along it, range 0 with the reason), or every library primitive the hand
    meets (every generator moves).  ``seed`` is kept for the workspace's sampling rules
    (the continuation itself is deterministic); ``workspace`` False skips the workspaces.
    """
    wanted = list(LIBRARY) if names is None else list(names)
    unknown = [n for n in wanted if n not in LIBRARY]
    if unknown:
        raise HandsearchError(f"unknown primitive '{unknown[0]}' (library: {', '.join(LIBRARY)})")
    ctx = _context(hand)
    out = {}
    done: dict[str, Range] = {}  # a basic motion shared by several primitives is followed once
    for name in wanted:
        gens = _primitive_generators(hand, name)
        for label, xi in gens.items():
            if label not in done:
                done[label] = _range(ctx, xi, label, None)
        rs = tuple(done[label] for label in gens)
        met = all(r.extent > 0 for r in rs)
        ws = None
        if len(rs) > 1 and workspace:
            ws = workspace_of(ctx.chain, hand, gens, rs, met)
        if names is None and not met:
            continue
        out[name] = PrimitiveRange(name, rs, ws, met)
    return out


# ------------------------------------------------------------------------- witnesses
def pose_at(hand: HandSpec, r: Range, key: str, twist) -> np.ndarray:
    """The object displacement (palm units) at end ``key`` (``minus``/``plus``) of range ``r``
    of ``twist``: ``exp(t·ξ)`` with ``ξ`` normalised as :func:`range_of` does."""
    palm, _, rot = _normalised(hand, twist)
    t = r.minus if key == "minus" else r.plus
    return screws.exp6(palm * (np.radians(t) if rot else t))


def witness_residual(hand: HandSpec, witness: dict[str, float], g: np.ndarray) -> float:
    """The largest distance (palm units) between a fingertip's contact point, by forward
    kinematics of the joints at ``witness`` (degrees, the hand's length unit), and the object's
    contact point moved by ``g`` (a sliding contact: its distance from the tip's tangent
    plane); a rigid contact also compares the frames (radians).

    An independent check of a witness (it uses no part of the path follower):

    >>> from handsearch.model.handfile import load_hand
    >>> hand = load_hand("search_spaces/hands/2F-2RR.yaml")
    >>> r = primitive_ranges(hand, ["slide_x"])["slide_x"].generators[0]
    >>> g = pose_at(hand, r, "plus", [0, 0, 0, 1, 0, 0])
    >>> witness_residual(hand, r.witness["plus"], g) < 1e-6
    True
    """
    worst = 0.0
    for f in hand.fingers:
        tip = np.eye(4)
        for j in f.joints:
            for c, tw in zip(j.coordinates, j.twists()):
                v = witness.get(c, 0.0)
                turns = np.linalg.norm(tw[:3]) > ZERO_ROTATION
                tip = tip @ screws.exp6(tw * (np.radians(v) if turns else v))
        C = np.array([float(x) for x in f.contact.point])
        gap = screws.act(g, C) - screws.act(tip, C)
        if f.contact.type is ContactType.SLIDING:  # the object's point slides in the tip's tangent plane
            n = tip[:3, :3] @ np.array([float(x) for x in f.contact.normal])
            gap = (gap @ n) / np.linalg.norm(n)
        worst = max(worst, float(np.linalg.norm(gap)))
        if not f.contact.type.dof:  # welded: the frames too
            worst = max(worst, float(np.linalg.norm(screws.log6(screws.inv(tip) @ g)[:3])))
    return worst


def trace(hand: HandSpec, twist, *, cap: float | None = None, points: int = 40) -> dict:
    """The path of :func:`range_of` sampled at ``points`` parameters a sense: ``t`` (degrees or
    length units), the joint values there, the :func:`witness_residual` of each sample, and
    the range (for figures, as ``docs/ranges.md``'s)."""
    ctx = _context(hand)
    r = _range(ctx, twist, "ξ", cap)
    palm, scaled, rot = _normalised(hand, twist)
    L = ctx.chain.model.scale
    ts, rows = [], []
    for key, sense in (("minus", -1.0), ("plus", 1.0)):
        end = abs(r.minus if key == "minus" else r.plus)
        st = start(ctx.chain)
        for u in np.linspace(0.0, end, points)[1:]:
            target = np.radians(u) if rot else u / L
            st2, stop = follow(ctx.chain, sense * scaled, target, 1e-6, None, state=st)
            if stop.reason != "cap":
                break
            st = st2
            ts.append(sense * u)
            rows.append(_witness(ctx.chain, st))
    ts.append(0.0)
    rows.append(_witness(ctx.chain, start(ctx.chain)))
    order = np.argsort(ts)
    t = np.array(ts)[order]
    rows = [rows[k] for k in order]
    res = [witness_residual(hand, w, screws.exp6(palm * (np.radians(x) if rot else x))) for w, x in zip(rows, t)]
    return {"t": t, "joints": {c: np.array([w[c] for w in rows]) for c in rows[0]}, "residual": np.array(res),
            "range": r}


# ------------------------------------------------------------------------------- JSON
def _range_json(r: Range) -> dict:
    return {
        "unit": r.unit,
        "minus": round(r.minus, 6) + 0.0,
        "plus": round(r.plus, 6) + 0.0,
        "ends": {k: {"reason": e.reason, "joint": e.joint, "bound": e.bound} for k, e in r.ends.items()},
        "witness": {k: {j: round(v, 9) + 0.0 for j, v in w.items()} for k, w in r.witness.items()},
    }


def to_json(ranges: dict[str, PrimitiveRange]) -> dict:
    """``{"ranges": {NAME: ...}}``: a one-parameter primitive's range fields at its top, a
    multi-dimensional one's generators under ``"generators"`` and its ``"workspace"``."""
    out = {}
    for name, p in ranges.items():
        if p.workspace is None and len(p.generators) == 1:
            d = {"generator": p.generators[0].generator, **_range_json(p.generators[0])}
        else:
            d = {"generators": [{"generator": g.generator, **_range_json(g)} for g in p.generators]}
            if p.workspace is not None:
                d["workspace"] = {"value": p.workspace.value, "unit": p.workspace.unit, "grid": p.workspace.grid}
        d["met"] = p.met
        out[name] = d
    return {"ranges": out}
