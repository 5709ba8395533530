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

from dataclasses import dataclass, field

import networkx as nx

from handsearch.algebra.describe import describe_twist, prose
from handsearch.algebra.subgroups import Product
from handsearch.analysis._reduce.factors import (
    _left_right,
    _rank_at_identity,
    _text,
    finger_factors,
)
from handsearch.analysis._reduce.graph import _edge_labels, _with_s2, constraint_graph
from handsearch.analysis._reduce.parallel import (
    _Ctx,
    _intersect_sets,
    _order_fingers,
    _Set,
    _subhand_dim_and_tangent,
    _verdict,
    _vocabulary,
)
from handsearch.analysis._reduce.serial import serial_reduce
from handsearch.engine import numeric
from handsearch.engine.check import Verdicts
from handsearch.model.spec import HandSpec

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


# --------------------------------------------------------------------------- the reduction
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
                     (chain[0][0], ("{S2(N)} = {R(N, a)}·{R(N, b)}: "
                                    "a universal joint is two rotations about axes meeting at N"))] + chain[1:]
        dim = _rank_at_identity(fs, ctx.scale)
        left, right = _left_right(fs)
        text = _text(fs)
        verdict = _verdict(ctx, [f.name], fs)
        label = f"{prefix}S{i}"
        steps.append(Step(label, "serial", tuple(p for p, _ in _edge_labels(f)), (f.name,), tuple(chain), dim,
                          verdict, locked))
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
        steps.append(Step(label, "parallel", (cur_label, label_of[name]), tuple(fingers), tuple(chain), res.dim,
                          verdict, locked))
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
