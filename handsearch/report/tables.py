"""Write a run's tables: ranked CSV/Parquet/Markdown, hand files and the manifest.

Files (documented column by column in ``results/README.md``)::

    ranked.csv  ranked.parquet  ranked.md  report.html  manifest.json
    hands/rank-0001.yaml ...    figures/rank-0001.png ...

The report is :mod:`handsearch.report.html`, the drawings :mod:`handsearch.report.drawings`.
``ranked.csv`` depends only on the rows (never on timings, paths or the number of jobs).
"""

from __future__ import annotations

import inspect
import json
from pathlib import Path

import numpy as np
import pandas as pd

from handsearch.core.files import atomic_parquet, atomic_write
from handsearch.model.handfile import dump_hand
from handsearch.model.spec import HandSpec

__all__ = ["MARKS", "MD_COLUMNS", "MD_ROWS", "answer_lines", "configurations", "default_of", "display_rows",
           "format_cell", "place_texts",
           "population", "primitive_names", "primitive_states", "provisional", "rank_list", "rows_line",
           "rule_sentence", "stage_legend", "write_hands", "write_manifest", "write_markdown", "write_tables"]

MD_ROWS = 30
#: the shown columns (``primitives``: one ✓/✗ column per target primitive, :data:`MARKS`)
MD_COLUMNS = (
    "place", "rank", "key", "stage", "verified", "object_dof", "controllable_dof", "uncontrollable_dof", "idle_dof",
    "n_joints", "n_actuators", "primitives_met", "primitives", "reference_singular",
    "dexterity", "motion", "feasible", "tie_note",
)

#: a primitive's state in a shown row, its mark and what the mark means
MARKS = {
    "met": ("✓", "met (the numeric judge's finite check)"),
    "screen": ("✓?", "passes only the screen's test, an upper bound: not verified"),
    "uncontrollable": ("◐", ("the object can make this motion but the motors cannot drive it (rows analysed in "
                            "full or judged in this report)")),
    "no": ("✗", "not met"),
}




def write_tables(df: pd.DataFrame, out: Path) -> None:
    """``ranked.csv`` and ``ranked.parquet`` (same rows, same columns)."""
    atomic_write(out / "ranked.csv", df.to_csv(index=False, lineterminator="\n"))
    atomic_parquet(df, out / "ranked.parquet")


def format_cell(v) -> str:
    """A table cell as text (booleans as yes/no)."""
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    return str(v)


def _md_cell(v) -> str:
    return format_cell(v).replace("|", "\\|")


# ------------------------------------------------------------------- what a row shows
def primitive_names(df: pd.DataFrame) -> list[str]:
    """The target primitives, in the space's order (from the ``p_<name>`` columns)."""
    return [c[2:] for c in df.columns if c.startswith("p_")]


def _flags(df: pd.DataFrame, column: str) -> np.ndarray:
    """A boolean column as an array (all false when absent)."""
    if column not in df.columns:
        return np.zeros(len(df), bool)
    v = df[column]
    return v.to_numpy(bool) if v.dtype == bool else np.array([x is True or x == 1 for x in v], dtype=bool)


def place_texts(df: pd.DataFrame, rows: int | None = None) -> list[str]:
    """The place of each of the first ``rows`` rows (all by default): ``=1`` for rows tied
    at place 1, ``4`` for a row alone at place 4 (the rank without a ``place`` column)."""
    head = df if rows is None else df.head(rows)
    if "place" not in df.columns:
        return [str(r) for r in head["rank"]]
    n = df["place"].value_counts()
    return [f"={p}" if n[p] > 1 else str(p) for p in head["place"]]


def provisional(df: pd.DataFrame) -> np.ndarray:
    """Rows not verified but ranked above a verified row: their screen figures are upper
    bounds, so they may fall once judged."""
    ver = _flags(df, "verified")
    if not ver.any():
        return np.zeros(len(df), bool)
    return ~ver & (np.arange(len(df)) < np.flatnonzero(ver)[-1])


def primitive_states(df: pd.DataFrame, details=()) -> dict[str, list[str]]:
    """Per primitive, each row's state (a key of :data:`MARKS`): ``met`` or ``no`` from the
    ``p_*`` columns of verified rows, ``screen`` where an unverified row passes the screen's
    test, ``uncontrollable`` where an analysis (``details``' ``primitive_results``) found the
    motion in the object's but not driven by the motors."""
    found = {d["key"]: {p["name"]: p for p in d.get("primitive_results", [])} for d in details}
    ver = _flags(df, "verified")
    keys = list(df["key"])
    out = {}
    for name in primitive_names(df):
        on = _flags(df, f"p_{name}")
        states = []
        for k, o, v in zip(keys, on, ver):
            r = found.get(k, {}).get(name)
            if r is not None:
                states.append("met" if r["met"] else "uncontrollable"
                              if r["contained"] == "finite" and int(r["uncontrollable_overlap"]) > 0 else "no")
            else:
                states.append("no" if not o else "met" if v else "screen")
        out[name] = states
    return out


def _motion_text(r) -> str:
    stage = str(r.get("stage", ""))
    if stage == "failed":
        return "failed"
    m = str(r.get("motion", "") or "")
    return m if stage == "full" and m else "not analysed"


def display_rows(df: pd.DataFrame, rows: int = MD_ROWS, details=(),
                 marks: bool = True) -> tuple[list[str], list[list[str]]]:
    """The header and cells of the first ``rows`` rows as shown (md and html): ``place``
    (``=1`` for ties), ``stage`` (``, provisional`` where :func:`provisional`), one mark per
    primitive (:data:`MARKS`; with ``marks``, else the count ``primitives_met`` alone),
    ``motion`` ("not analysed" below the top), booleans yes/no."""
    head = df.head(rows)
    names = primitive_names(df) if marks else []
    states = primitive_states(head, details)
    prov = provisional(df)[: len(head)]
    places = place_texts(df, len(head))
    cols = [c for c in MD_COLUMNS if c in df.columns or c == "place"]
    header = [x for c in cols for x in (names if c == "primitives" else [c])]
    body = []
    for i, (_, r) in enumerate(head.iterrows()):
        cells = []
        for c in cols:
            if c == "place":
                cells.append(places[i])
            elif c == "stage":
                cells.append(str(r["stage"]) + (", provisional" if prov[i] else ""))
            elif c == "primitives":
                cells += [MARKS[states[n][i]][0] for n in names]
            elif c == "motion":
                cells.append(_motion_text(r))
            else:
                cells.append(format_cell(r[c]))
        body.append(cells)
    return header, body


# --------------------------------------------------------------------- what it says
def rank_list(ranks, limit: int = 12) -> str:
    """``#1–#3, #7`` (runs of consecutive ranks as ranges; at most ``limit`` items, then ``…``)."""
    ranks = [int(r) for r in ranks]
    runs: list[list[int]] = []
    for r in ranks:
        if runs and r == runs[-1][1] + 1:
            runs[-1][1] = r
        else:
            runs.append([r, r])
    items = [f"#{a}" if a == b else f"#{a}–#{b}" for a, b in runs]
    return ", ".join(items[:limit]) + (f", … ({len(items) - limit} more)" if len(items) > limit else "")


def population(df: pd.DataFrame, counts: dict) -> str:
    """What the rows are: ``the 16 distinct layouts evaluated`` (a search), ``all 36 layouts of
    the space`` (a whole enumeration) or ``the 36 layouts screened`` (a limited or sampled one)."""
    n = len(df)
    if "distinct" in counts:
        return f"the {n:,} distinct layouts evaluated"
    if counts.get("unique") == n:
        return f"all {n:,} layouts of the space"
    return f"the {n:,} layouts screened"


def answer_lines(df: pd.DataFrame, counts: dict, details=(), context: dict | None = None) -> list[str]:
    """One sentence per target primitive: which layouts meet it (verified), which pass only
    the screen, where the motors cannot drive it; from the table, the analyses in
    ``details`` and the run's ``context`` (``attrs['run']``: the primitives' meanings)."""
    ctx = context or {}
    what = {p[0]: p for p in ctx.get("primitives", [])}
    ver = _flags(df, "verified")
    rank = df["rank"].to_numpy()
    pop = population(df, counts)
    free: dict[str, list[int]] = {}  # where an analysis found the motion but not the motors' control of it
    for d in details:
        for r in d.get("primitive_results", []):
            if not r["met"] and r["contained"] == "finite" and int(r["uncontrollable_overlap"]) > 0:
                free.setdefault(r["name"], []).append(int(d["rank"]))
    out = []
    for name in primitive_names(df):
        on = _flags(df, f"p_{name}")
        met, maybe = rank[on & ver], rank[on & ~ver]
        p = what.get(name)
        label = f"{name} ({p[2] or p[1]})" if p else name
        if len(met):
            text = f"{label} is met by {len(met):,} of {pop}: {rank_list(met)}"
        else:
            text = f"{label}: the numeric judge verified none of {pop} to meet it"
        if len(maybe):
            verb = "passes" if len(maybe) == 1 else "pass"
            text += (f"; {len(maybe):,} more, not verified, {verb} only the screen's test (an upper bound): "
                     f"{rank_list(maybe)}")
        elif len(df):
            text += "; no other row passes even the screen's test (an upper bound)"
        unc = sorted(free.get(name, []))
        if unc:
            text += f"; in {rank_list(unc)} the object can make this motion but the motors cannot drive it"
        out.append(text + ".")
    return out


_CRITERIA = {
    "feasible": ("feasible layouts first", "infeasible layouts first"),
    "pareto": ("layouts on the Pareto front first", "layouts off the Pareto front first"),
    "reference_singular": ("layouts singular at the reference pose first",
                           "layouts regular at the reference pose first"),
    "dexterity": ("higher dexterity", "lower dexterity"),
    "cgk_mobility": ("higher CGK mobility", "lower CGK mobility"),
}
_NOUNS = {"primitives_met": "primitives met", "controllable_dof": "controllable DOF",
          "uncontrollable_dof": "uncontrollable DOF", "object_dof": "object DOF", "idle_dof": "idle DOF",
          "n_fingers": "fingers", "n_joints": "joints", "n_actuators": "actuators"}


def _criterion(word: str, context: dict) -> str:
    desc, col = word.startswith("-"), word.lstrip("-")
    if col in _CRITERIA:
        text = _CRITERIA[col][0 if desc else 1]
        if col == "pareto":
            objs = context.get("objectives")
            text += f" (of {', '.join(objs)})" if objs else " (one objective: the score of rank_by)"
        return text
    if col in _NOUNS:
        return ("more " if desc else "fewer ") + _NOUNS[col]
    return ("higher " if desc else "lower ") + col


def rule_sentence(df: pd.DataFrame) -> str:
    """The ranking rule in one sentence, from ``df.attrs['ranking']`` (the order
    :func:`handsearch.design.ranking.rank` sorted by and its constraints in words)."""
    how = df.attrs.get("ranking") or {}
    order = list(how.get("order") or [])
    if not order:
        return ("Ranked by the space's rank_by (manifest.json); rows equal on every criterion are listed in "
                "alphabetical order of key, which is arbitrary.")
    ctx = df.attrs.get("run") or {}
    words = [_criterion(w, ctx) for w in order]
    if order[0].lstrip("-") == "feasible" and "feasible_if" in how:
        bounds = how["feasible_if"]
        words[0] += f" (feasible: {', '.join(bounds)})" if bounds else " (the space sets no constraint)"
    listed = ("and are listed in the order the search first drew them (trial number), as optuna lists them"
              if how.get("tiebreak") == "trial" else ", and their order, alphabetical by key, is arbitrary")
    return (f"Ranked {words[0]}, then " + ", then ".join(words[1:]) if len(words) > 1 else f"Ranked {words[0]}") + (
        f"; rows equal on all of these are exact ties: they share a place (=1){listed}.")


def rows_line(shown: int, total: int) -> str:
    """``The first 30 of 36 rows …`` where the table is cut, else ``All 16 rows.``"""
    if shown < total:
        return f"The first {shown:,} of {total:,} rows (every row is in ranked.csv and ranked.parquet)."
    return f"All {total:,} rows."


def default_of(fn, name: str):
    """The default of parameter ``name`` of ``fn`` (``None`` when it has none, e.g. a wrapper)."""
    try:
        p = inspect.signature(inspect.unwrap(fn)).parameters.get(name)
    except (TypeError, ValueError):
        return None
    return None if p is None or p.default is inspect.Parameter.empty else p.default


def configurations() -> str:
    """``5 sampled configurations``: how many generic configurations the judge's figures come
    from (:func:`handsearch.engine.numeric.figures`' default)."""
    from handsearch.engine import numeric

    n = default_of(numeric.figures, "samples")
    return f"{n} sampled configurations" if n is not None else "the sampled configurations"


def stage_legend() -> list[tuple[str, str]]:
    """What each ``stage`` means (how far a row was checked), least checked first."""
    return [
        ("screen", ("the batched screen only: figures from one generic configuration (a Newton projection from the "
                   "reference), primitives by first-order containment at the reference -- upper bounds, not verified")),
        ("finite-screen", ("the screen's figures; its primitives also went through the batched finite test, which "
                          "removes first-order false positives -- still upper bounds, not verified")),
        ("verified", (f"the numeric judge: generic figures (the most frequent over {configurations()}) "
                     "and finite primitive checks; the motion is not analysed")),
        ("full", ("verified and analysed in full (as handsearch analyze): motion, its verdict, uncontrollable "
                 "motion, derivation")),
        ("failed", ("the judge or the full analysis raised or ran past the time limit: the screen's figures are "
                   "kept (manifest.json says why)")),
    ]


def _legend_lines(df: pd.DataFrame, cells: list[list[str]]) -> list[str]:
    seen = set(df["stage"].astype(str)) if "stage" in df.columns else set()
    used = {c for row in cells for c in row}
    lines = [f"- stage `{s}`: {t}" for s, t in stage_legend() if s in seen or s != "failed"]
    lines += [f"- {m}: {t}" for m, t in MARKS.values() if m in used]
    lines += [("- place `=1`: tied with the other rows at =1 (equal on every ranking criterion; see tie_note); "
              "rank keeps the order and the file names (hands/rank-0002.yaml)"),
              ("- provisional: not verified, yet ranked above a verified row (its screen figures may fall when "
              "judged)"),
              "- not analysed: the motion is analysed for the top rows only (stage full)"]
    return lines


def write_markdown(df: pd.DataFrame, out: Path, title: str, counts: dict, rows: int = MD_ROWS,
                   warning: str | None = None, summary: str | None = None) -> None:
    """``ranked.md``: the ``warning`` (if any), the ``summary`` line (default: the counts), the
    space's question and the answer per primitive, the ranking rule, the first ``rows`` rows
    (:func:`display_rows`) and the legend."""
    ctx = df.attrs.get("run") or {}
    lines = [f"# {title}", ""]
    if warning:
        lines += [f"> **Warning:** {warning}.", ""]
    lines.append(summary or (
        f"{counts.get('raw', '?')} raw option combinations, {counts.get('candidates', '?')} candidate layouts, "
        f"{counts.get('unique', '?')} unique after palm symmetries; {counts.get('screened', len(df))} screened, "
        f"{counts.get('feasible', '?')} feasible, top {counts.get('full', 0)} fully analysed."
    ))
    lines.append("")
    if ctx.get("description"):
        lines += [f"**Question** (the space's description): {ctx['description']}", ""]
    answers = answer_lines(df, counts, context=ctx)
    if answers:
        lines += ["**Answer:**", ""] + [f"- {a}" for a in answers] + [""]
    lines += [f"**Ranking:** {rule_sentence(df)}", "", rows_line(min(rows, len(df)), len(df)), ""]
    header, body = display_rows(df, rows)
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_md_cell(c) for c in cells) + " |" for cells in body]
    lines += ["", "Legend:", ""] + _legend_lines(df, body) + [""]
    atomic_write(out / "ranked.md", "\n".join(lines))


def write_hands(hands: list[tuple[int, HandSpec, str]], out: Path) -> list[str]:
    """``hands/rank-0001.yaml`` … (each re-analysable with ``handsearch analyze``), and beside
    each the same hand as a URDF (``rank-0001.urdf``) and an MJCF model (``rank-0001.xml``):
    :mod:`handsearch.model.urdf_export`.  Returns the hand files' paths (relative to ``out``)."""
    from handsearch.model.urdf_export import to_mjcf, to_urdf

    paths = []
    for rank, hand, header in hands:
        p = out / "hands" / f"rank-{rank:04d}.yaml"
        atomic_write(p, dump_hand(hand, header))
        rel = str(p.relative_to(out))
        for suffix, write in ((".urdf", to_urdf), (".xml", to_mjcf)):
            atomic_write(p.with_suffix(suffix), write(hand, header, path=rel[: -len(".yaml")] + suffix))
        paths.append(rel)
    return paths








def write_manifest(out: Path, manifest: dict) -> None:
    atomic_write(out / "manifest.json", json.dumps(manifest, indent=2, sort_keys=True, default=str) + "\n")
