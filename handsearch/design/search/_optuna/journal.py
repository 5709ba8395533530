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
:meth:`JournalFile._scan` is the one place that reads the records.  A final line without
its newline is a *torn* record -- a writer is appending it now, or died doing so -- and is
not read (it is read once complete); a line that is not a JSON record before the end is an
error, :class:`DamagedJournal` (one line: the file, the line number and ``--repair``).

Repair
------
Only a writer repairs, and only under the lock, where no append is under way: a torn tail
found there was left by a writer that died (or whose disk filled) while appending it.

* **Torn tail.**  Opening the journal for writing (``handsearch search``;
  :meth:`JournalFile.cut_torn_tail`) cuts the bytes after the last newline off, after
  keeping a copy of the file beside it (``study.log.torn-20261220T181500Z``), and warns in
  one line how many bytes it dropped.  So does an append that finds one (a writer that died
  beside a live one): a record is never glued onto a torn one.  The lost record belonged
  to a trial of the dead writer, which is thus left running: the search fails it and
  draws it again like any trial of a killed worker.  A reader (``handsearch report``)
  never writes: it reads the complete records and leaves the file as it is.
* **A broken record before the end** is never repaired silently: it stops the command
  with :class:`DamagedJournal`.  ``handsearch search … --repair`` cuts the file at the
  start of that line (:meth:`JournalFile.cut`: the last good record stays), keeps the same
  copy, warns with the records and bytes dropped, and resumes; the trials whose records
  were dropped are failed or drawn again.
* **Disk full.**  An append that fails (``ENOSPC``, ``EDQUOT``, or any ``OSError``) cuts
  its own part-written record off again; the disk being full, it raises a one-line
  :class:`~handsearch.errors.HandsearchError` (run the same command again once there is
  space: it resumes).  Should the cut fail too, what is left is a torn tail, repaired by
  the next open.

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

A torn tail is not read, and a writer cuts it off, keeping a copy:

>>> with tempfile.TemporaryDirectory() as d:
...     journal = JournalFile(f"{d}/study.log")
...     journal.append_logs([{"op_code": 8, "i": 0}])
...     with open(journal.path, "ab") as f:
...         _ = f.write(b'{"op_code":8,"i"')  # a writer died appending this
...     read = list(journal.read_logs(0))
...     cut = journal.cut_torn_tail()  # (and warns)
...     kept = sorted(p.name[:15] for p in Path(d).glob("study.log.torn-*"))
>>> read, cut, kept
([{'op_code': 8, 'i': 0}], 16, ['study.log.torn-'])
"""

from __future__ import annotations

import contextlib
import datetime
import enum
import fcntl
import json
import logging
import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from optuna.storages.journal import BaseJournalBackend

from handsearch.core.files import DISK_FULL_ADVICE, disk_full
from handsearch.errors import HandsearchError

__all__ = ["SYNCED", "DamagedJournal", "JournalFile", "Op"]

log = logging.getLogger(__name__)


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


class DamagedJournal(HandsearchError):
    """Line ``line`` (at byte ``offset``) of the journal ``path``, before its end, is not a
    journal record; ``after`` records from it on (it included) would be cut by ``--repair``."""

    def __init__(self, path: str | os.PathLike, line: int, offset: int, after: int) -> None:
        self.path, self.line, self.offset, self.after = Path(path), line, offset, after
        super().__init__(f"{path}: line {line} (byte {offset}) is not a journal record: the journal is damaged "
                         f"there ({after} records from it on); run the same search command with --repair to "
                         "cut them off (a copy of the file is kept; their trials run again)")

    def __reduce__(self):  # errors must pickle
        return (type(self), (str(self.path), self.line, self.offset, self.after))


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
        """Append ``logs`` in one write, under the lock; synced if one is in :data:`SYNCED`.

        A torn tail found first (its writer died) is cut off (:meth:`cut_torn_tail`).  A
        failed write is cut off again; on a full disk it raises a one-line
        :class:`~handsearch.errors.HandsearchError`.
        """
        data = "".join(json.dumps(record, separators=(",", ":")) + "\n" for record in logs).encode("utf-8")
        sync = any(record.get("op_code") in SYNCED for record in logs)
        with self._locked():
            fd = os.open(self.path, os.O_RDWR | os.O_APPEND)
            try:
                end = os.fstat(fd).st_size
                if end and os.pread(fd, 1, end - 1) != b"\n":
                    end = self._cut_torn(fd, end)
                try:
                    _write_all(fd, data)
                    if sync:
                        os.fsync(fd)
                except OSError as exc:
                    with contextlib.suppress(OSError):  # no half record stays (else: a torn tail, cut on open)
                        os.ftruncate(fd, end)
                    full = disk_full(exc)
                    if full:
                        raise HandsearchError(f"{self.path}: cannot append to the journal: {full}; "
                                              f"{DISK_FULL_ADVICE}") from None
                    raise
            finally:
                os.close(fd)

    def cut_torn_tail(self) -> int:
        """Cut a torn last record off the file, under the lock; returns the bytes cut (0: none).

        For a writer opening the journal: under the lock no append is under way, so the bytes
        after the last newline were left by a writer that died appending them.  A copy of the
        file is kept first (:meth:`keep_copy`) and a one-line warning says what was dropped.
        """
        with self._locked():
            fd = os.open(self.path, os.O_RDWR)
            try:
                size = os.fstat(fd).st_size
                return size - self._cut_torn(fd, size)
            finally:
                os.close(fd)

    def cut(self, offset: int) -> tuple[int, int]:
        """``--repair``: cut the file at byte ``offset`` (the start of a broken line: the last
        good record stays), under the lock, after keeping a copy; returns the records and
        bytes dropped (a torn tail counts as a record) and warns in one line."""
        with self._locked():
            fd = os.open(self.path, os.O_RDWR)
            try:
                size = os.fstat(fd).st_size
                if offset >= size:
                    return 0, 0
                rest = os.pread(fd, size - offset, offset)
                records = rest.count(b"\n") + (not rest.endswith(b"\n"))
                copy = self._truncate(fd, offset)
            finally:
                os.close(fd)
        log.warning("%s: --repair dropped %d records (%d bytes) from line %d on, the first broken one; "
                    "the original is kept as %s", self.path, records, size - offset, self._line(offset), copy)
        return records, size - offset

    def keep_copy(self) -> Path:
        """Copy the file beside it, ``<name>.torn-<UTC time>`` (under the lock, before a cut); returns its path."""
        stamp = datetime.datetime.now(datetime.UTC).strftime("%Y%m%dT%H%M%SZ")
        copy, i = self.path.with_name(f"{self.path.name}.torn-{stamp}"), 1
        while copy.exists():  # two cuts in one second
            copy, i = self.path.with_name(f"{self.path.name}.torn-{stamp}-{i}"), i + 1
        part = copy.with_name(copy.name + ".part")
        try:
            shutil.copyfile(self.path, part)
            _sync(part)
            os.replace(part, copy)
            _sync(self.path.parent)
        except OSError as exc:
            with contextlib.suppress(OSError):
                part.unlink()
            why = disk_full(exc) or exc.strerror or type(exc).__name__
            raise HandsearchError(f"{self.path}: cannot keep a copy of the journal before cutting off its damaged "
                                  f"end: {why}; free some space and run the same command again") from None
        return copy

    def _cut_torn(self, fd: int, size: int) -> int:
        """(Under the lock.)  Cut what follows the last newline off; returns the new size."""
        end = _line_end(fd, size)
        if end < size:
            copy = self._truncate(fd, end)
            log.warning("%s: dropped a torn last record (%d bytes without a newline: its writer died or its disk "
                        "filled; a trial it belonged to runs again); the original is kept as %s", self.path,
                        size - end, copy)
        return end

    def _truncate(self, fd: int, end: int) -> Path:
        copy = self.keep_copy()
        os.ftruncate(fd, end)
        os.fsync(fd)
        if self._next[1] > end:  # (never: a read stops at the last newline)
            self._next = (0, 0)
        return copy

    def _line(self, offset: int) -> int:
        """The line number (from 1) of the line starting at byte ``offset``."""
        with open(self.path, "rb") as f:
            return f.read(offset).count(b"\n") + 1

    def _scan(self, number: int) -> Iterator[dict[str, Any]]:
        """The complete records from log number ``number`` on: the one place that reads records.

        It never writes: what follows the last newline (a torn record) is left unread, and
        is cut off only by a writer, under the lock (:meth:`cut_torn_tail`, or the next
        append).  A line before it that is not a record raises :class:`DamagedJournal`,
        whose ``offset`` is where ``--repair`` cuts (:meth:`cut`).
        """
        start, offset = self._next if self._next[0] <= number else (0, 0)
        base = offset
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
                    after = data.count(b"\n", offset - base) + (not data.endswith(b"\n"))
                    raise DamagedJournal(self.path, n + 1, offset, after)
                yield record
            offset += len(line) + 1
            self._next = (n + 1, offset)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:  # a write may be partial (a full disk: the next one raises)
        view = view[os.write(fd, view):]


def _line_end(fd: int, size: int, chunk: int = 1 << 16) -> int:
    """The end of the file's last complete line: the byte after its last newline (0: none)."""
    pos = size
    while pos > 0:
        start = max(0, pos - chunk)
        i = os.pread(fd, pos - start, start).rfind(b"\n")
        if i >= 0:
            return start + i + 1
        pos = start
    return 0


def _sync(path: Path, flags: int = os.O_RDONLY) -> None:
    """Open ``path`` with ``flags`` and sync it to disk (a folder: its entries)."""
    fd = os.open(path, flags, 0o644)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
