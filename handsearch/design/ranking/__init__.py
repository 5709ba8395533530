"""Ranking (stage 4 of design/: space → layouts → screen → **ranking** → judge → export →
exhaustive | search): the table's rows and columns, feasibility, and the order.

``_table`` (the screen's rows, columns and stages), ``_rank`` (feasibility and rank),
``_ties`` (exact ties: ``place`` and ``tie_note``; the run's context for the report).

A row's columns are documented in ``results/README.md``.  Ranking is a stable sort:
feasible rows first, then the space's ``rank_by`` criteria in order, then the layout
key (so ties are broken the same way on every run and for any number of jobs).  Rows
equal on every criterion are exact ties: the key orders them (alphabetically, which is
arbitrary; a search's table orders them by the trial that first drew them), they share a
``place`` (the rank of the first of them) and ``tie_note`` says what tells them apart.

Examples
--------
>>> import pandas as pd
>>> from handsearch.design.space import Constraints, RankKey
>>> df = pd.DataFrame({"key": ["b", "a", "c"], "object_dof": [4, 4, 5], "n_actuators": [4, 4, 8],
...                    "uncontrollable_dof": [0, 0, 1], "primitives_met": [1, 1, 0],
...                    "required_missing": ["", "", ""], "reference_singular": [False] * 3,
...                    "controllable_dof": [4, 4, 4], "idle_dof": [0, 0, 0], "n_joints": [4, 4, 6]})
>>> out = rank(df, (RankKey("object_dof", True),), Constraints(max_actuators=6))
>>> out[["rank", "key", "feasible"]].values.tolist()
[[1, 'a', True], [2, 'b', True], [3, 'c', False]]
>>> out["place"].tolist(), out.loc[1, "tie_note"]
([1, 1, 3], 'ties #1; differs from it only in the key (b instead of a)')
"""

from __future__ import annotations

from handsearch.design.ranking._rank import feasibility, rank
from handsearch.design.ranking._table import (
    COLUMNS,
    DEX_DIGITS,
    JUDGED,
    STAGES,
    UNJUDGED,
    apply_refuted,
    primitive_columns,
    round_sig,
    screen_table,
)
from handsearch.design.ranking._ties import (
    FIGURES,
    TIE_COLUMNS,
    TIE_DETAIL,
    bound_texts,
    key_difference,
    mark_ties,
    places,
    run_context,
)

__all__ = [
    "COLUMNS",
    "DEX_DIGITS",
    "FIGURES",
    "JUDGED",
    "STAGES",
    "TIE_COLUMNS",
    "TIE_DETAIL",
    "UNJUDGED",
    "apply_refuted",
    "bound_texts",
    "feasibility",
    "key_difference",
    "mark_ties",
    "places",
    "primitive_columns",
    "rank",
    "round_sig",
    "run_context",
    "screen_table",
]
