"""Feasibility and ranking: the space's constraints and ``rank_by`` order, exact ties ordered by the layout key
(alphabetical: arbitrary, the same on every run) and marked as ties (``place``, ``tie_note``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from handsearch.design.ranking._table import COLUMNS
from handsearch.design.ranking._ties import TIE_COLUMNS, bound_texts, mark_ties
from handsearch.design.space import Constraints, RankKey

__all__ = ["feasibility", "rank"]


def feasibility(df: pd.DataFrame, c: Constraints) -> tuple[pd.Series, pd.Series]:
    """Per row: feasible, and the violated constraints (``;``-joined, empty if none), from
    the space's one table of bounds (:meth:`~handsearch.design.space.Constraints.bounds`)."""
    viol = pd.Series([""] * len(df), index=df.index, dtype=object)
    for b in c.bounds():
        if b.kind == "number":
            bad = b.sign * (df[b.column] - b.bound) > 0
        elif b.kind == "count":
            bad = df[b.column] != ""
        else:
            bad = df[b.column].astype(bool)
        viol = viol.where(~bad, viol.where(viol == "", viol + ";") + b.name)
    return viol == "", viol


def rank(df: pd.DataFrame, rank_by: tuple[RankKey, ...], constraints: Constraints, ties: bool = True,
         tiebreak: str = "key") -> pd.DataFrame:
    """Rows sorted best first (feasible first, then ``rank_by``, then ``tiebreak``: the key, or
    a search's ``trial``), with ``rank``, ``place`` and ``tie_note``
    (:func:`~handsearch.design.ranking.mark_ties`: rows equal on every criterion share a place;
    ``tiebreak`` only orders them).  ``attrs['ranking']`` records the order and the constraints
    in words (what the report's ranking sentence says).

    ``ties=False`` leaves ``place`` and ``tie_note`` out: for the rankings a run makes on its
    way (the refinement's windows), whose ties nobody reads; the final table marks them."""
    feas, viol = feasibility(df, constraints)
    out = df.drop(columns=[c for c in TIE_COLUMNS if c in df.columns]).assign(feasible=feas.values,
                                                                             violations=viol.values)
    cols = ["feasible"] + [k.column for k in rank_by] + [tiebreak] + (["key"] if tiebreak != "key" else [])
    asc = [False] + [not k.descending for k in rank_by] + [True] * (len(cols) - 1 - len(rank_by))
    out = out.sort_values(cols, ascending=asc, kind="mergesort").reset_index(drop=True)
    out.insert(0, "rank", np.arange(1, len(out) + 1))
    order = [("feasible", True)] + [(k.column, k.descending) for k in rank_by]
    if ties:
        mark_ties(out, order, by=tiebreak)
    else:
        out.attrs["ranking"] = {**out.attrs.get("ranking", {}), "order": [("-" if d else "") + c for c, d in order]}
    extra = [c for c in out.columns if c not in COLUMNS]
    res = out[[c for c in COLUMNS if c in out.columns] + extra]
    res.attrs = {**df.attrs, "ranking": {**out.attrs["ranking"], "feasible_if": bound_texts(constraints)}}
    return res
