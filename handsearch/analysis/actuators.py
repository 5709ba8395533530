"""Actuator sets: which K-subsets of a hand's actuators make it rigid when locked.

The actuators are :attr:`~handsearch.model.spec.HandSpec.actuable`: the 1-DOF joints, and
each coupling as one actuator (locking it holds its group,
:meth:`~handsearch.model.spec.HandSpec.lock_rows`).

Examples
--------
>>> from handsearch.model.handfile import load_hand
>>> rep = actuator_sets(load_hand("search_spaces/hands/2F-2RR.yaml"), 3)
>>> rep.total, len(rep.rigid)
(4, 0)

At a singular reference the picture can differ: every 3-subset of the 3F-3RR hand is rigid
generically, but half of them lose control at its reference pose (first order), and four
of those move finitely there:

>>> rep = actuator_sets(load_hand("search_spaces/hands/3F-3RR.yaml"), 3)
>>> len(rep.rigid), len(rep.reference_not_rigid)
(20, 10)
>>> [(d["joints"], d["motion"], d["verdict"]) for d in rep.reference_not_rigid][0]
(['A1', 'B1', 'A2'], '{R(C1, c1c2)}', 'finite')
>>> sum(d["finite"] for d in rep.reference_not_rigid)
4

Every subset in one list, generic and reference figures side by side (``actuators`` prints it
as its table):

>>> s = rep.subsets()[0]
>>> s["joints"], s["uncontrollable_dof"], s["reference_dof"], s["reference_finite"]
(['A1', 'B1', 'A2'], 0, 1, True)
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from handsearch.algebra.describe import describe
from handsearch.algebra.subgroups import Product
from handsearch.engine import numeric
from handsearch.engine.check import contained_in_motion
from handsearch.model.spec import HandSpec

__all__ = ["ActuatorReport", "actuator_sets"]


@dataclass(frozen=True, slots=True)
class ActuatorReport:
    """Which K-subsets of the actuators make the hand rigid when locked."""

    hand: str
    size: int
    total: int
    rigid: tuple[tuple[str, ...], ...]
    not_rigid: tuple[dict, ...]
    #: subsets that leave motion at the reference pose (first order), each with ``finite``
    #: (does that motion extend to finite displacements?) and its ``verdict``
    reference_not_rigid: tuple[dict, ...] = ()
    #: the actuators the subsets are drawn from, in the hand's order
    actuators: tuple[str, ...] = ()

    def subsets(self) -> list[dict]:
        """Every subset, in the order of ``itertools.combinations(actuators, size)``, with
        its generic figures (``uncontrollable_dof``, ``motion``, ``description``: ``{I}`` when
        rigid) and those at the reference pose (``reference_dof``, ``reference_motion``,
        ``reference_description``, and ``reference_finite``, ``reference_verdict``: ``None``
        when rigid there)."""
        generic = {tuple(d["joints"]): d for d in self.not_rigid}
        at_ref = {tuple(d["joints"]): d for d in self.reference_not_rigid}
        rigid = {"uncontrollable_dof": 0, "motion": "{I}", "description": "no motion (rigid)"}
        out = []
        for subset in itertools.combinations(self.actuators, self.size):
            g, r = generic.get(subset, rigid), at_ref.get(subset)
            out.append({
                "joints": list(subset),
                "uncontrollable_dof": g["uncontrollable_dof"], "motion": g["motion"], "description": g["description"],
                "reference_dof": r["uncontrollable_dof"] if r else 0,
                "reference_motion": r["motion"] if r else rigid["motion"],
                "reference_description": r["description"] if r else rigid["description"],
                "reference_finite": r["finite"] if r else None,
                "reference_verdict": r["verdict"] if r else None,
            })
        return out

    def to_dict(self) -> dict:
        return {
            "hand": self.hand,
            "size": self.size,
            "total": self.total,
            "rigid": [list(r) for r in self.rigid],
            "not_rigid": [dict(d) for d in self.not_rigid],
            "reference_not_rigid": [dict(d) for d in self.reference_not_rigid],
            "actuators": list(self.actuators),
            "subsets": self.subsets(),
        }


def _at_reference(hand: HandSpec, subset: tuple[str, ...], twists: np.ndarray, pts, seed: int) -> dict:
    """What the locked hand can still do at the reference pose: first order, and finite?

    The motion is finite when its subgroup is contained in the locked hand's finite motion
    set (:func:`~handsearch.engine.check.contained_in_motion`), or, with no subgroup, when
    every tangent direction at the reference extends (:func:`~handsearch.engine.numeric.regular`).
    """
    d = describe(twists, pts)
    if d.subgroup is not None:
        verdict = contained_in_motion(hand, Product((d.subgroup,)), seed=seed, locked=subset)
    else:
        lm = numeric.build(hand, locked=subset)
        verdict = "finite" if numeric.regular(lm, numeric.reference_config(lm)) else "first-order"
    return {
        "joints": list(subset),
        "uncontrollable_dof": len(twists),
        "motion": d.notation,
        "description": d.prose,
        "finite": verdict == "finite",
        "verdict": verdict,
    }


def actuator_sets(hand: HandSpec, size: int, seed: int = 0, samples: int = 5) -> ActuatorReport:
    """Lock every ``size``-subset of the actuators and report what still moves.

    Figures are generic (the mode over sampled configurations of the closed chain); the
    motion left is described at the reference pose.  The tangent of the closure manifold is
    taken once per configuration, and each set costs one small SVD there
    (:func:`~handsearch.engine.numeric.held_twists`).  ``reference_not_rigid`` lists the
    subsets that leave motion *at the reference pose* (an actuation singularity there when
    the subset is rigid generically), each with whether that motion is finite.
    """
    joints = hand.actuable
    if not 0 <= size <= len(joints):
        raise ValueError(f"--size must be between 0 and {len(joints)} (the hand's actuators), got {size}")
    model = numeric.build(hand)
    tangents = [numeric.tangent(model, c) for c in numeric.sample_configs(model, samples, seed)]
    ref = numeric.tangent(model, numeric.reference_config(model))
    rows = {a: model.lock_rows([a]) for a in joints}
    pts = hand.points()
    rigid, not_rigid, at_ref = [], [], []
    for subset in itertools.combinations(joints, size):
        L = np.vstack([rows[a] for a in subset]) if subset else np.zeros((0, model.n))
        dofs = [len(numeric.held_twists(model, K, L)) for K in tangents]
        dof = max(set(dofs), key=lambda k: (dofs.count(k), k))
        tw = numeric.held_twists(model, ref, L)
        if len(tw):
            at_ref.append(_at_reference(hand, subset, numeric.to_palm_twists(model, tw), pts, seed))
        if dof == 0:
            rigid.append(subset)
            continue
        d = describe(numeric.to_palm_twists(model, tw), pts) if len(tw) == dof else None
        not_rigid.append(
            {
                "joints": list(subset),
                "uncontrollable_dof": dof,
                "motion": d.notation if d else f"{dof}-dimensional motion (at a generic configuration)",
                "description": d.prose if d else "",
            }
        )
    return ActuatorReport(
        hand.name, size, math.comb(len(joints), size), tuple(rigid), tuple(not_rigid), tuple(at_ref), tuple(joints)
    )
