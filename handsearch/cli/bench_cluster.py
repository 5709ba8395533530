"""``handsearch bench-cluster``: ``enumerate`` on a Dask ``LocalCluster`` against ``--jobs``, and
the client's peak memory in bounded mode (:mod:`handsearch.bench.cluster` says how it measures).
``python -m handsearch.cli.bench_cluster`` works without the CLI.
"""

from __future__ import annotations

import argparse
import json
import sys

from handsearch.errors import HandsearchError

__all__ = ["add_parser", "main", "run"]


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("space", nargs="?", default="search_spaces/two_finger.yaml",
                   help="design-space file (default %(default)s)")
    p.add_argument("--workers", type=int, default=2, help="worker processes of both runs (default 2)")
    p.add_argument("--limit", type=int, default=None, help="screen only the first N candidates (default: all)")
    p.add_argument("--chunk-size", type=int, default=None, help="candidates per chunk (default enumerate's)")
    p.add_argument("--rss", type=int, nargs="+", default=None, metavar="L",
                   help="instead: the client's peak RSS of enumerate --keep top --limit L on a LocalCluster, "
                   "for each L (e.g. --rss 1000000 10000000)")
    p.add_argument("--merge", type=int, nargs="+", default=None, metavar="N",
                   help="instead: the peak RSS of bounded mode's client state merging N candidates' worth of "
                   "synthetic chunks (no screen), each N in a fresh process (e.g. --merge 1000000 10000000)")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "bench-cluster", help="enumerate on a LocalCluster against --jobs; the client's memory in bounded mode",
        description="Screen throughput of enumerate --cluster local:N against --jobs N on the same space and "
        "chunks (target: at least 0.9 of it), or with --rss the client's peak resident memory in bounded mode "
        "as the space grows.")
    _arguments(p)
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    from handsearch.bench.cluster import client_peak_rss, throughput

    if args.workers < 1:
        raise HandsearchError(f"--workers must be >= 1, got {args.workers}")
    if args.merge:
        rows = [_merge_in_child(args.space, n, args.chunk_size) for n in args.merge]
        if args.json:
            print(json.dumps(rows))
            return 0
        for r in rows:
            print(f"{args.space}: merge of {r['candidates']:,} candidates ({r['chunks']:,} chunks, {r['rows_kept']:,} "
                  f"rows kept, {r['histogram_bins']} histogram bins): peak RSS {r['peak_rss_mb']:,.0f} MB "
                  f"({r['wall_s']:.0f} s)")
        if len(rows) > 1:
            print(f"ratio last/first: {rows[-1]['peak_rss_mb'] / rows[0]['peak_rss_mb']:.2f} (target: at most 1.2)")
        return 0
    if args.rss:
        rows = client_peak_rss(args.space, args.rss, args.workers, args.chunk_size)
        if args.json:
            print(json.dumps(rows))
            return 0
        for r in rows:
            print(f"{args.space} --keep top --limit {r['limit']:,}: client peak RSS {r['client_peak_rss_mb']:,.0f} MB "
                  f"({r['wall_s']:.0f} s)")
        if len(rows) > 1:
            print(f"ratio last/first: {rows[-1]['client_peak_rss_mb'] / rows[0]['client_peak_rss_mb']:.2f} "
                  "(target: at most 1.2)")
        return 0
    r = throughput(args.space, args.workers, args.limit, args.chunk_size)
    if args.json:
        print(json.dumps(r))
        return 0
    print(f"{r['space']}: {r['candidates']:,} candidates, chunks of {r['chunk_size']:,}, {r['workers']} workers")
    print(f"  --jobs {r['workers']}:            screen {r['jobs_screen_s']:.1f} s, {r['jobs_rate']:,} candidates/s "
          f"(run {r['jobs_total_s']:.1f} s)")
    print(f"  --cluster local:{r['workers']}:   screen {r['cluster_screen_s']:.1f} s, {r['cluster_rate']:,} "
          f"candidates/s (run {r['cluster_total_s']:.1f} s; the cluster's start {r['cluster_start_s']:.1f} s apart)")
    print(f"  cluster/jobs throughput {r['ratio']:.2f} (target >= 0.9); ranked.csv "
          + ("identical" if r["identical"] else "DIFFERS"))
    return 0 if r["identical"] else 1


def _merge_in_child(space: str, n: int, chunk_size: int | None) -> dict:
    """:func:`~handsearch.bench.cluster.merge_peak_rss` in a fresh process (its own peak RSS)."""
    import subprocess

    code = ("import json, sys; from handsearch.bench.cluster import merge_peak_rss; "
            f"print(json.dumps(merge_peak_rss({n}, {space!r}, {chunk_size!r})))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    if res.returncode:
        raise HandsearchError(f"bench-cluster --merge {n} failed: {res.stderr.strip()[-300:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    from handsearch.cli.runner import standalone

    return standalone("handsearch bench-cluster", _arguments, run, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
