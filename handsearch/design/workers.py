"""One pool of worker processes for the design stages: ``enumerate`` and ``search`` both run
their tasks in it.

A worker's state is the space it works on (and that space's catalog, built on first use
and kept for the process) and the per-layout time limit.  :class:`Pool` sets it in every
worker by its initializer, and in this process too, so that a task runs the same here as
there: with ``jobs`` 1 every task runs here, with more a single task still does (no round
trip for one).  Tasks are module-level functions of one argument, a ``NamedTuple``.

Workers never outlive the run: each exits within a second or so of its parent's death, however
the parent dies (SIGKILL included), by the kernel's parent-death signal on Linux and a thread
watching the parent's pid everywhere (:func:`_die_with_parent`).  A worker that dies (killed,
or by the system when memory runs out) does not stop the run either: the pool starts its
workers again and hands them the unfinished tasks (every task is a pure function of its
argument, its files written atomically), :data:`RESTARTS` times at most.  Closing the pool
while an exception propagates (an error, Ctrl-C) stops the workers at once.

The screen's fallback is here too, as both runs screen in the workers: :func:`screen_rows`
screens a batch, and when the batched screen raises, screens its rows one by one, a row that
raises again becoming a ``failed`` row (:func:`failed_rows`).  The test hook
``HANDSEARCH_FAULT_LAYOUT`` (:func:`fault_hook`) makes a layout raise in the screen.

Examples
--------
>>> from handsearch.design.space import load_space
>>> with Pool(1, load_space("search_spaces/quickstart.yaml")) as pool:
...     list(pool.map(abs, [-1, 2, -3]))
[1, 2, 3]
>>> state().timeout
600.0
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Self

import numpy as np
import pandas as pd

from handsearch.design import ranking
from handsearch.design.defaults import LAYOUT_TIMEOUT
from handsearch.design.layouts import Catalog, catalog
from handsearch.design.screen import ScreenResult, choice_arrays
from handsearch.design.space import Space
from handsearch.errors import HandsearchError, LayoutTimeout

__all__ = ["FAULT_ENV", "LAYOUT_TIMEOUT", "RESTARTS", "Pool", "WorkerState", "failed_rows", "fault_hook", "limited",
           "screen_rows", "state", "worker_catalog"]

log = logging.getLogger("handsearch.design.workers")

RESTARTS = 3  #: times a pool starts its workers again after one died; the next death stops the run
WATCH_S = 1.0  #: seconds between a worker's checks that its parent lives
FAULT_ENV = "HANDSEARCH_FAULT_LAYOUT"  #: the test hook of :func:`fault_hook`


@dataclass(frozen=True, slots=True)
class WorkerState:
    """What every task of a pool may read (:func:`state`)."""

    space: Space
    timeout: float | None = LAYOUT_TIMEOUT  #: per-layout limit of :func:`limited` (``None``: none)


_STATE: WorkerState | None = None


def _init(st: WorkerState) -> None:
    global _STATE
    _STATE = st


def _worker_init(st: WorkerState, parent: int, parent_main: int | None) -> None:
    """A worker's initializer: the state, and the worker tied to its parent's life."""
    _init(st)
    _die_with_parent(parent, parent_main)


def _die_with_parent(parent: int, parent_main: int | None) -> None:
    """Make this worker exit soon after ``parent`` (the pid that started it) dies, however it
    dies.  On Linux the kernel sends SIGKILL at once (``prctl(PR_SET_PDEATHSIG)``); that
    signal follows the *thread* that forked this process, so it is set only when the
    parent's main thread did (``parent_main``: its ident, which a forked child keeps).  A
    daemon thread polling the parent's pid every :data:`WATCH_S` seconds covers every other
    case (another start method, another platform, a pool started off the main thread).  A
    parent already gone before any of this (the race of a fresh fork) ends the worker here."""
    if sys.platform.startswith("linux") and threading.get_ident() == parent_main:
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL, 0, 0, 0)  # 1: PR_SET_PDEATHSIG
        except (OSError, AttributeError):  # no prctl: the watch alone
            pass
    if os.getppid() != parent:
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), name="handsearch-watch-parent", daemon=True).start()


def _watch_parent(parent: int) -> None:
    if hasattr(signal, "pthread_sigmask"):  # signals go to the main thread (limited's alarm wakes it)
        signal.pthread_sigmask(signal.SIG_BLOCK, signal.valid_signals())
    while os.getppid() == parent:
        time.sleep(WATCH_S)
    os._exit(1)  # the parent died: this whole process ends, whatever its main thread is doing


def state() -> WorkerState:
    """The state of the pool this process works for."""
    if _STATE is None:
        raise RuntimeError("no worker state: tasks run inside a Pool")
    return _STATE


def worker_catalog() -> Catalog:
    """The catalog of the pool's space (built once per process; a forked worker inherits it)."""
    return catalog(state().space)


class _Alarm(BaseException):
    """The per-layout time limit went off (a BaseException: no ``except Exception`` in the
    analysis can swallow it; :func:`limited` raises it, callers turn it into an error)."""


def _on_alarm(signum, frame):
    raise _Alarm


def limited(fn: Callable, *args):
    """``fn(*args)`` under the per-layout time limit (SIGALRM; none off the main thread or
    where the platform has no timer).  Raises :class:`~handsearch.errors.LayoutTimeout`
    when it goes off."""
    limit = state().timeout
    if not limit or not hasattr(signal, "setitimer"):
        return fn(*args)
    try:
        old = signal.signal(signal.SIGALRM, _on_alarm)
    except ValueError:  # not the main thread: no alarm there
        return fn(*args)
    signal.setitimer(signal.ITIMER_REAL, limit)
    try:
        return fn(*args)
    except _Alarm:
        raise LayoutTimeout(f"ran past the per-layout time limit of {limit:g} s") from None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


class Pool:
    """``jobs`` worker processes (none for 1) sharing one :class:`WorkerState`."""

    def __init__(self, jobs: int, space: Space, timeout: float | None = LAYOUT_TIMEOUT) -> None:
        self.jobs = max(1, int(jobs))
        self._st = WorkerState(space, timeout)
        _init(self._st)  # this process runs single tasks, and every task with one job
        self.restarts = 0  #: times the workers were started again after one died
        self._ex = self._start() if self.jobs > 1 else None

    def _start(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=self.jobs, initializer=_worker_init,
                                   initargs=(self._st, os.getpid(), threading.main_thread().ident))

    def _restart(self, broken: ProcessPoolExecutor, exc: BaseException) -> ProcessPoolExecutor:
        """The workers started again after one died (``broken``: the executor it belonged to;
        already replaced when a task of an earlier one noticed).  Past :data:`RESTARTS`, a
        one-line error: the run stops (a resume redoes only what the checkpoint lacks)."""
        if broken is self._ex:
            self.restarts += 1
            if self.restarts > RESTARTS:
                raise HandsearchError(
                    f"a worker process died {self.restarts} times (killed from outside, or by the system when "
                    "memory ran out): stopping; run the same command again: it resumes") from exc
            log.warning("a worker process died (killed from outside, or by the system when memory ran out): "
                        "starting the workers again, its unfinished tasks with them (restart %d of %d)",
                        self.restarts, RESTARTS)
            broken.shutdown(wait=True, cancel_futures=True)
            self._ex = self._start()
        return self._ex

    def _submit(self, fn: Callable, task) -> tuple[Future, ProcessPoolExecutor]:
        ex = self._ex
        try:
            return ex.submit(fn, task), ex
        except BrokenProcessPool as exc:  # a worker died while the pool was idle
            ex = self._restart(ex, exc)
            return ex.submit(fn, task), ex

    @property
    def parallel(self) -> bool:
        return self._ex is not None

    def map(self, fn: Callable, tasks: Iterable) -> Iterator:
        """``fn`` over ``tasks``, results in order.  With workers, every task is handed to
        them now and the results wait for the caller; here, each runs as it is read.  When a
        worker dies, the tasks not yet read are handed to fresh workers (:meth:`_restart`)."""
        tasks = list(tasks)
        if self._ex is None or len(tasks) <= 1:
            return map(fn, tasks)
        return self._results(fn, tasks, [self._submit(fn, t) for t in tasks])

    def _results(self, fn: Callable, tasks: list, futs: list) -> Iterator:
        i = 0
        try:
            while i < len(tasks):
                fut, ex = futs[i]
                try:
                    r = fut.result()
                except BrokenProcessPool as exc:
                    self._restart(ex, exc)
                    for f, _ in futs[i:]:
                        f.cancel()
                    futs[i:] = [self._submit(fn, t) for t in tasks[i:]]
                    continue
                yield r
                i += 1
        finally:  # as Executor.map: the tasks of results never read are cancelled
            for f, _ in futs[i:]:
                f.cancel()

    def submit(self, fn: Callable, task) -> Future:
        """``fn(task)`` in a worker (here without workers), as a future."""
        if self._ex is not None:
            return self._submit(fn, task)[0]
        fut: Future = Future()
        try:
            fut.set_result(fn(task))
        except Exception as exc:  # noqa: BLE001 - surfaces at .result(), as from a worker
            fut.set_exception(exc)
        return fut

    def queue(self, fn: Callable, tasks: Iterable) -> list:
        """Hand ``tasks`` to the workers without waiting (see :meth:`finish`); without
        workers they wait for :meth:`finish` to run them here."""
        tasks = list(tasks)
        if self._ex is None:
            return [(fn, t, None) for t in tasks]
        return [(fn, t, self._submit(fn, t)[0]) for t in tasks]

    @staticmethod
    def finish(queued: list) -> list:
        """The results of :meth:`queue`'s tasks, in order (run here without workers, or when a
        worker died with one); errors surface here.  With workers this process only waits:
        a worker has the task's imports and compiled kernels warm, this process has not (a
        drawing run here first imports matplotlib and loads the kernels, seconds on its own)."""
        done: dict[int, object] = {}
        for i, (fn, task, fut) in enumerate(queued):
            if fut is None:
                done[i] = fn(task)
        out = []
        for i, (fn, task, fut) in enumerate(queued):
            if i not in done:
                try:
                    done[i] = fut.result()
                except BrokenProcessPool:
                    done[i] = fn(task)
            out.append(done[i])
        return out

    def close(self, kill: bool | None = None) -> None:
        """Stop the workers: after their running tasks, or at once with ``kill`` (by default
        when an exception propagates: an error or Ctrl-C stops the run without waiting)."""
        if self._ex is None:
            return
        ex, self._ex = self._ex, None
        if kill is None:
            kill = sys.exc_info()[0] is not None
        procs = list((getattr(ex, "_processes", None) or {}).values()) if kill else []
        for p in procs:
            p.terminate()
        ex.shutdown(wait=True, cancel_futures=True)
        for p in procs:
            p.join(5)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.close(kill=exc_type is not None)


# ---------------------------------------------------------------- the screen's fallback
def fault_hook(keys, batched: bool) -> None:
    """A test hook: raise ``RuntimeError`` when ``HANDSEARCH_FAULT_LAYOUT`` names one of the
    layout ``keys`` -- in the batched screen (``batched``) and in the row's screen on its own,
    so that the row ends ``failed``; ``batch:KEY`` raises in the batched screen only (the row
    alone then screens).  Read here only, once per batch or row: unset, it costs nothing more."""
    bad = os.environ.get(FAULT_ENV)
    if not bad:
        return
    if bad.startswith("batch:"):
        if not batched:
            return
        bad = bad[len("batch:"):]
    if bad in set(keys):
        raise RuntimeError(f"injected fault: {FAULT_ENV} names layout {bad}")


def _reason(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def screen_rows(cat: Catalog, L: np.ndarray, table: Callable[[slice, bool], pd.DataFrame],
                what: str) -> tuple[pd.DataFrame, dict[int, str]]:
    """``table(rows, batched)`` (the screen rows of ``L[rows]``, ``rows`` a slice) for all of
    ``L`` at once (``slice(None)``); when that raises, for each row on its own
    (``slice(i, i + 1)``), and a row that raises then too becomes a :func:`failed_rows` row.
    Returns the table (rows in ``L``'s order) and the failed rows' reasons by position
    (``{}`` when the batch went through: nothing is done per row then).  ``what`` names the
    batch in the warning."""
    try:
        return table(slice(None), True), {}
    except Exception as exc:  # noqa: BLE001 - one layout's failure must not lose the batch
        log.warning("%s: the batched screen of %d layouts failed (%s): screening them one by one", what, len(L),
                    _reason(exc))
    frames, failed = [], {}
    for i in range(len(L)):
        try:
            frames.append(table(slice(i, i + 1), False))
        except Exception as exc:  # noqa: BLE001 - the layout is recorded as failed, the run goes on
            failed[i] = "screen: " + _reason(exc)
            frames.append(failed_rows(cat, L[i : i + 1]))
    if failed:
        log.warning("%s: %d of %d layouts failed their screen, recorded as stage 'failed'", what, len(failed), len(L))
    return pd.concat(frames, ignore_index=True), failed


#: the figures a failed row lacks, each with True where a larger value is worse when the
#: space says nothing about it (no constraint, no rank_by or objective)
_UNKNOWN = {"object_dof": False, "controllable_dof": False, "uncontrollable_dof": True, "idle_dof": True,
            "primitives_met": False, "reference_singular": True, "dexterity": False, "ref_object_dof": False,
            "ref_uncontrollable_dof": True, "ref_idle_dof": True}
LOW, HIGH = -1, 999  #: a failed row's figures: never a screen figure, the worse end of every order


def failed_rows(cat: Catalog, L: np.ndarray) -> pd.DataFrame:
    """Rows of layouts ``L`` the screen failed on: the table's columns, ``stage`` and
    ``motion_verdict`` ``failed``, ``converged`` false, no primitive met.  What follows from
    the layout alone is its own (key, choices, fingers, joints, coordinates, the actuated
    joints but under a budget); every figure the screen would have given is the worse end of
    the space's orders -- a value that breaks a constraint on its column, else the last of
    ``rank_by`` (then ``objectives``) -- :data:`LOW` (-1) or :data:`HIGH` (999), so that the
    row is infeasible under any bound on a figure and ranks last among the rows of its
    feasibility (a bound on the layout's own columns, such as ``max_actuators``, it may meet)."""
    sp, ca = cat.space, choice_arrays(cat)
    L = np.asarray(L, dtype=np.int64)
    B = len(L)
    zero = np.zeros(B, np.int64)
    budget = sp.actuation.policy == "budget"
    act = np.zeros((B, L.shape[1] * ca.kc), bool) if budget else ca.actuated[L].reshape(B, -1)
    res = ScreenResult(object_dof=zero, uncontrollable_dof=zero, idle_dof=zero, config_dof=zero,
                       ref_object_dof=zero, ref_uncontrollable_dof=zero, ref_idle_dof=zero,
                       reference_singular=np.zeros(B, bool), converged=np.zeros(B, bool), dexterity=np.zeros(B),
                       n_joints=ca.n_joints[L].sum(1), n_coordinates=ca.valid[L].sum((1, 2)), actuated=act,
                       primitives=np.zeros((B, len(sp.primitives)), bool))
    df = ranking.screen_table(cat, L, res)
    worse_high = dict(_UNKNOWN, **({"n_actuators": True} if budget else {}))
    for k in reversed((*sp.rank_by, *sp.objectives)):  # the first key of a column decides
        if k.column in worse_high:
            worse_high[k.column] = not k.descending
    for b in sp.constraints.bounds():
        if b.column in worse_high and b.kind != "count":
            worse_high[b.column] = b.sign > 0
    for c, high in worse_high.items():
        if df[c].dtype == bool:
            df[c] = high
        else:
            df[c] = np.full(B, HIGH if high else LOW, dtype=df[c].dtype)
    df["stage"] = "failed"
    df["motion_verdict"] = "failed"
    return df
