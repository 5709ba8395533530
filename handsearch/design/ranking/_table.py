"""Rows of the ranked table: the screen's rows, their columns and stages, the primitives the batched finite test
refuted.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import pandas as pd

from handsearch.design.layouts import Catalog
from handsearch.design.screen import ScreenResult, choice_arrays
from handsearch.design.screen._arrays import _rename
from handsearch.design.space import Space

__all__ = ["COLUMNS", "DEX_DIGITS", "JUDGED", "STAGES", "UNJUDGED", "apply_refuted", "primitive_columns", "round_sig",
           "screen_table"]


#: column order of ranked tables (p_<primitive> columns follow ``primitives``)
COLUMNS = (
    "rank", "place", "key", "feasible", "violations", "stage", "verified",
    "object_dof", "controllable_dof", "uncontrollable_dof", "idle_dof", "cgk_mobility",
    "n_fingers", "n_joints", "n_actuators", "primitives_met", "primitives", "required_missing",
    "reference_singular", "dexterity",
    "ref_object_dof", "ref_uncontrollable_dof", "ref_idle_dof", "converged",
    "motion", "motion_verdict", "uncontrollable_motion",
    "topologies", "actuated", "choices", "tie_note",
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
    est = res.ranges or {}
    for c in cat.space.range_columns():  # the screen's estimate; workspaces the judge's only (empty until then)
        df[c] = est.get(c, np.nan)
    return df


@dataclass(frozen=True, slots=True, eq=False)
class _ChoiceTexts:
    """Per choice of a catalog, the text its rows are made of (object arrays, by choice)."""

    keys: np.ndarray  #: ``base:label`` (:func:`handsearch.design.layouts.layout_key`'s parts)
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
    n_primitives)`` answer of :func:`handsearch.design.screen.finite.finite_refuted`.  The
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
