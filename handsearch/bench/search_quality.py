"""How fast the guided search finds an exhaustive ranking's top (``handsearch bench-search``).

Ground truth is the ranked table of ``handsearch enumerate SPACE`` (every unique layout,
the top judged).  For each sampler and seed a search runs until ``evals`` distinct layouts
have been evaluated, and :func:`bench_search` reports, per run:

* distinct evaluations until a true rank-1 layout was drawn (rank 1 or a judged layout
  tied with it on every ``rank_by`` figure: only the key's spelling ranks them), and until
  10 of the true top 20 (widened so to the judged rows tied with rank 20) were;
* recall of the true top 20 after 300, 1,000 and 3,000 distinct evaluations;
* trials (repeats included: a repeat costs no evaluation), wall time, and the sampler's own
  overhead (asking and drawing, ms per trial) beside the screen's cost (ms per layout).

The baseline ``uniform`` draws canonical layouts uniformly without replacement (a seeded
permutation of the ground truth's keys), the best a sampler that knows nothing can do; its
metrics are exact, its wall time is the evaluations times the measured screen cost.

The searches run as ``handsearch search`` does: the judge scores every layout entering the
top (a few seconds each), so the sampler learns which first-order screen rows are false
(on ``two_finger``, 1,236 feasible layouts look as good as the true top 20 to the screen).
``judge=False`` measures the sampler on the screen's figures alone (fast; the screen's
plateau then hides the true top).

Examples
--------
>>> rows = metrics(["a", "b", "c", "d"], ["c", "x"], marks=(2, 4))
>>> rows["to_rank1"], rows["recall@2"], rows["recall@4"]
(3, 0.0, 0.5)
"""

from __future__ import annotations

import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from typing import TYPE_CHECKING

import numpy as np

from handsearch.errors import HandsearchError

if TYPE_CHECKING:  # pragma: no cover - types only
    import pandas as pd

__all__ = ["MARKS", "bench_search", "metrics", "tied_top"]

MARKS = (300, 1000, 3000)


def metrics(order: list[str], top: list[str], marks=MARKS, need: int = 10, first: list[str] | None = None) -> dict:
    """Evaluations until a rank-1 layout (``first``, default ``top[0]``: the layouts tied
    with rank 1 on every ``rank_by`` figure) and until ``need`` of ``top`` appear in
    ``order``; recalls of ``top``."""
    want = set(top)
    first_set = set(first) if first else {top[0]}
    out: dict = {"to_rank1": None, f"to_{need}of{len(top)}": None}
    hits = 0
    for i, k in enumerate(order, 1):
        if k in first_set and out["to_rank1"] is None:
            out["to_rank1"] = i
        if k in want:
            hits += 1
            if hits == need and out[f"to_{need}of{len(top)}"] is None:
                out[f"to_{need}of{len(top)}"] = i
    for m in marks:
        out[f"recall@{m}"] = round(len(want & set(order[:m])) / len(top), 3)
    return out


def tied_top(df: pd.DataFrame, cols: list[str], top: int) -> tuple[list[str], list[str]]:
    """Keys of the true top ``top`` and of rank 1, each widened to the judged rows (stage
    ``verified`` or ``full``) tied with its last row on every ``rank_by`` column: a tie
    is broken by the key's spelling only, so any of them is as good an answer.

    >>> import pandas as pd
    >>> df = pd.DataFrame({"key": list("abcde"), "s": [3, 3, 2, 2, 2],
    ...                    "stage": ["full", "full", "full", "verified", "screen"]})
    >>> tied_top(df, ["s"], 3)
    (['a', 'b', 'c', 'd'], ['a', 'b'])
    """
    vals = df[cols].to_numpy()
    from handsearch.design.ranking import JUDGED

    judged = df["stage"].isin(JUDGED).to_numpy() if "stage" in df else np.ones(len(df), bool)

    def upto(n: int) -> list[str]:
        n = min(n, len(df))
        if n == 0:
            return []
        last = vals[n - 1]
        while n < len(df) and judged[n] and (vals[n] == last).all():
            n += 1
        return list(df["key"].iloc[:n])

    return upto(top), upto(1)


def _one(task) -> dict:
    space, sampler, seed, evals, top, batch, judge, local = task
    import optuna

    from handsearch.design.search import distinct_rows, search

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        res = search(space, trials=30 * evals, seed=seed, sampler=sampler, out=d, report=False, judge=judge,
                     distinct=evals, batch=batch, top=top, local=local)
        wall = time.perf_counter() - t
        _, first, n_done = distinct_rows(res.study)
        local = res.study.user_attrs["handsearch"].get("local")  # while the study's folder exists
    order = sorted(first, key=first.get)[:evals]
    tm = res.timings
    label = sampler + ("+local" if local else "") + ("" if judge else " (screen only)")
    return {"sampler": label, "seed": seed, "order": order, "trials": n_done, "distinct": len(first),
            "wall_s": round(wall, 1), "ask_ms_per_trial": round(1000 * tm["ask_s"] / max(1, n_done), 1),
            "screen_ms_per_layout": round(1000 * tm["screen_s"] / max(1, len(first)), 1),
            # the sampler's whole overhead against the whole cost of evaluating (screen,
            # finite test and judge), seconds over the run
            "ask_s": round(tm["ask_s"], 1), "evaluate_s": round(tm["screen_s"] + tm["judge_s"], 1)}


def bench_search(space: str = "search_spaces/two_finger.yaml", truth: str = "results/two_finger/ranked.csv",
                 samplers: tuple[str, ...] = ("tpe",), seeds: int = 5, evals: int = 3000, top: int = 20,
                 batch: int = 16, jobs: int = 1, first_seed: int = 0, judge: bool = True,
                 local: bool | None = None) -> pd.DataFrame:
    """One row per (sampler, seed), ``uniform`` included (see the module docstring)."""
    import pandas as pd

    from handsearch.design.space import load_space

    cols = [k.column for k in load_space(space).rank_by]
    try:
        df = pd.read_csv(truth, keep_default_na=False, usecols=["rank", "key", "stage", *cols])
    except (OSError, ValueError) as exc:
        raise HandsearchError(
            f"--truth {truth}: cannot read the ground-truth ranked.csv of enumerate ({exc})") from None
    df = df.sort_values("rank")
    best, firsts = tied_top(df, cols, top)
    seed_list = range(first_seed, first_seed + seeds)
    tasks = [(space, s, seed, evals, top, batch, judge, local) for s in samplers for seed in seed_list]
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as pool:
            runs = list(pool.map(_one, tasks))
    else:
        runs = [_one(t) for t in tasks]
    rows = []
    marks = tuple(m for m in MARKS if m < evals) + (evals,)  # recalls only where the runs reach
    screen_ms = np.median([r["screen_ms_per_layout"] for r in runs]) if runs else float("nan")
    for r in runs:
        rows.append({**{k: v for k, v in r.items() if k != "order"},
                     **metrics(r["order"], best, marks=marks, first=firsts)})
    keys = list(df["key"])
    for seed in seed_list:
        # the whole permutation: the evaluations to rank 1 and to 10 of the top are exact
        # even when uniform sampling needs far more than --evals
        order = list(np.random.default_rng(seed).permutation(keys))
        rows.append({"sampler": "uniform", "seed": seed, "trials": evals, "distinct": evals,
                     "wall_s": round(evals * screen_ms / 1000, 1), "ask_ms_per_trial": 0.0,
                     "screen_ms_per_layout": screen_ms, **metrics(order, best, marks=marks, first=firsts)})
    return pd.DataFrame(rows)
