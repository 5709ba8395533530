"""``handsearch enumerate SPACE`` (stage 7a of design/: space → layouts → screen → ranking →
judge → export → **exhaustive** | search): screen every layout of a design space, rank,
verify the top, report.

Stages:

1. **screen** -- the candidate stream of :mod:`handsearch.design.layouts` is cut into fixed
   chunks (``--chunk-size`` candidates; the cut never depends on ``--jobs``); each chunk is
   deduped (palm symmetries) and screened in one batch (:mod:`handsearch.design.screen`) with
   the seed ``(seed, chunk index)``, by the workers of :class:`~handsearch.design.workers.Pool`.
   Each finished chunk is written to ``OUT/checkpoint/chunk-NNNNNN.parquet`` (atomically),
   so a killed run started again skips the chunks it has and gives the same table.  A chunk
   whose batched screen raises is screened row by row; a row that raises again is kept as
   ``stage = 'failed'`` (:func:`~handsearch.design.workers.failed_rows`), listed with its
   reason in ``manifest.json``, and the run goes on.
2. **rank** -- feasible first, then the space's ``rank_by``, then the key.
3. **refine** -- the shown top is made the verified top, by construction.  The screen's
   primitives are first-order tests, an upper bound of the finite ones; the rows are
   re-ranked after each step of this loop until the first ``--top`` rows are all judged:

   * while the top holds rows with screen primitives, the first untested screen rows in
     rank order (``FINITE_BATCH`` rows, doubling up to ``FINITE_BATCH_MAX``) get the
     batched finite test (:mod:`handsearch.design.screen.finite`), which clears first-order
     false positives in bulk (``stage = 'finite-screen'``);
   * then the unjudged rows of the top get the numeric judge (generic figures and finite
     primitive checks, ``stage = 'verified'``; cached in ``OUT/checkpoint/judge/``).

   A row only moves down when tested or judged, and each pass tests or judges at least one
   row, so the loop ends with ``top_stable: true`` unless ``judge_limit`` or
   ``time_limit`` stops it (``stopped_by``; every output warns, and the ``verified``
   column marks the judged rows).  The verified rows of the final top then get
   :func:`handsearch.analysis.analyze.analyze` (composition, verdict, derivation;
   ``stage = 'full'``, cached in ``OUT/checkpoint/full/``): only rows that end in the top,
   starting from the judge's figures and primitive checks (kept in memory for the rows
   this run judged; a resumed run computes them again, to the same numbers).
4. **export** -- :mod:`handsearch.design.export`; the workers draw the top's pictures
   meanwhile (queued as soon as the top is final, behind its full analyses).

Spaces with ``sample: N`` are sampled instead (N seeded random layouts, deduped by key).

With ``cluster`` (``--cluster ADDRESS``), the same tasks run on a Dask cluster's workers and
this process is the client: :class:`ClusterPool` (:mod:`handsearch.design.cluster`) has the pool's interface, the
chunks stream into the client's checkpoint, and the table is the table of ``--jobs 1``.

``_tasks`` (the screen stage and the checkpoint), ``_refine`` (:class:`Refiner`), ``_cluster``
(the screen's stream on a cluster; the pool: :mod:`handsearch.design.cluster`), ``_bounded``
(bounded mode and the histogram), ``_plan`` (``--plan``), ``_run`` (:func:`enumerate_space`).
"""

from __future__ import annotations

from handsearch.design.cluster import ClusterMismatch, ClusterPool, ClusterUnavailable, parse_address
from handsearch.design.defaults import CHUNK, LAYOUT_TIMEOUT
from handsearch.design.exhaustive._bounded import KEEP_ALL_BELOW, default_depth, histogram
from handsearch.design.exhaustive._plan import Plan, format_plan, plan, write_plan
from handsearch.design.exhaustive._refine import (
           FINITE_BATCH,
           FINITE_BATCH_MAX,
           WINDOW,
           Refiner,
           top_warning,
)
from handsearch.design.exhaustive._run import RunSummary, enumerate_space
from handsearch.design.exhaustive._tasks import SAMPLE_CHUNK

__all__ = [
           "CHUNK",
           "FINITE_BATCH",
           "FINITE_BATCH_MAX",
           "KEEP_ALL_BELOW",
           "LAYOUT_TIMEOUT",
           "SAMPLE_CHUNK",
           "WINDOW",
           "ClusterMismatch",
           "ClusterPool",
           "ClusterUnavailable",
           "Plan",
           "Refiner",
           "RunSummary",
           "default_depth",
           "enumerate_space",
           "format_plan",
           "histogram",
           "parse_address",
           "plan",
           "top_warning",
           "write_plan",
]
