"""A damaged journal: a torn last record is cut off (with a copy) when a search opens it and its
trial is run again; a record broken before the end stops the search (one line, exit 2) until
``--repair``; a reader never writes; a full disk stops the search in one line and the rerun
resumes.  Every resumed search ends with the uninterrupted search's table, byte for byte."""

import errno
import fcntl
import json
import logging
import os
import re

import optuna
import pytest

from handsearch.cli import main
from handsearch.design.search import search
from handsearch.design.search._optuna import journal as journal_module
from handsearch.design.search._optuna.journal import DamagedJournal, JournalFile
from handsearch.design.search._optuna.storage import RETRY_ATTR, open_storage
from handsearch.errors import HandsearchError

optuna.logging.set_verbosity(optuna.logging.WARNING)

QS = "search_spaces/quickstart.yaml"
ARGS = {"trials": 40, "seed": 3, "top": 1, "batch": 8}
CLI = [QS, "--trials", "40", "--seed", "3", "--top", "1", "--batch", "8", "--no-progress"]
TORN = re.compile(r"study\.log\.torn-\d{8}T\d{6}Z")
TELL = 18  #: the trial whose tell is torn: the third of the third batch, in the middle of the run


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted seeded run: its journal (lines) and its table."""
    out = tmp_path_factory.mktemp("ref")
    search(QS, out=out, report=False, **ARGS)
    return (out / "study.log").read_bytes().split(b"\n")[:-1], (out / "ranked.csv").read_bytes()


def _tell_line(lines, trial):
    """The index of the line telling ``trial`` (its SET_TRIAL_STATE_VALUES record)."""
    return next(i for i, line in enumerate(lines)
                if (r := json.loads(line))["op_code"] == 6 and r["trial_id"] == trial)


def _study(out):
    storage = optuna.storages.JournalStorage(JournalFile(out / "study.log"))
    return optuna.load_study(study_name="quickstart", storage=storage)


def _warnings(caplog):
    """handsearch's warnings (not matplotlib's and the like)."""
    return [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING and r.name.startswith("handsearch")]


def _copies(out):
    return sorted(p for p in out.iterdir() if p.name.startswith("study.log.torn-"))


def _run(capsys, *args):
    rc = main(list(args))
    cap = capsys.readouterr()
    return rc, cap.err


def _retried(out, trial):
    """``trial`` failed and was asked again (by recover_stale) and completed."""
    trials = _study(out).trials
    done = [t for t in trials if t.state == optuna.trial.TrialState.COMPLETE]
    return (len(done) == 40 and trials[trial].state == optuna.trial.TrialState.FAIL
            and any(t.user_attrs.get(RETRY_ATTR) == trial for t in done))


# ------------------------------------------------------------------------ torn tail
def test_a_torn_tail_is_cut_off_with_a_copy_and_its_trial_runs_again(reference, tmp_path, caplog, capsys):
    lines, table = reference
    i = _tell_line(lines, TELL)
    torn = lines[i][: len(lines[i]) // 2]  # the worker died writing the tell of trial 18
    original = b"".join(line + b"\n" for line in lines[:i]) + torn
    (tmp_path / "study.log").write_bytes(original)
    with caplog.at_level(logging.WARNING, logger="handsearch"):
        rc, err = _run(capsys, "search", *CLI, "--out", str(tmp_path))
    assert rc == 0, err
    (msg,) = [m for m in _warnings(caplog) if "torn" in m]
    assert msg.startswith(f"{tmp_path / 'study.log'}: dropped a torn last record ({len(torn)} bytes without a newline")
    assert "\n" not in msg
    (copy,) = _copies(tmp_path)
    assert TORN.fullmatch(copy.name) and copy.read_bytes() == original and str(copy) in msg
    assert (tmp_path / "study.log").read_bytes().startswith(original[: -len(torn)])
    assert _retried(tmp_path, TELL)  # left running with a dead worker: failed and asked again
    assert (tmp_path / "ranked.csv").read_bytes() == table


def test_an_append_after_a_torn_tail_cuts_it_first(tmp_path, caplog):
    path = tmp_path / "study.log"
    journal = JournalFile(path)
    journal.append_logs([{"op_code": 8, "i": 0}])
    with open(path, "ab") as f:
        f.write(b'{"op_code":8,"i"')  # a writer died appending (another worker lives on)
    with caplog.at_level(logging.WARNING, logger="handsearch"):
        journal.append_logs([{"op_code": 8, "i": 1}])
    assert [r["i"] for r in JournalFile(path).read_logs(0)] == [0, 1]  # not glued onto the torn record
    assert path.read_bytes().count(b"\n") == 2 and len(_copies(tmp_path)) == 1
    assert "dropped a torn last record (16 bytes" in _warnings(caplog)[0]


def test_a_reader_leaves_a_torn_journal_as_it_is(reference, tmp_path, caplog, capsys):
    lines, table = reference
    (tmp_path / "study.log").write_bytes(b"".join(line + b"\n" for line in lines) + lines[-1][:30])
    before = (tmp_path / "study.log").read_bytes(), (tmp_path / "study.log").stat().st_mtime_ns
    with caplog.at_level(logging.WARNING, logger="handsearch"):
        rc, err = _run(capsys, "report", str(tmp_path))
    assert rc == 0, err
    assert ((tmp_path / "study.log").read_bytes(), (tmp_path / "study.log").stat().st_mtime_ns) == before
    assert not _copies(tmp_path) and not _warnings(caplog)
    assert (tmp_path / "ranked.csv").read_bytes() == table  # every complete record read


# ----------------------------------------------------------- a record broken before the end
def _damage(lines, tmp_path, n=200):
    """The journal with line ``n`` cut short (its newline kept): broken before the end."""
    damaged = list(lines)
    damaged[n - 1] = damaged[n - 1][:40]
    data = b"".join(line + b"\n" for line in damaged)
    (tmp_path / "study.log").write_bytes(data)
    return data, len(b"".join(line + b"\n" for line in damaged[: n - 1]))


def test_a_record_broken_before_the_end_stops_the_search_in_one_line(reference, tmp_path, capsys):
    lines, _ = reference
    data, offset = _damage(lines, tmp_path)
    mtime = (tmp_path / "study.log").stat().st_mtime_ns
    for command in (["search", *CLI, "--out", str(tmp_path)], ["report", str(tmp_path)]):
        rc, err = _run(capsys, *command)
        assert rc == 2 and err.count("\n") == 1
        assert err.startswith(f"handsearch: error: {tmp_path / 'study.log'}: line 200 (byte {offset}) "
                              "is not a journal record")
        assert f"({len(lines) - 199} records from it on)" in err and "--repair" in err
    assert (tmp_path / "study.log").read_bytes() == data and (tmp_path / "study.log").stat().st_mtime_ns == mtime
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.log"]  # nothing written, no copy


def test_repair_cuts_at_the_last_good_record_and_resumes(reference, tmp_path, caplog, capsys):
    lines, table = reference
    data, offset = _damage(lines, tmp_path)
    with caplog.at_level(logging.WARNING, logger="handsearch"):
        rc, err = _run(capsys, "search", *CLI, "--out", str(tmp_path), "--repair")
    assert rc == 0, err
    (msg,) = [m for m in _warnings(caplog) if "--repair" in m]
    (copy,) = _copies(tmp_path)
    assert msg == (f"{tmp_path / 'study.log'}: --repair dropped {len(lines) - 199} records ({len(data) - offset} "
                   f"bytes) from line 200 on, the first broken one; the original is kept as {copy}")
    assert TORN.fullmatch(copy.name) and copy.read_bytes() == data
    assert (tmp_path / "study.log").read_bytes().startswith(data[:offset])  # the good records stay
    assert (tmp_path / "ranked.csv").read_bytes() == table


def test_repair_waits_for_the_other_workers_to_stop(reference, tmp_path):
    lines, _ = reference
    data, _ = _damage(lines, tmp_path)
    (tmp_path / "workers").mkdir()
    with open(tmp_path / "workers" / "other.lock", "w") as other:
        fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)  # a worker of this study is running
        with pytest.raises(HandsearchError, match="other workers are running on this study"):
            open_storage(None, tmp_path, write=True, repair=True)
    with pytest.raises(DamagedJournal):  # and a reader never repairs
        open_storage(None, tmp_path, repair=True)
    assert (tmp_path / "study.log").read_bytes() == data and not _copies(tmp_path)


# ------------------------------------------------------------------------- disk full
def _fill_disk(monkeypatch, path, tell, rollback):
    """From the ``tell``-th tell on, writes to the journal ``path`` fail with ENOSPC, the
    first after writing half its bytes; ``rollback=False``: cutting them off fails too."""
    real_write, real_truncate = os.write, os.ftruncate
    ino = os.stat(path).st_ino
    state = {"tells": 0, "full": False}

    def journal(fd):
        return os.fstat(fd).st_ino == ino

    def write(fd, data):
        if journal(fd) and (state["full"] or b'"op_code":6,' in bytes(data)):
            state["tells"] += 1
            if state["tells"] >= tell:
                if not state["full"]:
                    state["full"] = True
                    return real_write(fd, bytes(data)[: len(data) // 2])
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_write(fd, data)

    def ftruncate(fd, n):
        if journal(fd) and not rollback:
            raise OSError(errno.EIO, os.strerror(errno.EIO))
        return real_truncate(fd, n)

    monkeypatch.setattr(journal_module.os, "write", write)
    monkeypatch.setattr(journal_module.os, "ftruncate", ftruncate)


@pytest.mark.parametrize("rollback", [True, False], ids=["cut-back", "torn-left"])
def test_a_full_disk_stops_the_search_in_one_line_and_the_rerun_resumes(reference, tmp_path, monkeypatch, caplog,
                                                                          capsys, rollback):
    _, table = reference
    path = tmp_path / "study.log"
    JournalFile(path)
    with monkeypatch.context() as m:
        _fill_disk(m, path, TELL + 1, rollback)
        rc, err = _run(capsys, "search", *CLI, "--out", str(tmp_path))
    assert rc == 2
    assert err == (f"handsearch: error: {path}: cannot append to the journal: no space left on device; "
                   "free some space and run the same command again: it resumes\n")
    data = path.read_bytes()
    assert data.endswith(b"\n") == rollback  # the half-written tell is cut off again, or left torn
    assert [json.loads(line) for line in data.split(b"\n")[:-1]]  # and every complete line is a record
    with caplog.at_level(logging.WARNING, logger="handsearch"):
        search(QS, out=tmp_path, report=False, **ARGS)
    assert bool(_copies(tmp_path)) == (not rollback)  # a torn tail is cut on open, with its copy
    assert len([m for m in _warnings(caplog) if "torn" in m]) == (not rollback)
    assert _retried(tmp_path, TELL)
    assert (tmp_path / "ranked.csv").read_bytes() == table


def test_a_full_disk_when_keeping_the_copy_changes_nothing(tmp_path, monkeypatch):
    path = tmp_path / "study.log"
    optuna.create_study(study_name="s", storage=optuna.storages.JournalStorage(JournalFile(path)))
    with open(path, "ab") as f:
        f.write(b'{"op_code":4,"wor')  # a torn tail, left by a writer that died
    data = path.read_bytes()

    def copyfile(src, dst):
        open(dst, "wb").close()
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(journal_module.shutil, "copyfile", copyfile)
    with pytest.raises(HandsearchError, match=r"study\.log: cannot keep a copy .*: no space left on device; free"):
        open_storage(None, tmp_path, write=True)
    assert path.read_bytes() == data and not [p for p in tmp_path.iterdir() if "torn" in p.name]  # no part copy


def test_repair_refuses_a_database(tmp_path, capsys):
    """``--repair`` cuts journal files; on a database URL it says so and does nothing."""
    url = f"sqlite:///{tmp_path / 'study.db'}"
    rc, err = _run(capsys, "search", *CLI, "--out", str(tmp_path / "out"), "--storage", url, "--repair")
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert "--repair: repairs a journal file" in err and "drop --repair" in err
    assert not (tmp_path / "study.db").exists()
