"""``--cluster ADDRESS``: tasks on the workers of a Dask cluster (``enumerate``, ``search``).

:class:`ClusterPool` has the interface of :class:`~handsearch.design.workers.Pool` (``map``,
``submit``, ``queue``, ``finish``, ``jobs``), so the stages of ``enumerate`` (the screen's
chunks, the batched finite tests, the judge and full analyses of
:class:`~handsearch.design.exhaustive.Refiner`) run unchanged on a cluster: the same tasks,
the same seeds, the same table; ``search --cluster`` runs its search workers as
long-running tasks (:mod:`handsearch.design.search.cluster`).  The command is the Dask
client: :meth:`ClusterPool.unordered` streams results in (at most :data:`IN_FLIGHT` tasks
per worker thread handed out at a time, so that a stream of any length costs the scheduler
and the client a bounded number of futures), and the client writes every output itself --
the results folder lives on the client only, and the drawings are drawn there.

What every worker needs: the same handsearch version and the space file at the path the
client names (absolute).  Each worker checks both at its first task
(:func:`_ready`); a mismatch is a one-line :class:`ClusterMismatch` naming the worker.

Faults: a worker that dies mid-task is Dask's business (its tasks run again elsewhere; a
task is deterministic, so its rows come back the same).  A scheduler that cannot be reached,
or is lost mid-run, is a one-line :class:`ClusterUnavailable` (exit 2): the chunks done are in
the checkpoint, and the same command resumes.

``ADDRESS`` is ``tcp://HOST:PORT`` (a running ``dask scheduler``), or ``local:N``: a
``LocalCluster`` of ``N`` worker processes of one thread each, on loopback.

The per-layout time limit (``--layout-timeout``) holds on a cluster too, for the tasks of
one layout (:func:`per_layout`): a Dask task runs off its process's main thread, where no
alarm can interrupt it, so a timer raises the timeout in the task's thread instead
(:func:`_limited_here`).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from itertools import islice
from pathlib import Path
from typing import Self

from handsearch.design.space import Space, load_space
from handsearch.design.workers import Pool
from handsearch.errors import HandsearchError
from handsearch.errors import LayoutTimeout as _LayoutTimeout

log = logging.getLogger("handsearch.design.cluster")

__all__ = ["IN_FLIGHT", "PER_LAYOUT", "ClusterMismatch", "ClusterPool", "ClusterUnavailable", "LayoutTimeout",
           "parse_address", "per_layout"]

IN_FLIGHT = 4  #: screen tasks handed out per worker thread at a time
CENSUS_S = 2.0  #: seconds between two counts of the cluster's workers
CONNECT_S = 10  #: seconds to wait for the scheduler


class ClusterUnavailable(HandsearchError):
    """The Dask scheduler cannot be reached, or was lost mid-run (exit 2; the same command resumes)."""


class ClusterMismatch(HandsearchError):
    """A worker runs another handsearch version, or holds another space file, than the client."""


def parse_address(address: str) -> tuple[str, int | None]:
    """``("local", N)`` for ``local:N``, ``(address, None)`` for a scheduler's address.

    Examples
    --------
    >>> parse_address("local:2")
    ('local', 2)
    >>> parse_address("tcp://10.0.0.5:8786")
    ('tcp://10.0.0.5:8786', None)
    >>> parse_address("local:0")
    Traceback (most recent call last):
    ...
    handsearch.errors.HandsearchError: --cluster local:N needs N >= 1 worker processes, got 'local:0'
    """
    if address.startswith("local:"):
        n = address[len("local:"):]
        if not n.isdigit() or int(n) < 1:
            raise HandsearchError(f"--cluster local:N needs N >= 1 worker processes, got {address!r}")
        return "local", int(n)
    if "://" not in address:
        raise HandsearchError(f"--cluster expects tcp://HOST:PORT (a dask scheduler) or local:N, got {address!r}")
    return address, None


@dataclass(frozen=True, slots=True)
class Context:
    """What a worker checks at its first task and the state its tasks read."""

    version: str
    space: str  #: the space file's absolute path (every worker reads it there)
    digest: str  #: its sha256 on the client
    timeout: float | None


def package_version() -> str:
    """The installed handsearch's version (what a worker and the client compare)."""
    from handsearch.design.export import versions

    return versions()["handsearch"]


_READY: Context | None = None  #: the context this worker process has checked and set up


def _worker_name() -> str:
    try:
        from distributed import get_worker

        w = get_worker()
        return f"{w.name} ({w.address})" if str(w.name) != w.address else str(w.address)
    except (ImportError, ValueError):
        import socket

        return socket.gethostname()


def _ready(ctx: Context) -> None:
    """Check, once per worker process, that it runs the client's handsearch version and
    holds the client's space file; then set the worker state its tasks read."""
    global _READY
    if _READY == ctx:
        return
    name, mine = _worker_name(), package_version()
    if mine != ctx.version:
        raise ClusterMismatch(f"worker {name} runs handsearch {mine}, the client {ctx.version}: "
                              "install the same version on every machine")
    path = Path(ctx.space)
    if not path.is_file():
        raise ClusterMismatch(f"worker {name} has no space file {path}: every machine needs it at the same path")
    sp = load_space(path)
    if sp.digest != ctx.digest:
        raise ClusterMismatch(f"worker {name}: space file {path} differs from the client's "
                              f"(sha256 {sp.digest[:12]}…, the client's {ctx.digest[:12]}…)")
    Pool(1, sp, ctx.timeout)  # one job: no processes, the state of this process set
    _READY = ctx


PER_LAYOUT = "handsearch_per_layout"  #: the attribute :func:`per_layout` sets on a task function


def per_layout(fn: Callable) -> Callable:
    """Mark ``fn`` as a task of one layout: on a cluster it runs under the per-layout time
    limit (:func:`_limited_here`), as :func:`~handsearch.design.workers.limited` does in a
    local pool's worker.  Returns ``fn``."""
    setattr(fn, PER_LAYOUT, True)
    return fn


class LayoutTimeout(_LayoutTimeout):
    """The per-layout time limit went off in a cluster worker's task thread (raised there by
    :func:`_limited_here`, which can give it no arguments: its message says the limit)."""

    limit: float = 0.0

    def __init__(self, *args) -> None:
        super().__init__(*(args or (f"ran past the per-layout time limit of {type(self).limit:g} s",)))


def _limited_here(limit: float, fn: Callable, task):
    """``fn(task)`` under a time limit in this thread (a Dask task runs off the main thread,
    where no alarm can interrupt it): a timer raises :class:`LayoutTimeout` in this thread
    when the limit passes (``PyThreadState_SetAsyncExc``: at its next Python instruction, so a
    long C call is interrupted when it returns).  One raised as ``fn`` returns is cleared."""
    import ctypes

    LayoutTimeout.limit = limit
    tid = ctypes.c_ulong(threading.get_ident())
    lock, state = threading.Lock(), {"done": False, "fired": False}

    def fire() -> None:
        with lock:
            if not state["done"]:
                state["fired"] = True
                ctypes.pythonapi.PyThreadState_SetAsyncExc(tid, ctypes.py_object(LayoutTimeout))

    timer = threading.Timer(limit, fire)
    timer.daemon = True
    timer.start()
    try:
        return fn(task)
    finally:
        with lock:
            state["done"] = True
            if state["fired"]:  # not raised yet (fn returned first): cleared
                ctypes.pythonapi.PyThreadState_SetAsyncExc(tid, None)
        timer.cancel()


def _call(ctx: Context, fn: Callable, task):
    """A task on a worker: the worker checked and set up, then ``fn(task)`` (a
    :func:`per_layout` one under the per-layout time limit)."""
    _ready(ctx)
    if ctx.timeout and getattr(fn, PER_LAYOUT, False):
        return _limited_here(ctx.timeout, fn, task)
    return fn(task)


def _lost(exc: BaseException) -> bool:
    """Whether ``exc`` says the scheduler (not a task) failed."""
    import asyncio
    import concurrent.futures

    from distributed.comm.core import CommClosedError

    return isinstance(exc, (CommClosedError, OSError, TimeoutError, asyncio.CancelledError,
                            concurrent.futures.CancelledError))


class ClusterPool:
    """The run's tasks on a Dask cluster (``address``: see :func:`parse_address`), with the
    interface of :class:`~handsearch.design.workers.Pool`; ``jobs`` is the cluster's worker
    threads when it connects."""

    def __init__(self, address: str, space_path: str | Path, space: Space, timeout: float | None) -> None:
        try:
            import distributed
        except ImportError:
            raise HandsearchError("--cluster needs the optional dependency distributed: "
                                  "pip install 'handsearch[cluster]'") from None
        self.address = address
        where, n = parse_address(address)
        self.ctx = Context(package_version(), str(Path(space_path).resolve()), space.digest, timeout)
        self.cluster = None
        silence = logging.CRITICAL
        # distributed's own log lines (a lost connection, a restarted worker) would come on
        # top of this command's one-line errors: only its critical ones are shown
        self._dlog = logging.getLogger("distributed")
        self._dlevel = self._dlog.level
        self._dlog.setLevel(silence)
        try:
            if n is not None:
                self.cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                        host="127.0.0.1", protocol="tcp", dashboard_address=None,
                                                        silence_logs=silence)
                self.client = distributed.Client(self.cluster, set_as_default=False)
            else:
                self.client = distributed.Client(where, timeout=CONNECT_S, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            self.close()
            raise ClusterUnavailable(f"--cluster {address}: cannot reach the Dask scheduler "
                                     f"({' '.join(str(exc).split()) or type(exc).__name__})") from None
        self._seen: tuple[float, dict] | None = None
        if n is None and not self.workers():
            log.warning("the scheduler at %s has no workers yet: the tasks wait for them", address)

    # -- the cluster
    def _census(self) -> dict:
        """Worker address -> threads, asked of the scheduler at most every :data:`CENSUS_S` seconds."""
        now = time.monotonic()
        if self._seen is None or now - self._seen[0] > CENSUS_S:
            try:
                self._seen = (now, dict(self.client.nthreads()))
            except Exception as exc:  # noqa: BLE001 - a count for the window and the bar, never an error here
                log.debug("worker census failed: %s", exc)
                return self._seen[1] if self._seen else {}
        return self._seen[1]

    def threads(self) -> int:
        """The cluster's worker threads now (workers may join and leave during a run)."""
        return int(sum(self._census().values()))

    def workers(self) -> int:
        """The cluster's workers now (the progress bar's)."""
        return len(self._census())

    @property
    def jobs(self) -> int:
        """Worker threads now (at least 1): what the refinement splits its batches by."""
        return max(1, self.threads())

    @property
    def parallel(self) -> bool:
        return True

    def _unavailable(self, exc: BaseException) -> ClusterUnavailable:
        why = " ".join(str(exc).split()) or type(exc).__name__
        if "scheduler-connection-lost" in why:
            why = "the connection to it was lost"
        return ClusterUnavailable(f"--cluster {self.address}: lost the Dask scheduler ({why}); the checkpoint "
                                  "keeps what is done: run the same command again to resume")

    def _submit(self, fn: Callable, task):
        try:
            return self.client.submit(_call, self.ctx, fn, task, pure=False)
        except Exception as exc:
            if _lost(exc):
                raise self._unavailable(exc) from None
            raise

    def _result(self, fut):
        try:
            return fut.result()
        except HandsearchError:
            raise
        except Exception as exc:
            from distributed import KilledWorker

            if isinstance(exc, KilledWorker):
                raise ClusterUnavailable(f"--cluster {self.address}: a task killed every worker it ran on "
                                         f"({exc}); run the same command again to resume") from None
            if _lost(exc):
                raise self._unavailable(exc) from None
            raise

    # -- the Pool interface
    def map(self, fn: Callable, tasks: Iterable) -> Iterator:
        """``fn`` over ``tasks`` on the cluster, results in order."""
        futs = [self._submit(fn, t) for t in tasks]
        return self._ordered(futs)

    def _ordered(self, futs: list) -> Iterator:
        i = 0
        try:
            while i < len(futs):
                yield self._result(futs[i])
                i += 1
        finally:
            for f in futs[i:]:
                f.cancel()

    def submit(self, fn: Callable, task):
        """``fn(task)`` on a worker, as an object with ``result()``."""
        fut = self._submit(fn, task)
        pool = self

        class _Future:
            def result(self, timeout=None):
                return pool._result(fut)

        return _Future()

    def unordered(self, fn: Callable, tasks: Iterable) -> Iterator:
        """``(task, fn(task))`` as the cluster finishes them, at most :data:`IN_FLIGHT` tasks
        per worker thread handed out at a time (a stream of any length costs bounded memory)."""
        from distributed import as_completed

        it = iter(tasks)
        pending: dict[str, object] = {}

        def window() -> int:  # the cluster may grow or shrink during the run
            return max(IN_FLIGHT * self.threads(), 2)

        def sub(t):
            f = self._submit(fn, t)
            pending[f.key] = t
            return f

        ac = as_completed([sub(t) for t in islice(it, window())], loop=self.client.loop)
        try:
            for fut in ac:
                t = pending.pop(fut.key)
                r = self._result(fut)
                fut.release()
                yield t, r
                for nxt in islice(it, max(window() - len(pending), 0 if pending else 1)):
                    ac.add(sub(nxt))
        finally:
            for f in list(ac.futures):
                f.cancel()

    def on_each_worker(self, fn: Callable, task) -> list:
        """``fn(task)`` once on every worker connected now (each checks the client's version
        and space file: a mismatch stops the run here, naming the worker); the results."""
        try:
            addrs = list(self.client.nthreads())
        except Exception as exc:
            if _lost(exc):
                raise self._unavailable(exc) from None
            raise
        futs = [self.client.submit(_call, self.ctx, fn, task, pure=False, workers=[a], allow_other_workers=True)
                for a in addrs]
        return [self._result(f) for f in futs]

    def queue(self, fn: Callable, tasks: Iterable) -> list:
        """Tasks run here by :meth:`finish` (the drawings: the outputs are the client's)."""
        return [(fn, t, None) for t in tasks]

    finish = staticmethod(Pool.finish)

    def close(self, kill: bool | None = None) -> None:
        """Disconnect (and stop a ``local:N`` cluster)."""
        client, self.client = getattr(self, "client", None), None
        for x in (client, self.cluster):
            if x is None:
                continue
            try:
                x.close()
            except Exception:  # closing a lost connection must not hide the error
                log.debug("closing %s failed", x, exc_info=True)
        self.cluster = None
        if hasattr(self, "_dlog"):
            self._dlog.setLevel(self._dlevel)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.close()
