"""``handsearch bench-search``: how fast the guided search finds an exhaustive ranking's top.

Parses the options, runs :func:`handsearch.bench.search_quality.bench_search` (its module
docstring says what each column measures) and prints the per-run table and a summary per
sampler.  ``--no-judge`` measures the sampler on the screen's figures alone.
``python -m handsearch.cli.bench_search`` works without the CLI.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

import numpy as np

from handsearch.bench.search_quality import bench_search
from handsearch.cli._text import terminal_width, wrote
from handsearch.errors import HandsearchError

if TYPE_CHECKING:  # pragma: no cover - types only
    import pandas as pd

__all__ = ["add_parser", "main", "run"]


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
    p.add_argument("space", nargs="?", default="search_spaces/two_finger.yaml",
                   help="design-space file (default %(default)s)")
    p.add_argument("--truth", default="results/two_finger/ranked.csv",
                   help="ranked.csv of `handsearch enumerate SPACE`, the ground truth (default %(default)s)")
    p.add_argument("--sampler", action="append", default=None, help="sampler(s) to measure (default tpe)")
    p.add_argument("--seeds", type=int, default=5, help="seeds per sampler (default 5)")
    p.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--evals", type=int, default=3000, help="distinct evaluations per run (default 3000)")
    p.add_argument("--jobs", type=int, default=1, help="runs in parallel (default 1)")
    p.add_argument("--csv", default=None, metavar="FILE", help="also write the per-run table to this CSV file")
    p.add_argument("--no-judge", action="store_true",
                   help="search on the screen's figures alone, no judge: measures the sampler by itself (fast; "
                        "the screen's plateau of first-order look-alikes then hides the true top)")
    p.add_argument("--local", dest="local", action="store_true", default=None,
                   help="local moves around the best layouts (the search's default with tpe)")
    p.add_argument("--no-local", dest="local", action="store_false", help="the sampler alone")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "bench-search", help="search quality against an exhaustive ranking",
        description="Run the guided search with each sampler and seed until EVALS distinct layouts are evaluated, "
        "and measure against an exhaustive ranking (--truth) how soon it finds the true rank 1 and the true top "
        "20, beside a uniform sampler; prints the per-run table and a summary per sampler.")
    _arguments(p)
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    import pandas as pd

    from handsearch.design.defaults import SAMPLERS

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
        wrote(args.csv, "the per-run table")
    with pd.option_context("display.width", terminal_width(), "display.max_columns", 30):
        print(df.to_string(index=False))
    for line in _summary(df, args.evals):
        print(line)
    return 0


def main(argv=None) -> int:
    from handsearch.cli.runner import standalone

    return standalone("handsearch bench-search", _arguments, run, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
