"""Parallel reduction: two motion sets intersected, each claim checked on its sub-hand."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from handsearch.algebra import rules as algebra
from handsearch.algebra import subgroups as sg
from handsearch.algebra.subgroups import Kind, Product, Subgroup
from handsearch.analysis._reduce.factors import (
    _label_axis,
    _left_right,
    _rank_at_identity,
    _scaled_basis,
    _text,
)
from handsearch.core import geom, linalg
from handsearch.core.tolerances import RANK_TOL
from handsearch.engine import numeric
from handsearch.engine.check import Verdicts, check
from handsearch.model.spec import HandSpec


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
            facs = (([left] if left.kind is not Kind.I else []) + list(combo)
                    + ([right] if right.kind is not Kind.I else []))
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
            return done([h], f"the tangent space at the reference is the Lie algebra of {h}; "
                             f"{h} lies in the motion set (finite check) and has its dimension {dim}", v)
    found, v = _search_middle(ctx, fingers, L, Rr, dim, tangent)
    if found is not None:
        why = (
            "a middle factor found among the hand's rotations and translations; "
            + ("the numeric check confirms it for finite displacements" if v == "finite"
               else "it agrees with the motion set only to first order (no finite product found)")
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
