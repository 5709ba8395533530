"""``handsearch search SPACE`` and ``handsearch report RUN`` (argparse front ends).

The work is done by :func:`handsearch.design.search.search` and
:func:`handsearch.design.search.outputs.rebuild`; this module parses options and prints summaries.
"""

from __future__ import annotations

import argparse
import sys

from handsearch.cli._text import result_table, wrote
from handsearch.errors import HandsearchError

__all__ = ["add_parser", "main", "run_report", "run_search"]

SHOW = ["rank", "key", "object_dof", "controllable_dof", "uncontrollable_dof", "n_actuators", "primitives_met",
        "pareto", "trial", "motion"]


def add_parser(subparsers) -> None:
    """Register ``search`` and ``report`` on an argparse sub-parsers object."""
    p = subparsers.add_parser(
        "search", help="guided (optuna) search of a design space into ranked tables and a report",
        description="Search a design space (search_spaces/*.yaml) with optuna: screen and judge each drawn "
        "layout once, rank, analyse the top in full and write results/<space>/. Re-running the same "
        "command continues the study.")
    _search_arguments(p)
    p.set_defaults(func=run_search)
    r = subparsers.add_parser("report", help="rebuild a search's tables, plots and report from its study",
                              description="Rebuild the outputs of `handsearch search` from the study alone.")
    r.add_argument("run", help="the run folder (holds study.log unless --storage is given)")
    r.add_argument("--storage", default=None, help="RDB URL or journal file of the study (default RUN/study.log)")
    r.add_argument("--study", default=None, help="study name (default: the only study in the storage)")
    r.add_argument("--jobs", type=int, default=1, help="worker processes for the full analyses")
    r.add_argument("--top", type=int, default=None, help="layouts analysed in full (default: the search's)")
    r.add_argument("--wide", action="store_true",
                   help="print the table whole (full column names and keys) instead of fitting the terminal")
    r.set_defaults(func=run_report)


def _search_arguments(p: argparse.ArgumentParser) -> None:
    from handsearch.design.defaults import BATCH, SAMPLERS

    p.add_argument("space", help="design-space file (.yaml or .toml)")
    p.add_argument("--trials", type=int, default=None,
                   help="completed trials the study should hold (default 200 unless --timeout is given)")
    p.add_argument("--timeout", default=None, help="stop after this long: 8h, 30m, 90s, 1h30m")
    p.add_argument("--jobs", type=int, default=1, help="worker processes on this machine (default 1)")
    p.add_argument("--seed", type=int, default=None,
                   help="seed of the sampler, screen and judge (default: the space's)")
    p.add_argument("--sampler", default="tpe",
                   help=f"one of {', '.join(SAMPLERS)} (default tpe: grouped multivariate TPE)")
    p.add_argument("--storage", default=None,
                   help="shared study storage: postgresql+psycopg2://USER@HOST/DB, "
                        "or a journal file (default OUT/study.log)")
    p.add_argument("--storage-retry", default="10m", metavar="DURATION",
                   help="how long to wait for a database server that goes away mid-run (restart, outage) before "
                        "stopping with exit code 3; the same command then resumes (default 10m)")
    p.add_argument("--study", default=None, help="study name (default: the space's name)")
    p.add_argument("--out", default=None, help="output folder (default results/<space name>)")
    p.add_argument("--top", type=int, default=None,
                   help="layouts judged into the top and analysed in full (default: the space's)")
    p.add_argument("--local", dest="local", action="store_true", default=None,
                   help="give half of each batch to neighbours of the best judged layouts (default with tpe)")
    p.add_argument("--no-local", dest="local", action="store_false", help="the sampler alone")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--wide", action="store_true",
                   help="print the table whole (full column names and keys) instead of fitting the terminal")
    p.add_argument("--repair", action="store_true",
                   help="cut a damaged journal (OUT/study.log) off at its last good record, keeping a copy "
                        "beside it (study.log.torn-<time>), then resume")
    p.add_argument("--cluster", default=None, metavar="ADDRESS",
                   help="run the search workers as long-running tasks on a Dask cluster: tcp://HOST:PORT or local:N "
                   "(one per worker thread; needs --storage that every worker reaches, and handsearch[cluster]); "
                   "this command then rebuilds the outputs from the study (docs/cluster.md)")
    p.add_argument("--cluster-workers", type=int, default=None, metavar="N",
                   help="search workers on the cluster (default: one per worker thread)")
    p.add_argument("--batch", type=int, default=BATCH, help=argparse.SUPPRESS)
    p.add_argument("--heartbeat", type=int, default=30, help=argparse.SUPPRESS)


def run_search(args) -> int:
    """Run ``search`` from parsed arguments; prints a summary, returns the exit code."""
    from handsearch.design.search import search
    from handsearch.design.search._optuna.samplers import SAMPLERS

    if args.sampler not in SAMPLERS:
        raise HandsearchError(f"--sampler: unknown sampler {args.sampler!r} (expected one of {', '.join(SAMPLERS)})")
    if args.batch < 1 or args.heartbeat < 1:
        raise HandsearchError("--batch and --heartbeat must be >= 1")
    if args.cluster is not None:
        return _run_on_cluster(args)
    res = search(args.space, trials=args.trials, timeout=args.timeout, seed=args.seed, sampler=args.sampler,
                 storage=args.storage, study=args.study, out=args.out, jobs=args.jobs, progress=not args.no_progress,
                 top=args.top, batch=args.batch, heartbeat=args.heartbeat, local=args.local,
                 repair=args.repair, storage_retry=args.storage_retry)
    c, t = res.counts, res.timings
    print(f"{args.space}: study {res.study.study_name!r} in {res.storage}: {c.get('trials', 0)} trials, "
          f"{c.get('distinct', 0)} distinct layouts ({c.get('repeats', 0)} repeats), {c.get('feasible', 0)} feasible, "
          f"{c.get('pareto', 0)} on the Pareto front; top {c.get('full', 0)} analysed in full "
          f"({t['search_s']:.1f} s searching, {t['outputs_s']:.1f} s outputs)")
    _print_table(res.table, args.wide)
    wrote(f"{res.out}/", _OUTPUTS)
    if args.storage is None:
        print(f"browse the study offline: optuna-dashboard {res.out}/study.log   (pip install optuna-dashboard)",
              file=sys.stderr)
    return 0


def _run_on_cluster(args) -> int:
    from handsearch.design.search.cluster import search_on_cluster

    if args.repair:
        raise HandsearchError("--repair runs on one machine: repair the journal without --cluster first")
    table, counts, out, _ = search_on_cluster(
        args.space, args.cluster, storage=args.storage, study=args.study, out=args.out, workers=args.cluster_workers,
        trials=args.trials, timeout=args.timeout, seed=args.seed, sampler=args.sampler, top=args.top,
        batch=args.batch, heartbeat=args.heartbeat, local=args.local, storage_retry=args.storage_retry)
    print(f"{args.space}: {counts['workers']} search workers on {args.cluster}: {counts.get('trials', 0)} trials, "
          f"{counts.get('distinct', 0)} distinct layouts, {counts.get('feasible', 0)} feasible; outputs rebuilt "
          "from the study")
    _print_table(table, args.wide)
    wrote(f"{out}/", _OUTPUTS)
    return 0


#: what search and report write into the run folder (named on stderr)
_OUTPUTS = ("ranked.csv, ranked.parquet, ranked.md, report.html, pareto.png, convergence.png, manifest.json, "
            "hands/, figures/")


def _print_table(df, wide: bool = False) -> None:
    for line in result_table(df, SHOW, wide=wide):
        print(line)


def run_report(args) -> int:
    from handsearch.design.search.outputs import rebuild

    table, counts, out = rebuild(args.run, storage=args.storage, study=args.study, jobs=args.jobs, top=args.top)
    print(f"{out}: {counts.get('trials', 0)} trials, {counts.get('distinct', 0)} distinct layouts; "
          "rebuilt from the study")
    _print_table(table, args.wide)
    wrote(f"{out}/", _OUTPUTS)
    return 0


def main(argv=None) -> int:
    """Stand-alone entry: ``python -m handsearch.cli.search SPACE [...]``."""
    from handsearch.cli.runner import standalone

    return standalone("handsearch search", _search_arguments, run_search, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
