"""The journal file of a run folder (``OUT/study.log``): an optuna journal backend of our own.

:class:`JournalFile` is a :class:`~optuna.storages.journal.BaseJournalBackend` for
:class:`~optuna.storages.JournalStorage`.  Its file is optuna's journal file, byte for byte:
one JSON record a line (``{"op_code": …, "worker_id": …, …}``, compact separators), so it
reads and appends the files optuna's :class:`~optuna.storages.journal.JournalFileBackend`
writes and the other way round (``optuna-dashboard study.log`` reads them too).  :class:`Op`
names the op codes.  Use one kind of backend at a time on a file: the two lock differently.

Lock
----
An append holds ``fcntl.flock`` on ``OUT/study.log.flock`` (created once, never removed).
The kernel releases it when its holder dies, so a SIGKILLed worker never leaves a stale
lock behind (optuna's symlink and open-file locks do, until their grace period).  Reading
takes no lock: a record is complete once its newline is written.

When it syncs (``fsync``), and why
----------------------------------
Every append is one ``write`` of whole lines, flushed at once: a killed worker loses
nothing, its records are in the kernel.  Only ``fsync`` makes them survive a power loss,
and it costs a round trip to the disk; optuna syncs every append, about 18 a trial here
(each parameter and attribute: 40 % of the time spent asking on ``two_finger``).  This
backend syncs an append that holds a record of :data:`SYNCED`: a change of a trial's state
(above all its tell: values and the final state) and the study's creation, deletion,
attributes and discarded trials.  ``fsync`` writes the whole file, the records appended
before by any worker included, so **a told trial survives a power loss** with its
parameters and attributes (its row) and everything before it; a power cut can lose only
records of trials still running, which a resume fails and draws again.  Creating the file
also syncs its folder, so that the file itself survives.

Reading
-------
:meth:`JournalFile._scan` is the one place that reads the file.  A final line without its
newline is a *torn* record -- a writer is appending it now, or died doing so -- and is not
read (it is read once complete); a line that is not a JSON record before the end is an
error.  A later repair of a torn last record on open would go there too.

Examples
--------
>>> import tempfile, optuna
>>> optuna.logging.set_verbosity(optuna.logging.WARNING)
>>> with tempfile.TemporaryDirectory() as d:
...     journal = JournalFile(f"{d}/study.log")
...     study = optuna.create_study(storage=optuna.storages.JournalStorage(journal))
...     study.optimize(lambda t: t.suggest_float("x", 0, 1), n_trials=2)
...     ops = [Op(r["op_code"]).name for r in journal.read_logs(0)]
>>> ops[:3]
['CREATE_STUDY', 'CREATE_TRIAL', 'SET_TRIAL_PARAM']
>>> [op for op in ops if Op[op] in SYNCED]    # the appends synced: the study, each trial's tell
['CREATE_STUDY', 'SET_TRIAL_STATE_VALUES', 'SET_TRIAL_STATE_VALUES']
"""

from __future__ import annotations

import contextlib
import enum
import fcntl
import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from optuna.storages.journal import BaseJournalBackend

from handsearch.errors import HandsearchError

__all__ = ["SYNCED", "JournalFile", "Op"]


class Op(enum.IntEnum):
    """The op code of a journal record: optuna's ``JournalOperation``, value for value."""

    CREATE_STUDY = 0
    DELETE_STUDY = 1
    SET_STUDY_USER_ATTR = 2
    SET_STUDY_SYSTEM_ATTR = 3
    CREATE_TRIAL = 4
    SET_TRIAL_PARAM = 5
    SET_TRIAL_STATE_VALUES = 6
    SET_TRIAL_INTERMEDIATE_VALUE = 7
    SET_TRIAL_USER_ATTR = 8
    SET_TRIAL_SYSTEM_ATTR = 9
    DISCARD_TRIALS = 10


#: the records whose append is synced to disk (see the module docstring)
SYNCED = frozenset({Op.CREATE_STUDY, Op.DELETE_STUDY, Op.SET_STUDY_USER_ATTR, Op.SET_STUDY_SYSTEM_ATTR,
                    Op.SET_TRIAL_STATE_VALUES, Op.DISCARD_TRIALS})


class JournalFile(BaseJournalBackend):
    """The journal file ``path``, locked with ``flock`` on ``path + ".flock"``, synced on :data:`SYNCED`.

    Creates the file (empty) when it does not exist.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.lock_path = self.path.with_name(self.path.name + ".flock")
        # (log number, byte offset) of the first record not read yet: where the next read starts
        self._next = (0, 0)
        if not self.path.exists():
            with self._locked():
                _sync(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND)  # created, empty
                _sync(self.path.parent)  # its name in the folder

    def __repr__(self) -> str:
        return f"JournalFile({str(self.path)!r})"

    @contextlib.contextmanager
    def _locked(self) -> Iterator[None]:
        with open(self.lock_path, "a") as f:  # closing it releases the lock
            fcntl.flock(f, fcntl.LOCK_EX)
            yield

    def read_logs(self, log_number_from: int) -> Iterator[dict[str, Any]]:
        """The records numbered ``log_number_from`` on (0: all), complete ones only."""
        return self._scan(log_number_from)

    def append_logs(self, logs: list[dict[str, Any]]) -> None:
        """Append ``logs`` in one write, under the lock; synced if one is in :data:`SYNCED`."""
        text = "".join(json.dumps(record, separators=(",", ":")) + "\n" for record in logs)
        sync = any(record.get("op_code") in SYNCED for record in logs)
        with self._locked(), open(self.path, "ab") as f:
            f.write(text.encode("utf-8"))
            f.flush()
            if sync:
                os.fsync(f.fileno())

    def _scan(self, number: int) -> Iterator[dict[str, Any]]:
        """The complete records from log number ``number`` on: the one place that reads the file.

        A repair of a torn last record on open would hook in here: the torn tail starts at
        ``offset`` once every complete line is read (truncate it there under the lock).
        """
        start, offset = self._next if self._next[0] <= number else (0, 0)
        with open(self.path, "rb") as f:
            f.seek(offset)
            data = f.read()
        lines = data.split(b"\n")
        lines.pop()  # what follows the last newline: nothing, or a torn record (not read)
        for n, line in enumerate(lines, start):
            if n >= number:
                try:
                    record = json.loads(line)
                except ValueError:
                    record = None
                if not isinstance(record, dict):
                    raise HandsearchError(f"{self.path}: line {n + 1} (byte {offset}) is not a journal record")
                yield record
            offset += len(line) + 1
            self._next = (n + 1, offset)


def _sync(path: Path, flags: int = os.O_RDONLY) -> None:
    """Open ``path`` with ``flags`` and sync it to disk (a folder: its entries)."""
    fd = os.open(path, flags, 0o644)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
