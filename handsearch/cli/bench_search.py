"""``handsearch bench-search``: how fast the guided search finds an exhaustive ranking's top.

Ground truth is the ranked table of ``handsearch enumerate SPACE`` (every unique layout,
the top judged).  For each sampler and seed a search runs until ``--evals`` distinct layouts
have been evaluated, and the bench reports, per run:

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
``--no-judge`` measures the sampler on the screen's figures alone (fast; the screen's
plateau then hides the true top).  ``python -m handsearch.cli.bench_search`` works without
the CLI.

Examples
--------
>>> rows = metrics(["a", "b", "c", "d"], ["c", "x"], marks=(2, 4))
>>> rows["to_rank1"], rows["recall@2"], rows["recall@4"]
(3, 0.0, 0.5)
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd

from handsearch.errors import HandsearchError

__all__ = ["add_parser", "bench_search", "main", "metrics", "run", "tied_top"]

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
    from handsearch.design.space import load_space

    cols = [k.column for k in load_space(space).rank_by]
    try:
        df = pd.read_csv(truth, keep_default_na=False, usecols=["rank", "key", "stage", *cols])
    except (OSError, ValueError) as exc:
        raise HandsearchError(f"--truth {truth}: cannot read the ground-truth ranked.csv of enumerate ({exc})") from None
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


def _summary(df: pd.DataFrame, evals: int) -> list[str]:
    lines = []
    need = next(c for c in df.columns if c.startswith("to_") and c != "to_rank1")
    last = [c for c in df.columns if c.startswith("recall@")][-1]
    med = {}
    for s, g in df.groupby("sampler", sort=False):
        r1 = g["to_rank1"].dropna()
        n10 = g[need].dropna()
        med[s] = float(n10.median()) if len(n10) == len(g) else float("inf")
        lines.append(f"{s}: rank-1 found in {len(r1)}/{len(g)} seeds (median {r1.median() if len(r1) else '-'}, "
                     f"max {r1.max() if len(r1) else '-'} evaluations; within 1500 in "
                     f"{int((g['to_rank1'].fillna(np.inf) <= 1500).sum())}/{len(g)}); {need}: median "
                     f"{n10.median() if len(n10) else '-'} ({int((g[need] <= evals).sum())}/{len(g)} seeds within "
                     f"{evals}); {last} median {g[last].median()}")
    if "uniform" in med:
        for s, m in med.items():
            if s != "uniform" and np.isfinite(m):
                ratio = med["uniform"] / m if np.isfinite(med["uniform"]) else float("inf")
                lines.append(f"{s}: {ratio:.1f}x fewer evaluations than uniform to reach {need.removeprefix('to_')}")
        for s, g in df.groupby("sampler", sort=False):
            if s != "uniform" and "ask_s" in g and g["ask_s"].notna().all():
                lines.append(f"{s}: sampler overhead {g['ask_s'].sum():.0f} s against {g['evaluate_s'].sum():.0f} s "
                             f"evaluating ({g['ask_s'].sum() / max(g['evaluate_s'].sum(), 1e-9):.2f}x)")
    return lines


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("space", nargs="?", default="search_spaces/two_finger.yaml", help="design-space file")
    p.add_argument("--truth", default="results/two_finger/ranked.csv",
                   help="ranked.csv of `handsearch enumerate SPACE` (the ground truth)")
    p.add_argument("--sampler", action="append", default=None, help="sampler(s) to measure (default tpe)")
    p.add_argument("--seeds", type=int, default=5, help="seeds per sampler (default 5)")
    p.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--evals", type=int, default=3000, help="distinct evaluations per run (default 3000)")
    p.add_argument("--jobs", type=int, default=1, help="runs in parallel (default 1)")
    p.add_argument("--csv", default=None, help="also write the per-run table here")
    p.add_argument("--no-judge", action="store_true", help="screen figures only (the sampler alone; see above)")
    p.add_argument("--local", dest="local", action="store_true", default=None,
                   help="local moves around the best layouts (the search's default with tpe)")
    p.add_argument("--no-local", dest="local", action="store_false", help="the sampler alone")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("bench-search", help="search quality against an exhaustive ranking")
    _arguments(p)
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    from handsearch.design.search._optuna.samplers import SAMPLERS

    samplers = tuple(args.sampler or ["tpe"])
    for s in samplers:
        if s not in SAMPLERS:
            raise HandsearchError(f"--sampler: unknown sampler {s!r} (expected one of {', '.join(SAMPLERS)})")
    if args.seeds < 1 or args.evals < 1 or args.jobs < 1:
        raise HandsearchError("--seeds, --evals and --jobs must be >= 1")
    df = bench_search(args.space, args.truth, samplers, args.seeds, args.evals, jobs=args.jobs,
                      first_seed=args.first_seed, judge=not args.no_judge, local=args.local)
    if args.csv:
        df.to_csv(args.csv, index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 30):
        print(df.to_string(index=False))
    for line in _summary(df, args.evals):
        print(line)
    return 0


def main(argv=None) -> int:
    from handsearch.cli.runner import standalone

    return standalone("handsearch bench-search", _arguments, run, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
