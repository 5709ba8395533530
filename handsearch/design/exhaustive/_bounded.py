"""Bounded mode of ``enumerate`` (``--keep top``): memory and disk that do not grow with the space.

Every chunk is screened as in ``--keep all``; of its rows, the chunk keeps only those that
can still reach the top: the first ``depth`` rows of its screen order (feasible first, then
``rank_by``, then the key) that also rank ahead of the client's current ``depth``-th row
(the *threshold*, sent with the task once known), and the best row it drops (its
*cut-off*).  The client merges the kept rows into the run's first ``depth`` rows and keeps
the best cut-off of all: it bounds every row dropped, since a row only moves down when the
refinement tests or judges it.  Each chunk also counts every row's screen score tuple
(:func:`histogram`), added up exactly by the client.

The merged rows are the exact first ``depth`` rows of the space's screen order, whatever
the threshold each chunk saw (a row ahead of the ``depth``-th is ahead of every threshold).
When the refinement would need a row past them (the cut-off could still enter the top),
the run screens the chunks again with twice the depth: the screen is deterministic, so the
rows come back the same (:class:`~handsearch.design.exhaustive.Refiner`'s judge cache
keeps the rows judged).

The checkpoint holds the chunks' kept rows and counts (``chunk-NNNNNN.parquet``,
``hist-NNNNNN.parquet``) until :data:`FOLD` of them are folded into ``state-G.parquet``,
``state-hist-G.parquet`` and ``state.json`` (the chunks done, as ranges; written last:
it commits the fold), after which the chunk files go.
"""

from __future__ import annotations

import json
import logging
import sys
import time
from collections import Counter
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

from handsearch.core.files import atomic_parquet, atomic_write
from handsearch.design import ranking
from handsearch.design.exhaustive._tasks import ScreenTask, chunk_file, screen_task
from handsearch.design.space import Space
from handsearch.design.workers import Pool, state

log = logging.getLogger("handsearch.design.exhaustive")

__all__ = ["FOLD", "KEEP_ALL_BELOW", "Bounded", "BoundedTask", "cut", "default_depth", "histogram",
           "histogram_columns", "screen_bounded"]

KEEP_ALL_BELOW = 10_000_000  #: candidates up to which ``--keep auto`` keeps every row
FOLD = 256  #: chunk results folded into the checkpoint's state at a time
_CUT = "_cutoff"  #: the column marking a chunk's cut-off row in its checkpoint file


def default_depth(top: int) -> int:
    """Rows bounded mode keeps: enough for the refinement of a top of ``top`` rows.

    >>> default_depth(20)
    16384
    """
    return max(16384, 512 * top)


def histogram_columns(space: Space) -> list[str]:
    """The score tuple: feasibility, then the discrete columns of ``rank_by`` (a float
    column, such as ``dexterity``, would make every row its own bin)."""
    return ["feasible"] + [k.column for k in space.rank_by if k.column not in ("dexterity",)]


def histogram(df: pd.DataFrame, space: Space) -> pd.DataFrame:
    """Every row's score tuple counted (columns :func:`histogram_columns` and ``count``),
    best first (the order of ``rank_by``)."""
    cols = histogram_columns(space)
    if not len(df):
        return pd.DataFrame({**{c: [] for c in cols}, "count": []})
    feas, _ = ranking.feasibility(df, space.constraints)
    t = df[cols[1:]].assign(feasible=feas.values)[cols]
    h = t.value_counts(sort=False).rename("count").reset_index()
    return _sort(h, space)


def _sort(h: pd.DataFrame, space: Space) -> pd.DataFrame:
    cols = histogram_columns(space)
    desc = {k.column: k.descending for k in space.rank_by}
    return h.sort_values(cols, ascending=[False] + [not desc[c] for c in cols[1:]], kind="mergesort",
                         ignore_index=True).astype({"count": np.int64})


class BoundedTask(NamedTuple):
    """A screen task of bounded mode: keep ``depth`` rows at most, ahead of ``threshold``
    (a one-row table, or ``None``)."""

    task: ScreenTask
    depth: int
    threshold: pd.DataFrame | None


def _order(df: pd.DataFrame, space: Space) -> pd.DataFrame:
    return ranking.rank(df, space.rank_by, space.constraints, ties=False)


def _strip(ranked: pd.DataFrame, columns) -> pd.DataFrame:
    return ranked[[c for c in columns]].reset_index(drop=True)


def cut(df: pd.DataFrame, space: Space, depth: int, threshold: pd.DataFrame | None) -> pd.DataFrame:
    """A chunk's rows cut (see the module docstring): the first ``depth`` of its screen order
    that rank ahead of ``threshold``, then its best row dropped (column ``_cutoff`` true)."""
    n = len(df)
    if not n:
        return df.assign(**{_CUT: np.zeros(0, bool)})
    cols = list(df.columns)
    ranked = _order(df, space)
    keep = min(depth, n)
    if threshold is not None and keep:
        both = _order(pd.concat([ranked.head(keep)[cols], threshold[cols]], ignore_index=True), space)
        at = int(np.flatnonzero(both["key"].to_numpy() == threshold["key"].iloc[0])[0])
        keep = min(keep, at)
    kept = _strip(ranked.head(keep + 1), cols)  # the cut-off row last (when there is one)
    kept[_CUT] = np.arange(len(kept)) == keep
    return kept


def screen_bounded(bt: BoundedTask) -> tuple[int, pd.DataFrame, pd.DataFrame, int]:
    """A chunk screened and cut (:func:`cut`): its index, its kept rows with the cut-off row
    last, its histogram and its row count."""
    space = state().space
    df = screen_task(bt.task)
    return bt.task.index, cut(df, space, bt.depth, bt.threshold), histogram(df, space), len(df)


def screen_bounded_chunk(job: tuple[BoundedTask, Path]) -> tuple[int, int]:
    """:func:`screen_bounded` written to the checkpoint by the worker; its index and rows."""
    bt, ck = job
    index, kept, h, n = screen_bounded(bt)
    write_chunk(ck, index, kept, h)
    return index, n


def write_chunk(ck: Path, index: int, kept: pd.DataFrame, h: pd.DataFrame) -> None:
    """A chunk's kept rows and histogram, atomically (the histogram last: it marks the chunk done)."""
    atomic_parquet(kept, chunk_file(ck, index))
    atomic_parquet(h, _hist_file(ck, index))


def _hist_file(ck: Path, index: int) -> Path:
    return ck / f"hist-{index:06d}.parquet"


def _ranges(done: Iterable[int]) -> list[list[int]]:
    """Sorted integers as ``[first, last]`` runs.

    >>> _ranges([5, 1, 2, 3, 7])
    [[1, 3], [5, 5], [7, 7]]
    """
    out: list[list[int]] = []
    for i in sorted(done):
        if out and out[-1][1] == i - 1:
            out[-1][1] = i
        else:
            out.append([i, i])
    return out


class Bounded:
    """The client's side: the run's first ``depth`` rows, the best cut-off and the exact
    histogram, merged chunk by chunk and folded into the checkpoint ``ck``."""

    def __init__(self, space: Space, ck: Path, depth: int) -> None:
        self.space, self.ck, self.depth = space, ck, depth
        self.rows: pd.DataFrame | None = None
        self.cutoff: pd.DataFrame | None = None
        self.hist: Counter = Counter()
        self.rows_total = 0  #: rows screened, all chunks
        self.done: set[int] = set()
        self._pending: list[int] = []  #: chunks merged, not yet folded
        self.gen = 0
        self._load()

    # -- merging
    def threshold(self) -> pd.DataFrame | None:
        """The current ``depth``-th row (chunks need keep only rows ahead of it), once known."""
        if self.rows is None or len(self.rows) < self.depth:
            return None
        return self.rows.iloc[[self.depth - 1]].reset_index(drop=True)

    def add(self, index: int, kept: pd.DataFrame, h: pd.DataFrame, n: int | None = None) -> None:
        """Merge chunk ``index``'s kept rows (its cut-off last, marked) and histogram (once:
        a chunk already merged is not counted again)."""
        if index in self.done:
            return
        cut = kept[_CUT].to_numpy(bool) if _CUT in kept.columns else np.zeros(len(kept), bool)
        rows = kept.loc[~cut].drop(columns=[_CUT], errors="ignore")
        if cut.any():
            self._cut(kept.loc[cut].drop(columns=[_CUT]))
        for rec in h.itertuples(index=False):
            self.hist[tuple(rec[:-1])] += int(rec[-1])
        self.rows_total += int(h["count"].sum()) if len(h) else 0
        if len(rows):
            both = rows if self.rows is None else pd.concat([self.rows, rows], ignore_index=True)
            self.rows = both
            if len(both) > 2 * self.depth:
                self._trim()
        self.done.add(index)
        self._pending.append(index)

    def _cut(self, row: pd.DataFrame) -> None:
        if self.cutoff is None:
            self.cutoff = row.reset_index(drop=True)
            return
        cols = list(row.columns)
        both = _order(pd.concat([self.cutoff[cols], row[cols]], ignore_index=True), self.space)
        self.cutoff = _strip(both.head(1), cols)

    def _trim(self) -> None:
        cols = list(self.rows.columns)
        ranked = _order(self.rows, self.space)
        if len(ranked) > self.depth:
            self._cut(_strip(ranked.iloc[[self.depth]], cols))
        self.rows = _strip(ranked.head(self.depth), cols)

    def table(self) -> pd.DataFrame:
        """The merged rows, the first ``depth`` of the screen order, in that order."""
        if self.rows is None:
            return pd.DataFrame(columns=list(ranking.COLUMNS))
        self._trim()
        return self.rows

    def histogram(self) -> pd.DataFrame:
        """The exact histogram of every screened row's score tuple, best first."""
        cols = histogram_columns(self.space)
        h = pd.DataFrame([(*k, v) for k, v in self.hist.items()], columns=[*cols, "count"])
        return _sort(h, self.space) if len(h) else h

    def reaches(self, head: pd.DataFrame) -> bool:
        """Whether the best dropped row could still enter the top ``head`` (then the run
        needs more depth)."""
        if self.cutoff is None or not len(head):
            return False
        cols = list(self.cutoff.columns)
        both = _order(pd.concat([head[cols], self.cutoff[cols]], ignore_index=True), self.space)
        return self.cutoff["key"].iloc[0] in set(both["key"].head(len(head)))

    # -- the checkpoint
    def _state_files(self, gen: int) -> tuple[Path, Path]:
        return self.ck / f"state-{gen}.parquet", self.ck / f"state-hist-{gen}.parquet"

    def _load(self) -> None:
        """The folded state, then every chunk file not folded yet."""
        sj = self.ck / "state.json"
        if sj.exists():
            st = json.loads(sj.read_text())
            self.gen, self.rows_total = int(st["gen"]), int(st["rows"])
            self.depth = max(self.depth, int(st.get("depth", 0)))  # a deepened run's depth stays
            self.done = {i for a, b in st["done"] for i in range(a, b + 1)}
            rows, h = (pd.read_parquet(p) for p in self._state_files(self.gen))
            self.add(-1, rows, h)  # the state's rows and cut-off: a chunk of their own
            self.done.discard(-1)
            self._pending = []
            self.rows_total = int(st["rows"])
        for p in sorted(self.ck.glob("hist-*.parquet")):
            i = int(p.stem.split("-")[1])
            if i not in self.done:
                self.add(i, pd.read_parquet(chunk_file(self.ck, i)), pd.read_parquet(p))

    def fold(self, force: bool = False) -> None:
        """Write the merged state and remove the chunk files it holds (every :data:`FOLD`
        chunks, or now with ``force``)."""
        if not self._pending or (len(self._pending) < FOLD and not force):
            return
        rows = self.table()
        cut = self.cutoff
        out = rows.assign(**{_CUT: False})
        if cut is not None:
            out = pd.concat([out, cut.assign(**{_CUT: True})], ignore_index=True)
        gen = self.gen + 1
        fr, fh = self._state_files(gen)
        atomic_parquet(out, fr)
        atomic_parquet(self.histogram(), fh)
        atomic_write(self.ck / "state.json", json.dumps({"gen": gen, "rows": self.rows_total, "depth": self.depth,
                                                         "done": _ranges(self.done)}))
        for p in self._state_files(self.gen):
            p.unlink(missing_ok=True)
        for i in self._pending:
            chunk_file(self.ck, i).unlink(missing_ok=True)
            _hist_file(self.ck, i).unlink(missing_ok=True)
        self.gen, self._pending = gen, []


class BoundedStage(NamedTuple):
    """What :func:`bounded_screen_stage` returns."""

    rows: pd.DataFrame
    screened_now: int
    streamed_now: int
    screen_s: float
    failed: dict
    state: Bounded


def bounded_screen_stage(space: Space, todo_all: list[ScreenTask], total: int, ck: Path, pool, progress: bool,
                         depth: int, cluster: bool) -> BoundedStage:
    """The screen stage of bounded mode: the chunks the checkpoint lacks screened and cut,
    merged as they come (in any order), folded into the checkpoint."""
    from handsearch.design.progress import Bar

    st = Bounded(space, ck, depth)
    depth = st.depth
    todo = [t for t in todo_all if t.index not in st.done]
    sizes = {t.index: t.size for t in todo_all}
    bar = Bar(total=total, initial=sum(sizes[i] for i in st.done if i in sizes), unit="layout", file=sys.stderr,
              disable=not progress, desc=f"screen {space.name} (keep top {depth:,})", dynamic_ncols=True)
    t1 = time.perf_counter()
    workers = getattr(pool, "workers", lambda: pool.jobs)
    n_done, n_all, now = len(st.done), len(todo_all), 0

    def jobs() -> Iterator[BoundedTask]:
        for t in todo:  # each task takes the threshold known when it is handed out
            yield BoundedTask(t, depth, st.threshold())

    if cluster:
        results = ((i, kept, h, n) for _, (i, kept, h, n) in pool.unordered(screen_bounded, jobs()))
    else:
        results = ((i, *_read(ck, i), n) for i, n in _lazy_map(pool, jobs(), ck))
    for index, kept, h, n in results:
        if cluster:
            write_chunk(ck, index, kept, h)
        st.add(index, kept, h)
        st.fold()
        now += n
        n_done += 1
        bar.set_postfix_str(f"chunks {n_done}/{n_all}, workers {workers()}", refresh=False)
        bar.update(sizes[index])
    st.fold(force=True)
    bar.close()
    rows = st.table()
    failed: dict[str, str] = {}
    if "failure" in rows.columns:
        failed = {k: r for k, r in zip(rows["key"], rows["failure"]) if isinstance(r, str) and r}
        rows = rows.drop(columns="failure")
    return BoundedStage(rows, now, sum(sizes[t.index] for t in todo), time.perf_counter() - t1, failed, st)


def _read(ck: Path, index: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    return pd.read_parquet(chunk_file(ck, index)), pd.read_parquet(_hist_file(ck, index))


def _lazy_map(pool: Pool, jobs: Iterator[BoundedTask], ck: Path) -> Iterator[tuple[int, int]]:
    """The local pool's side: tasks handed out a few per worker at a time (each with the
    threshold known then), results in order."""
    window = max(2 * pool.jobs, 1)
    batch: list = []
    for bt in jobs:
        batch.append((bt, ck))
        if len(batch) >= window:
            yield from pool.map(screen_bounded_chunk, batch)
            batch = []
    if batch:
        yield from pool.map(screen_bounded_chunk, batch)


def reset(ck: Path) -> None:
    """Remove bounded mode's screen state from the checkpoint ``ck`` (the judge's and the full
    analysis' caches stay)."""
    for pat in ("state.json", "state-*.parquet", "chunk-*.parquet", "hist-*.parquet"):
        for p in ck.glob(pat):
            p.unlink(missing_ok=True)


def screen_and_refine(space: Space, todo: list[ScreenTask], total: int, ck: Path, pool, progress: bool, depth: int,
                      cluster: bool, refiner, top: int):
    """Bounded mode's screen, then the refinement (``refiner(rows)``: a
    :class:`~handsearch.design.exhaustive.Refiner` of the rows); while the best dropped row
    could still enter the refined top, the chunks again with twice the depth.  Returns the
    last :class:`BoundedStage`, the refiner, the ranked table and the screen's total seconds."""
    spent = 0.0
    while True:
        bs = bounded_screen_stage(space, todo, total, ck, pool, progress, depth, cluster)
        spent += bs.screen_s
        ref = refiner(bs.rows)
        ranked = ref.refine()
        if ref.stopped or not bs.state.reaches(ranked.head(top)):
            return bs, ref, ranked, spent
        depth = 2 * bs.state.depth
        log.warning("the refinement needs rows past the %d kept: screening the chunks again, keeping %d",
                    bs.state.depth, depth)
        reset(ck)
