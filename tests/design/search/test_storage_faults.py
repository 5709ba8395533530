"""The study's database server going away mid-run: each worker waits for it (``--storage-retry``,
default 10 minutes) and resumes, or stops with one line and exit code 3, no trial half told;
the same command then resumes the study.

The fast tests drive :class:`~handsearch.design.search._optuna.storage.RetryingStorage` over
SQLite with calls made to fail; the slow ones stop and restart a real PostgreSQL server
(``pg_server``, conftest.py) under two worker processes.  The workers run with ``--no-local``:
the local moves' queue has a race between two workers of its own (a worker that counted a
queued trial the other one took asks a trial without a slot), outside what is tested here.
"""

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pandas as pd
import pytest
import sqlalchemy.exc

from handsearch.cli import main
from handsearch.design.search._optuna import storage as storage_mod
from handsearch.design.search._optuna.storage import REDRAWN_ATTR, connection_lost, open_storage, recover_stale
from handsearch.errors import StorageUnavailable
from tests.paths import ROOT

QS = "search_spaces/quickstart.yaml"
NOTICE = "handsearch.design.search._optuna.storage"
UNREACHABLE = re.compile(r"storage postgresql\+psycopg2://\*\*\*@127\.0\.0\.1:\d+/hs unreachable \(.+\), "
                         r"retrying for up to (10m|5s)")
BACK = re.compile(r"storage postgresql\+psycopg2://\*\*\*@127\.0\.0\.1:\d+/hs back after \d+ s")
FINISHED_ELSEWHERE = re.compile(r"trial \d+ was finished elsewhere \(.*\): its result is dropped")
GAVE_UP = re.compile(r"handsearch: error: storage postgresql\+psycopg2://\*\*\*@127\.0\.0\.1:\d+/hs unreachable "
                     r"for \d+s \(--storage-retry 5s\): .+ run the same command again to resume .+")


def _lost(text="server closed the connection unexpectedly"):
    """What optuna's RDB storage raises when the server goes away mid-call."""
    try:
        raise sqlalchemy.exc.OperationalError("SELECT 1", {}, Exception(text))
    except sqlalchemy.exc.OperationalError as e:
        raise optuna.exceptions.StorageInternalError("An exception is raised during the commit.") from e


@pytest.fixture
def sqlite(tmp_path, monkeypatch):
    """A search's storage on SQLite (a RetryingStorage), with short waits."""
    monkeypatch.setattr(storage_mod, "BACKOFF", (0.01, 0.05))
    st = open_storage(f"sqlite:///{tmp_path}/s.db", tmp_path, heartbeat=1, retry=0.5)
    yield st
    st.close()


def _flaky(fn, failures: int, calls: list):
    def call(*a, **k):
        calls.append(a)
        if len(calls) <= failures:
            _lost()
        return fn(*a, **k)
    return call


# ----------------------------------------------------------------------------- fast
def test_connection_errors_are_told_from_the_others():
    def raised(exc, cause=None):
        try:
            raise exc from cause
        except Exception as e:  # noqa: BLE001
            return e

    gone = sqlalchemy.exc.OperationalError("SELECT 1", {}, Exception("connection refused"))
    invalidated = sqlalchemy.exc.DBAPIError("SELECT 1", {}, Exception("closed"), connection_invalidated=True)
    integrity = sqlalchemy.exc.IntegrityError("INSERT", {}, Exception("duplicate key"))
    assert connection_lost(gone) and connection_lost(invalidated)
    assert connection_lost(raised(optuna.exceptions.StorageInternalError("commit"), gone))
    assert not connection_lost(integrity) and not connection_lost(ValueError("bad value"))
    assert not connection_lost(raised(optuna.exceptions.StorageInternalError("commit"), integrity))
    assert not connection_lost(optuna.exceptions.UpdateFinishedTrialError("finished"))
    psycopg2 = pytest.importorskip("psycopg2")
    assert connection_lost(psycopg2.OperationalError("server closed the connection unexpectedly"))


def test_a_lost_connection_is_waited_for_and_announced_once(sqlite, monkeypatch, caplog):
    study = optuna.create_study(study_name="s", storage=sqlite.storage)
    calls: list = []
    inner = sqlite.storage._inner
    monkeypatch.setattr(inner, "get_all_trials", _flaky(inner.get_all_trials, 3, calls))
    with caplog.at_level("WARNING", logger=NOTICE):
        assert study.get_trials() == []
    assert len(calls) == 4
    lines = [r.getMessage() for r in caplog.records if r.name == NOTICE]
    assert len(lines) == 2, lines
    assert re.fullmatch(r"storage sqlite:///.*/s\.db unreachable \(server closed the connection unexpectedly\), "
                        r"retrying for up to 0\.5s", lines[0])
    assert re.fullmatch(r"storage sqlite:///.*/s\.db back after 0 s", lines[1])


def test_the_first_call_through_wakes_the_others(sqlite, monkeypatch):
    import threading

    monkeypatch.setattr(storage_mod, "BACKOFF", (5.0, 5.0))  # a waiting call would sleep 5 s
    sqlite.storage.budget = 30
    down = threading.Event()
    down.set()

    def studies():
        if down.is_set():
            _lost()
        return []

    monkeypatch.setattr(sqlite.storage._inner, "get_all_studies", studies)
    waiting = threading.Thread(target=sqlite.storage.get_all_studies)  # as the heartbeat thread, say
    waiting.start()
    time.sleep(0.3)
    down.clear()  # the server is back, and the search's next call gets through at once ...
    t0 = time.monotonic()
    assert sqlite.storage.get_all_studies() == []
    waiting.join(timeout=10)
    assert not waiting.is_alive() and time.monotonic() - t0 < 1  # ... which wakes the waiting one


def test_past_the_budget_a_call_raises_storage_unavailable(tmp_path, monkeypatch):
    monkeypatch.setattr(storage_mod, "BACKOFF", (0.05, 0.1))
    st = open_storage(f"sqlite:///{tmp_path}/s.db", tmp_path, heartbeat=1, retry=0.3)
    st.storage.label = "postgresql+psycopg2://***@db.example:5432/night"  # as a masked URL is shown
    st.storage._scrub = lambda m: m.replace("s3cret", "***")
    calls: list = []
    monkeypatch.setattr(st.storage._inner, "get_all_studies", _flaky(list, 10**6, calls))
    t0 = time.monotonic()
    with pytest.raises(StorageUnavailable) as e:
        st.storage.get_all_studies()
    assert 0.3 <= time.monotonic() - t0 < 2 and len(calls) > 2
    msg = str(e.value)
    assert e.value.exit_code == 3 and "\n" not in msg and "s3cret" not in msg
    assert msg.startswith("storage postgresql+psycopg2://***@db.example:5432/night unreachable for ")
    assert "(--storage-retry 0.3s)" in msg and "run the same command again to resume" in msg
    with pytest.raises(StorageUnavailable):  # the outage is the worker's: its budget is spent
        st.storage.get_all_studies()
    assert time.monotonic() - t0 < 2.5


def test_other_errors_are_raised_at_once(sqlite, monkeypatch):
    calls = []

    def broken(*a, **k):
        calls.append(a)
        raise optuna.exceptions.StorageInternalError("invalid data") from sqlalchemy.exc.IntegrityError(
            "INSERT", {}, Exception("duplicate key"))

    monkeypatch.setattr(sqlite.storage._inner, "get_all_studies", broken)
    with pytest.raises(optuna.exceptions.StorageInternalError):
        sqlite.storage.get_all_studies()
    assert len(calls) == 1


@pytest.mark.filterwarnings("ignore:Heartbeat of storage:UserWarning")  # study.ask() here
def test_a_tell_whose_answer_was_lost_is_done_once(sqlite, monkeypatch):
    study = optuna.create_study(study_name="s", storage=sqlite.storage)
    trial = study.ask()
    inner = sqlite.storage._inner
    real = inner.set_trial_state_values
    calls = []

    def answer_lost(*a, **k):  # the first attempt commits, then the connection drops
        calls.append(a)
        out = real(*a, **k)
        if len(calls) == 1:
            _lost()
        return out

    monkeypatch.setattr(inner, "set_trial_state_values", answer_lost)
    study.tell(trial, 1.5)
    assert len(calls) == 2
    (t,) = study.get_trials()
    assert t.state == optuna.trial.TrialState.COMPLETE and t.values == [1.5]


@pytest.mark.filterwarnings("ignore:Heartbeat of storage:UserWarning")
def test_just_after_an_outage_no_trial_is_stale(sqlite, monkeypatch):
    study = optuna.create_study(study_name="s", storage=sqlite.storage)
    trial = study.ask()
    sqlite.storage.record_heartbeat(trial._trial_id)
    time.sleep(4.2)  # past the grace period (2 · 1 s + 1 s, on a clock of whole seconds): the trial is stale
    inner = sqlite.storage._inner
    monkeypatch.setattr(inner, "get_all_trials", _flaky(inner.get_all_trials, 1, []))
    study.get_trials()  # an outage, and the server back
    assert not sqlite.storage.settled()
    assert recover_stale(study, sqlite) == 0 and study.get_trials()[0].state == optuna.trial.TrialState.RUNNING
    monkeypatch.setattr(sqlite.storage, "_back_at", time.monotonic() - 3.1)  # three beats later
    assert sqlite.storage.settled()
    recover_stale(study, sqlite)
    assert study.get_trials()[0].state == optuna.trial.TrialState.FAIL


def test_bad_storage_retry_one_line_exit_2(tmp_path, capsys):
    rc = main(["search", QS, "--trials", "2", "--out", str(tmp_path), "--no-progress", "--storage-retry", "soon"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "--storage-retry: must be a duration" in err


# ----------------------------------------------------------------------------- slow
def _worker(url, out, trials, *extra):
    args = [sys.executable, "-m", "handsearch", "search", QS, "--trials", str(trials), "--seed", "5", "--top", "1",
            "--batch", "8", "--no-local", "--heartbeat", "1", "--storage", url, "--study", "night",
            "--out", str(out), "--no-progress", *extra]
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _wait_for(url, complete, workers, probe):
    """Until the study holds ``complete`` completed trials (the workers still running)."""
    st = open_storage(url, probe)
    try:
        deadline = time.time() + 120
        while time.time() < deadline:
            assert all(p.poll() is None for p in workers), "a worker ended before the fault"
            try:
                study = optuna.load_study(study_name="night", storage=st.storage)
            except KeyError:  # not created yet
                time.sleep(0.2)
                continue
            if len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))) >= complete:
                return
            time.sleep(0.1)
        raise AssertionError(f"the study never held {complete} completed trials")
    finally:
        st.close()


def _trials(url):
    storage = optuna.storages.RDBStorage(url)
    try:
        return optuna.load_study(study_name="night", storage=storage).get_trials()
    finally:
        storage.engine.dispose()


def _check_complete(trials, n, out: Path):
    """``n`` completed trials, nothing left running or queued, the ranked table one row per layout."""
    states = {s: [t for t in trials if t.state == s] for s in optuna.trial.TrialState}
    done = states[optuna.trial.TrialState.COMPLETE]
    assert len(done) == n, {s.name: len(v) for s, v in states.items()}
    assert not states[optuna.trial.TrialState.RUNNING] and not states[optuna.trial.TrialState.WAITING]
    assert all(t.values is not None and "key" in t.user_attrs for t in done)  # every told trial told in full
    df = pd.read_csv(out / "ranked.csv", keep_default_na=False)
    assert df["key"].is_unique and len(df) == len({t.user_attrs["key"] for t in done})
    return done


@pytest.mark.slow
def test_two_workers_outlast_a_server_restart(pg_server, tmp_path):
    out, n = tmp_path / "run", 96
    workers = [_worker(pg_server.url, out, n) for _ in range(2)]
    try:
        _wait_for(pg_server.url, 16, workers, tmp_path / "probe")
        pg_server.stop()  # sessions terminated: both workers lose their connections mid-run ...
        time.sleep(4)  # ... for longer than the grace period of their heartbeats (3 s)
        pg_server.start()
        errs = [p.communicate(timeout=180)[1] for p in workers]
    finally:
        for p in workers:
            p.kill()
    assert [p.returncode for p in workers] == [0, 0], errs
    for err in errs:  # one notice when the connection is lost, one when it is back, nothing else
        lines = [x for x in err.splitlines() if not x.startswith("wrote ")]  # the files written: said on stderr
        assert len(lines) >= 2 and UNREACHABLE.fullmatch(lines[0]) and BACK.fullmatch(lines[1]), err
        # on a loaded machine one worker may take the other's trials for stale before they beat
        # again (redone work, said in one line each): never a lost or double-counted trial
        assert all(FINISHED_ELSEWHERE.fullmatch(x) for x in lines[2:]), err
    trials = _trials(pg_server.url)
    done = _check_complete(trials, n, out)
    # no trial lost or scored twice by the outage: a failure is an ask over the study's cap, or
    # a trial taken for stale and retried (by a trial that names it)
    retried = {t.system_attrs["failed_trial"] for t in trials if "failed_trial" in t.system_attrs}
    assert all(t.user_attrs.get("over_cap") or t.number in retried or t.user_attrs.get(REDRAWN_ATTR)
               for t in trials if t.state == optuna.trial.TrialState.FAIL)
    assert len({t.system_attrs["hs:worker"] for t in done}) == 2


@pytest.mark.slow
def test_a_server_gone_past_storage_retry_stops_with_exit_3_then_the_same_command_resumes(pg_server, tmp_path):
    out, n = tmp_path / "run", 64
    workers = [_worker(pg_server.url, out, n, "--storage-retry", "5s") for _ in range(2)]
    try:
        _wait_for(pg_server.url, 16, workers, tmp_path / "probe")
        pg_server.stop()
        t0 = time.monotonic()
        errs = [p.communicate(timeout=60)[1] for p in workers]
        waited = time.monotonic() - t0
    finally:
        for p in workers:
            p.kill()
    assert [p.returncode for p in workers] == [3, 3], errs
    assert 5 <= waited < 20
    for err in errs:  # the notice of the outage, then the one-line error
        lines = [x for x in err.splitlines() if not x.startswith("wrote ")]  # the files written: said on stderr
        assert len(lines) == 2 and UNREACHABLE.fullmatch(lines[0]) and GAVE_UP.fullmatch(lines[1]), err
    pg_server.start()
    before = _trials(pg_server.url)
    assert all(t.values is not None for t in before if t.state == optuna.trial.TrialState.COMPLETE)
    left = {t.number for t in before if t.state == optuna.trial.TrialState.RUNNING}
    assert left and all(t.values is None for t in before if t.number in left)  # in flight, not half told
    again = _worker(pg_server.url, out, n, "--storage-retry", "5s")
    _, err = again.communicate(timeout=180)
    assert again.returncode == 0 and [x for x in err.splitlines() if not x.startswith("wrote ")] == [], err
    trials = _trials(pg_server.url)
    _check_complete(trials, n, out)
    by_number = {t.number: t for t in trials}
    assert all(by_number[k].state == optuna.trial.TrialState.FAIL for k in left)  # failed as stale ...
    retried = {t.system_attrs["failed_trial"] for t in trials
               if "failed_trial" in t.system_attrs and t.state == optuna.trial.TrialState.COMPLETE}
    redrawn = {t.number for t in trials if t.user_attrs.get(REDRAWN_ATTR)}
    assert retried | redrawn == left and not retried & redrawn  # ... and retried (or drawn afresh)


def test_optunas_own_notice_of_the_loss_is_dropped_in_a_retried_call_only(sqlite, monkeypatch):
    import logging

    seen = []
    handler = logging.Handler()
    handler.emit = lambda record: seen.append(record.getMessage())
    rdb_log = logging.getLogger("optuna.storages._rdb.storage")
    monkeypatch.setattr(rdb_log, "handlers", [handler])
    monkeypatch.setattr(rdb_log, "level", logging.WARNING)

    def falls_back():  # as optuna's RDB storage reads trials when the server went away
        try:
            _lost()
        except optuna.exceptions.StorageInternalError:
            rdb_log.warning("Caught an error from sqlalchemy: (psycopg2.OperationalError) server closed the "
                            "connection unexpectedly\n[SQL: SELECT ...]. Falling back to a slower alternative.")
        return []

    monkeypatch.setattr(sqlite.storage._inner, "get_all_studies", falls_back)
    assert sqlite.storage.get_all_studies() == [] and seen == []
    falls_back()  # not in a call of the search's storage: optuna's notice is shown
    assert len(seen) == 1
