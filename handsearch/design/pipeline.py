"""``handsearch enumerate SPACE``: screen every layout of a design space, rank, report.

Stages:

1. **screen** -- the candidate stream of :mod:`handsearch.design.generate` is cut into fixed
   chunks (``--chunk-size`` layouts; the cut never depends on ``--jobs``); each chunk is
   deduped (palm symmetries) and screened in one batch (:mod:`handsearch.design.screen`) with
   the seed ``(seed, chunk index)``, in a process pool of ``--jobs`` workers.  Each
   finished chunk is written to ``OUT/checkpoint/chunk-NNNNNN.parquet`` (atomically), so
   a killed run started again skips the chunks it has and gives the same table.
2. **rank** -- feasible first, then the space's ``rank_by``, then the key.
3. **refine** -- the shown top is made the verified top, by construction.  The screen's
   primitives are first-order tests, an upper bound of the finite ones; the rows are
   re-ranked after each step of this loop until the first ``--top`` rows are all judged:

   * while the top holds rows with screen primitives, the first untested screen rows in
     rank order (``FINITE_BATCH`` rows, doubling up to ``FINITE_BATCH_MAX``) get the
     batched finite test (:mod:`handsearch.design.finite`), which clears first-order false
     positives in bulk (``stage = 'finite-screen'``);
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
4. **export** -- :mod:`handsearch.report`; the pool of ``--jobs`` workers draws the top's
   pictures meanwhile (queued as soon as the top is final, behind its full analyses).

Spaces with ``sample: N`` are sampled instead (N seeded random layouts, deduped by key).
"""

from __future__ import annotations

import hashlib
import json
import logging
import platform
import shutil
import signal
import sys
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from handsearch.core import kernels
from handsearch.core.files import atomic_parquet, atomic_write, ensure_dir
from handsearch.design import generate, score
from handsearch.design.finite import finite_refuted
from handsearch.design.screen import SCREEN_VERSION, screen
from handsearch.design.space import Space, load_space
from handsearch.errors import LayoutTimeout
from handsearch.model.spec import HandSpec
from handsearch.report import drawings, html, tables

__all__ = ["CHUNK", "RunSummary", "enumerate_space"]

log = logging.getLogger(__name__)
#: default chunk size (candidate layouts per screened batch of an exhaustive space: about a
#: third are distinct layouts; a screen call costs some 20 ms whatever its size, so larger
#: batches screen faster, and a space still splits into enough tasks for every worker)
CHUNK = 8192
SAMPLE_CHUNK = 2048  #: samples per screened batch of a sampled space, at most (every one distinct)
LAYOUT_TIMEOUT = 600.0  #: default time limit (s) of one layout's judge or full analysis
FINITE_BATCH = 1024  #: rows of the first batch of the batched finite test (then doubling)
FINITE_BATCH_MAX = 16384  #: rows of a batch of the batched finite test, at most
WINDOW = 65536  #: rows re-ranked while refining (the window grows when the top reaches its end)


@dataclass(frozen=True, slots=True)
class RunSummary:
    out: Path
    counts: dict
    timings: dict
    table: pd.DataFrame
    warning: str | None = None  #: set when the shown top is not all verified and analysed

    def to_dict(self) -> dict:
        """The run's folder, counts, timings and warning (the table is :attr:`table`)."""
        return {"out": str(self.out), "counts": dict(self.counts), "timings": dict(self.timings),
                "warning": self.warning}


# ------------------------------------------------------------------------- workers
_CAT: generate.Catalog | None = None
_TIMEOUT: float | None = LAYOUT_TIMEOUT


def _init(space: Space, timeout: float | None = LAYOUT_TIMEOUT) -> None:
    global _CAT, _TIMEOUT
    _CAT = generate.catalog(space)
    _TIMEOUT = timeout


class _Alarm(BaseException):
    """The per-layout time limit went off (a BaseException: no ``except Exception`` in the
    analysis can swallow it; :func:`_full_task` turns it into a :class:`LayoutTimeout`)."""


def _on_alarm(signum, frame):
    raise _Alarm


def _limited(fn, *args):
    """``fn(*args)`` under the per-layout time limit (SIGALRM; none off the main thread)."""
    if not _TIMEOUT or not hasattr(signal, "setitimer"):
        return fn(*args)
    try:
        old = signal.signal(signal.SIGALRM, _on_alarm)
    except ValueError:  # not the main thread: no alarm there
        return fn(*args)
    signal.setitimer(signal.ITIMER_REAL, _TIMEOUT)
    try:
        return fn(*args)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _screen_task(task) -> tuple[int, pd.DataFrame]:
    kind, index, payload, seed = task
    cat = _CAT
    if kind == "enum":
        L = generate.chunk_layouts(cat, generate.Chunk(index, payload))
        groups = [L[generate.canonical_mask(cat, L)]] if len(L) else []
    else:
        groups = list(generate.sample_layouts(cat, payload, seed, index).values())
    frames = []
    for L in groups:
        if len(L):
            frames.append(score.screen_table(cat, L, screen(cat, L, seed=[seed, index])))
    df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    return index, df


def _screen_chunk(job) -> tuple[int, int]:
    """:func:`_screen_task` of ``job = (task, checkpoint folder)``, its rows written to the
    checkpoint by the worker (atomically: a killed run never leaves part of a chunk), so the
    parent neither unpickles nor writes them.  Returns the chunk's index and row count."""
    task, ck = job
    index, df = _screen_task(task)
    atomic_parquet(df, ck / f"chunk-{index:06d}.parquet")
    return index, len(df)


def _full_task(task) -> tuple[str, dict, object]:
    """One layout's judge (:func:`score.judge_scores`) or full analysis
    (:func:`score.full_scores`, from the judge's result and figures when ``judged`` is given).

    Returns the key, the scores and the judge's figures (``None`` from the full analysis).
    A layout whose analysis raises or runs past the time limit does not stop the run: it
    comes back ``stage = 'failed'`` with the reason in ``failure`` (kept in its checkpoint,
    listed in ``manifest.json``)."""
    key, row, seed, analyse, judged, fig = task
    try:
        try:
            if analyse:
                return key, _limited(score.full_scores, _CAT, pd.Series(row), seed, True, judged, fig), None
            return (key, *_limited(score.judge_scores, _CAT, pd.Series(row), seed))
        except _Alarm:
            raise LayoutTimeout(f"ran past the per-layout time limit of {_TIMEOUT:g} s") from None
    except Exception as exc:  # noqa: BLE001 - any failure of one layout is recorded, not raised
        reason = " ".join(f"{type(exc).__name__}: {exc}".split())
        log.warning("layout %s failed: %s", key, reason)
        return key, {"stage": "failed", "failure": reason, "motion_verdict": "failed"}, None


def _finite_task(task) -> np.ndarray:
    L, seed, mask = task
    return finite_refuted(_CAT, L, seed=seed, mask=mask)


def _draw_task(task) -> None:
    hand, path, title = task
    drawings.draw_hand(hand, path, title)


# -------------------------------------------------------------------------- helpers
def _versions() -> dict:
    """The versions of handsearch and the libraries its outputs depend on (from the
    installed packages' metadata: importing matplotlib for its version costs a fifth of a
    second)."""
    from importlib.metadata import PackageNotFoundError, version

    def of(name: str) -> str:
        try:
            return version(name)
        except PackageNotFoundError:
            return "unknown"

    return {"handsearch": of("handsearch"), "python": platform.python_version(),
            **{m: of(m) for m in ("numpy", "pandas", "pyarrow", "matplotlib")}}


def _tasks(cat: generate.Catalog, seed: int, chunk_size: int, limit: int | None):
    sp = cat.space
    if sp.sample is not None:
        n = sp.sample if limit is None else min(sp.sample, limit)
        out, i = [], 0
        while n > 0:
            k = min(chunk_size, SAMPLE_CHUNK, n)
            out.append(("sample", i, k, seed))
            n -= k
            i += 1
        return out, sum(t[2] for t in out)
    out, total = [], 0
    for ch in generate.chunks(cat, chunk_size):
        parts = ch.parts
        if limit is not None:
            room = limit - total
            if room <= 0:
                break
            cut, acc = [], 0
            for s, a, b in parts:
                take = min(b - a, room - acc)
                if take > 0:
                    cut.append((s, a, a + take))
                    acc += take
            parts = tuple(cut)
        size = sum(b - a for _, a, b in parts)
        out.append(("enum", ch.index, parts, seed))
        total += size
    return out, total


def _task_size(t) -> int:
    return t[2] if t[0] == "sample" else sum(b - a for _, a, b in t[2])


def _prepare_checkpoint(ck: Path, meta: dict) -> None:
    mpath = ck / "meta.json"
    if mpath.exists():
        try:
            old = json.loads(mpath.read_text())
        except (OSError, ValueError):
            old = None
        if old == meta:
            return
        why = ", ".join(f"{k} {old.get(k)!r} (now {v!r})" for k, v in meta.items()
                        if old.get(k) != v) if isinstance(old, dict) else "unreadable"
        log.warning("checkpoint in %s is from another run (%s): starting afresh", ck, why)
        shutil.rmtree(ck)
    ck.mkdir(parents=True, exist_ok=True)
    atomic_write(mpath, json.dumps(meta, indent=2, sort_keys=True))


def _pool(jobs: int, space: Space, cat: generate.Catalog, timeout: float | None = LAYOUT_TIMEOUT):
    global _CAT, _TIMEOUT
    if jobs <= 1:
        # the catalog built already (building it again costs seconds on large spaces)
        _CAT, _TIMEOUT = cat, timeout
        return None
    return ProcessPoolExecutor(max_workers=jobs, initializer=_init, initargs=(space, timeout))


def _kernel_path(pool) -> str:
    """The screen's kernel path (:func:`handsearch.core.kernels.path`) where the screen runs:
    here, or in a worker of ``pool`` (its first task: the workers start meanwhile).  The
    numpy path is said in one warning line."""
    if pool is None:
        path, notice = kernels.path(), kernels.fallback_notice()
    else:
        path, notice = pool.submit(_kernel_task).result()
    if notice:
        log.warning("%s", notice)
    return path


def _kernel_task() -> tuple[str, str | None]:
    return kernels.path(), kernels.fallback_notice()


def _submit(pool, fn, tasks) -> list:
    """``fn`` over ``tasks`` in the pool (futures; without a pool, the tasks themselves, run
    by :func:`_steal`)."""
    if pool is None:
        return [(fn, t) for t in tasks]
    return [(fn, t, pool.submit(fn, t)) for t in tasks]


def _steal(submitted: list) -> None:
    """Wait for :func:`_submit`'s tasks, running here every one the pool has not started (the
    parent is idle otherwise: the drawings are the pool's last work); errors surface here."""
    for item in submitted:
        fn, task, *fut = item
        if not fut or fut[0].cancel():
            fn(task)
    for item in submitted:
        if len(item) == 3 and not item[2].cancelled():
            item[2].result()


def _map(pool, fn, tasks) -> Iterator:
    """``fn`` over ``tasks``, results in order: a pool gets every task now (its workers start
    at once, the results wait for the caller); without one, each runs as it is read."""
    if pool is None:
        return map(fn, tasks)
    return pool.map(fn, tasks, chunksize=1)


def _full_path(ck: Path, key: str, stage: str = "full") -> Path:
    return ck / stage / (hashlib.sha1(key.encode()).hexdigest() + ".json")


# ----------------------------------------------------------------------- refinement
class _Refiner:
    """Stage 3 of the module docstring: rank, clear in bulk, judge in rank order, analyse the top.

    Holds the run's screen table and updates it in place as rows are tested (the batched
    finite test), judged (:func:`score.judge_scores`, cached in ``checkpoint/judge/``) and
    analysed in full (``checkpoint/full/``).  Every decision depends only on the rows, the
    seed and the limits, never on ``jobs`` (a time limit makes a run depend on the clock).
    """

    def __init__(self, space: Space, cat, df: pd.DataFrame, ck: Path, pool, jobs: int, seed: int, top: int,
                 progress: bool, judge_limit: int | None, time_limit: float | None) -> None:
        self.space, self.cat, self.ck, self.pool, self.jobs, self.seed, self.top = space, cat, ck, pool, jobs, seed, top
        self.base = df.reset_index(drop=True).copy()
        self.pos = {k: i for i, k in enumerate(self.base["key"])}
        self.judge_limit, self.time_limit = judge_limit, time_limit
        self.judged: dict[str, dict] = {}
        self.figures: dict[str, object] = {}  #: the judge's numeric figures of rows judged by this run
        self.final: dict[str, dict] = {}
        self.stopped: str | None = None
        self._on_top = None  #: :meth:`run`'s ``on_top``, until called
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
        for stage in ("judge", "full"):
            (ck / stage).mkdir(exist_ok=True)

    # -- pieces
    def rank_all(self) -> pd.DataFrame:
        return score.rank(self.base, self.space.rank_by, self.space.constraints)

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
            ranked = score.rank(win, self.space.rank_by, self.space.constraints)
            if self.w >= len(self.order):
                return ranked
            edge = pd.concat([ranked.head(self.top).drop(columns=["rank", "feasible", "violations"]),
                              self.base.iloc[self.order[self.w : self.w + 1]]])
            first_out = self.base.iloc[self.order[self.w]]["key"]
            if first_out not in set(score.rank(edge, self.space.rank_by, self.space.constraints)["key"].head(self.top)):
                return ranked
            self.w = min(2 * self.w, len(self.order))

    def out_of_time(self) -> bool:
        return self.time_limit is not None and time.perf_counter() - self.t0 > self.time_limit

    def finite(self, ranked: pd.DataFrame, n: int) -> None:
        """The batched finite test on the first ``n`` untested screen rows in rank order."""
        t = time.perf_counter()
        self._unchanged = None
        cand = ranked[(ranked["stage"] == "screen") & (ranked["primitives_met"] > 0)].head(n)
        cols = score.primitive_columns(self.space)
        for m, grp in cand.groupby("n_fingers", sort=True):
            pos = np.array([self.pos[k] for k in grp["key"]])
            L = np.array([[int(c) for c in str(x).split()] for x in grp["choices"]], dtype=np.int64)
            mask = grp[cols].to_numpy(bool)
            parts = [p for p in np.array_split(np.arange(len(L)), max(1, self.jobs)) if len(p)]
            res = list(_map(self.pool, _finite_task, [(L[p], self.seed, mask[p]) for p in parts]))
            refuted = np.concatenate(res) if res else np.zeros(mask.shape, bool)
            score.apply_refuted(self.base, pos, refuted, self.space)
            self.finite_tested += len(pos)
            self.finite_refuted += int(refuted.any(1).sum())
        log.info("batched finite test: %d rows (%d with a primitive refuted so far)", len(cand), self.finite_refuted)
        self.timings["finite_s"] += time.perf_counter() - t

    def judge(self, keys: list[str], stage: str, store: dict, bar) -> None:
        """The judge stage (rows become ``verified``) or the full analysis (``full``) of ``keys``, cached; applied to the table."""
        t = time.perf_counter()
        self._unchanged = None
        fresh = []
        for k in keys:
            p = _full_path(self.ck, k, stage)
            if p.exists():
                store[k] = json.loads(p.read_text())
                bar.update(1)
            else:
                fresh.append(k)
        full = stage == "full"
        # the full analysis starts from the judge's result and figures (figures of this run only)
        # the costliest first (most joints: the longest analyses), so that the pool's workers
        # finish together; the results are stored by key, whatever the order
        cost = {k: int(self.base.iat[self.pos[k], self.base.columns.get_loc("n_joints")]) for k in fresh}
        fresh = sorted(fresh, key=lambda k: -cost[k])
        tasks = [(k, self.base.iloc[self.pos[k]].to_dict(), self.seed, full, self.judged.get(k) if full else None,
                  self.figures.pop(k, None) if full else None) for k in fresh]
        results = _map(self.pool, _full_task, tasks)
        if full:
            self._top_known()  # the pool queues the top's pictures behind its analyses
        for k, vals, fig in results:
            atomic_write(_full_path(self.ck, k, stage), json.dumps(vals, sort_keys=True, default=str))
            store[k] = json.loads(_full_path(self.ck, k, stage).read_text())
            if fig is not None:
                self.figures[k] = fig
            bar.update(1)
        loc = {c: self.base.columns.get_loc(c) for c in self.base.columns}
        for k in keys:  # in place: the table may have millions of rows
            for c, v in store[k].items():
                if c in loc:
                    self.base.iat[self.pos[k], loc[c]] = v
        self.timings["full_s" if stage == "full" else "judge_s"] += time.perf_counter() - t

    def _top_known(self) -> None:
        if self._on_top is not None:
            call, self._on_top = self._on_top, None
            call()

    # -- the loop
    def run(self, on_top=None) -> pd.DataFrame:
        """Refine, then analyse the top in full; returns the ranked table.

        ``on_top(head)`` is called once with the top's rows when they are final (the full
        analysis repeats the judge's figures, so it cannot reorder them): as soon as the
        full analyses are handed to the pool, so that work queued by it runs behind them.
        """
        from tqdm import tqdm

        top, ranked = self.top, self.rank()
        bar = tqdm(total=min(top, len(ranked)), unit="layout", file=sys.stderr, disable=not self.progress,
                   desc=f"judge top {self.space.name}", dynamic_ncols=True)
        nb = FINITE_BATCH
        while True:
            head = ranked.head(top)
            untested = (head["stage"] == "screen") & (head["primitives_met"] > 0)
            need = [k for k in head["key"] if k not in self.judged]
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
                bar.total = max(bar.total, len(self.judged) + len(need))
                log.info("judging %d layout(s) entering the top %d (%d judged so far)", len(need), top, len(self.judged))
                self.judge(need, "judge", self.judged, bar)
            ranked = self.rank()
        bar.set_description(f"full analysis {self.space.name}")
        head = ranked.head(top)
        self._on_top = None if on_top is None else (lambda: on_top(head))
        keys = [k for k in head["key"] if k in self.judged and self.judged[k].get("stage") != "failed"]
        bar.reset(total=len(keys))
        # all at once (the pool balances them) unless the clock is checked between batches
        step = max(1, self.jobs) if self.time_limit is not None else max(1, len(keys))
        for i in range(0, len(keys), step):
            if self.out_of_time():
                self.stopped = self.stopped or f"--time-limit {self.time_limit:g}"
                break
            self.judge(keys[i : i + step], "full", self.final, bar)
        self._top_known()
        bar.close()
        before = list(ranked.head(top)["key"])
        ranked = self.rank_all()
        if list(ranked.head(top)["key"]) != before:  # the full stage repeats the judge's figures
            log.warning("the full analysis changed the order of the top %d (it should repeat the judge's figures)", top)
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
    """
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


# ------------------------------------------------------------------------------ run
def _screen_stage(space: Space, tasks, total: int, ck: Path, pool, progress: bool):
    """Stage 1: screen the chunks the checkpoint lacks (each written as it finishes), then
    read every chunk back.  Returns the rows, the rows and candidates screened by this
    invocation (a resumed run counts the checkpoint's apart) and the screen's wall time."""
    from tqdm import tqdm

    done = {t[1] for t in tasks if (ck / f"chunk-{t[1]:06d}.parquet").exists()}
    todo = [t for t in tasks if t[1] not in done]
    bar = tqdm(total=total, initial=sum(_task_size(t) for t in tasks if t[1] in done), unit="layout",
               file=sys.stderr, disable=not progress, desc=f"screen {space.name}", dynamic_ncols=True)
    t1 = time.perf_counter()
    sizes = {t[1]: _task_size(t) for t in tasks}
    screened_now = 0
    chunks = _map(pool, _screen_chunk, [(t, ck) for t in todo])
    # each chunk is read back as soon as it is written: with a pool, while it screens others
    frames = {i: pd.read_parquet(ck / f"chunk-{i:06d}.parquet") for i in sorted(done)}
    for index, rows in chunks:
        frames[index] = pd.read_parquet(ck / f"chunk-{index:06d}.parquet")
        screened_now += rows
        bar.update(sizes[index])
    bar.close()
    t_screen = time.perf_counter() - t1
    frames = [frames[t[1]] for t in tasks]
    frames = [f for f in frames if len(f)]
    df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(score.COLUMNS))
    if space.sample is not None:
        df = df.drop_duplicates("key", keep="first").reset_index(drop=True)
    return df, screened_now, int(sum(sizes[t[1]] for t in todo)), t_screen


def _top_hand(cat, space: Space, r) -> HandSpec:
    """The hand of a ranked row, named by its rank."""
    return generate.build_hand(cat, [int(c) for c in str(r["choices"]).split()],
                               actuated=tuple(str(r["actuated"]).split()), name=f"{space.name}-rank-{int(r['rank']):04d}")


def _drawn_as(head: pd.DataFrame, out: Path) -> list[tuple[Path, str]]:
    """Per top row, its drawing's path and title."""
    return [(out / f"figures/rank-{int(r):04d}.png", f"#{int(r)} {k}") for r, k in zip(head["rank"], head["key"])]


def _draw_tasks(head: pd.DataFrame, cat, space: Space, out: Path) -> list[tuple]:
    """The drawings of the top rows ``head``: ``(hand, path, title)`` each."""
    return [(_top_hand(cat, space, r), *name) for (_, r), name in zip(head.iterrows(), _drawn_as(head, out))]


def _write_top(ranked: pd.DataFrame, cat, space: Space, out: Path, top: int, seed: int, ref) -> list:
    """Stage 4: the hand files of the top, and the report's details of each row (the
    drawings are :func:`_draw_tasks`)."""
    details, hands = [], []
    for _, r in ranked.head(top).iterrows():
        rk = int(r["rank"])
        header = (f"rank {rk} of {space.name} ({space.source}), seed {seed}\nkey {r['key']}\n"
                  f"object DOF {r['object_dof']}, uncontrollable DOF {r['uncontrollable_dof']}, "
                  f"primitives met: {r['primitives'] or 'none'}\nanalyse again: handsearch analyze hands/rank-{rk:04d}.yaml")
        hands.append((rk, _top_hand(cat, space, r), header))
        d = dict(ref.final.get(r["key"]) or ref.judged.get(r["key"]) or {})
        d.update(rank=rk, key=r["key"], figure=f"figures/rank-{rk:04d}.png", hand=f"hands/rank-{rk:04d}.yaml",
                 dexterity=r["dexterity"], stage=r["stage"], verified=bool(r["verified"]))
        details.append(d)
    tables.write_hands(hands, out)
    return details


def enumerate_space(
    space_path: str | Path,
    out: str | Path | None = None,
    jobs: int = 1,
    top: int | None = None,
    seed: int | None = None,
    limit: int | None = None,
    progress: bool = True,
    chunk_size: int = CHUNK,
    report: bool = True,
    layout_timeout: float | None = LAYOUT_TIMEOUT,
    judge_limit: int | None = None,
    time_limit: float | None = None,
) -> RunSummary:
    """Run the whole pipeline (see the module docstring); returns the ranked table.

    Stages: screen (:func:`_screen_stage`), refine (:class:`_Refiner`: the batched finite
    test, the judge and the full analysis of the top), export (tables, the top's hand files
    and drawings, the report, the manifest).

    ``judge_limit`` (layouts judged at most) and ``time_limit`` (seconds of refinement and
    full analysis, checked between batches) stop the refinement early: the counts then say
    ``top_stable: false`` and ``stopped_by``, and every output warns.
    """
    t0 = time.perf_counter()
    space = load_space(space_path)
    seed = space.seed if seed is None else seed
    top = space.top if top is None else top
    out = Path(out) if out is not None else Path("results") / space.name
    ensure_dir(out)
    ck = out / "checkpoint"
    cat = generate.catalog(space)
    tasks, total = _tasks(cat, seed, chunk_size, limit)
    t_cat = time.perf_counter() - t0

    pool = _pool(jobs, space, cat, layout_timeout)
    try:
        path = _kernel_path(pool)
        meta = {"space": space.digest, "seed": seed, "chunk_size": chunk_size, "limit": limit,
                "tasks": len(tasks), "screen": SCREEN_VERSION, "kernels": path}
        _prepare_checkpoint(ck, meta)
        df, screened_now, streamed_now, t_screen = _screen_stage(space, tasks, total, ck, pool, progress)
        t2 = time.perf_counter()
        ref = _Refiner(space, cat, df, ck, pool, jobs, seed, top, progress, judge_limit, time_limit)
        drawing: list = []  # the top's drawings and their results: the pool draws them once the top is final

        def draw(head: pd.DataFrame) -> None:
            tasks = _draw_tasks(head, cat, space, out) if report else []
            drawing[:] = [tasks, _submit(pool, _draw_task, tasks)]

        ranked = ref.run(draw)
        t_full = time.perf_counter() - t2

        # export (the pool draws the top's pictures)
        t3 = time.perf_counter()
        counts = {
            "raw": cat.raw, "candidates": int(sum(cat.segment_sizes)), "streamed": total,
            "unique": len(ranked) if limit is None and space.sample is None else None,
            "screened": len(ranked), "screened_now": screened_now,
            "streamed_now": streamed_now,
            "feasible": int(ranked["feasible"].sum()) if len(ranked) else 0,
            "full": int((ranked["stage"] == "full").sum()) if len(ranked) else 0,
            "reference_singular": int(ranked["reference_singular"].sum()) if len(ranked) else 0,
            "not_converged": int((~ranked["converged"].astype(bool)).sum()) if len(ranked) else 0,
            **ref.counts(ranked),
        }
        full = {**ref.judged, **ref.final}
        failed = [{"key": k, "failure": d.get("failure", "")} for k, d in sorted(full.items()) if d.get("stage") == "failed"]
        counts["failed"] = len(failed)
        warning = top_warning(counts, top)
        if warning:  # the CLI prints it (RunSummary.warning); every output file carries it
            log.info("%s", warning)
        title = f"handsearch enumerate {space.name}"
        details = _write_top(ranked, cat, space, out, top, seed, ref)
        tables.write_tables(ranked, out)
        tables.write_markdown(ranked, out, title, counts, warning=warning)
        if report:
            html.write_report(ranked, out, title, counts, details, warning=warning)
        versions = _versions()
        drawn, results = drawing
        _steal(results)  # the drawings' errors surface here
        if report and _drawn_as(ranked.head(top), out) != [t[1:] for t in drawn]:  # run() says it cannot be
            log.warning("the top changed after it was drawn: drawing it again")
            for _ in _map(pool, _draw_task, _draw_tasks(ranked.head(top), cat, space, out)):
                pass
    finally:
        if pool is not None:
            pool.shutdown()
    t_export = time.perf_counter() - t3
    timings = {"catalog_s": round(t_cat, 3), "screen_s": round(t_screen, 3),
               "screen_rate_per_core": round(screened_now / max(t_screen, 1e-9) / jobs) if screened_now else None,
               **{k: round(v, 3) for k, v in ref.timings.items()}, "refine_s": round(t_full, 3),
               "export_s": round(t_export, 3), "total_s": round(time.perf_counter() - t0, 3)}
    manifest = {
        "space": str(space_path), "space_name": space.name, "space_sha256": space.digest, "seed": seed,
        "top": top, "limit": limit, "judge_limit": judge_limit, "time_limit": time_limit, "jobs": jobs,
        "chunk_size": chunk_size, "mode": "sample" if space.sample else "exhaustive",
        "symmetries": [s.name for s in cat.symmetries], "counts": counts, "timings": timings,
        "versions": versions, "columns": list(ranked.columns),
        "rank_by": [str(k) for k in space.rank_by], "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "layout_timeout_s": layout_timeout, "failed": failed, "kernels": path,
    }
    if warning:
        manifest["warning"] = warning
    tables.write_manifest(out, manifest)
    return RunSummary(out, counts, timings, ranked, warning)
