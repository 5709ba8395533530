"""Exact ties of a ranked table and what the report needs to know about its run.

Rows equal on every ranking criterion (``feasible``, the search's ``pareto``, the space's
``rank_by`` columns) are *exact ties*: their order is the layout key's (alphabetical, so
arbitrary but the same on every run).  :func:`mark_ties` gives them one ``place`` (the rank
of the first of them) and a ``tie_note`` naming what separates them; :func:`run_context` is
the run's space and seed, as plain data the report reads (``DataFrame.attrs['run']``).

Examples
--------
>>> key_difference("0:UR(n,t,t)/40/point|1:UR(n,t,t)/40/point", "0:UR(n,t,t)/40/point|1:UR(t,n,t)/40/point")
"the axis order of A2's U joint"
>>> key_difference("0:RR(t,t)/40/point|1:RR(t,n)/40/point", "0:RR(t,t)/40/point|1:RR(t,t)/40/point")
"B2's axis (t instead of n)"
>>> key_difference("0:RR(t,t)/40/point", "0:UR(t,t,t)/30/point")
"finger 1's chain (UR instead of RR) and length (30 instead of 40)"
>>> import pandas as pd
>>> df = pd.DataFrame({"rank": [1, 2, 3], "key": ["0:R(t)/4/point", "0:R(n)/4/point", "0:R(x)/4/point"],
...                    "feasible": [True, True, True], "object_dof": [2, 2, 1]})
>>> mark_ties(df, [("feasible", True), ("object_dof", True)])
>>> df[["place", "tie_note"]].values.tolist()  # doctest: +NORMALIZE_WHITESPACE
[[1, 'tied with #2 (equal on every ranking criterion; listed in alphabetical order of key, which is arbitrary)'],
 [1, "ties #1; differs from it only in A1's axis (n instead of t)"], [3, '']]
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

from handsearch.design.layouts import JOINT_LETTERS
from handsearch.design.space import LIBRARY, Constraints, Space

__all__ = ["FIGURES", "TIE_COLUMNS", "TIE_DETAIL", "TIE_ORDER", "bound_texts", "key_difference", "mark_ties", "places",
           "run_context"]

TIE_COLUMNS = ("place", "tie_note")  #: the columns :func:`mark_ties` writes

TIE_DETAIL = 1000  #: ranks down to which a tie note spells out how a key differs (below: "its key")

#: columns compared between tied rows (besides the key): a difference is named in the note
FIGURES = ("object_dof", "controllable_dof", "uncontrollable_dof", "idle_dof", "cgk_mobility", "n_fingers",
           "n_joints", "n_actuators", "primitives", "reference_singular", "dexterity", "ref_object_dof",
           "ref_uncontrollable_dof", "ref_idle_dof", "converged", "stage", "verified", "motion", "motion_verdict",
           "uncontrollable_motion")

_SLOTS = {"U": 2, "S": 0}  #: axis slots of a joint letter (others: one)
_PART = re.compile(r"^(?P<base>[^:()]+):(?P<top>[A-Z]+)\((?P<axes>.*)\)(?P<rest>(?:/[^/]*)*)$")


def places(df: pd.DataFrame, columns: list[str]) -> np.ndarray:
    """Per row of a ranked table (sorted, with ``rank``): the rank of the first row of its
    run of rows equal on every one of ``columns`` (two missing values count as equal)."""
    return df["rank"].to_numpy(np.int64)[_starts(df, columns)]


def _starts(df: pd.DataFrame, columns: list[str]) -> np.ndarray:
    """Per row, the position of the first row of its run of rows equal on ``columns``."""
    n = len(df)
    if not n:
        return np.zeros(0, np.int64)
    new = np.zeros(n, bool)
    new[0] = True
    for c in columns:
        v = df[c].to_numpy()
        a, b = v[1:], v[:-1]
        diff = np.asarray(a != b, bool)
        if v.dtype.kind == "f":
            diff &= ~(np.isnan(a) & np.isnan(b))
        new[1:] |= diff
    return np.maximum.accumulate(np.where(new, np.arange(n), 0))


def _split_axes(text: str) -> list[str]:
    """Axis labels of a key's ``(…)``, split at commas outside brackets (``[1,1,0]`` is one)."""
    out, depth, cur = [], 0, ""
    for ch in text:
        depth += (ch == "[") - (ch == "]")
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    return out + [cur] if text else out


def _joints(top: str, axes: list[str]) -> list[tuple[str, list[str]]]:
    """(joint letter, its axis labels) of a chain, palm side first."""
    out, i = [], 0
    for t in top:
        k = _SLOTS.get(t, 1)
        out.append((t, axes[i:i + k]))
        i += k
    return out


def _finger_difference(j: int, a: str, b: str) -> list[str]:
    """What finger ``j`` (1-based) of key part ``b`` changes from part ``a``."""
    pa, pb = _PART.match(a), _PART.match(b)
    if pa is None or pb is None:
        return [f"finger {j} ({b} instead of {a})"]
    own: list[str] = []  # the finger's own words: chain, length, contact
    out: list[str] = []
    if pa["base"] != pb["base"]:
        own.append(f"base ({pb['base']} instead of {pa['base']})")
    if pa["top"] != pb["top"]:
        own.append(f"chain ({pb['top']} instead of {pa['top']})")
    else:
        ja, jb = _joints(pa["top"], _split_axes(pa["axes"])), _joints(pb["top"], _split_axes(pb["axes"]))
        for n, ((t, xa), (_, xb)) in enumerate(zip(ja, jb)):
            if xa == xb:
                continue
            name = f"{JOINT_LETTERS[n] if n < len(JOINT_LETTERS) else '?'}{j}"
            if len(xa) == 2 and xa == xb[::-1]:
                out.append(f"the axis order of {name}'s {t} joint")
            else:
                word = "axis" if len(xa) == 1 else "axes"
                out.append(f"{name}'s {word} ({','.join(xb)} instead of {','.join(xa)})")
    ra, rb = pa["rest"].split("/")[1:], pb["rest"].split("/")[1:]
    words = ["length", "contact"]
    for n, (x, y) in enumerate(zip(ra, rb)):
        if x != y:
            what = words[n] if n < len(words) else {"h": "contact height", "c": "contact radius"}.get(y[:1], "key")
            own.append(f"{what} ({y} instead of {x})")
    if len(ra) != len(rb):
        own.append(f"key ({pb['rest']} instead of {pa['rest']})")
    if own:
        out.insert(0, f"finger {j}'s " + " and ".join(own))
    return out


def _join(words: list[str]) -> str:
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]


def _part_words(j: int, pa: str, pb: str) -> list[str]:
    """What key part ``pb`` changes from ``pa`` (finger ``j`` when it is a finger's part)."""
    if pa == pb:
        return []
    if ":" in pa.partition("(")[0]:
        return _finger_difference(j, pa, pb)
    return [f"{'the palm' if pa.startswith('palm') else 'the key'} ({pb} instead of {pa})"]


def key_difference(a: str, b: str, memo: dict | None = None) -> str:
    """What layout key ``b`` changes from ``a``, in words (joints named as in the built hand:
    ``A2`` is finger 2's first joint); ``memo`` keeps the words of each pair of key parts
    (a table's keys are made of few distinct parts)."""
    xa, xb = a.split("|"), b.split("|")
    if len(xa) != len(xb):
        return f"the number of fingers or palm parameters ({len(xb)} key parts instead of {len(xa)})"
    memo = {} if memo is None else memo
    palm = int(xa[0].startswith("palm"))
    out: list[str] = []
    for f, (pa, pb) in enumerate(zip(xa, xb)):
        if pa != pb:
            got = memo.get((f - palm, pa, pb))
            if got is None:
                got = memo[(f - palm, pa, pb)] = _part_words(f + 1 - palm, pa, pb)
            out += got
    return _join(out) if out else "nothing (the same key)"


#: how the rows of a tie are listed, by the column that orders them (:func:`mark_ties`'s ``by``)
TIE_ORDER = {"key": "listed in alphabetical order of key, which is arbitrary",
             "trial": "listed in the order the search first drew them (trial number), as optuna lists them"}


def mark_ties(df: pd.DataFrame, order: list[tuple[str, bool]], by: str = "key") -> None:
    """Write ``place`` and ``tie_note`` into a ranked table (sorted, with ``rank``), in place,
    and record the order in ``df.attrs['ranking']['order']`` (``-column``: larger first).

    ``order`` is the sort's criteria, best first: ``(column, descending)`` pairs; ``by`` the
    column that orders the rows of a tie (:data:`TIE_ORDER`).  A row
    equal to the row above it on all of them shares its place; the first row of a tie names
    the others, the others name the first and how their key differs from its key (spelt out
    for the first :data:`TIE_DETAIL` ranks; further down only "its key") and any of
    :data:`FIGURES` that differs (none of them a criterion).
    """
    cols = [c for c, _ in order]
    start = _starts(df, cols)
    rank = df["rank"].to_numpy(np.int64)
    place = rank[start]
    n = len(df)
    notes = np.full(n, "", dtype=object)
    if n:
        size = np.bincount(start, minlength=n)[start]
        first = start == np.arange(n)
        for i in np.flatnonzero((size > 1) & first).tolist():
            others = f"#{rank[i + 1]}" + (f"–#{rank[i + size[i] - 1]}" if size[i] > 2 else "")
            notes[i] = f"tied with {others} (equal on every ranking criterion; {TIE_ORDER[by]})"
        member = np.flatnonzero((size > 1) & ~first)
        if len(member):
            s = start[member]
            figs = [c for c in FIGURES if c in df.columns and c not in cols]
            bits = np.zeros(len(member), np.int64)
            for k, c in enumerate(figs):
                v = df[c].to_numpy()
                bits |= np.asarray(v[member] != v[s], bool).astype(np.int64) << k
            keys = df["key"].to_numpy()
            detail = rank[member] <= TIE_DETAIL
            memo: dict = {}
            for m, i, lead, b, d in zip(range(len(member)), member.tolist(), s.tolist(), bits.tolist(),
                                        detail.tolist()):
                if not d:  # the rest below, one text per (lead, figures) pair
                    break
                also = ", ".join(c for k, c in enumerate(figs) if b >> k & 1)
                diff = key_difference(str(keys[lead]), str(keys[i]), memo)
                notes[i] = (f"ties #{rank[lead]}; differs from it "
                            + (f"in {diff}; also in {also} (not ranking criteria)" if also else f"only in {diff}"))
            rest = ~detail
            if rest.any():
                pair = s[rest] * (1 << len(figs)) + bits[rest]
                got, inv = np.unique(pair, return_inverse=True)
                texts = []
                for p in got.tolist():
                    lead, b = divmod(p, 1 << len(figs))
                    also = ", ".join(c for k, c in enumerate(figs) if b >> k & 1)
                    texts.append(f"ties #{rank[lead]}; differs from it " + (
                        f"in its key; also in {also} (not ranking criteria)" if also else "only in its key"))
                notes[member[rest]] = np.array(texts, dtype=object)[inv.reshape(-1)]
    df["place"] = place
    df["tie_note"] = pd.Series(notes, index=df.index, dtype=str)
    df.attrs["ranking"] = {**df.attrs.get("ranking", {}),
                           "order": [("-" if d else "") + c for c, d in order], "tiebreak": by}


def bound_texts(constraints: Constraints) -> list[str]:
    """The constraints of a space in words (``at most 6 actuators``), in the order violations are listed."""
    nouns = {"n_actuators": "actuators", "n_joints": "joints", "object_dof": "object DOF",
             "controllable_dof": "controllable DOF", "uncontrollable_dof": "uncontrollable DOF",
             "idle_dof": "idle DOF", "primitives_met": "primitives met"}
    out = []
    for b in constraints.bounds():
        if b.kind == "number":
            v = f"{b.bound:g}" if isinstance(b.bound, float) else str(b.bound)
            out.append(f"{'at most' if b.sign > 0 else 'at least'} {v} {nouns.get(b.column, b.column)}")
        elif b.kind == "count":
            out.append("meets " + ", ".join(constraints.required_primitives))
        else:
            out.append("regular at the reference pose")
    return out


def run_context(space: Space, seed: int) -> dict:
    """What the report says about a run beyond its table, as plain (JSON) data: the space's
    name and description (its question), its primitives (name, motion, meaning), the seed and
    the search's objectives (``-col``: maximised; none: one score from ``rank_by``).

    Put on a ranked table as ``table.attrs['run']``; the writers of
    :mod:`handsearch.report` read it (it rides along into ``ranked.parquet``'s metadata).

    >>> from handsearch.design.space import load_space
    >>> c = run_context(load_space("search_spaces/quickstart.yaml"), 0)
    >>> c["description"][:21], c["primitives"][0], c["seed"]
    ('Two opposed fingers (', ['twist', 'R(O,z)', 'turn about the palm normal through O (screwdriver)'], 0)
    """
    prims = []
    for p in space.primitives:
        lib = LIBRARY.get(p.name)
        prims.append([p.name, p.motion, lib.doc if lib is not None and lib.motion == p.motion else ""])
    return {"name": space.name, "description": space.description, "primitives": prims, "seed": int(seed),
            "objectives": [str(k) for k in space.objectives]}
