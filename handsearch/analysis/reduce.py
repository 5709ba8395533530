"""The reduction engine: the graph of kinematic constraints reduced by Hervé's rules.

This is the paper's method made automatic.  Each finger chain is reduced *serially*
(the product of its pairs' subgroups, simplified by absorption, closure and insertion
rules), then the fingers are reduced *in parallel* (intersection of their motion sets).
Every intermediate result is the motion set of a sub-hand (one finger for a serial
reduction, the fingers reduced so far for a parallel one), so **every step is checked
by the numeric engine** on that sub-hand and printed with its verdict.

Sound rules only:

* serial: ``{A}·{B} = {B}`` when ``{A} ⊆ {B}``; closure of two or three factors into a
  subgroup (:func:`handsearch.algebra.rules.product`, :func:`~handsearch.algebra.rules.product3`);
  insertion ``{Z} = {W}·{Z}`` for ``{W} ⊆ {Z}`` when it lets the preceding factors
  close (the paper's eq. (3)); a chain whose tangent at the reference spans the Lie
  algebra of a subgroup ``{H}`` that contains every factor *is* ``{H}`` near the
  reference (inverse function theorem);
* parallel: intersection of two subgroups (exact table); ``{D} ∩ E = E``; for motion sets
  with left-acting subgroups ``L1, L2`` and right-acting ``R1, R2``,
  ``(L1 ∩ L2)·(R1 ∩ R2) ⊆ E1 ∩ E2``, an equality when the dimensions agree;
* where no product rule gives the dimension of the intersection, the engine looks for
  a product ``L·N·R`` whose factors are rotations and translations about the hand's
  named points and directions, and keeps one only if the numeric check says ``finite``
  (or, failing that, labels the best one ``first-order``); otherwise the result is the
  numeric description (``verdict: numeric``).

Examples
--------
>>> from handsearch.model.handfile import load_hand
>>> red = reduce_hand(load_hand("search_spaces/hands/2F-2RR.yaml"))
>>> red.motion, red.verdict
('{G(y)}·{R(C1, c1c2)}', 'finite')
>>> [s.label for s in red.steps]
['S1', 'S2', 'P1', 'LS1', 'LS2', 'LP1']
>>> red.uncontrollable, red.uncontrollable_verdict
('{R(C1, c1c2)}', 'finite')
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from handsearch.algebra import rules as algebra
from handsearch.algebra import subgroups as sg
from handsearch.algebra.describe import describe_twist, prose
from handsearch.algebra.subgroups import Kind, Product, Subgroup
from handsearch.core import geom, linalg
from handsearch.core.tolerances import RANK_TOL
from handsearch.engine import numeric
from handsearch.engine.check import Verdicts, check
from handsearch.model.pairs import Motion, Move
from handsearch.model.spec import Contact, ContactType, Finger, HandSpec, JointType

__all__ = ["Reduction", "Step", "constraint_graph", "finger_factors", "reduce_hand"]


# ------------------------------------------------------------------------------ values
@dataclass(frozen=True, slots=True)
class Step:
    """One reduction: ``label = op(inputs)``, the chain of equal forms, the final rule.

    ``chain`` is a tuple of ``(expression, rule)``: each expression equals the previous
    one by its rule (the first one's rule is the definition).
    """

    label: str
    operation: str  #: "serial", "parallel" (and "lock" variants)
    inputs: tuple[str, ...]
    fingers: tuple[str, ...]
    chain: tuple[tuple[str, str], ...]
    dim: int
    verdict: str
    locked: bool = False

    @property
    def result(self) -> str:
        return self.chain[-1][0]

    @property
    def rule(self) -> str:
        return self.chain[-1][1]

    def to_dict(self) -> dict:
        return {
            "label": self.label,
            "operation": self.operation,
            "inputs": list(self.inputs),
            "fingers": list(self.fingers),
            "result": self.result,
            "rule": self.rule,
            "chain": [{"expression": e, "rule": r} for e, r in self.chain],
            "dim": self.dim,
            "verdict": self.verdict,
            "locked": self.locked,
        }


@dataclass(frozen=True, slots=True)
class _Set:
    """A motion set during reduction: a product (or None: numeric), acting subgroups."""

    factors: tuple[Subgroup, ...] | None
    left: Subgroup
    right: Subgroup
    dim: int
    text: str

    @property
    def product(self) -> Product | None:
        return None if self.factors is None else Product(self.factors)


@dataclass(frozen=True, slots=True)
class Reduction:
    """Result of :func:`reduce_hand`."""

    motion: str
    verdict: str
    description: str
    steps: tuple[Step, ...]
    uncontrollable: str | None
    uncontrollable_verdict: str
    graph: nx.MultiGraph = field(repr=False, compare=False)
    notes: tuple[str, ...] = ()
    product: Product | None = field(default=None, repr=False, compare=False)


# ----------------------------------------------------------------------------- helpers
def _text(factors) -> str:
    return str(Product(tuple(factors))) if factors else "{I}"


def _label_axis(v) -> str:
    return sg.axis_label(v)


_PALM_AXES = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}


def _motion_subgroup(m: Motion, axes, point, pitch, normal, name: str) -> Subgroup:
    """The one-parameter subgroup of an elementary motion of a pair (exact geometry)."""
    if m.axis in _PALM_AXES:
        a = _PALM_AXES[m.axis]
    elif m.axis in ("t1", "t2"):
        a = geom.normal_plane_basis(geom.vec(normal))[m.axis == "t2"]
    else:
        a = axes[int(m.axis[-1])]
    if m.move is Move.TRANSLATION:
        return sg.T(a, axis_label=_label_axis(a))
    if m.move is Move.SCREW:
        return sg.H(point, a, pitch, point_label=name, axis_label=_label_axis(a))
    return sg.R(point, a, point_label=name, axis_label=_label_axis(a))


def _group_subgroup(word: str, axes, point, normal, name: str) -> Subgroup:
    """A pair's whole subgroup, by its word in the pair table (``C``, ``S``, ``T2``)."""
    if word == "C":
        return sg.C(point, axes[0], point_label=name, axis_label=_label_axis(axes[0]))
    if word == "S":
        return sg.S(point, point_label=name)
    if word == "T2":
        return sg.T2(normal, axis_label=_label_axis(normal))
    raise ValueError(f"no subgroup for the pair-table word {word!r}")


def _pair_factors(kind, free, axes, point, pitch, normal, name) -> list[Subgroup]:
    if kind.group and all(free):
        return [_group_subgroup(w, axes, point, normal, name) for w in kind.group]
    return [_motion_subgroup(m, axes, point, pitch, normal, name) for m, ok in zip(kind.motions, free) if ok]


def finger_factors(finger: Finger, locked=()) -> list[Subgroup]:
    """The subgroups of a finger's pairs, palm to object; ``locked`` coordinates → ``{I}``.

    From the pair table (:mod:`handsearch.model.pairs`): a pair's subgroup when it is free
    (``{C}``, ``{S}``, a sliding contact's ``{T2(n)}·{S(C)}``), else its free elementary
    motions (a U joint's two rotations, a soft contact's two tangent rotations at C).
    """
    locked = set(locked)
    out: list[Subgroup] = []
    for j in finger.joints:
        free = [c not in locked for c in j.coordinates]
        p = geom.vec(j.point) if j.point is not None else None
        out += _pair_factors(j.kind, free, j.axes, p, j.pitch, None, j.name)
    c = finger.contact
    out += _pair_factors(c.kind, [True] * c.type.dof, (), geom.vec(c.point), 0, c.normal, c.name)
    return out


def _edge_labels(finger: Finger) -> list[tuple[str, str]]:
    """(pair name, subgroup text) per edge of a finger, palm to object (U as {S2})."""
    out = []
    for j in finger.joints:
        fs = _joint_factors(finger, j)
        out.append((j.name, f"{{S2({j.name})}} = {_text(fs)}" if j.type is JointType.U else _text(fs)))
    c = finger.contact
    out.append((c.name, _text(finger_factors(Finger(finger.name, (), c)))))
    return out


def _joint_factors(finger: Finger, joint, locked=()) -> list[Subgroup]:
    """The subgroups of one joint of a finger (its contact left out)."""
    rigid = Contact(finger.contact.name, ContactType.RIGID, finger.contact.point)
    return finger_factors(Finger(finger.name, (joint,), rigid), locked)


def _with_s2(finger: Finger, locked=()) -> str | None:
    """The finger's product with each free universal joint written ``{S2(NAME)}`` (or None)."""
    parts, any_u = [], False
    for j in finger.joints:
        fs = _joint_factors(finger, j, locked)
        if j.type is JointType.U and len(fs) == 2:
            parts.append(f"{{S2({j.name})}}")
            any_u = True
        else:
            parts += [str(x) for x in fs]
    if not any_u:
        return None
    parts += [str(x) for x in finger_factors(Finger(finger.name, (), finger.contact))]
    return "·".join(parts)


def constraint_graph(hand: HandSpec) -> nx.MultiGraph:
    """The graph of kinematic constraints: palm, links and object; pairs as edges.

    Node attributes: ``kind`` (palm, link, object), ``finger``, ``index`` (number as in
    the paper's figures: 1 is the palm, the object comes after the first finger's links).
    Edge attributes: ``pair`` (joint or contact name), ``label`` (its subgroup), ``finger``.
    """
    g = nx.MultiGraph(name=hand.name)
    g.add_node("palm", kind="palm", finger=None)
    g.add_node("object", kind="object", finger=None)
    for f in hand.fingers:
        labels = _edge_labels(f)
        prev = "palm"
        for k, (pair, lab) in enumerate(labels):
            node = "object" if k == len(labels) - 1 else f"{f.name}.{k + 1}"
            if node != "object":
                g.add_node(node, kind="link", finger=f.name)
            g.add_edge(prev, node, pair=pair, label=lab, finger=f.name)
            prev = node
    # paper-style numbering: palm 1, first finger's links, object, then the others
    order = ["palm"]
    for i, f in enumerate(hand.fingers):
        order += [n for n in g.nodes if g.nodes[n]["finger"] == f.name]
        if i == 0:
            order.append("object")
    if "object" not in order:
        order.append("object")
    for i, n in enumerate(order, 1):
        g.nodes[n]["index"] = i
    return g


def _rank_at_identity(factors, scale: float) -> int:
    """Dimension of the span of the factors' twists at the reference (scaled units)."""
    if not factors:
        return 0
    return linalg.row_basis(np.vstack([_scaled_basis(f, scale) for f in factors])).shape[0]


def _left_right(factors) -> tuple[Subgroup, Subgroup]:
    if not factors:
        return sg.I(), sg.I()
    return factors[0], factors[-1]


# ----------------------------------------------------------------------- serial rules
def _rewrite_once(fs: list[Subgroup], scale: float = 1.0) -> tuple[list[Subgroup], str] | None:
    # drop identities
    for i, f in enumerate(fs):
        if f.kind is Kind.I:
            return fs[:i] + fs[i + 1 :], "{I} is the identity"
    # absorption
    for i in range(len(fs) - 1):
        a, b = fs[i], fs[i + 1]
        if algebra.includes(a, b):
            return fs[:i] + fs[i + 1 :], f"{a} ⊆ {b}, so {a}·{b} = {b}"
        if algebra.includes(b, a):
            return fs[: i + 1] + fs[i + 2 :], f"{b} ⊆ {a}, so {a}·{b} = {a}"
    # triple closure (before pairs, so three parallel revolutes give G)
    # a closure counts only where the block's tangent at the reference spans the whole
    # group: then the product is a neighbourhood of the identity in it (not only generically)
    for i in range(len(fs) - 2):
        res, rule = algebra.product3_with_rule(fs[i], fs[i + 1], fs[i + 2])
        if res is not None and _rank_at_identity(fs[i : i + 3], scale) == res.dim:
            return fs[:i] + [res] + fs[i + 3 :], rule
    for i in range(len(fs) - 1):
        res, rule = algebra.product_with_rule(fs[i], fs[i + 1])
        if res is not None and _rank_at_identity(fs[i : i + 2], scale) == res.dim:
            return fs[:i] + [res] + fs[i + 2 :], rule
    return None


def _insertions(fs: list[Subgroup], scale: float = 1.0):
    """Candidate insertions ``{Z} = {W}·{Z}`` (W ⊂ Z) before a multi-DOF factor Z."""
    for k in range(1, len(fs)):
        z = fs[k]
        if z.dim < 2:
            continue
        prev = fs[k - 1]
        if prev.direction is None:
            continue
        u = prev.direction
        cands = []
        if z.kind is Kind.S:
            cands.append(sg.R(z.point, u, point_label=z.point_label, axis_label=prev.direction_label))
        elif z.kind in (Kind.G, Kind.X, Kind.C) and z.direction is not None and geom.parallel(z.direction, u):
            p = z.anchor if z.anchor is not None else (0, 0, 0)
            cands.append(sg.R(p, u, point_label=z.point_label, axis_label=prev.direction_label))
        if z.kind in (Kind.T2, Kind.T3, Kind.G, Kind.X, Kind.D) and prev.kind is Kind.T:
            cands.append(sg.T(u, axis_label=prev.direction_label))
        for w in cands:
            if not algebra.includes(w, z):
                continue
            # does inserting w let the factors before it close?
            for start in (k - 2, k - 1):
                if start < 0:
                    continue
                block = fs[start:k] + [w]
                res = algebra.product3(*block) if len(block) == 3 else algebra.product(*block)
                # only a closure that merges the preceding factors into a larger group counts
                if (
                    res is not None
                    and res.dim > max(f.dim for f in fs[start:k])
                    and not algebra.includes(w, fs[k - 1])
                    and _rank_at_identity(block, scale) == res.dim
                ):
                    yield k, w, z, start, res


def serial_reduce(factors: list[Subgroup], scale: float) -> tuple[list[Subgroup], list[tuple[str, str]]]:
    """Simplify a chain's product; returns the factors and the chain of (form, rule)."""
    fs = list(factors)
    chain = [(_text(fs), "product of the pairs' subgroups, palm to object")]
    for _ in range(50):
        step = _rewrite_once(fs, scale)
        if step is not None:
            fs, rule = step
            chain.append((_text(fs), rule))
            continue
        ins = next(iter(_insertions(fs, scale)), None)
        if ins is None:
            break
        k, w, z, start, res = ins
        inserted = fs[:k] + [w] + fs[k:]
        chain.append((_text(inserted), f"{w} ⊂ {z}, so {z} = {w}·{z}"))
        block = fs[start:k] + [w]
        rule = (algebra.product3_with_rule(*block) if len(block) == 3 else algebra.product_with_rule(*block))[1]
        fs = fs[:start] + [res] + fs[k:]
        chain.append((_text(fs), rule))
    # a chain whose tangent at the reference spans a subgroup's algebra is that subgroup
    if len(fs) > 1:
        tw = np.vstack([f.basis() for f in fs])
        gen = algebra.generated(tw)
        r0 = _rank_at_identity(fs, scale)
        if gen.shape[0] == r0:
            h = sg.D() if r0 == 6 else algebra.identify(gen)
            if h is not None:
                fs = [h]
                chain.append(
                    (
                        _text(fs),
                        (
                            f"the chain's tangent at the reference has dimension {r0} and spans the Lie "
                            f"algebra of {h}, which contains every factor: the chain is {h} near the reference"
                        ),
                    )
                )
    return fs, chain


# ---------------------------------------------------------------------- parallel rules
def _vocabulary(hand: HandSpec) -> list[Subgroup]:
    """1-parameter subgroups named by the hand: rotations about named points and
    directions (x, y, z, joint axes, lines through two contacts), translations."""
    pts = hand.points()
    dirs: list[tuple[tuple, str]] = [((1, 0, 0), "x"), ((0, 1, 0), "y"), ((0, 0, 1), "z")]
    for j in hand.joints:
        for a in j.axes:
            dirs.append((geom.vec(a), _label_axis(a)))
    contacts = [f.contact for f in hand.fingers]
    for a, b in itertools.combinations(contacts, 2):
        d = geom.sub(geom.vec(b.point), geom.vec(a.point))
        if not geom.is_zero_vec(d):
            dirs.append((d, a.name.lower() + b.name.lower()))
    uniq: list[tuple[tuple, str]] = []
    for d, lab in dirs:
        if not any(geom.parallel(d, e) for e, _ in uniq):
            uniq.append((d, lab))
    out: list[Subgroup] = []
    # two rotations are equal only about parallel directions: each new one is compared with
    # the rotations about directions parallel to its own (the answer of ``r in out``, at a
    # fraction of the comparisons)
    by_dir: list[list[Subgroup]] = [[] for _ in uniq]
    canon: dict[int, tuple] = {}  # uniq index -> the direction its rotations carry
    par: dict[tuple[int, int], bool] = {}
    names = [n for n in pts if n != "O"] + ["O"]
    for n in names:
        for a, (d, lab) in enumerate(uniq):
            r = sg.R(geom.vec(pts[n]), d, point_label=n, axis_label=lab)
            canon.setdefault(a, r.direction)
            near = []
            for b, u in canon.items():
                if (a, b) not in par:
                    par[a, b] = par[b, a] = geom.parallel(canon[a], u)
                if par[a, b]:
                    near += by_dir[b]
            if r not in near:
                out.append(r)
                by_dir[a].append(r)
    for d, lab in uniq:
        out.append(sg.T(d, axis_label=lab))
    return out


def _in_span(tw: np.ndarray, basis: np.ndarray, tol: float = RANK_TOL) -> bool:
    if basis.shape[0] == 0:
        return False
    coef, *_ = np.linalg.lstsq(basis.T, tw, rcond=None)
    return float(np.linalg.norm(basis.T @ coef - tw)) < tol * max(1.0, float(np.linalg.norm(tw)))


def _scaled_basis(f: Subgroup, scale: float) -> np.ndarray:
    """The subgroup's twists in the numeric engine's scaled units."""
    return np.array([linalg.scaled_twist(x, scale) for x in f.basis()]).reshape(-1, 6)


@dataclass(frozen=True, slots=True)
class _Ctx:
    hand: HandSpec
    scale: float
    locked: tuple[str, ...]
    seed: int
    vocab: tuple[Subgroup, ...]
    verdicts: Verdicts  #: shared by a hand's reductions (and its analysis)


def _subhand_dim_and_tangent(ctx: _Ctx, fingers) -> tuple[int, np.ndarray]:
    sub = ctx.hand.subhand(fingers)
    model = numeric.build(sub, locked=[c for c in ctx.locked if c in sub.coordinates])
    ref = numeric.reference_config(model)
    A, _ = numeric.closure_matrix(model, ref)
    K = linalg.kernel(A)
    obj = linalg.row_basis(K[model.n :].T)
    return obj.shape[0], obj


def _verdict(ctx: _Ctx, fingers, factors) -> str:
    sub = ctx.hand.subhand(fingers)
    locked = [c for c in ctx.locked if c in sub.coordinates]
    return ctx.verdicts(sub, Product(tuple(factors)), seed=ctx.seed, locked=locked)


def _search_middle(ctx: _Ctx, fingers, left, right, dim, tangent) -> tuple[list[Subgroup] | None, str]:
    """Find N with L·N·R equal to the sub-hand's motion set (finite), else first-order."""
    base = [f for f in (left, right) if f.kind is not Kind.I]
    base_rank = _rank_at_identity(base, ctx.scale)
    need = dim - base_rank
    if need <= 0 or need > 3:
        return None, ""
    # 1-parameter subgroups whose twist lies in the motion's tangent space, not already in L·R
    base_tw = np.vstack([_scaled_basis(f, ctx.scale) for f in base]) if base else np.zeros((0, 6))
    cands = []
    for v in ctx.vocab:
        tw = _scaled_basis(v, ctx.scale)[0]
        if not _in_span(tw, tangent):
            continue
        if base_tw.shape[0] and _in_span(tw, base_tw):
            continue
        cands.append(v)
    sub = ctx.hand.subhand(fingers)
    locked = [c for c in ctx.locked if c in sub.coordinates]
    contained = {}
    for v in cands:
        contained[id(v)] = check(sub, Product((v,)), seed=ctx.seed, locked=locked).contained
    finite_c = [v for v in cands if contained[id(v)] == "finite"]
    tried = 0
    best_first = None
    for pool in (finite_c, cands):
        for combo in itertools.permutations(pool, need):
            facs = ([left] if left.kind is not Kind.I else []) + list(combo) + ([right] if right.kind is not Kind.I else [])
            if _rank_at_identity(facs, ctx.scale) != dim:
                continue
            tried += 1
            if tried > 40:
                break
            v = _verdict(ctx, fingers, facs)
            if v == "finite":
                return facs, "finite"
            if v == "first-order" and best_first is None:
                best_first = facs
        if tried > 40:
            break
    if best_first is not None:
        return best_first, "first-order"
    return None, ""


def _intersect_sets(ctx: _Ctx, a: _Set, b: _Set, fingers) -> tuple[_Set, list[tuple[str, str]], str]:
    """Parallel reduction of two motion sets; returns the set, its chain and the verdict."""
    head = f"{a.text} ∩ {b.text}"
    chain: list[tuple[str, str]] = [(head, "intersection of the two kinematic constraints")]
    dim, tangent = _subhand_dim_and_tangent(ctx, fingers)

    def done(factors, rule, verdict=None):
        factors = [f for f in factors if f.kind is not Kind.I]
        text = _text(factors)
        chain.append((text, rule))
        left, right = _left_right(factors) if factors else (sg.I(), sg.I())
        s = _Set(tuple(factors), left, right, dim, text)
        return s, chain, verdict or _verdict(ctx, fingers, factors)

    if a.factors is not None and b.factors is not None:
        if len(a.factors) == 1 and len(b.factors) == 1:
            res, rule = algebra.intersect_with_rule(a.factors[0], b.factors[0])
            return done([res], rule)
        if len(a.factors) == 1 and a.factors[0].kind is Kind.D:
            return done(list(b.factors), "{D} ∩ E = E")
        if len(b.factors) == 1 and b.factors[0].kind is Kind.D:
            return done(list(a.factors), "E ∩ {D} = E")
    # acting subgroups
    L, rl = algebra.intersect_with_rule(a.left, b.left)
    Rr, rr = algebra.intersect_with_rule(a.right, b.right)
    facs = [f for f in (L, Rr) if f.kind is not Kind.I]
    if len(facs) == 2:
        if algebra.includes(facs[1], facs[0]):
            facs = [facs[0]]
        elif algebra.includes(facs[0], facs[1]):
            facs = [facs[1]]
    rank = _rank_at_identity(facs, ctx.scale)
    lr_rule = (
        f"left-acting subgroups: {rl}; right-acting: {rr}; so "
        f"{_text(facs)} ⊆ {head}"
    )
    if rank == dim:
        return done(facs, lr_rule + f", and both have dimension {dim}")
    chain.append((f"{_text(facs)} ⊊ …", lr_rule + f" (dimension {rank} < {dim}: not all of it)"))
    # the tangent space may be a subgroup's algebra
    h = algebra.identify(numeric.to_palm_twists(numeric.build(ctx.hand.subhand(fingers)), tangent), ctx.hand.points())
    if h is not None and h.dim == dim:
        v = _verdict(ctx, fingers, [h])
        if v == "finite":
            return done([h], f"the tangent space at the reference is the Lie algebra of {h}; {h} lies in the motion set (finite check) and has its dimension {dim}", v)
    found, v = _search_middle(ctx, fingers, L, Rr, dim, tangent)
    if found is not None:
        why = (
            "a middle factor found among the hand's rotations and translations; "
            + ("the numeric check confirms it for finite displacements" if v == "finite" else "it agrees with the motion set only to first order (no finite product found)")
        )
        return done(found, why, v)
    text = f"{dim}-dimensional motion set" + (f" ⊇ {_text(facs)}" if facs else " (not a product of subgroups)")
    chain.append((text, "no sound product rule applies: numeric description (left- and right-acting subgroups kept)"))
    return _Set(None, L, Rr, dim, text), chain, "numeric"


def _order_fingers(sets: list[tuple[str, _Set]]) -> list[tuple[str, _Set]]:
    """Reduction order: start from the pair with the largest common left subgroup;
    limbs that are all of {D} go last (they do not constrain)."""
    if len(sets) <= 2:
        return sets
    def is_d(s):
        return s.factors is not None and len(s.factors) == 1 and s.factors[0].kind is Kind.D
    best = None
    for (i, a), (j, b) in itertools.combinations(enumerate(sets), 2):
        if is_d(a[1]) or is_d(b[1]):
            continue
        d = algebra.intersect(a[1].left, b[1].left).dim
        if best is None or d > best[0]:
            best = (d, i, j)
    if best is None:
        return sets
    _, i, j = best
    rest = [s for k, s in enumerate(sets) if k not in (i, j)]
    rest.sort(key=lambda s: is_d(s[1]))
    return [sets[i], sets[j]] + rest


def _reduce(ctx: _Ctx, prefix: str) -> tuple[_Set, list[Step], str]:
    hand = ctx.hand
    steps: list[Step] = []
    sets: list[tuple[str, _Set]] = []
    locked = bool(ctx.locked)
    for i, f in enumerate(hand.fingers, 1):
        fs, chain = serial_reduce(finger_factors(f, ctx.locked), ctx.scale)
        s2 = _with_s2(f, ctx.locked)
        if s2 is not None:  # the paper writes a universal joint as {S2(A1)} first
            chain = [(s2, "product of the pairs' subgroups, palm to object"),
                     (chain[0][0], "{S2(N)} = {R(N, a)}·{R(N, b)}: a universal joint is two rotations about axes meeting at N")] + chain[1:]
        dim = _rank_at_identity(fs, ctx.scale)
        left, right = _left_right(fs)
        text = _text(fs)
        verdict = _verdict(ctx, [f.name], fs)
        label = f"{prefix}S{i}"
        steps.append(Step(label, "serial", tuple(p for p, _ in _edge_labels(f)), (f.name,), tuple(chain), dim, verdict, locked))
        sets.append((f.name, _Set(tuple(fs), left, right, dim, text)))
    ordered = _order_fingers(sets)
    label_of = {name: f"{prefix}S{i}" for i, (name, _) in enumerate(sets, 1)}
    cur_names = [ordered[0][0]]
    cur = ordered[0][1]
    cur_label = label_of[ordered[0][0]]
    verdict = steps[[f.name for f in hand.fingers].index(ordered[0][0])].verdict
    for k, (name, s) in enumerate(ordered[1:], 1):
        fingers = cur_names + [name]
        res, chain, verdict = _intersect_sets(ctx, cur, s, fingers)
        label = f"{prefix}P{k}"
        steps.append(Step(label, "parallel", (cur_label, label_of[name]), tuple(fingers), tuple(chain), res.dim, verdict, locked))
        cur, cur_names, cur_label = res, fingers, label
    return cur, steps, verdict


def reduce_hand(hand: HandSpec, figures=None, seed: int = 0, verdicts: Verdicts | None = None) -> Reduction:
    """Reduce the graph of kinematic constraints of ``hand``; motion and uncontrollable motion.

    ``verdicts``: the :class:`~handsearch.engine.check.Verdicts` to check claims with (a
    caller's, to share checks it asks too; else a fresh one).
    """
    scale = hand.length_scale()
    vocab = tuple(_vocabulary(hand))
    verdicts = Verdicts() if verdicts is None else verdicts
    ctx = _Ctx(hand, scale, (), seed, vocab, verdicts)
    final, steps, verdict = _reduce(ctx, "")
    notes: list[str] = []
    if figures is not None and figures.reference_singular:
        notes.append("the reduction uses the reference pose, which is singular: its verdicts are taken there "
                     "(analysis.analyze derives at a generic configuration instead)")
    lctx = _Ctx(hand, scale, tuple(hand.actuated), seed, vocab, verdicts)
    if hand.actuated:
        lfinal, lsteps, lverdict = _reduce(lctx, "L")
        steps += lsteps
        unc = lfinal.text if lfinal.factors is not None else None
    else:
        unc, lverdict = final.text if final.factors is not None else None, verdict
    motion = final.text
    if final.factors is None:
        verdict = "numeric"

    if final.factors:
        desc = ", then ".join(prose(f) for f in final.factors)
    else:
        dim, tangent = _subhand_dim_and_tangent(ctx, [f.name for f in hand.fingers])
        gens = numeric.to_palm_twists(numeric.build(hand), tangent)
        desc = (
            f"numeric description: dimension {dim}; largest subgroups found acting on the left {final.left} "
            f"and on the right {final.right}; tangent at the reference spanned by: "
            + "; ".join(describe_twist(t, hand.points()).prose for t in gens)
        )
    return Reduction(
        motion=motion,
        verdict=verdict,
        description=desc,
        steps=tuple(steps),
        uncontrollable=unc,
        uncontrollable_verdict=lverdict if unc is not None else "numeric",
        graph=constraint_graph(hand),
        notes=tuple(notes),
        product=final.product,
    )
