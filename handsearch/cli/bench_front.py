"""``handsearch bench-front``: the search's Pareto front against a random sample's, same wall time.

Parses the options, runs :func:`handsearch.bench.front.bench_front` (its module docstring
says how the fronts are taken and compared) and prints the per-seed table and the medians.
``python -m handsearch.cli.bench_front`` works without the CLI.
"""

from __future__ import annotations

import argparse
import sys

from handsearch.bench.front import bench_front
from handsearch.cli._text import terminal_width, wrote
from handsearch.errors import HandsearchError

__all__ = ["add_parser", "main", "run"]


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--continuous", default="search_spaces/three_finger_continuous.yaml",
                   help="space the search runs on (it needs objectives; default %(default)s)")
    p.add_argument("--discrete", default="search_spaces/three_finger.yaml",
                   help="space enumerate samples (default %(default)s)")
    p.add_argument("--samples", type=int, default=2000, help="random layouts enumerate screens (default 2000)")
    p.add_argument("--seeds", type=int, default=1, help="seeds (default 1)")
    p.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--jobs", type=int, default=1, help="worker processes of both runs (default 1)")
    p.add_argument("--csv", default=None, metavar="FILE", help="also write the per-seed table to this CSV file")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "bench-front", help="search's Pareto front against a random sample's, same wall time",
        description="For each seed, enumerate screens a seeded random sample of the discrete space, then search "
        "runs on the continuous space for the same wall time; prints both fronts' hypervolumes and how much of "
        "the sample's front the search's dominates, over all feasible rows and over judged rows only.")
    _arguments(p)
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    import pandas as pd

    if args.samples < 1 or args.seeds < 1 or args.jobs < 1:
        raise HandsearchError("--samples, --seeds and --jobs must be >= 1")
    df = bench_front(args.continuous, args.discrete, args.samples, args.seeds, args.first_seed, args.jobs)
    if args.csv:
        df.to_csv(args.csv, index=False)
        wrote(args.csv, "the per-seed table")
    with pd.option_context("display.width", terminal_width(), "display.max_columns", 30):
        print(df.to_string(index=False))
    for tag, what in (("", "all feasible rows"), ("judged_", "judged rows only")):
        r = df[f"{tag}hv_ratio"]
        print(f"{what}: hypervolume search/sample median {r.median():.3f} (min {r.min():.3f}); search front "
              f"dominates {df[f'{tag}sample_front_dominated'].median():.0%} of the sample's front (median)")
    return 0


def main(argv=None) -> int:
    from handsearch.cli.runner import standalone

    return standalone("handsearch bench-front", _arguments, run, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
