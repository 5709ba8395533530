"""Evaluating drawn layouts: screened in parts by the workers (each row seeded by its layout),
the batched finite test on the rows that could matter, and the judge for the rows entering
the top."""

from __future__ import annotations

import logging
import math
import zlib
from typing import NamedTuple

import numpy as np
import pandas as pd

from handsearch.design import ranking
from handsearch.design.judge import full_scores
from handsearch.design.judge.cache import normalise
from handsearch.design.screen import finite_refuted, screen
from handsearch.design.search.objectives import constraints_ok, objective_values
from handsearch.design.search.params import Layout, layout_catalog
from handsearch.design.space import Space
from handsearch.design.workers import Pool, fault_hook, screen_rows, state

__all__ = ["FINITE_GOOD", "SCREEN_PART", "JudgeTask", "ScreenPart", "finite_line", "judge_task", "judge_top",
           "screen_layouts", "top_keys"]

log = logging.getLogger("handsearch.design.search")

SCREEN_PART = 8  #: layouts screened per task (a fixed split: it never depends on --jobs)
#: single objective: a new row gets the batched finite test only when its screen score could
#: place it among this many best told values (what a sampler learns from: TPE's good set is at
#: most 25 trials, NSGA-II's population 50).  The test only lowers a score, so a row below
#: that line would stay below it; it keeps stage 'screen' and costs nothing more.
FINITE_GOOD = 50


class ScreenPart(NamedTuple):
    """Layouts with one finger count, screened together: ``(key, designs, choices)`` each."""

    items: tuple
    seed: int
    line: float | None  #: :func:`finite_line` (``None``: every row gets the finite test)


def screen_part(task: ScreenPart) -> list[tuple[str, dict]]:
    """Screen rows of a part, after the batched finite test.

    One catalog holds every layout's designs; each row has its own walk generator, seeded
    from ``(seed, crc32(key))``, and the finite test's rows are independent of each other,
    so a row's figures depend on its layout and the seed only.  When the part's screen
    raises, its rows are screened one by one (the same figures); a row that raises alone
    too comes back ``stage = 'failed'`` (:func:`~handsearch.design.workers.failed_rows`:
    the worst figures, last of its feasibility) with its reason in ``failure`` (a column of
    the search's table, empty for every other row).
    """
    sp = state().space
    items = task.items
    m = len(items[0][1])
    cat = layout_catalog(sp, tuple(d for _, designs, _ in items for d in designs))
    L = np.arange(m * len(items), dtype=np.int64).reshape(len(items), m)
    keys = [key for key, _, _ in items]
    seeds = [[task.seed, zlib.crc32(key.encode())] for key in keys]

    def table(rows: slice, batched: bool) -> pd.DataFrame:
        fault_hook(keys[rows], batched)
        df = ranking.screen_table(cat, L[rows], screen(cat, L[rows], row_seeds=seeds[rows]))
        mask = df[ranking.primitive_columns(sp)].to_numpy(bool)
        worth = np.ones(len(df), bool) if task.line is None else \
            np.array([objective_values(sp, r)[0] >= task.line for r in df.to_dict("records")])
        tested = np.flatnonzero(mask.any(1) & worth)
        if len(tested):  # the batched finite test clears first-order false positives, as in enumerate
            ranking.apply_refuted(df, tested, finite_refuted(cat, L[rows][tested], seed=task.seed,
                                                             mask=mask[tested]), sp)
        return df

    # a row's figures depend on its layout and seed only: screened alone (when the batch
    # raised) it gets the batch's figures; a row that raises alone too comes back failed
    df, failed = screen_rows(cat, L, table, f"screen part of {len(items)} layouts")
    out = []
    for i, ((key, _, choices), row) in enumerate(zip(items, df.to_dict("records"))):
        row = {k: v.item() if isinstance(v, np.generic) else v for k, v in row.items()}
        row["key"] = key
        row["choices"] = " ".join(map(str, choices)) if choices is not None else ""
        if i in failed:
            row["failure"] = failed[i]
        out.append((key, row))
    return out


def finite_line(space: Space, rows: dict[str, dict]) -> float | None:
    """The score a new row must reach to get the batched finite test (:data:`FINITE_GOOD`);
    ``None`` (test every row) with several objectives."""
    if space.objectives:
        return None
    vals = sorted((objective_values(space, r)[0] for r in rows.values() if constraints_ok(space, r)), reverse=True)
    return vals[FINITE_GOOD - 1] if len(vals) >= FINITE_GOOD else -math.inf


def screen_layouts(new: dict[str, Layout], pool: Pool, seed: int, line: float | None = None) -> dict[str, dict]:
    """Screen rows of the ``new`` layouts, by finger count in parts of :data:`SCREEN_PART`,
    in the workers; rows scoring at least ``line`` (:func:`finite_line`) get the finite test."""
    tasks = []
    for m in sorted({len(lay.designs) for lay in new.values()}):
        items = [(k, lay.designs, lay.choices) for k, lay in new.items() if len(lay.designs) == m]
        tasks += [ScreenPart(tuple(items[i:i + SCREEN_PART]), seed, line) for i in range(0, len(items), SCREEN_PART)]
    return {k: row for part in pool.map(screen_part, tasks) for k, row in part}


class JudgeTask(NamedTuple):
    """One drawn layout's judge (``analyse`` false) or full analysis."""

    key: str
    designs: tuple
    row: dict
    seed: int
    analyse: bool


def judge_task(task: JudgeTask) -> tuple[str, dict]:
    cat = layout_catalog(state().space, task.designs)
    r = dict(task.row, choices=" ".join(str(i) for i in range(len(task.designs))))
    return task.key, normalise(full_scores(cat, pd.Series(r), seed=task.seed, analyse=task.analyse))


def judge_top(space: Space, rows: dict[str, dict], designs: dict[str, tuple], pool: Pool,
              top: int, seed: int, first: dict[str, int] | None = None) -> pd.DataFrame:
    """Judge the rows entering the top ``top`` until it holds judged rows only; ranked table
    (its ties not marked).  With ``first`` (the trial that first drew each key), exact ties are
    ordered by it, as the final table orders them; else by key."""
    while True:
        df = pd.DataFrame(list(rows.values()))
        if first is not None:
            df["trial"] = [first[k] for k in df["key"]]
        df = ranking.rank(df, space.rank_by, space.constraints, ties=False,
                          tiebreak="key" if first is None else "trial")
        need = [k for k in df.head(top)["key"] if rows[k]["stage"] in ranking.UNJUDGED]
        if not need:
            return df
        log.info("judging %d layout(s) entering the top %d", len(need), top)
        for k, vals in pool.map(judge_task, [JudgeTask(k, designs[k], rows[k], seed, False) for k in need]):
            vals.pop("primitive_results", None)
            rows[k] = {**rows[k], **{c: v for c, v in vals.items() if c in rows[k]}}


def top_keys(sp: Space, rows: dict, top: int) -> list[str]:
    """The keys of the top ``top`` rows as ranked now."""
    if not rows or top <= 0:
        return []
    df = ranking.rank(pd.DataFrame(list(rows.values())), sp.rank_by, sp.constraints, ties=False)
    return list(df.head(top)["key"])
