"""The screen stage of ``enumerate``: the candidate stream cut into tasks, each screened in a
worker and written to the checkpoint, and the checkpoint's bookkeeping."""

from __future__ import annotations

import json
import logging
import os
import shutil
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import NamedTuple

import pandas as pd

from handsearch.core import kernels
from handsearch.core.files import atomic_parquet, atomic_write
from handsearch.design import layouts, ranking
from handsearch.design.layouts import Catalog
from handsearch.design.screen import screen
from handsearch.design.space import Space
from handsearch.design.workers import Pool, fault_hook, screen_rows, worker_catalog

log = logging.getLogger("handsearch.design.exhaustive")

SAMPLE_CHUNK = 2048  #: samples per screened batch of a sampled space, at most (every one distinct)


class ScreenTask(NamedTuple):
    """One batch of the stream: a chunk of an exhaustive space (``payload``: its parts) or
    ``payload`` seeded samples of a sampled one; screened with the seed ``(seed, index)``."""

    kind: str  #: ``enum`` or ``sample``
    index: int
    payload: object
    seed: int

    @property
    def size(self) -> int:
        """Candidates of the task."""
        return self.payload if self.kind == "sample" else sum(b - a for _, a, b in self.payload)


class ScreenJob(NamedTuple):
    task: ScreenTask
    checkpoint: Path


def tasks(cat: Catalog, seed: int, chunk_size: int, limit: int | None) -> tuple[list[ScreenTask], int]:
    """The stream's tasks (a fixed cut: it never depends on ``jobs``) and their candidates."""
    sp = cat.space
    if sp.sample is not None:
        n = sp.sample if limit is None else min(sp.sample, limit)
        out, i = [], 0
        while n > 0:
            k = min(chunk_size, SAMPLE_CHUNK, n)
            out.append(ScreenTask("sample", i, k, seed))
            n -= k
            i += 1
        return out, sum(t.size for t in out)
    out, total = [], 0
    for ch in layouts.chunks(cat, chunk_size):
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
        t = ScreenTask("enum", ch.index, parts, seed)
        out.append(t)
        total += t.size
    return out, total


def screen_task(task: ScreenTask) -> pd.DataFrame:
    """The screen rows of one task (its distinct layouts: orbit representatives).

    Each group of layouts (one per finger count) is screened in one batch with the seed
    ``(seed, index)``.  When that raises, its rows are screened one by one, row ``i`` of
    group ``g`` with the seed ``(seed, index, g, i)`` (the same on every run: a resume or
    another ``--jobs`` gives the same figures), and a row that raises again becomes
    ``stage = 'failed'`` (:func:`~handsearch.design.workers.failed_rows`) with its reason in
    the column ``failure``, which the chunk file carries only then
    (:func:`screen_stage` moves it to the run's failed list)."""
    cat = worker_catalog()
    if task.kind == "enum":
        L = layouts.chunk_layouts(cat, layouts.Chunk(task.index, task.payload))
        groups = [L[layouts.canonical_mask(cat, L)]] if len(L) else []
    else:
        groups = list(layouts.sample_layouts(cat, task.payload, task.seed, task.index).values())
    frames = []
    for g, L in enumerate(groups):
        if not len(L):
            continue

        def table(rows, batched, L=L, g=g):
            seed = [task.seed, task.index] if batched else [task.seed, task.index, g, rows.start]
            df = ranking.screen_table(cat, L[rows], screen(cat, L[rows], seed=seed))
            fault_hook(df["key"], batched)
            return df

        df, failed = screen_rows(cat, L, table, f"chunk {task.index}")
        if failed:
            df["failure"] = [failed.get(i, "") for i in range(len(df))]
        frames.append(df)
    df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    if "failure" in df.columns:
        df["failure"] = df["failure"].fillna("")
    return df


def chunk_file(ck: Path, index: int) -> Path:
    """The checkpoint file of chunk ``index``."""
    return ck / f"chunk-{index:06d}.parquet"


def screen_chunk(job: ScreenJob) -> tuple[int, int]:
    """:func:`screen_task`, its rows written to the checkpoint by the worker (atomically: a
    killed run never leaves part of a chunk), so the parent neither unpickles nor writes
    them.  Returns the chunk's index and row count."""
    df = screen_task(job.task)
    atomic_parquet(df, chunk_file(job.checkpoint, job.task.index))
    return job.task.index, len(df)


def prepare_checkpoint(ck: Path, meta: dict) -> None:
    """Keep the checkpoint of a run with the same ``meta`` (without the temporary files of a
    killed writer), else start it afresh (saying why)."""
    mpath = ck / "meta.json"
    if mpath.exists():
        try:
            old = json.loads(mpath.read_text())
        except (OSError, ValueError):
            old = None
        if old == meta:
            _sweep_temporaries(ck)
            return
        why = ", ".join(f"{k} {old.get(k)!r} (now {v!r})" for k, v in meta.items()
                        if old.get(k) != v) if isinstance(old, dict) else "unreadable"
        log.warning("checkpoint in %s is from another run (%s): starting afresh", ck, why)
        shutil.rmtree(ck)
    ck.mkdir(parents=True, exist_ok=True)
    atomic_write(mpath, json.dumps(meta, indent=2, sort_keys=True))


def _sweep_temporaries(ck: Path) -> None:
    """Remove the temporary files a killed run left in the checkpoint (``NAME.PID-XXXX.tmp``
    of :mod:`handsearch.core.files`, never read: a file counts only under its final name)
    whose writer is gone."""
    if os.name != "posix":  # no signal-0 probe of a pid
        return
    for p in ck.rglob("*.tmp"):
        pid = p.name[: -len(".tmp")].rsplit(".", 1)[-1].split("-")[0]
        if pid.isdigit():
            try:
                os.kill(int(pid), 0)
                continue  # its writer lives (another process writing this checkpoint)
            except ProcessLookupError:
                pass
            except OSError:  # alive, another user's
                continue
        try:
            p.unlink()
        except OSError:
            pass


def _kernel_task(_=None) -> tuple[str, str | None]:
    return kernels.path(), kernels.fallback_notice()


def _warm_task(task: ScreenTask) -> tuple[str, str | None]:
    """A cluster worker's first task: one candidate screened (its imports and compiled
    kernels loaded before the run's chunks come), then its kernel path."""
    screen_task(task)
    return _kernel_task()


def kernel_path(pool: Pool, first: ScreenTask | None = None) -> str:
    """The screen's kernel path (:func:`handsearch.core.kernels.path`) where the screen runs:
    here, or in a worker (its first task: the workers start meanwhile).  On a cluster
    (``pool.on_each_worker``), every worker screens the first candidate of ``first`` at once,
    so that each is checked and warm before the chunks come.  The numpy path is said in one
    warning line."""
    each = getattr(pool, "on_each_worker", None)
    if each is not None and first is not None and first.kind == "enum" and first.payload:
        s, a, _ = first.payload[0]
        got = each(_warm_task, first._replace(payload=((s, a, a + 1),)))
        if got:
            path, notice = got[0]
            if notice:
                log.warning("%s", notice)
            return path
    path, notice = pool.submit(_kernel_task, None).result()
    if notice:
        log.warning("%s", notice)
    return path


def screen_stage(space: Space, todo_all: list[ScreenTask], total: int, ck: Path, pool: Pool, progress: bool,
                 stream: Callable[[list[ScreenTask]], Iterable[tuple[int, int]]] | None = None):
    """Screen the tasks the checkpoint lacks (each written as it finishes), then read every
    chunk back.  ``stream(tasks)`` screens them elsewhere (a cluster: it yields each chunk's
    index and rows once written, in any order); by default ``pool`` screens them, in order.
    Returns the rows, the rows and candidates screened by this invocation (a resumed run
    counts the checkpoint's apart), the screen's wall time and the reasons of the rows the
    screen failed on (``stage = 'failed'``), by key."""
    from handsearch.design.progress import Bar  # its rate (ETA) excludes the first chunk: compilation

    done = {t.index for t in todo_all if chunk_file(ck, t.index).exists()}
    todo = [t for t in todo_all if t.index not in done]
    bar = Bar(total=total, initial=sum(t.size for t in todo_all if t.index in done), unit="layout",
              file=sys.stderr, disable=not progress, desc=f"screen {space.name}", dynamic_ncols=True)
    t1 = time.perf_counter()
    sizes = {t.index: t.size for t in todo_all}
    screened_now = 0
    results = pool.map(screen_chunk, [ScreenJob(t, ck) for t in todo]) if stream is None else stream(todo)
    n_done, n_all = len(done), len(todo_all)
    workers = getattr(pool, "workers", lambda: pool.jobs)
    # each chunk is read back as soon as it is written: with workers, while they screen others
    frames = {i: pd.read_parquet(chunk_file(ck, i)) for i in sorted(done)}
    for index, rows in results:
        frames[index] = pd.read_parquet(chunk_file(ck, index))
        screened_now += rows
        n_done += 1
        bar.set_postfix_str(f"chunks {n_done}/{n_all}, workers {workers()}", refresh=False)
        bar.update(sizes[index])
    bar.close()
    t_screen = time.perf_counter() - t1
    frames = [frames[t.index] for t in todo_all]
    frames = [f for f in frames if len(f)]
    failed: dict[str, str] = {}
    for i, f in enumerate(frames):  # a chunk with rows the screen failed on carries their reasons
        if "failure" in f.columns:
            failed.update((k, r) for k, r in zip(f["key"], f["failure"]) if r)
            frames[i] = f.drop(columns="failure")
    df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(ranking.COLUMNS))
    if space.sample is not None:
        df = df.drop_duplicates("key", keep="first").reset_index(drop=True)
        failed = {k: r for k, r in failed.items() if k in set(df.loc[df["stage"] == "failed", "key"])}
    return df, screened_now, int(sum(sizes[t.index] for t in todo)), t_screen, failed
