"""``handsearch enumerate SPACE``: the command over :func:`handsearch.design.exhaustive.enumerate_space`."""

from __future__ import annotations

import argparse
import sys

from handsearch.cli._text import result_table, wrote
from handsearch.design import defaults
from handsearch.errors import HandsearchError

__all__ = ["add_parser", "main", "run"]


# ------------------------------------------------------------------------------- CLI
def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``enumerate`` on an argparse sub-parsers object."""
    p = subparsers.add_parser(
        "enumerate", help="screen every layout of a design space into ranked tables and a report",
        description="Enumerate a design space (search_spaces/*.yaml), drop symmetric duplicates, screen, "
        "rank, analyse the top in full and write results/<space>/ (resumable after a kill).",
    )
    _arguments(p)
    p.set_defaults(func=run)
    return p


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("space", help="design-space file (.yaml or .toml)")
    p.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    p.add_argument("--out", default=None, help="output folder (default results/<space name>)")
    p.add_argument("--top", type=int, default=None,
                   help="layouts to analyse in full and export (default: the space's top, 20)")
    p.add_argument("--seed", type=int, default=None,
                   help="seed of the generic-configuration steps (default: the space's)")
    p.add_argument("--limit", type=int, default=None, help="screen only the first N candidate layouts (or N samples)")
    p.add_argument("--judge-limit", type=int, default=None, metavar="N",
                   help="judge at most N layouts while refining the top (default: until the top is verified)")
    p.add_argument("--time-limit", type=float, default=None, metavar="S",
                   help="stop refining and analysing the top after S seconds (default: no limit)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--wide", action="store_true",
                   help="print the table whole (full column names and keys) instead of fitting the terminal")
    p.add_argument("--layout-timeout", type=float, default=defaults.LAYOUT_TIMEOUT, metavar="S",
                   help="time limit of one layout's judge or full analysis, seconds (0: none; default 600); "
                   "a layout past it, or whose analysis fails, is recorded as failed and the run goes on")
    p.add_argument("--cluster", default=None, metavar="ADDRESS",
                   help="run the tasks on a Dask cluster: tcp://HOST:PORT (a running dask scheduler) or local:N "
                   "(N local worker processes); this command is the client and writes the outputs "
                   "(docs/cluster.md; needs handsearch[cluster])")
    p.add_argument("--keep", choices=("auto", "all", "top"), default="auto",
                   help="rows the table keeps: all (every screened row, spaces up to about 10^8), top (bounded "
                   "memory and disk: the rows that can still reach the top), auto (top above 10^7 candidates; "
                   "the default); histogram.csv counts every row's score either way")
    p.add_argument("--plan", action="store_true",
                   help="do not run: print the candidates, unique layouts, the screen rate measured here on a "
                   "sample, the estimated core-hours and disk, and write them to OUT/plan.json")
    p.add_argument("--plan-json", default=None, metavar="PATH",
                   help="where --plan writes its JSON (default OUT/plan.json)")
    p.add_argument("--chunk-size", type=int, default=defaults.CHUNK, help=argparse.SUPPRESS)


def run(args) -> int:
    """Run ``enumerate`` from parsed arguments; prints a summary, returns the exit code."""
    if args.jobs < 1:
        raise HandsearchError(f"--jobs must be >= 1, got {args.jobs}")
    if not args.layout_timeout >= 0:
        raise HandsearchError(f"--layout-timeout must be >= 0 seconds, got {args.layout_timeout}")
    if args.judge_limit is not None and args.judge_limit < 0:
        raise HandsearchError(f"--judge-limit must be >= 0, got {args.judge_limit}")
    if args.time_limit is not None and not args.time_limit >= 0:
        raise HandsearchError(f"--time-limit must be >= 0 seconds, got {args.time_limit}")
    if args.cluster is not None:
        from handsearch.design.exhaustive import parse_address

        parse_address(args.cluster)
    from handsearch.design import exhaustive

    if args.plan or args.plan_json:
        return _plan(args)
    res = exhaustive.enumerate_space(args.space, args.out, args.jobs, args.top, args.seed, args.limit,
                                   progress=not args.no_progress, chunk_size=args.chunk_size,
                                   layout_timeout=args.layout_timeout or None,
                                   judge_limit=args.judge_limit, time_limit=args.time_limit,
                                   cluster=args.cluster, keep=args.keep)
    c, t = res.counts, res.timings
    cached = c["screened"] - c["screened_now"]
    print(f"{args.space}: {c['raw']} raw option combinations, {c['candidates']} candidates, "
          f"{c['screened']} unique layouts screened"
          + (f" ({c['screened_now']} now in {t['screen_s']:.1f} s, {cached} from the checkpoint)" if cached
             else f" in {t['screen_s']:.1f} s") + f", {c['feasible']} feasible"
          + (f" ({c['kept']} kept: --keep top)" if "kept" in c else "")
          + (f"; {c['best_screen_score_rows']} share the best screen score (histogram.csv)"
             if c.get("best_screen_score_rows") else ""))
    print(f"refined: {c['finite_tested']} rows through the batched finite test ({c['finite_refuted']} overrated, "
          f"{t['finite_s']:.1f} s), {c['judged']} judged ({t['judge_s']:.1f} s), "
          f"top {c['top_full']} analysed in full ({t['full_s']:.1f} s)"
          + (f", {c['failed']} layout(s) failed ("
             + (f"{c['screen_failed']} in the screen; " if c.get("screen_failed") else "")
             + "see manifest.json)" if c.get("failed") else ""))
    if res.warning:
        print(f"WARNING: {res.warning}")
    cols = ["rank", "key", "verified", "object_dof", "controllable_dof", "uncontrollable_dof", "n_actuators",
            "primitives_met", "motion"]
    for line in result_table(res.table, cols, wide=args.wide):
        print(line)
    wrote(f"{res.out}/", "ranked.csv, ranked.parquet, ranked.md, report.html, manifest.json, hands/, figures/")
    return 0


def _plan(args) -> int:
    """``--plan``: print the plan, write its JSON; no run."""
    from pathlib import Path

    from handsearch.design.exhaustive import format_plan, plan, write_plan
    from handsearch.design.space import load_space

    p = plan(args.space, limit=args.limit, chunk_size=args.chunk_size, seed=args.seed)
    for line in format_plan(p):
        print(line)
    path = args.plan_json or Path(args.out or Path("results") / load_space(args.space).name) / "plan.json"
    wrote(str(write_plan(p, path)), "the plan (JSON)")
    return 0


def main(argv=None) -> int:
    """Stand-alone entry: ``python -m handsearch.cli.enumerate SPACE [...]``."""
    from handsearch.cli.runner import standalone

    return standalone("handsearch enumerate", _arguments, run, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
