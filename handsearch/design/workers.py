"""One pool of worker processes for the design stages: ``enumerate`` and ``search`` both run
their tasks in it.

A worker's state is the space it works on (and that space's catalog, built on first use
and kept for the process) and the per-layout time limit.  :class:`Pool` sets it in every
worker by its initializer, and in this process too, so that a task runs the same here as
there: with ``jobs`` 1 every task runs here, with more a single task still does (no round
trip for one).  Tasks are module-level functions of one argument, a ``NamedTuple``.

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

import signal
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass
from typing import Self

from handsearch.design.defaults import LAYOUT_TIMEOUT
from handsearch.design.layouts import Catalog, catalog
from handsearch.design.space import Space
from handsearch.errors import LayoutTimeout

__all__ = ["LAYOUT_TIMEOUT", "Pool", "WorkerState", "limited", "state", "worker_catalog"]



@dataclass(frozen=True, slots=True)
class WorkerState:
    """What every task of a pool may read (:func:`state`)."""

    space: Space
    timeout: float | None = LAYOUT_TIMEOUT  #: per-layout limit of :func:`limited` (``None``: none)


_STATE: WorkerState | None = None


def _init(st: WorkerState) -> None:
    global _STATE
    _STATE = st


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
        st = WorkerState(space, timeout)
        _init(st)  # this process runs single tasks, and every task with one job
        self._ex = ProcessPoolExecutor(max_workers=self.jobs, initializer=_init, initargs=(st,)) \
            if self.jobs > 1 else None

    @property
    def parallel(self) -> bool:
        return self._ex is not None

    def map(self, fn: Callable, tasks: Iterable) -> Iterator:
        """``fn`` over ``tasks``, results in order.  With workers, every task is handed to
        them now and the results wait for the caller; here, each runs as it is read."""
        tasks = list(tasks)
        if self._ex is None or len(tasks) <= 1:
            return map(fn, tasks)
        return self._ex.map(fn, tasks, chunksize=1)

    def submit(self, fn: Callable, task) -> Future:
        """``fn(task)`` in a worker (here without workers), as a future."""
        if self._ex is not None:
            return self._ex.submit(fn, task)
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
        return [(fn, t, self._ex.submit(fn, t)) for t in tasks]

    @staticmethod
    def finish(queued: list) -> list:
        """The results of :meth:`queue`'s tasks, in order, running here every one the workers
        have not started (this process is idle otherwise); errors surface here."""
        done: dict[int, object] = {}
        for i, (fn, task, fut) in enumerate(queued):
            if fut is None or fut.cancel():
                done[i] = fn(task)
        return [done[i] if i in done else fut.result() for i, (_, _, fut) in enumerate(queued)]

    def close(self) -> None:
        if self._ex is not None:
            self._ex.shutdown(cancel_futures=True)
            self._ex = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
