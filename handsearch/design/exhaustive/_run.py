"""``enumerate_space``: the stages of an exhaustive run, one after the other."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import pandas as pd

from handsearch.core.files import atomic_write, ensure_dir
from handsearch.design import export, layouts, ranking
from handsearch.design.cluster import ClusterPool
from handsearch.design.defaults import CHUNK, LAYOUT_TIMEOUT
from handsearch.design.exhaustive._bounded import (
    KEEP_ALL_BELOW,
    Bounded,
    default_depth,
    histogram,
    histogram_columns,
    screen_and_refine,
)
from handsearch.design.exhaustive._cluster import screen_stream
from handsearch.design.exhaustive._refine import Refiner, top_warning
from handsearch.design.exhaustive._tasks import kernel_path, prepare_checkpoint, screen_stage, tasks
from handsearch.design.screen import SCREEN_VERSION
from handsearch.design.space import Space, load_space
from handsearch.design.workers import Pool
from handsearch.errors import HandsearchError
from handsearch.report import tables

log = logging.getLogger("handsearch.design.exhaustive")


@dataclass(frozen=True, slots=True)
class RunSummary:
    """What :func:`enumerate_space` returns: the output folder, counts, timings, the ranked
    table and the warning the outputs carry (``None`` when the top is verified in full)."""

    out: Path
    counts: dict
    timings: dict
    table: pd.DataFrame
    warning: str | None = None

    def to_dict(self) -> dict:
        """The run's folder, counts, timings and warning (the table is :attr:`table`)."""
        return {"out": str(self.out), "counts": dict(self.counts), "timings": dict(self.timings),
                "warning": self.warning}


def _top_hands(cat: layouts.Catalog, space: Space, head: pd.DataFrame) -> dict:
    """The hands of the top rows, by key, named by rank."""
    return {r["key"]: layouts.build_hand(cat, [int(c) for c in str(r["choices"]).split()],
                                         actuated=tuple(str(r["actuated"]).split()),
                                         name=f"{space.name}-rank-{int(r['rank']):04d}")
            for _, r in head.iterrows()}


def _counts(cat: layouts.Catalog, space: Space, ranked: pd.DataFrame, ref: Refiner, total: int, limit,
            screened_now: int, streamed_now: int) -> dict:
    n = len(ranked)
    counts = {
        "raw": cat.raw, "candidates": int(sum(cat.segment_sizes)), "streamed": total,
        "unique": n if limit is None and space.sample is None else None,
        "screened": n, "screened_now": screened_now, "streamed_now": streamed_now,
        "feasible": int(ranked["feasible"].sum()) if n else 0,
        "full": int((ranked["stage"] == "full").sum()) if n else 0,
        "reference_singular": int(ranked["reference_singular"].sum()) if n else 0,
        "not_converged": int((~ranked["converged"].astype(bool)).sum()) if n else 0,
        **ref.counts(ranked),
    }
    return counts


def _histogram_counts(counts: dict, hist: pd.DataFrame | Bounded, ranked: pd.DataFrame, sp: Space, top: int,
                      bounded: bool) -> pd.DataFrame:
    """The histogram of every screened row's score tuple (bounded mode's, or that of the
    table); ``counts`` gains ``best_screen_score_rows`` (rows sharing the best screen score
    tuple), ``top_best_score_rows`` (rows of the top sharing the first row's tuple) and, in
    bounded mode, the exact ``screened`` and ``feasible`` (the table holds the kept rows:
    ``kept``)."""
    if bounded:
        counts.update(screened=hist.rows_total, kept=len(ranked), depth=hist.depth)
        hist = hist.histogram()
        counts["feasible"] = int(hist.loc[hist["feasible"].astype(bool), "count"].sum()) if len(hist) else 0
        if sp.sample is None and counts.get("unique") is not None:
            counts["unique"] = counts["screened"]
    cols = histogram_columns(sp)
    counts["best_screen_score_rows"] = int(hist["count"].iloc[0]) if len(hist) else 0
    head = ranked.head(top)
    if len(head):
        best = head.iloc[0][cols].tolist()
        counts["top_best_score_rows"] = int((head[cols] == best).all(axis=1).sum())
    counts["top_rows"] = len(head)
    return hist


def _failed(ref: Refiner, screen_failed: dict[str, str]) -> list[dict]:
    """Every layout that failed: its screen (reason ``screen: ...``), judge or full analysis, by key."""
    full = {**ref.judged, **ref.final}
    out = {k: d.get("failure", "") for k, d in full.items() if d.get("stage") == "failed"}
    return [{"key": k, "failure": r} for k, r in sorted({**screen_failed, **out}.items())]


class _Run(NamedTuple):
    """One run's inputs, resolved (the space's defaults filled in)."""

    space_path: str | Path
    space: Space
    out: Path
    jobs: int
    top: int
    seed: int
    limit: int | None
    chunk_size: int
    layout_timeout: float | None
    judge_limit: int | None
    time_limit: float | None
    cluster: str | None = None


def _pool(run: _Run, cluster: str | None) -> Pool | ClusterPool:
    """The run's workers: ``jobs`` local processes, or the Dask cluster at ``cluster``."""
    if cluster:
        return ClusterPool(cluster, run.space_path, run.space, run.layout_timeout)
    return Pool(run.jobs, run.space, run.layout_timeout)


def _timings(run: _Run, t0: float, t_cat: float, t_screen: float, screened_now: int, ref: Refiner,
             t_full: float, t_export: float) -> dict:
    return {"catalog_s": round(t_cat, 3), "screen_s": round(t_screen, 3),
            "screen_rate_per_core": round(screened_now / max(t_screen, 1e-9) / run.jobs) if screened_now else None,
            **{k: round(v, 3) for k, v in ref.timings.items()}, "refine_s": round(t_full, 3),
            "export_s": round(t_export, 3), "total_s": round(time.perf_counter() - t0, 3)}


def _manifest(run: _Run, cat: layouts.Catalog, summary: RunSummary, versions: dict, failed: list[dict],
              kernels: str) -> dict:
    """``manifest.json`` (documented in ``results/README.md``)."""
    sp = run.space
    manifest = {
        "space": str(run.space_path), "space_name": sp.name, "space_sha256": sp.digest, "seed": run.seed,
        "top": run.top, "limit": run.limit, "judge_limit": run.judge_limit, "time_limit": run.time_limit,
        "jobs": run.jobs, **({"cluster": run.cluster} if run.cluster else {}), "chunk_size": run.chunk_size,
        "mode": "sample" if sp.sample else "exhaustive",
        "symmetries": [s.name for s in cat.symmetries], "counts": summary.counts, "timings": summary.timings,
        "versions": versions, "columns": list(summary.table.columns),
        "rank_by": [str(k) for k in sp.rank_by], "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "layout_timeout_s": run.layout_timeout, "failed": failed, "kernels": kernels,
    }
    if summary.warning:
        manifest["warning"] = summary.warning
    return manifest


def enumerate_space(
    space: str | Path,
    out: str | Path | None = None,
    jobs: int = 1,
    top: int | None = None,
    seed: int | None = None,
    limit: int | None = None,
    progress: bool = False,
    chunk_size: int = CHUNK,
    report: bool = True,
    layout_timeout: float | None = LAYOUT_TIMEOUT,
    judge_limit: int | None = None,
    time_limit: float | None = None,
    cluster: str | None = None,
    keep: str = "auto",
    depth: int | None = None,
) -> RunSummary:
    """Screen every layout of the design-space file ``space``, rank, verify the top, write
    the outputs (see :mod:`handsearch.design.exhaustive`); returns the ranked table.

    Stages: screen (the chunks the checkpoint lacks), refine (:class:`Refiner`: the batched
    finite test, the judge and the full analysis of the top), export (tables, the top's hand
    files and drawings, the report, the manifest).

    ``judge_limit`` (layouts judged at most) and ``time_limit`` (seconds of refinement and
    full analysis, checked between batches) stop the refinement early: the counts then say
    ``top_stable: false`` and ``stopped_by``, and every output warns.  ``progress`` draws
    progress bars on stderr (the command line's default).  ``cluster`` (``tcp://HOST:PORT``
    or ``local:N``) runs the tasks on a Dask cluster instead of ``jobs`` local processes
    (:mod:`handsearch.design.cluster`): the same table.  ``keep`` is ``all``
    (every screened row in the table), ``top`` (bounded mode,
    :mod:`handsearch.design.exhaustive._bounded`: the first ``depth`` rows of the screen
    order, more when the refinement needs them) or ``auto`` (``top`` above
    :data:`~handsearch.design.exhaustive._bounded.KEEP_ALL_BELOW` candidates); either way
    ``histogram.csv`` counts every screened row's score tuple.
    """
    if keep not in ("auto", "all", "top"):
        raise HandsearchError(f"--keep must be one of auto, all, top, got {keep!r}")
    t0 = time.perf_counter()
    sp = load_space(space)
    run = _Run(space, sp, Path(out) if out is not None else Path("results") / sp.name, jobs,
               sp.top if top is None else top, sp.seed if seed is None else seed, limit, chunk_size,
               layout_timeout, judge_limit, time_limit)
    out, top, seed = run.out, run.top, run.seed
    ensure_dir(out)
    ck = out / "checkpoint"
    cat = layouts.catalog(sp)
    todo, total = tasks(cat, seed, chunk_size, limit)
    t_cat = time.perf_counter() - t0

    with _pool(run, cluster) as pool:
        run = run._replace(jobs=pool.jobs, cluster=cluster)
        stream = (lambda todo: screen_stream(pool, todo, ck)) if cluster else None
        path = kernel_path(pool, todo[0] if todo else None)
        # a sampled space keeps every row: its samples may repeat across chunks, deduped on the table
        bounded = sp.sample is None and (keep == "top" or (keep == "auto" and total > KEEP_ALL_BELOW))
        if keep == "top" and sp.sample is not None:
            log.warning("--keep top: a sampled space (sample: %d) keeps every row", sp.sample)
        prepare_checkpoint(ck, {"space": sp.digest, "seed": seed, "chunk_size": chunk_size, "limit": limit,
                                "tasks": len(todo), "screen": SCREEN_VERSION, "kernels": path,
                                **({"keep": "top"} if bounded else {})})
        if bounded:
            bs, ref, ranked, t_screen = screen_and_refine(
                sp, todo, total, ck, pool, progress, depth or default_depth(top), cluster is not None,
                lambda rows: Refiner(sp, rows, ck, pool, seed, top, progress, judge_limit, time_limit), top)
            screened_now, streamed_now, screen_failed, hist = bs.screened_now, bs.streamed_now, bs.failed, bs.state
            t2 = time.perf_counter()
        else:
            df, screened_now, streamed_now, t_screen, screen_failed = screen_stage(sp, todo, total, ck, pool,
                                                                                   progress, stream)
            hist = histogram(df, sp)
            t2 = time.perf_counter()
            ref = Refiner(sp, df, ck, pool, seed, top, progress, judge_limit, time_limit)
            ranked = ref.refine()
        ref.start_full(ranked)
        # the top is final (the full analysis repeats the judge's figures): its drawings
        # queue behind its full analyses
        head = ranked.head(top)
        hands = _top_hands(cat, sp, head)
        drawing = pool.queue(export.draw, export.draw_tasks(head, hands, out, export.motions(sp))) if report else []
        ranked = ref.finish_full()
        t_full = time.perf_counter() - t2

        t3 = time.perf_counter()
        counts = _counts(cat, sp, ranked, ref, total, limit, screened_now, streamed_now)
        hist = _histogram_counts(counts, hist, ranked, sp, top, bounded)
        failed = _failed(ref, screen_failed)
        counts["failed"] = len(failed)
        counts["screen_failed"] = len(screen_failed)
        warning = top_warning(counts, top)
        if warning:  # the CLI prints it (RunSummary.warning); every output file carries it
            log.info("%s", warning)
        drawn, head = head, ranked.head(top)
        if list(drawn["key"]) != list(head["key"]):  # finish_full warned: redraw what is shown
            hands = _top_hands(cat, sp, head)
            drawing = pool.queue(export.draw, export.draw_tasks(head, hands, out, export.motions(sp))) if report else []
        details = export.write_top(head, hands, {**ref.judged, **ref.final}, sp, seed, out)
        ranked.attrs["run"] = ranking.run_context(sp, seed)  # the report's question, meanings, seed
        export.write_outputs(ranked, out, f"handsearch enumerate {sp.name}", counts, details, warning=warning,
                             report=report)
        atomic_write(out / "histogram.csv", hist.to_csv(index=False))
        versions = export.versions()
        pool.finish(drawing)  # the drawings' errors surface here
    timings = _timings(run, t0, t_cat, t_screen, screened_now, ref, t_full, time.perf_counter() - t3)
    summary = RunSummary(out, counts, timings, ranked, warning)
    tables.write_manifest(out, _manifest(run, cat, summary, versions, failed, path))
    return summary
