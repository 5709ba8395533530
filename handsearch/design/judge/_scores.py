"""The judge and the full analysis of one layout: the numeric judge's generic figures and finite primitive checks, then
the symbolic analysis of the top.
"""

from __future__ import annotations

import pandas as pd

from handsearch.design import layouts
from handsearch.design.judge.ranges import apply_requirements, range_scores
from handsearch.design.layouts import Catalog
from handsearch.design.space import Space
from handsearch.design.space import primitives as prim
from handsearch.engine import numeric

__all__ = ["full_scores", "judge_scores", "trial_workspaces"]


def judge_scores(cat: Catalog, row: pd.Series, seed: int = 0) -> tuple[dict, numeric.NumericFigures]:
    """The judge's scores of one ranked layout (``stage = 'verified'``) and the numeric
    figures they rest on, which :func:`full_scores` can take again.

    Numeric generic figures and finite primitive checks: the columns they replace plus
    ``primitive_results``.
    """
    return _judge(_hand(cat, row), cat.space, seed)


def _judge(hand, space: Space, seed: int) -> tuple[dict, numeric.NumericFigures]:
    fig = numeric.figures(hand, seed=seed)
    pres = [prim.meets(hand, p, fig=fig, seed=seed) for p in space.primitives]
    met = [r.name for r in pres if r.met]
    req = space.constraints.required_primitives
    g, ref = fig.generic, fig.reference
    out = {
        "stage": "verified",
        "verified": True,
        "object_dof": int(g.object_dof),
        "uncontrollable_dof": int(g.uncontrollable_dof),
        "controllable_dof": int(g.object_dof - g.uncontrollable_dof),
        "idle_dof": int(g.idle_dof),
        "cgk_mobility": int(hand.cgk_mobility()),
        "reference_singular": bool(fig.reference_singular),
        "ref_object_dof": int(ref.object_dof),
        "ref_uncontrollable_dof": int(ref.uncontrollable_dof),
        "ref_idle_dof": int(ref.idle_dof),
        "primitives_met": len(met),
        "primitives": ";".join(met),
        "required_missing": ";".join(r for r in req if r not in met),
    }
    for r in pres:
        out[f"p_{r.name}"] = bool(r.met)
    out["primitive_results"] = [
        {"name": r.name, "motion": r.motion, "met": r.met, "contained": r.contained,
         "uncontrollable_overlap": r.uncontrollable_overlap}
        for r in pres
    ]
    if space.range_needs() != ((), ()):
        cols, res = range_scores(hand, space, set(met), seed=seed)
        out = apply_requirements({**out, **cols}, space)
        for r in out["primitive_results"]:
            r["met"] = bool(out[f"p_{r['name']}"])
            r["range_short"] = r["name"] not in out["primitives"].split(";") and r["name"] in met
        out["range_results"] = res
    return out, fig


def trial_workspaces(cat: Catalog, row: dict, seed: int = 0) -> dict:
    """A screened row (a search trial) with the workspace columns its space asks for, from the
    judge's engine (:func:`~handsearch.design.judge.ranges.range_scores`, the same seed: the
    judge finds the same numbers), its primitives short of a required workspace taken away;
    the row as is when the space asks for none.  (Its one-parameter ranges are the screen's
    estimate: :mod:`handsearch.design.screen._range_estimate`.)  The primitives followed are
    the row's (the screen's, after the batched finite test)."""
    if not cat.space.range_needs()[1]:
        return row
    met = {n for n in str(row.get("primitives") or "").split(";") if n}
    cols, _ = range_scores(_hand(cat, pd.Series(row)), cat.space, met, seed=seed, workspaces_only=True)
    return apply_requirements({**row, **cols}, cat.space)


def _hand(cat: Catalog, row: pd.Series):
    choices = [int(c) for c in str(row["choices"]).split()]
    return layouts.build_hand(cat, choices, actuated=tuple(str(row["actuated"]).split()))


def full_scores(cat: Catalog, row: pd.Series, seed: int = 0, analyse: bool = True, judged: dict | None = None,
                fig: numeric.NumericFigures | None = None) -> dict:
    """The judge's scores of one ranked layout (:func:`judge_scores`), and with ``analyse``
    (the final top-K) :func:`handsearch.analysis.analyze.analyze` too.

    The analysis adds the motion's composition, its verdict and the derivation
    (``stage = 'full'``); without it (the refinement of the ranking) only the figures and
    primitives (``stage = 'verified'``), which are the same numbers the full stage gives.
    Returns the columns it replaces plus ``primitive_results`` (and ``analysis``, the JSON
    of ``analyze``).  ``judged`` (this row's :func:`judge_scores` result, as its JSON reads
    back) and ``fig`` (the figures it rests on) give the full stage what the judge
    computed: the analysis then starts from them instead of computing them again (the same
    seed gives the same figures, so the same result).
    """
    hand = _hand(cat, row)
    if judged is None:
        out, fig = _judge(hand, cat.space, seed)
    else:
        out = dict(judged)
    if not analyse:
        return out
    from handsearch.analysis.analyze import analyze

    res = analyze(hand, seed=seed, figures=numeric.figures(hand, seed=seed) if fig is None else fig)
    prims = out.pop("primitive_results")
    out.update(
        stage="full",
        motion=str(res.motion),
        motion_verdict=str(res.motion_verdict),
        uncontrollable_motion=str(res.uncontrollable_motion),
        analysis=res.to_dict(),
        primitive_results=prims,
    )
    return out
