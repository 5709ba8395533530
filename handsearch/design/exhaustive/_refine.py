"""The refinement of ``enumerate``: the shown top made the verified top -- rank, clear
first-order false positives in bulk, judge in rank order -- then the top analysed in full."""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

from handsearch.design import ranking
from handsearch.design.cluster import per_layout
from handsearch.design.judge import full_scores, judge_scores
from handsearch.design.judge.cache import JudgeCache
from handsearch.design.screen import finite_refuted
from handsearch.design.space import Space
from handsearch.design.workers import Pool, limited, worker_catalog

log = logging.getLogger("handsearch.design.exhaustive")

FINITE_BATCH = 1024  #: rows of the first batch of the batched finite test (then doubling)
FINITE_BATCH_MAX = 16384  #: rows of a batch of the batched finite test, at most
WINDOW = 65536  #: rows re-ranked while refining (the window grows when the top reaches its end)


class FullTask(NamedTuple):
    """One layout's judge (``analyse`` false) or full analysis (from the judge's result
    ``judged`` and figures ``fig`` when this run judged it)."""

    key: str
    row: dict
    seed: int
    analyse: bool
    judged: dict | None = None
    fig: object = None


@per_layout
def full_task(task: FullTask) -> tuple[str, dict, object]:
    """:func:`~handsearch.design.judge.judge_scores` or
    :func:`~handsearch.design.judge.full_scores` of one layout, under the per-layout time
    limit.  Returns the key, the scores and the judge's figures (``None`` from the full
    analysis).  A layout whose analysis raises or runs past the limit does not stop the run:
    it comes back ``stage = 'failed'`` with the reason in ``failure`` (kept in its checkpoint,
    listed in ``manifest.json``)."""
    cat = worker_catalog()
    try:
        if task.analyse:
            vals = limited(full_scores, cat, pd.Series(task.row), task.seed, True, task.judged, task.fig)
            return task.key, vals, None
        return (task.key, *limited(judge_scores, cat, pd.Series(task.row), task.seed))
    except Exception as exc:  # noqa: BLE001 - any failure of one layout is recorded, not raised
        reason = " ".join(f"{type(exc).__name__}: {exc}".split())
        log.warning("layout %s failed: %s", task.key, reason)
        return task.key, {"stage": "failed", "failure": reason, "motion_verdict": "failed"}, None


class FiniteTask(NamedTuple):
    layouts: np.ndarray
    seed: int
    mask: np.ndarray


def finite_task(task: FiniteTask) -> np.ndarray:
    return finite_refuted(worker_catalog(), task.layouts, seed=task.seed, mask=task.mask)


class _Pending(NamedTuple):
    """Analyses handed to the workers by :meth:`Refiner._submit`, not yet stored."""

    keys: list
    stage: str
    store: dict
    bar: object
    results: object  #: the workers' results, in order
    spent: float  #: seconds spent handing them over


class Refiner:
    """Rank, clear in bulk, judge in rank order, analyse the top (the package docstring's
    stage 3): :meth:`refine`, then :meth:`start_full` and :meth:`finish_full`.

    Holds the run's screen table and updates it in place as rows are tested (the batched
    finite test), judged (:func:`~handsearch.design.judge.judge_scores`, cached in
    ``checkpoint/judge/``) and analysed in full (``checkpoint/full/``).  Every decision
    depends only on the rows, the seed and the limits, never on ``jobs`` (a time limit makes
    a run depend on the clock).
    """

    def __init__(self, space: Space, df: pd.DataFrame, ck: Path, pool: Pool, seed: int, top: int,
                 progress: bool, judge_limit: int | None, time_limit: float | None) -> None:
        self.space, self.pool, self.seed, self.top = space, pool, seed, top
        self.cache = JudgeCache(ck)
        self.base = df.reset_index(drop=True).copy()
        self.pos = {k: i for i, k in enumerate(self.base["key"])}
        self.judge_limit, self.time_limit = judge_limit, time_limit
        self.judged: dict[str, dict] = {}
        self.figures: dict[str, object] = {}  #: the judge's numeric figures of rows judged by this run
        self.final: dict[str, dict] = {}
        self.stopped: str | None = None
        self.finite_tested = self.finite_refuted = 0
        self.timings = {"finite_s": 0.0, "judge_s": 0.0, "full_s": 0.0}
        self.progress = progress
        self.t0 = time.perf_counter()
        # the screen's order, once; refinement re-ranks only a window at its front
        first = self.rank_all()
        self.order = pd.Index(self.base["key"]).get_indexer(first["key"])
        self.w = min(max(WINDOW, 64 * top), len(self.order))
        # keys are unique, so the ranking is a total order: while no row has changed, the
        # window's ranking is this one whenever the window is the whole table
        self._unchanged = first if self.w >= len(self.order) else None

    # -- pieces
    def rank_all(self, ties: bool = False) -> pd.DataFrame:
        """The whole table ranked; its ties marked only for the final table (``ties``)."""
        return ranking.rank(self.base, self.space.rank_by, self.space.constraints, ties=ties)

    def rank(self) -> pd.DataFrame:
        """The window ranked (the first ``W`` rows of the screen's order, tested or judged since).

        Rows outside it are untouched screen rows in the screen's order, so the first of
        them bounds them all; the window grows while that row would enter the top.
        """
        if self._unchanged is not None:
            ranked, self._unchanged = self._unchanged, None
            return ranked
        while True:
            win = self.base.iloc[self.order[: self.w]]
            ranked = ranking.rank(win, self.space.rank_by, self.space.constraints, ties=False)
            if self.w >= len(self.order):
                return ranked
            edge = pd.concat([ranked.head(self.top).drop(columns=["rank", "feasible", "violations"]),
                              self.base.iloc[self.order[self.w : self.w + 1]]])
            first_out = self.base.iloc[self.order[self.w]]["key"]
            if first_out not in set(
                    ranking.rank(edge, self.space.rank_by, self.space.constraints, ties=False)["key"].head(self.top)):
                return ranked
            self.w = min(2 * self.w, len(self.order))

    def out_of_time(self) -> bool:
        return self.time_limit is not None and time.perf_counter() - self.t0 > self.time_limit

    def finite(self, ranked: pd.DataFrame, n: int) -> None:
        """The batched finite test on the first ``n`` untested screen rows in rank order."""
        t = time.perf_counter()
        self._unchanged = None
        cand = ranked[(ranked["stage"] == "screen") & (ranked["primitives_met"] > 0)].head(n)
        cols = ranking.primitive_columns(self.space)
        for _, grp in cand.groupby("n_fingers", sort=True):
            pos = np.array([self.pos[k] for k in grp["key"]])
            L = np.array([[int(c) for c in str(x).split()] for x in grp["choices"]], dtype=np.int64)
            mask = grp[cols].to_numpy(bool)
            parts = [p for p in np.array_split(np.arange(len(L)), self.pool.jobs) if len(p)]
            res = list(self.pool.map(finite_task, [FiniteTask(L[p], self.seed, mask[p]) for p in parts]))
            refuted = np.concatenate(res) if res else np.zeros(mask.shape, bool)
            ranking.apply_refuted(self.base, pos, refuted, self.space)
            self.finite_tested += len(pos)
            self.finite_refuted += int(refuted.any(1).sum())
        log.info("batched finite test: %d rows (%d with a primitive refuted so far)", len(cand), self.finite_refuted)
        self.timings["finite_s"] += time.perf_counter() - t

    def judge(self, keys: list[str], stage: str, store: dict, bar) -> None:
        """The judge stage (rows become ``verified``) or the full analysis (``full``) of
        ``keys``, cached; applied to the table."""
        self._collect(self._submit(keys, stage, store, bar))

    def _submit(self, keys: list[str], stage: str, store: dict, bar) -> _Pending:
        """Hand ``keys``' analyses the cache lacks to the workers (the costliest first, so
        that they finish together: most joints, the longest analyses)."""
        t = time.perf_counter()
        self._unchanged = None
        fresh = []
        for k in keys:
            got = self.cache.get(stage, self.seed, k)
            if got is not None:
                store[k] = got
                bar.update(1)
            else:
                fresh.append(k)
        full = stage == "full"
        joints = self.base.columns.get_loc("n_joints")
        fresh.sort(key=lambda k: -int(self.base.iat[self.pos[k], joints]))
        # the full analysis starts from the judge's result and figures (figures of this run only)
        tasks = [FullTask(k, self.base.iloc[self.pos[k]].to_dict(), self.seed, full,
                          self.judged.get(k) if full else None, self.figures.pop(k, None) if full else None)
                 for k in fresh]
        results = self.pool.map(full_task, tasks)
        return _Pending(keys, stage, store, bar, results, time.perf_counter() - t)

    def _collect(self, p: _Pending) -> None:
        """Store the results of :meth:`_submit` as they come, then apply them to the table."""
        t = time.perf_counter()
        for k, vals, fig in p.results:
            p.store[k] = self.cache.put(p.stage, self.seed, k, vals)
            if fig is not None:
                self.figures[k] = fig
            p.bar.update(1)
        loc = {c: self.base.columns.get_loc(c) for c in self.base.columns}
        for k in p.keys:  # in place: the table may have millions of rows
            for c, v in p.store[k].items():
                if c in loc:
                    self.base.iat[self.pos[k], loc[c]] = v
        self.timings["full_s" if p.stage == "full" else "judge_s"] += p.spent + time.perf_counter() - t

    # -- the stages
    def refine(self) -> pd.DataFrame:
        """Rank, clear in bulk and judge until the top holds judged rows only (or a limit
        stops it); returns the ranked table, its top final."""
        from tqdm import tqdm

        top, ranked = self.top, self.rank()
        self.bar = tqdm(total=min(top, len(ranked)), unit="layout", file=sys.stderr, disable=not self.progress,
                        desc=f"judge top {self.space.name}", dynamic_ncols=True)
        nb = FINITE_BATCH
        while True:
            head = ranked.head(top)
            untested = (head["stage"] == "screen") & (head["primitives_met"] > 0)
            # a row the screen failed on is final: its figures are none to verify
            need = [k for k, s in zip(head["key"], head["stage"]) if k not in self.judged and s != "failed"]
            if not need:
                break
            if self.out_of_time():
                self.stopped = f"--time-limit {self.time_limit:g}"
                break
            if untested.any():
                # clear first-order false positives in bulk before judging one by one
                self.finite(ranked, max(nb, top))
                nb = min(2 * nb, FINITE_BATCH_MAX)
            elif self.judge_limit is not None and len(self.judged) >= self.judge_limit:
                self.stopped = f"--judge-limit {self.judge_limit}"
                break
            else:
                if self.judge_limit is not None:
                    need = need[: self.judge_limit - len(self.judged)]
                self.bar.total = max(self.bar.total, len(self.judged) + len(need))
                log.info("judging %d layout(s) entering the top %d (%d judged so far)", len(need), top,
                         len(self.judged))
                self.judge(need, "judge", self.judged, self.bar)
            ranked = self.rank()
        return ranked

    def start_full(self, ranked: pd.DataFrame) -> list[str]:
        """Hand the full analyses of the judged top rows to the workers (all of them; the
        first batch of ``jobs`` under a time limit, whose clock is checked between batches),
        so that work queued next runs behind them.  Returns the keys; see :meth:`finish_full`."""
        self._head = list(ranked.head(self.top)["key"])
        keys = [k for k in self._head if k in self.judged and self.judged[k].get("stage") != "failed"]
        self.bar.set_description(f"full analysis {self.space.name}")
        self.bar.reset(total=len(keys))
        step = self.pool.jobs if self.time_limit is not None else max(1, len(keys))
        self._batches = [keys[i : i + step] for i in range(0, len(keys), step)]
        self._first = self._submit(self._batches.pop(0), "full", self.final, self.bar) if self._batches else None
        return keys

    def finish_full(self) -> pd.DataFrame:
        """The full analyses started by :meth:`start_full` (and the batches after, while the
        clock allows); returns the final ranked table."""
        if self._first is not None:
            self._collect(self._first)
        for batch in self._batches:
            if self.out_of_time():
                self.stopped = self.stopped or f"--time-limit {self.time_limit:g}"
                break
            self.judge(batch, "full", self.final, self.bar)
        self.bar.close()
        ranked = self.rank_all(ties=True)
        if list(ranked.head(self.top)["key"]) != self._head:  # the full stage repeats the judge's figures
            log.warning("the full analysis changed the order of the top %d (it should repeat the judge's figures)",
                        self.top)
        return ranked

    def counts(self, ranked: pd.DataFrame) -> dict:
        head = ranked.head(self.top)
        failed = head["stage"] == "failed"
        return {
            "finite_tested": self.finite_tested,
            "finite_refuted": self.finite_refuted,
            "judged": len(self.judged),
            "top_verified": int(head["verified"].astype(bool).sum()),
            "top_full": int((head["stage"] == "full").sum()),
            "top_failed": int(failed.sum()),
            "top_stable": bool((head["verified"].astype(bool) | failed).all()),
            "stopped_by": self.stopped,
        }


def top_warning(counts: dict, top: int) -> str | None:
    """The warning every output carries when the shown top is not the verified top, else ``None``.

    Examples
    --------
    >>> top_warning({"top_stable": True, "top_full": 5, "top_verified": 5}, 5) is None
    True
    >>> top_warning({"top_stable": False, "top_verified": 3, "top_full": 3, "stopped_by": "--judge-limit 40"}, 5)
    "stopped by --judge-limit 40: only 3 of the top 5 rows are verified (column 'verified'); the others carry screen bounds and may rank too high"
    """  # noqa: E501
    n = min(top, counts["screened"]) if "screened" in counts else top
    bad = counts.get("top_failed", 0)
    if counts.get("top_stable") and counts.get("top_full", n) + bad >= n and not bad:
        return None
    why = f"stopped by {counts['stopped_by']}: " if counts.get("stopped_by") else ""
    fail = f"; {bad} of them failed their analysis (stage 'failed', manifest.json lists why)" if bad else ""
    if not counts.get("top_stable"):
        return (f"{why}only {counts.get('top_verified')} of the top {n} rows are verified (column 'verified'); "
                f"the others carry screen bounds and may rank too high{fail}")
    if bad and counts.get("top_full", n) + bad >= n:
        return f"{bad} of the top {n} rows failed their analysis (stage 'failed', manifest.json lists why)"
    return f"{why}only {counts.get('top_full')} of the top {n} rows are analysed in full (column 'stage'){fail}"


__all__ = ["FINITE_BATCH", "FINITE_BATCH_MAX", "WINDOW", "FiniteTask", "FullTask", "Refiner", "finite_task",
           "full_task", "top_warning"]
