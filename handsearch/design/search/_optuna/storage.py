"""Where a search's study lives: the journal file of the run folder, or a shared RDB server.

* **Journal** (the default, ``OUT/study.log``): an optuna journal file, read and written by
  our own backend (:mod:`~handsearch.design.search._optuna.journal`: its ``flock`` lock
  ``OUT/study.log.flock`` and when it syncs to disk).  It has no heartbeats, so each worker
  holds an exclusive lock on ``OUT/workers/<id>.lock`` while it runs; a trial left
  ``RUNNING`` by a worker whose lock is free (the worker was killed) is *stale*: it is marked
  failed and its parameters are queued again (:func:`recover_stale`).
* **RDB** (``--storage postgresql+psycopg2://USER@HOST/DB``): optuna's RDB storage with
  heartbeats; trials whose heartbeat stopped are failed and retried by optuna's
  :class:`~optuna.storages.RetryHeartbeatStaleTrialCallback`.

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

import contextlib
import datetime
import fcntl
import logging
import re
import threading
import time
import uuid
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import optuna
from optuna.trial import TrialState

from handsearch.design.search._optuna.internals import study_storage, trial_id
from handsearch.design.search._optuna.journal import JournalFile
from handsearch.errors import HandsearchError

__all__ = ["DRAWN_ATTR", "LOCAL_ATTR", "REDRAWN_ATTR", "RETRY_ATTR", "SLOT_ATTR", "WORKER_ATTR", "Heartbeat", "Store",
           "mask_url", "open_storage", "recover_stale"]

log = logging.getLogger(__name__)
WORKER_ATTR = "hs:worker"  #: trial system attribute: the id of the worker that asked it
RETRY_ATTR = "hs:retry_of"  #: trial user attribute: the number of the stale trial it repeats
SLOT_ATTR = "hs:slot"  #: trial user attribute: its logical number (batch · size + position)
DRAWN_ATTR = "hs:drawn"  #: trial user attribute: every parameter of its layout was drawn
LOCAL_ATTR = "hs:local"  #: trial user attribute: a neighbour of an incumbent (design/local.py)
REDRAWN_ATTR = "hs:redrawn"  #: trial user attribute: failed as stale, its slot drawn afresh (not retried)
ORPHAN_AGE = 60.0  #: seconds after which a running trial that never named its worker is stale
_RDB = ("postgresql", "mysql", "sqlite", "oracle", "mssql")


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


def open_storage(url: str | None, out: Path, heartbeat: int = 30) -> Store:
    """Open the study storage: ``url`` (an RDB URL or a journal path) or ``OUT/study.log``.

    Raises :class:`HandsearchError` (one line, URL masked) for a malformed URL or a server
    that cannot be reached.
    """
    if url is None or not re.match(r"^[A-Za-z][\w+.-]*://", url):
        path = Path(url) if url is not None else Path(out) / "study.log"
        if url is not None and path.suffix not in (".log", ".jsonl", ".journal"):
            raise HandsearchError(f"--storage: must be an RDB URL such as postgresql+psycopg2://USER@HOST/DB "
                                  f"or a journal file ending .log, got {mask_url(url)!r}")
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            storage = optuna.storages.JournalStorage(JournalFile(path))
        except Exception as exc:  # noqa: BLE001 - a broken journal is a user-facing error
            raise HandsearchError(f"{path}: cannot open the journal storage: {str(exc).splitlines()[0]}") from None
        st = Store(storage, str(path), path)
        _hold_lock(st)
        return st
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
        for attempt in range(4):  # workers starting together race to create the tables
            try:
                storage = optuna.storages.RDBStorage(url, engine_kwargs={"pool_pre_ping": True}, **kwargs)
                break
            except Exception as exc:  # noqa: BLE001 - driver errors of every kind end here
                text = str(exc).strip()
                if attempt < 3 and "onnection refused" not in text and "does not exist" not in text:
                    time.sleep(0.5 + attempt)
                    continue
                first = _scrub(text.splitlines()[0] if text else type(exc).__name__, url)
                raise HandsearchError(f"--storage {mask_url(url)}: cannot open the study storage: {first}") from None
    return Store(storage, mask_url(url), None)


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
    """
    before = len(study.get_trials(deepcopy=False, states=(TrialState.WAITING,)))
    if st.journal is None:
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
    """Records RDB heartbeats of this worker's running trials from a daemon thread."""

    def __init__(self, st: Store) -> None:
        self._st = st
        self._ids: set[int] = set()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = None
        if st.heartbeat:
            self._interval = st.storage.get_heartbeat_interval()
            self._thread = threading.Thread(target=self._run, daemon=True)
            self._thread.start()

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
            with self._lock:
                ids = list(self._ids)
            for i in ids:
                with contextlib.suppress(Exception):
                    self._st.storage.record_heartbeat(i)

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)

