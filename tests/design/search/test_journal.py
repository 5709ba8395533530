"""Our journal backend reads and appends optuna's journal files and the other way round; its
op codes are optuna's; it syncs a tell, not a parameter; a torn last record is not read."""

import json
import os

import optuna
import pytest

from handsearch.design.search._optuna import journal as journal_module
from handsearch.design.search._optuna.journal import SYNCED, JournalFile, Op
from handsearch.design.search._optuna.storage import open_storage
from handsearch.errors import HandsearchError
from tests.paths import ROOT

optuna.logging.set_verbosity(optuna.logging.WARNING)


def _optuna_backend(path):
    return optuna.storages.journal.JournalFileBackend(str(path))


def _fill(backend, name="s", trials=4):
    """A study like a search's: two objectives, a constraint, user attributes, a failed trial."""
    study = optuna.create_study(study_name=name, storage=optuna.storages.JournalStorage(backend),
                                directions=["maximize", "minimize"], load_if_exists=True)
    study.set_user_attr("handsearch", {"seed": 1, "top": 2})
    for i in range(trials):
        t = study.ask()
        x = t.suggest_float("x", 0, 1)
        c = t.suggest_categorical("chain", ["RR", "URR"])
        t.set_user_attr("hs:slot", i)
        t.set_user_attr("row", {"key": f"{c}-{x:.3f}", "n": i})
        t.set_constraint("odd", float(i % 2) - 0.5)
        if i == 2:
            study.tell(t, state=optuna.trial.TrialState.FAIL)
        else:
            study.tell(t, [x, len(c)])
    return study


def _summary(backend, name="s"):
    study = optuna.load_study(study_name=name, storage=optuna.storages.JournalStorage(backend))
    return study.user_attrs, [(t.number, t.state, t.params, t.values, t.user_attrs, t.constraints)
                              for t in study.trials]


def test_op_codes_mirror_optunas():
    from optuna.storages.journal._storage import JournalOperation  # the private original, here only

    assert [(o.name, o.value) for o in Op] == [(o.name, o.value) for o in JournalOperation]


def test_a_journal_optuna_wrote_is_read_and_appended_and_the_other_way_round(tmp_path):
    theirs, ours = tmp_path / "theirs.log", tmp_path / "ours.log"
    _fill(_optuna_backend(theirs))
    _fill(JournalFile(ours))
    for path in (theirs, ours):
        assert list(JournalFile(path).read_logs(0)) == list(_optuna_backend(path).read_logs(0))
        assert _summary(JournalFile(path)) == _summary(_optuna_backend(path))
    # each appends to the other's file, and both read the result alike
    _fill(JournalFile(theirs), trials=2)
    _fill(_optuna_backend(ours), trials=2)
    for path in (theirs, ours):
        attrs, trials = _summary(JournalFile(path))
        assert len(trials) == 6 and (attrs, trials) == _summary(_optuna_backend(path))
        assert list(JournalFile(path).read_logs(0)) == list(_optuna_backend(path).read_logs(0))


def test_the_records_are_written_as_optuna_writes_them(tmp_path):
    records = [{"op_code": Op.CREATE_STUDY, "worker_id": "w", "study_name": "é", "directions": [1]},
               {"op_code": Op.SET_TRIAL_PARAM, "worker_id": "w", "trial_id": 0, "value": 0.5}]
    JournalFile(tmp_path / "ours.log").append_logs(records)
    _optuna_backend(tmp_path / "theirs.log").append_logs(records)
    assert (tmp_path / "ours.log").read_bytes() == (tmp_path / "theirs.log").read_bytes()


def test_reading_from_a_log_number_and_again_after_appends(tmp_path):
    backend = JournalFile(tmp_path / "study.log")
    records = [{"op_code": int(Op.SET_TRIAL_USER_ATTR), "i": i} for i in range(10)]
    backend.append_logs(records[:6])
    assert list(backend.read_logs(0)) == records[:6]
    backend.append_logs(records[6:])
    assert list(backend.read_logs(6)) == records[6:]
    assert list(backend.read_logs(3)) == records[3:]  # backwards: read again from the start
    assert list(backend.read_logs(10)) == []


def test_a_tell_is_synced_a_parameter_is_not(tmp_path, monkeypatch):
    synced = []
    real = os.fsync
    monkeypatch.setattr(journal_module.os, "fsync", lambda fd: (synced.append(fd), real(fd)))
    backend = JournalFile(tmp_path / "study.log")
    assert synced  # the new file, and its folder
    study = optuna.create_study(storage=optuna.storages.JournalStorage(backend))
    synced.clear()
    t = study.ask()
    t.suggest_float("x", 0, 1)
    t.set_user_attr("row", {"a": 1})
    assert synced == []  # a running trial's records: written and flushed, not synced
    study.tell(t, 1.0)
    assert len(synced) == 1
    assert {Op.SET_TRIAL_STATE_VALUES, Op.CREATE_STUDY} <= SYNCED and Op.SET_TRIAL_PARAM not in SYNCED


def test_the_lock_file_is_the_documented_one(tmp_path):
    st = open_storage(None, tmp_path)
    try:
        optuna.create_study(study_name="s", storage=st.storage)
        assert (tmp_path / "study.log").stat().st_size > 0
        assert (tmp_path / "study.log.flock").exists()
        assert "`study.log.flock`" in (ROOT / "results" / "README.md").read_text()
    finally:
        st.close()


def test_a_torn_last_record_is_not_read_until_complete(tmp_path):
    path = tmp_path / "study.log"
    backend = JournalFile(path)
    backend.append_logs([{"op_code": 8, "i": 0}, {"op_code": 8, "i": 1}])
    line = json.dumps({"op_code": 8, "i": 2}, separators=(",", ":")).encode()
    with open(path, "ab") as f:
        f.write(line[:7])  # a writer is appending it, or died doing so
    for reader in (backend, JournalFile(path), _optuna_backend(path)):
        assert [r["i"] for r in reader.read_logs(0)] == [0, 1]
    with open(path, "ab") as f:
        f.write(line[7:] + b"\n")
    assert [r["i"] for r in backend.read_logs(2)] == [2]
    assert [r["i"] for r in JournalFile(path).read_logs(0)] == [0, 1, 2]


def test_a_broken_record_before_the_end_is_an_error_naming_the_file(tmp_path):
    path = tmp_path / "study.log"
    path.write_bytes(b'{"op_code":8}\n{"op_code":8,"i\n{"op_code":8}\n')
    with pytest.raises(HandsearchError, match=r"study\.log: line 2 \(byte 14\) is not a journal record"):
        list(JournalFile(path).read_logs(0))
