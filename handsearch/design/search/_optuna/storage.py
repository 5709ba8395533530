"""Where a search's study lives: the journal file of the run folder, or a shared RDB server.

* **Journal** (the default, ``OUT/study.log``): an optuna journal file, read and written by
  our own backend (:mod:`~handsearch.design.search._optuna.journal`: its ``flock`` lock
  ``OUT/study.log.flock`` and when it syncs to disk).  It has no heartbeats, so each worker
  holds an exclusive lock on ``OUT/workers/<id>.lock`` while it runs; a trial left
  ``RUNNING`` by a worker whose lock is free (the worker was killed) is *stale*: it is marked
  failed and its parameters are queued again (:func:`recover_stale`).
* **RDB** (``--storage postgresql+psycopg2://USER@HOST/DB``): optuna's RDB storage with
  heartbeats; trials whose heartbeat stopped are failed and retried by optuna's
  :class:`~optuna.storages.RetryHeartbeatStaleTrialCallback`.  Every call to the server goes
  through :class:`RetryingStorage`: a server that goes away (restarted, stopped, cut off) is
  waited for, up to ``--storage-retry`` (default 10 minutes), then the worker stops with
  :class:`~handsearch.errors.StorageUnavailable` (exit code 3) and no trial half told.

A storage URL is never printed or logged as given: :func:`mask_url` hides the user and the
password, and errors quote only the masked URL.

Examples
--------
>>> mask_url("postgresql+psycopg2://alice:s3cret@db.example:5432/night")
'postgresql+psycopg2://***@db.example:5432/night'
>>> mask_url("results/x/study.log")
'results/x/study.log'
"""

from __future__ import annotations

import abc
import contextlib
import datetime
import fcntl
import logging
import re
import sys
import threading
import time
import uuid
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import optuna
from optuna.trial import TrialState

from handsearch.design.search._optuna.internals import BaseHeartbeat, cached_storage, study_storage, trial_id
from handsearch.design.search._optuna.journal import DamagedJournal, JournalFile
from handsearch.errors import HandsearchError, StorageUnavailable

__all__ = ["DRAWN_ATTR", "LOCAL_ATTR", "REDRAWN_ATTR", "RETRY_ATTR", "SLOT_ATTR", "STORAGE_RETRY", "WORKER_ATTR",
           "Heartbeat", "RetryingStorage", "Store", "connection_lost", "mask_url", "open_storage", "recover_stale"]

log = logging.getLogger(__name__)
WORKER_ATTR = "hs:worker"  #: trial system attribute: the id of the worker that asked it
RETRY_ATTR = "hs:retry_of"  #: trial user attribute: the number of the stale trial it repeats
SLOT_ATTR = "hs:slot"  #: trial user attribute: its logical number (batch · size + position)
DRAWN_ATTR = "hs:drawn"  #: trial user attribute: every parameter of its layout was drawn
LOCAL_ATTR = "hs:local"  #: trial user attribute: a neighbour of an incumbent (design/local.py)
REDRAWN_ATTR = "hs:redrawn"  #: trial user attribute: failed as stale, its slot drawn afresh (not retried)
ORPHAN_AGE = 60.0  #: seconds after which a running trial that never named its worker is stale
_RDB = ("postgresql", "mysql", "sqlite", "oracle", "mssql")
STORAGE_RETRY = 600.0  #: seconds a worker waits for a lost RDB connection by default (``--storage-retry 10m``)
BACKOFF = (0.5, 30.0)  #: first and longest wait between two attempts of a call, seconds (doubling)


@dataclass(eq=False)
class Store:
    """An opened storage: the optuna storage, a printable label and this worker's id."""

    storage: optuna.storages.BaseStorage
    label: str  #: masked URL or journal path (safe to print)
    journal: Path | None  #: the journal file (None: RDB)
    worker: str = field(default_factory=lambda: uuid.uuid4().hex[:12])
    _lock_file: object = None

    @property
    def heartbeat(self) -> bool:
        return self.journal is None and bool(getattr(self.storage, "get_heartbeat_interval", lambda: None)())

    def close(self) -> None:
        if self._lock_file is not None:
            with contextlib.suppress(OSError):
                self._lock_file.close()
                (self.journal.parent / "workers" / f"{self.worker}.lock").unlink()
            self._lock_file = None
        if hasattr(self.storage, "remove_session"):
            self.storage.remove_session()
        engine = getattr(self.storage, "engine", None)
        if engine is not None:
            engine.dispose()


def mask_url(url: str) -> str:
    """The URL with its user and password replaced by ``***`` (paths unchanged)."""
    return re.sub(r"^([A-Za-z][\w+.-]*://)[^/@]*@", r"\1***@", str(url))


def _scrub(msg: str, url: str) -> str:
    m = re.match(r"^[A-Za-z][\w+.-]*://([^/@]*)@", url)
    if m:
        for secret in re.split(r"[:]", m.group(1)):
            if secret:
                msg = msg.replace(secret, "***")
    return msg


def open_storage(url: str | None, out: Path, heartbeat: int = 30, *, write: bool = False,
                 repair: bool = False, retry: float = STORAGE_RETRY) -> Store:
    """Open the study storage: ``url`` (an RDB URL or a journal path) or ``OUT/study.log``.

    A journal opened to ``write`` (a search) loses a torn last record (kept in a copy,
    :meth:`JournalFile.cut_torn_tail`); with ``repair`` also everything from a broken record
    before the end on (:meth:`JournalFile.cut`), which else raises
    :class:`~handsearch.design.search._optuna.journal.DamagedJournal`.  A reader changes nothing.

    Raises :class:`HandsearchError` (one line, URL masked) for a malformed URL or a server
    that cannot be reached.  Once open, an RDB storage waits up to ``retry`` seconds for a
    server that goes away (:class:`RetryingStorage`).
    """
    if url is None or not re.match(r"^[A-Za-z][\w+.-]*://", url):
        path = Path(url) if url is not None else Path(out) / "study.log"
        if url is not None and path.suffix not in (".log", ".jsonl", ".journal"):
            raise HandsearchError(f"--storage: must be an RDB URL such as postgresql+psycopg2://USER@HOST/DB "
                                  f"or a journal file ending .log, got {mask_url(url)!r}")
        path.parent.mkdir(parents=True, exist_ok=True)
        st = Store(None, str(path), path)
        try:
            journal = JournalFile(path)
            try:
                st.storage = optuna.storages.JournalStorage(journal)
            except DamagedJournal as exc:  # a broken record before the end: cut only when asked to
                if not (write and repair):
                    raise
                if _others_alive(st):
                    raise HandsearchError(f"{path}: --repair: other workers are running on this study "
                                          f"({path.parent / 'workers'}/*.lock held): stop them first") from None
                journal.cut(exc.offset)
                st.storage = optuna.storages.JournalStorage(journal)
            if write:  # a writer cuts a torn tail off (under the journal's lock); a reader never writes
                journal.cut_torn_tail()
        except HandsearchError:
            raise
        except Exception as exc:  # noqa: BLE001 - a broken journal is a user-facing error
            raise HandsearchError(f"{path}: cannot open the journal storage: {str(exc).splitlines()[0]}") from None
        _hold_lock(st)
        return st
    if repair:
        raise HandsearchError(f"--repair: repairs a journal file (OUT/study.log or --storage PATH.log); "
                              f"{mask_url(url)!r} is a database, which keeps itself consistent: drop --repair")
    scheme = url.split("://", 1)[0].split("+", 1)[0].lower()
    if scheme not in _RDB:
        raise HandsearchError(f"--storage: unknown scheme {scheme!r} in {mask_url(url)!r} (expected "
                              "postgresql+psycopg2://USER@HOST/DB or a journal file ending .log)")
    if scheme == "sqlite":
        log.warning("SQLite is not for parallel writers: use it with one worker, or PostgreSQL")
    with warnings.catch_warnings():  # heartbeats and the retry callback are "experimental"
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        kwargs = {"heartbeat_interval": heartbeat, "grace_period": 2 * heartbeat + 1,
                  "heartbeat_stale_trial_callback": optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=3)}
        engine = {"pool_pre_ping": True}
        if re.match(r"^postgresql(\+psycopg2?)?://", url) and "connect_timeout" not in url:
            engine["connect_args"] = {"connect_timeout": 10}  # a server cut off fails an attempt, not hangs it
        for attempt in range(4):  # workers starting together race to create the tables
            try:
                storage = optuna.storages.RDBStorage(url, engine_kwargs=engine, **kwargs)
                break
            except Exception as exc:  # noqa: BLE001 - driver errors of every kind end here
                text = str(exc).strip()
                if attempt < 3 and "onnection refused" not in text and "does not exist" not in text:
                    time.sleep(0.5 + attempt)
                    continue
                first = _scrub(text.splitlines()[0] if text else type(exc).__name__, url)
                raise HandsearchError(f"--storage {mask_url(url)}: cannot open the study storage: {first}") from None
    retrying = RetryingStorage(storage, mask_url(url), retry, scrub=lambda m: _scrub(m, url), settle=3 * heartbeat)
    return Store(retrying, mask_url(url), None)


def _hold_lock(st: Store) -> None:
    d = st.journal.parent / "workers"
    d.mkdir(exist_ok=True)
    f = open(d / f"{st.worker}.lock", "w")  # noqa: SIM115 - held open for the worker's lifetime
    fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    st._lock_file = f


def _alive(st: Store, worker: str) -> bool:
    """A journal worker is alive while it holds its lock file."""
    if worker == st.worker:
        return True
    p = st.journal.parent / "workers" / f"{worker}.lock"
    if not p.exists():
        return False
    try:
        with open(p) as f:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            fcntl.flock(f, fcntl.LOCK_UN)
    except OSError:
        return True
    with contextlib.suppress(OSError):
        p.unlink()
    return False


def _others_alive(st: Store) -> bool:
    """Another journal worker holds its lock now."""
    d = st.journal.parent / "workers"
    return any(_alive(st, p.stem) for p in d.glob("*.lock") if p.stem != st.worker)


def recover_stale(study: optuna.Study, st: Store) -> int:
    """Fail stale RUNNING trials and queue their parameters again (when every parameter of
    the layout was drawn); returns how many were failed.

    Journal: a trial is stale when its worker's lock is free.  RDB: optuna's heartbeat
    check (:func:`optuna.storages.fail_stale_trials`, whose callback retries the trial).
    A trial killed before it named its worker is stale when no other worker lives (journal)
    or once it is older than :data:`ORPHAN_AGE` seconds (or three grace periods, RDB).
    Just after the RDB server was unreachable (:meth:`RetryingStorage.settled`) nothing is
    stale yet: no worker could beat while it was away.
    """
    if st.journal is None and not getattr(st.storage, "settled", lambda: True)():
        return 0
    before = len(study.get_trials(deepcopy=False, states=(TrialState.WAITING,)))
    if st.journal is None:
        with warnings.catch_warnings():  # optuna's heartbeat check, chosen deliberately, is "experimental"
            warnings.filterwarnings("ignore", r".*fail_stale_trials is experimental",
                                    optuna.exceptions.ExperimentalWarning)
            optuna.storages.fail_stale_trials(study)
        orphan_age = 3 * (st.storage.get_heartbeat_interval() or ORPHAN_AGE)
        lonely = False
    else:
        orphan_age = ORPHAN_AGE
        lonely = not _others_alive(st)
    now = datetime.datetime.now()
    n = 0
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        w = t.system_attrs.get(WORKER_ATTR)
        if w is None:
            age = (now - t.datetime_start).total_seconds() if t.datetime_start else 0.0
            if not (lonely or age > orphan_age):
                continue
        elif st.journal is None or _alive(st, w):
            continue
        try:
            if not t.user_attrs.get(DRAWN_ATTR):  # its slot is drawn afresh: it holds no place
                study_storage(study).set_trial_user_attr(trial_id(t), REDRAWN_ATTR, True)
            if not study_storage(study).set_trial_state_values(trial_id(t), state=TrialState.FAIL):
                continue
        except optuna.exceptions.UpdateFinishedTrialError:
            continue
        if t.user_attrs.get(DRAWN_ATTR):  # else the slot is drawn afresh, with the same seed
            attrs = {RETRY_ATTR: t.number, SLOT_ATTR: t.user_attrs.get(SLOT_ATTR)}
            if t.user_attrs.get(LOCAL_ATTR):  # a local move stays one when retried
                attrs[LOCAL_ATTR] = True
            study.enqueue_trial(t.params, user_attrs=attrs, skip_if_exists=False)
        n += 1
    queued = len(study.get_trials(deepcopy=False, states=(TrialState.WAITING,))) - before
    if n or queued:
        log.info("trials left running by a killed worker: %d failed here, %d queued again", n, queued)
    return n


class Heartbeat:
    """Records RDB heartbeats of this worker's running trials from a daemon thread.

    Its beats go through the :class:`RetryingStorage` like every call, and when the server
    is back after an outage, this worker's trials are beaten before anything else is done.
    """

    def __init__(self, st: Store) -> None:
        self._st = st
        self._ids: set[int] = set()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = None
        if st.heartbeat:
            self._interval = st.storage.get_heartbeat_interval()
            if isinstance(st.storage, RetryingStorage):
                st.storage.running = self.running
            self._thread = threading.Thread(target=self._run, daemon=True)
            self._thread.start()

    def running(self) -> list[int]:
        """The storage ids of this worker's trials in flight."""
        with self._lock:
            return list(self._ids)

    def add(self, trial_id: int) -> None:
        if self._thread is not None:
            self._st.storage.record_heartbeat(trial_id)
            with self._lock:
                self._ids.add(trial_id)

    def remove(self, trial_id: int) -> None:
        with self._lock:
            self._ids.discard(trial_id)

    def _run(self) -> None:
        while not self._stop.wait(self._interval):
            for i in self.running():
                with contextlib.suppress(Exception):  # a server gone for good: the main thread says so
                    self._st.storage.record_heartbeat(i)

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)



# ----------------------------------------------------------------- a database server going away
def _chain(exc: BaseException | None):
    """``exc`` and the exceptions it was raised from (its cause, else its context), outermost first."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        yield exc
        exc = exc.__cause__ if exc.__cause__ is not None else (None if exc.__suppress_context__ else exc.__context__)


def connection_lost(exc: BaseException) -> bool:
    """Whether ``exc``, or an exception it was raised from, says that the connection to the
    database is lost or cannot be made: a :class:`sqlalchemy.exc.OperationalError`, any DBAPI
    error whose connection sqlalchemy invalidated, or a ``psycopg2.OperationalError``.  Not an
    integrity error, a bad value or a finished trial: those are no outage.

    >>> import sqlalchemy.exc
    >>> connection_lost(sqlalchemy.exc.OperationalError("SELECT 1", {}, Exception("server closed the connection")))
    True
    >>> connection_lost(optuna.exceptions.StorageInternalError("invalid data in the commit"))
    False
    """
    import sqlalchemy.exc

    lost: tuple[type, ...] = (sqlalchemy.exc.OperationalError,)
    with contextlib.suppress(ImportError):
        import psycopg2

        lost += (psycopg2.OperationalError,)
    return any(isinstance(e, lost) or (isinstance(e, sqlalchemy.exc.DBAPIError) and e.connection_invalidated)
               for e in _chain(exc))


def _span(seconds: float) -> str:
    """A duration as ``--storage-retry`` takes it: 600 → ``10m``, 5400 → ``1h30m``, 5 → ``5s``."""
    s = round(seconds)
    parts = ((s // 3600, "h"), (s // 60 % 60, "m"), (s % 60, "s"))
    return "".join(f"{v}{unit}" for v, unit in parts if v) or f"{seconds:g}s"


_in_call = threading.local()  # .depth: this thread is inside a RetryingStorage call


class _QuietLoss(logging.Filter):
    """Drops optuna's own notice of a lost connection (``Caught an error from sqlalchemy: ...
    Falling back to a slower alternative``, a dozen lines of SQL) in a :class:`RetryingStorage`
    call: the call is made again, and the outage announced once, on one line."""

    def filter(self, record: logging.LogRecord) -> bool:
        if not getattr(_in_call, "depth", 0) or not str(record.msg).startswith("Caught an error from sqlalchemy"):
            return True
        exc = sys.exc_info()[1]  # optuna logs it while handling the error
        return exc is None or not connection_lost(exc)


class RetryingStorage(optuna.storages.BaseStorage, BaseHeartbeat):
    """An RDB storage (behind optuna's trial cache) whose calls outlast a server going away.

    A call whose connection is lost (:func:`connection_lost`; any other error is raised as it
    is) is made again after 0.5 s, 1 s, 2 s ... (:data:`BACKOFF`: at most 30 s apart) until
    it goes through, or until ``budget`` seconds have passed since the connection was lost:
    then it raises :class:`~handsearch.errors.StorageUnavailable`.  The outage is the
    worker's, not the call's: every thread (the search and its :class:`Heartbeat`) counts
    from the same start, and the outage is announced once when it starts
    (``storage URL unreachable (...), retrying for up to 10m``) and once when it ends
    (``storage URL back after 42 s``), when the first call gets through and wakes the
    others (the heartbeats must not wait out their own backoff).

    Each call is one transaction, done once or not at all; a tell is one call.  Two calls
    may see their own first attempt when only its answer was lost: a tell then finds its
    trial finished just as told (and is done), and a trial created twice leaves one running
    that no worker names (failed as an orphan by :func:`recover_stale`).

    When the server is back, this worker's trials in flight (:attr:`running`, set by
    :class:`Heartbeat`) are beaten before the call is made again, and for a while
    :meth:`settled` is false: :func:`recover_stale` then takes no trial for stale, as no
    worker could beat while the server was away.  The while is ``settle`` seconds (three
    heartbeat intervals: the orphan age) plus the outage's length, at most 30 s: the other
    workers see the server back at their next attempt, at most that much later.
    """

    def __init__(self, rdb: optuna.storages.RDBStorage, label: str, budget: float = STORAGE_RETRY, *,
                 scrub: Callable[[str], str] | None = None, settle: float = 0.0) -> None:
        self.rdb = rdb
        self._inner = cached_storage(rdb)
        self.label, self.budget, self.settle = label, float(budget), float(settle)
        self._scrub = scrub if scrub is not None else (lambda msg: msg)
        self.running: Callable[[], list[int]] = list  #: this worker's trials in flight (none: list() is [])
        self._lock = threading.Condition()  # notified when an outage ends
        self._down_since: float | None = None  # time.monotonic() when the connection was lost
        self._back_at: float | None = None
        self._quiet = 0.0  # seconds after _back_at that settled() stays false
        self._outages = 0  # outages ended
        rdb_log = logging.getLogger("optuna.storages._rdb.storage")
        if not any(isinstance(f, _QuietLoss) for f in rdb_log.filters):
            rdb_log.addFilter(_QuietLoss())

    def _call(self, name: str, args: tuple, kwargs: dict):
        _in_call.depth = getattr(_in_call, "depth", 0) + 1  # (see _QuietLoss)
        try:
            return self._attempts(name, args, kwargs)
        finally:
            _in_call.depth -= 1

    def _attempts(self, name: str, args: tuple, kwargs: dict):
        fn = getattr(self._inner, name)
        delay, lost = BACKOFF[0], False
        while True:
            try:
                if lost:  # beat this worker's trials first: no worker may take them for stale
                    for tid in self.running():
                        self._inner.record_heartbeat(tid)
                out = fn(*args, **kwargs)
            except optuna.exceptions.UpdateFinishedTrialError:
                if not (lost and name == "set_trial_state_values" and self._told(*args, **kwargs)):
                    raise
                out = True  # the first attempt went through, only its answer was lost
            except Exception as exc:  # sorted by connection_lost, the rest raised as is
                if not connection_lost(exc):
                    raise
                lost = True
                delay = self._wait(exc, delay)
                continue
            if self._down_since is not None:
                self._back(beat=not lost)
            return out

    def _told(self, trial_id: int, state: TrialState, values=None) -> bool:
        t = self.get_trial(trial_id)
        return t.state == state and (values is None or t.values == list(values))

    def _reason(self, exc: BaseException) -> str:
        import sqlalchemy.exc

        chain = list(_chain(exc))  # the driver's own words (a DBAPI error's orig), else the last of the chain
        root = next((e.orig for e in chain if isinstance(e, sqlalchemy.exc.DBAPIError) and e.orig is not None),
                    chain[-1])
        text = str(root).strip()
        return self._scrub(text.splitlines()[0].strip() if text else type(root).__name__)

    def _wait(self, exc: BaseException, delay: float) -> float:
        """Sleep before the next attempt (returns the one after), or raise once the budget is spent."""
        with self._lock:
            now = time.monotonic()
            if self._down_since is None:
                self._down_since = now
                log.warning("storage %s unreachable (%s), retrying for up to %s", self.label, self._reason(exc),
                            _span(self.budget))
            spent = now - self._down_since
            if spent < self.budget:  # woken at once when another call of this worker gets through
                outages = self._outages
                self._lock.wait_for(lambda: self._outages != outages, timeout=min(delay, self.budget - spent))
                return min(2 * delay, BACKOFF[1])
        raise StorageUnavailable(
            f"storage {self.label} unreachable for {_span(spent)} (--storage-retry {_span(self.budget)}): "
            f"{self._reason(exc)}; this worker stopped, no trial half told: run the same command again to "
            "resume (the trials it had in flight are retried)") from None

    def _back(self, beat: bool) -> None:
        """The outage is over: announce it, wake the other waiting calls (``beat``: beat this
        worker's trials first, the call that got through having made no attempt before)."""
        if beat:
            with contextlib.suppress(Exception):
                for tid in self.running():
                    self._inner.record_heartbeat(tid)
        with self._lock:
            if self._down_since is None:
                return
            now = time.monotonic()
            log.warning("storage %s back after %.0f s", self.label, now - self._down_since)
            self._quiet = self.settle + min(BACKOFF[1], now - self._down_since)
            self._down_since, self._back_at = None, now
            self._outages += 1
            self._lock.notify_all()

    def settled(self) -> bool:
        """The server is reachable, and has been since the last outage for long enough that
        every worker could beat again (or there was none)."""
        with self._lock:
            return self._down_since is None and (self._back_at is None
                                                 or time.monotonic() - self._back_at >= self._quiet)

    # what needs no server
    def get_heartbeat_interval(self) -> int | None:
        return self._inner.get_heartbeat_interval()

    def get_heartbeat_stale_trial_callback(self):
        return self._inner.get_heartbeat_stale_trial_callback()

    def remove_session(self) -> None:
        self.rdb.remove_session()

    @property
    def engine(self):
        return self.rdb.engine


def _retried(name: str):
    def call(self, *args, **kwargs):
        return self._call(name, args, kwargs)

    call.__name__, call.__qualname__ = name, f"RetryingStorage.{name}"
    call.__doc__ = f"optuna's ``{name}``, made again while the server is unreachable."
    return call


for _name in ("create_new_study", "delete_study", "set_study_user_attr", "set_study_system_attr",
              "get_study_id_from_name", "get_study_name_from_id", "get_study_directions", "get_study_user_attrs",
              "get_study_system_attrs", "get_all_studies", "create_new_trial", "set_trial_param",
              "get_trial_id_from_study_id_trial_number", "get_best_trial", "set_trial_state_values",
              "set_trial_intermediate_value", "set_trial_user_attr", "set_trial_system_attr", "get_trial",
              "get_all_trials", "record_heartbeat", "_get_stale_trial_ids"):
    setattr(RetryingStorage, _name, _retried(_name))
abc.update_abstractmethods(RetryingStorage)
