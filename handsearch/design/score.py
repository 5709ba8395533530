"""Scores of layouts: screen rows, the full analysis of the top, feasibility and ranking.

A row's columns are documented in ``results/README.md``.  Ranking is a stable sort:
feasible rows first, then the space's ``rank_by`` criteria in order, then the layout
key (so ties are broken the same way on every run and for any number of jobs).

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
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import pandas as pd

from handsearch.design import generate
from handsearch.design import primitives as prim
from handsearch.design.generate import Catalog
from handsearch.design.screen import ScreenResult, _rename, choice_arrays
from handsearch.design.space import Constraints, RankKey, Space
from handsearch.engine import numeric

__all__ = [
    "COLUMNS",
    "JUDGED",
    "STAGES",
    "UNJUDGED",
    "apply_refuted",
    "feasibility",
    "full_scores",
    "judge_scores",
    "primitive_columns",
    "rank",
    "round_sig",
    "screen_table",
]

#: column order of ranked tables (p_<primitive> columns follow ``primitives``)
COLUMNS = (
    "rank", "key", "feasible", "violations", "stage", "verified",
    "object_dof", "controllable_dof", "uncontrollable_dof", "idle_dof", "cgk_mobility",
    "n_fingers", "n_joints", "n_actuators", "primitives_met", "primitives", "required_missing",
    "reference_singular", "dexterity",
    "ref_object_dof", "ref_uncontrollable_dof", "ref_idle_dof", "converged",
    "motion", "motion_verdict", "uncontrollable_motion",
    "topologies", "actuated", "choices",
)
DEX_DIGITS = 6
#: a row's ``stage``, least to most checked (``results/README.md``)
STAGES = ("screen", "finite-screen", "verified", "full")
UNJUDGED = STAGES[:2]  #: stages whose figures are the screen's (the judge has not seen the row)
JUDGED = STAGES[2:]  #: stages whose figures are the judge's


def round_sig(x: np.ndarray, digits: int = DEX_DIGITS) -> np.ndarray:
    """Round to ``digits`` significant digits (stable text in the CSV)."""
    x = np.asarray(x, dtype=float)
    out = np.zeros_like(x)
    nz = x != 0
    mag = np.floor(np.log10(np.abs(x[nz])))
    f = 10.0 ** (digits - 1 - mag)
    out[nz] = np.round(x[nz] * f) / f
    return out


def screen_table(cat: Catalog, L: np.ndarray, res: ScreenResult) -> pd.DataFrame:
    """One row per screened layout (``stage = 'screen'``)."""
    L = np.asarray(L)
    B, m = L.shape if L.size else (0, 0)
    names = [p.name for p in cat.space.primitives]
    txt = _choice_texts(cat)
    keys = ["|".join(s) for s in zip(*(txt.keys[L[:, i]] for i in range(m)))] if B else []
    tops = ["|".join(s) for s in zip(*(txt.topologies[L[:, i]] for i in range(m)))] if B else []
    acts = _actuated_texts(cat, L, res.actuated, txt)
    pm = res.primitives
    req = cat.space.constraints.required_primitives
    codes = pm.astype(np.int64) @ (1 << np.arange(len(names), dtype=np.int64)) if B else np.zeros(0, np.int64)
    met = {k: ";".join(n for j, n in enumerate(names) if k >> j & 1) for k in np.unique(codes).tolist()}
    gone = {k: ";".join(r for r in req if r not in set(t.split(";"))) for k, t in met.items()}
    prim_txt = [met[k] for k in codes.tolist()]
    missing = [gone[k] for k in codes.tolist()]
    df = pd.DataFrame({
        "key": keys,
        "stage": "screen",
        "verified": False,
        "object_dof": res.object_dof.astype(int),
        "controllable_dof": res.controllable_dof.astype(int),
        "uncontrollable_dof": res.uncontrollable_dof.astype(int),
        "idle_dof": res.idle_dof.astype(int),
        "cgk_mobility": (6 * (1 - m) + res.n_coordinates).astype(int),
        "n_fingers": np.full(B, m, int),
        "n_joints": res.n_joints.astype(int),
        "n_actuators": res.actuated.sum(1).astype(int),
        "primitives_met": pm.sum(1).astype(int),
        "primitives": prim_txt,
        "required_missing": missing,
        "reference_singular": res.reference_singular.astype(bool),
        "dexterity": round_sig(res.dexterity),
        "ref_object_dof": res.ref_object_dof.astype(int),
        "ref_uncontrollable_dof": res.ref_uncontrollable_dof.astype(int),
        "ref_idle_dof": res.ref_idle_dof.astype(int),
        "converged": res.converged.astype(bool),
        "motion": "",
        "motion_verdict": "",
        "uncontrollable_motion": "",
        "topologies": tops,
        "actuated": acts,
        "choices": [" ".join(s) for s in zip(*(txt.numbers[L[:, i]] for i in range(m)))] if B else [],
    })
    for k, n in enumerate(names):
        df[f"p_{n}"] = pm[:, k].astype(bool)
    return df


@dataclass(frozen=True, slots=True, eq=False)
class _ChoiceTexts:
    """Per choice of a catalog, the text its rows are made of (object arrays, by choice)."""

    keys: np.ndarray  #: ``base:label`` (:func:`handsearch.design.generate.layout_key`'s parts)
    topologies: np.ndarray
    numbers: np.ndarray  #: the choice number
    pieces: dict = field(default_factory=dict)  #: (finger, choice, actuated bits) -> names


@lru_cache(maxsize=8)
def _choice_texts(cat: Catalog) -> _ChoiceTexts:
    d = cat.designs
    return _ChoiceTexts(np.array([f"{x.base}:{x.label}" for x in d], dtype=object),
                        np.array([x.topology for x in d], dtype=object),
                        np.array([str(c) for c in range(len(d))], dtype=object))


def _actuated_texts(cat: Catalog, L: np.ndarray, actuated: np.ndarray, txt: _ChoiceTexts) -> list[str]:
    """``" ".join(ScreenResult.actuated_names(...))`` of every row, from per-finger pieces
    (a finger's choice and actuated columns give its names)."""
    B, m = L.shape if L.size else (0, 0)
    if not B:
        return []
    kc = actuated.shape[1] // m
    bits = actuated.reshape(B, m, kc).astype(np.int64) @ (1 << np.arange(kc, dtype=np.int64))
    names = choice_arrays(cat).names
    out: list[list[str]] = [[] for _ in range(B)]
    for i in range(m):
        for b, (c, k) in enumerate(zip(L[:, i].tolist(), bits[:, i].tolist())):
            piece = txt.pieces.get((i, c, k))
            if piece is None:
                piece = txt.pieces[(i, c, k)] = " ".join(
                    _rename(nm, i + 1) for j, nm in enumerate(names[c]) if k >> j & 1)
            if piece:
                out[b].append(piece)
    return [" ".join(p) for p in out]


def primitive_columns(space: Space) -> list[str]:
    """The table's per-primitive columns ``p_<name>``, in the space's order."""
    return [f"p_{p.name}" for p in space.primitives]


def apply_refuted(df: pd.DataFrame, rows: np.ndarray, refuted: np.ndarray, space: Space) -> None:
    """Clear the primitives the batched finite test refuted, in place (``stage = 'finite-screen'``).

    ``rows`` are positions in ``df`` (screen rows), ``refuted`` their ``(len(rows),
    n_primitives)`` answer of :func:`handsearch.design.finite.finite_refuted`.  The
    primitive columns (``p_*``, ``primitives``, ``primitives_met``, ``required_missing``) are
    recomputed; the figures stay the screen's.

    Examples
    --------
    >>> from handsearch.design.space import loads
    >>> sp = loads("{name: s, fingers: 1, finger: {topologies: [R], axes: [z]}, primitives: [twist, lift]}")
    >>> df = pd.DataFrame({"stage": ["screen"], "p_twist": [True], "p_lift": [True], "primitives": ["twist;lift"],
    ...                    "primitives_met": [2], "required_missing": [""]})
    >>> apply_refuted(df, np.array([0]), np.array([[False, True]]), sp)
    >>> df.loc[0, "stage"], df.loc[0, "primitives"], int(df.loc[0, "primitives_met"])
    ('finite-screen', 'twist', 1)
    """
    names = [p.name for p in space.primitives]
    if not len(rows):
        return
    cols = primitive_columns(space)
    pm = df[cols].to_numpy(bool)[rows] & ~np.asarray(refuted, bool)
    req = space.constraints.required_primitives
    text = [";".join(n for n, on in zip(names, r) if on) for r in pm]
    idx = df.index[rows]
    for n, c in enumerate(cols):
        df.loc[idx, c] = pm[:, n]
    df.loc[idx, "primitives"] = text
    df.loc[idx, "primitives_met"] = pm.sum(1).astype(int)
    df.loc[idx, "required_missing"] = [";".join(r for r in req if r not in set(t.split(";"))) for t in text]
    df.loc[idx, "stage"] = "finite-screen"


def feasibility(df: pd.DataFrame, c: Constraints) -> tuple[pd.Series, pd.Series]:
    """Per row: feasible, and the violated constraints (``;``-joined, empty if none)."""
    checks = [
        ("max_actuators", "n_actuators", "le"),
        ("max_joints", "n_joints", "le"),
        ("min_object_dof", "object_dof", "ge"),
        ("min_controllable_dof", "controllable_dof", "ge"),
        ("max_uncontrollable_dof", "uncontrollable_dof", "le"),
        ("max_idle_dof", "idle_dof", "le"),
        ("min_primitives_met", "primitives_met", "ge"),
    ]
    viol = pd.Series([""] * len(df), index=df.index, dtype=object)

    def add(mask, text):
        nonlocal viol
        viol = viol.where(~mask, viol.where(viol == "", viol + ";") + text)

    for name, col, op in checks:
        bound = getattr(c, name)
        if bound is None:
            continue
        bad = df[col] > bound if op == "le" else df[col] < bound
        add(bad, name)
    if c.required_primitives:
        add(df["required_missing"] != "", "required_primitives")
    if not c.allow_reference_singular:
        add(df["reference_singular"].astype(bool), "allow_reference_singular")
    return viol == "", viol


def rank(df: pd.DataFrame, rank_by: tuple[RankKey, ...], constraints: Constraints) -> pd.DataFrame:
    """Rows sorted best first (feasible first, then ``rank_by``, then key), with ``rank``."""
    feas, viol = feasibility(df, constraints)
    out = df.assign(feasible=feas.values, violations=viol.values)
    cols = ["feasible"] + [k.column for k in rank_by] + ["key"]
    asc = [False] + [not k.descending for k in rank_by] + [True]
    out = out.sort_values(cols, ascending=asc, kind="mergesort").reset_index(drop=True)
    out.insert(0, "rank", np.arange(1, len(out) + 1))
    extra = [c for c in out.columns if c not in COLUMNS]
    return out[[c for c in COLUMNS if c in out.columns] + extra]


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
    return out, fig


def _hand(cat: Catalog, row: pd.Series):
    choices = [int(c) for c in str(row["choices"]).split()]
    return generate.build_hand(cat, choices, actuated=tuple(str(row["actuated"]).split()))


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
