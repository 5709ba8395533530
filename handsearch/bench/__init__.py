"""Layer 7, the benchmarks: what ``handsearch bench``, ``bench-search``, ``bench-front`` and ``bench-cluster``
measure.  May import the layers below (core … design); the command line parses the options
and prints what these functions return.  Nothing heavy (pandas, optuna) is imported until a
benchmark runs.

One module per benchmark:

* :mod:`~handsearch.bench.speed` -- the speed table: screen rates, a per-layout Pinocchio
  baseline, ``enumerate`` wall times, judge agreement, peak memory, the machine's speed;
* :mod:`~handsearch.bench.search_quality` -- the guided search against an exhaustive ranking;
* :mod:`~handsearch.bench.front` -- the search's Pareto front against a random sample's;
* :mod:`~handsearch.bench.cluster` -- ``enumerate`` on a Dask ``LocalCluster`` against
  ``--jobs``, and the client's memory in bounded mode.
"""

from __future__ import annotations

from handsearch.bench.front import bench_front, dominated_share
from handsearch.bench.search_quality import bench_search, metrics, tied_top
from handsearch.bench.speed import (
    BASELINES,
    agreement,
    bench,
    blas,
    passed,
    pinocchio_rate,
    reference_loop_s,
    screen_rate,
    space_rate,
)

__all__ = ["BASELINES", "agreement", "bench", "bench_front", "bench_search", "blas", "dominated_share",
           "metrics", "passed", "pinocchio_rate", "reference_loop_s", "screen_rate",
           "space_rate", "tied_top"]
