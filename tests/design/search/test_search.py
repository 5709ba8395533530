"""handsearch search: parameters, cache, reproducibility, resume after SIGKILL, workers on the
journal and on a real PostgreSQL server, outputs rebuilt from the study, errors."""

import os
import shutil
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import optuna
import pandas as pd
import pytest

from handsearch.cli import main
from handsearch.design import layouts
from handsearch.design.search import objective_values, search
from handsearch.design.search._optuna.storage import (
    DRAWN_ATTR,
    REDRAWN_ATTR,
    mask_url,
    open_storage,
)
from handsearch.design.search.params import search_plan, suggest_layout
from handsearch.design.space import load_space, loads
from tests.paths import ROOT

QS = "search_spaces/quickstart.yaml"
ARGS = {"trials": 40, "seed": 3, "top": 1, "batch": 8}


def _study(out, name="quickstart"):
    st = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(Path(out) / "study.log")))
    return optuna.load_study(study_name=name, storage=st)


def _cli(args, capsys):
    rc = main(args)
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def _proc(args, **kw):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.Popen([sys.executable, "-m", "handsearch", "search", *args, "--no-progress"], cwd=ROOT,
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, **kw)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted run of quickstart (the table every other run must reproduce)."""
    out = tmp_path_factory.mktemp("ref")
    res = search(QS, out=out, report=False, **ARGS)
    return out, res


# ---------------------------------------------------------------------- parameters
def test_draws_cover_the_catalog_and_never_an_invalid_layout():
    sp = load_space(QS)
    plan = search_plan(sp)
    cat = plan.catalog
    every = {layouts.layout_key(cat, r) for r in layouts.iter_layouts(cat)}
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    seen = set()
    for _ in range(600):
        t = study.ask()
        seen.add(suggest_layout(t, plan).key)
        study.tell(t, 0.0)
    assert seen == every  # all 36 canonical layouts, nothing else


def test_two_finger_draws_are_canonical_catalog_layouts():
    plan = search_plan(load_space("search_spaces/two_finger.yaml"))
    cat = plan.catalog
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=1))
    import numpy as np

    for _ in range(300):
        t = study.ask()
        lay = suggest_layout(t, plan)
        study.tell(t, 0.0)
        row = np.array([lay.choices])
        assert layouts.canonical_mask(cat, row)[0]  # the orbit representative
        assert layouts.layout_key(cat, lay.choices) == lay.key


CONT = """
name: cont
fingers: 2
palm: {bases: {pattern: opposed, radius: 30}}
finger:
  topologies: [RR, UR]
  axes: [tangential, normal, parallel]
  length: {min: 30, max: 45}
  tilt: {min: -10, max: 10}
  contact: {type: point, radius: 15, height: {min: 55, max: 65}}
primitives: [twist, lift]
constraints: {max_actuators: 6}
top: 2
"""


def test_continuous_space_search_and_enumerate_refuses_it(tmp_path, capsys):
    f = tmp_path / "cont.yaml"
    f.write_text(CONT)
    rc, _, err = _cli(["enumerate", str(f), "--out", str(tmp_path / "e")], capsys)
    assert rc == 2 and err.count("\n") == 1 and "finger.length" in err and "handsearch search" in err
    res = search(f, trials=12, seed=0, out=tmp_path / "s", top=1, batch=6)
    assert len(res.table) == res.counts["distinct"] and res.counts["trials"] == 12
    key = res.table["key"].iloc[0]
    assert "/point/h" in key and "." in key.split("/")[1]  # continuous length and contact height in the key
    hand = tmp_path / "s" / "hands" / "rank-0001.yaml"
    rc, out, _ = _cli(["analyze", str(hand), "--json"], capsys)
    assert rc == 0 and '"object_dof"' in out
    assert (tmp_path / "s" / "pareto.png").stat().st_size > 0 and (tmp_path / "s" / "convergence.png").exists()


def test_stepped_length_is_enumerable_and_discrete_for_search():
    sp = loads(CONT.replace("{min: 30, max: 45}", "{min: 30, max: 45, step: 5}").replace(
        "  tilt: {min: -10, max: 10}\n", "").replace("height: {min: 55, max: 65}", "height: 60"))
    assert [int(x) for x in sp.finger_options[0].lengths] == [30, 35, 40, 45]
    plan = search_plan(sp)
    assert plan.catalog is not None  # discrete: keys are enumerate's canonical keys


# --------------------------------------------------------------- cache and results
def test_cache_counts_repeats_apart_and_rows_are_the_judges(reference):
    out, res = reference
    study = _study(out)
    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    keys = [t.user_attrs["key"] for t in done]
    assert len(done) == 40 and res.counts["distinct"] == len(set(keys)) == len(res.table)
    assert res.counts["repeats"] == 40 - len(set(keys)) > 0
    assert sum("row" in t.user_attrs for t in done) == len(set(keys))  # each layout scored once
    sp = load_space(QS)
    rows = {t.user_attrs["key"]: t.user_attrs["row"] for t in done if "row" in t.user_attrs}
    for t in done:  # a repeat is told the values of the layout's row
        assert t.values == objective_values(sp, rows[t.user_attrs["key"]])
    top = res.table.iloc[0]
    assert top["stage"] == "full" and top["motion"] and bool(top["pareto"]) and top["sampler"] in ("tpe", "local")
    assert list(res.table.columns[-3:]) == ["trial", "pareto", "sampler"]


def test_reproducible_across_runs_and_jobs(reference, tmp_path):
    out, _ = reference
    search(QS, out=tmp_path / "j2", report=False, jobs=2, **ARGS)
    assert (tmp_path / "j2" / "ranked.csv").read_bytes() == (out / "ranked.csv").read_bytes()


def test_report_rebuilds_from_the_study_alone(reference, tmp_path, capsys):
    out, _ = reference
    run = tmp_path / "run"
    run.mkdir()
    shutil.copy(out / "study.log", run / "study.log")
    rc, text, _ = _cli(["report", str(run)], capsys)
    assert rc == 0 and "rebuilt from the study" in text
    assert (run / "ranked.csv").read_bytes() == (out / "ranked.csv").read_bytes()
    assert (run / "report.html").exists() and (run / "hands" / "rank-0001.yaml").exists()


@pytest.mark.slow
@pytest.mark.parametrize("after", [0, 12])
def test_sigkill_and_resume_gives_the_uninterrupted_table(reference, tmp_path, after):
    ref, _ = reference
    out = tmp_path / "k"
    args = [QS, "--out", str(out), "--trials", "40", "--seed", "3", "--top", "1", "--batch", "8"]
    p = _proc(args)
    deadline = time.time() + 120
    while time.time() < deadline:  # kill it once some trials are done and a batch is in flight
        time.sleep(0.05)
        if (out / "study.log").exists():
            try:
                states = Counter(t.state for t in _study(out).trials) if p.poll() is None else None
            except KeyError:  # the journal exists, the study is not written yet
                continue
            if states and states[optuna.trial.TrialState.COMPLETE] >= after and states[optuna.trial.TrialState.RUNNING]:
                break
    assert p.poll() is None, "the run ended before it could be killed"
    p.send_signal(signal.SIGKILL)
    p.wait()
    running = [t for t in _study(out).trials if t.state == optuna.trial.TrialState.RUNNING]
    killed = [t.number for t in running]
    drawn = [t.number for t in running if t.user_attrs.get("hs:drawn")]
    # (the batch seen running may have been told just before the kill: then nothing is left
    # running and the resume below only continues the study)
    search(QS, out=out, report=False, **ARGS)
    trials = _study(out).trials
    done = [t for t in trials if t.state == optuna.trial.TrialState.COMPLETE]
    assert sorted(t.user_attrs["hs:slot"] for t in done) == list(range(40))  # every slot once
    assert sorted(t.number for t in trials if t.state == optuna.trial.TrialState.FAIL) == killed
    retried = [t.user_attrs.get("hs:retry_of") for t in done if "hs:retry_of" in t.user_attrs]
    assert sorted(retried) == drawn  # each fully drawn killed trial queued again once (others drawn anew)
    assert (out / "ranked.csv").read_bytes() == (ref / "ranked.csv").read_bytes()


@pytest.mark.slow
def test_two_workers_on_one_journal(tmp_path):
    out = tmp_path / "w"
    args = [QS, "--out", str(out), "--trials", "48", "--seed", "5", "--top", "1", "--batch", "8"]
    ps = [_proc(args), _proc(args)]
    for p in ps:
        assert p.wait(timeout=300) == 0, p.stderr.read().decode()
    trials = _study(out).trials
    done = [t for t in trials if t.state == optuna.trial.TrialState.COMPLETE]
    assert len(done) == 48
    assert {t.system_attrs["hs:worker"] for t in done}.__len__() == 2  # both worked on it
    assert all(t.user_attrs.get("over_cap") for t in trials if t.state == optuna.trial.TrialState.FAIL)
    df = pd.read_csv(out / "ranked.csv", keep_default_na=False)
    assert df["key"].is_unique and len(df) == len({t.user_attrs["key"] for t in done})


# ----------------------------------------------------------------------- PostgreSQL
# (the server: the ``postgres`` fixture of tests/design/search/conftest.py)
@pytest.mark.slow
def test_two_workers_on_postgres_and_a_killed_worker_is_retried(postgres, tmp_path):
    args = [QS, "--out", str(tmp_path / "pg"), "--trials", "40", "--seed", "7", "--top", "1", "--batch", "8",
            "--storage", postgres, "--study", "night1", "--heartbeat", "1"]
    # worker A is killed with trials in flight; B and C then finish the study
    a = _proc(args)
    deadline = time.time() + 120
    storage = study = None
    while time.time() < deadline and a.poll() is None:
        time.sleep(0.3)
        try:
            # worker A may be creating the tables right now: open_storage waits that out
            storage = storage or open_storage(postgres, tmp_path / "probe").storage
            study = optuna.load_study(study_name="night1", storage=storage)
        except KeyError:  # the study is not created yet
            continue
        # killed once a trial in flight holds its heartbeat and worker name (one asked a few
        # milliseconds ago has neither yet: its slot is drawn afresh, not retried)
        if any(t.state == optuna.trial.TrialState.RUNNING and "hs:worker" in t.system_attrs for t in study.trials):
            break
    a.send_signal(signal.SIGKILL)
    a.wait()
    assert study is not None, "worker A never created the study"
    killed = {t.number for t in study.trials if t.state == optuna.trial.TrialState.RUNNING}
    drawn = {t.number for t in study.trials
             if t.state == optuna.trial.TrialState.RUNNING and t.user_attrs.get(DRAWN_ATTR)}
    assert killed
    ps = [_proc(args), _proc(args)]
    for p in ps:
        assert p.wait(timeout=300) == 0, p.stderr.read().decode()
    trials = optuna.load_study(study_name="night1", storage=postgres).trials
    table = "\n".join(f"{t.number} {t.state.name} slot={t.user_attrs.get('hs:slot')} "
                      f"retry_of={t.system_attrs.get('failed_trial', t.user_attrs.get('hs:retry_of'))} "
                      f"over_cap={t.user_attrs.get('over_cap')} key={t.user_attrs.get('key')}" for t in trials)
    done = [t for t in trials if t.state == optuna.trial.TrialState.COMPLETE]
    assert len(done) == 40, table
    failed = {t.number for t in trials if t.state == optuna.trial.TrialState.FAIL and not t.user_attrs.get("over_cap")}
    assert failed == killed, table  # the stale trials, failed by the heartbeat check ...
    retried = {t.system_attrs.get("failed_trial") for t in done} - {None}
    redrawn = {t.number for t in trials if t.user_attrs.get(REDRAWN_ATTR)}
    # ... and retried, each to completion; one killed before it held a heartbeat and a
    # worker (a few milliseconds after it was asked) has its slot drawn afresh instead
    assert retried and drawn <= retried and retried | redrawn == killed and not retried & redrawn, table
    assert len({t.system_attrs["hs:worker"] for t in done}) >= 2
    text = (tmp_path / "pg" / "manifest.json").read_text()
    assert "hs@" not in text and mask_url(postgres) in text  # the storage URL is recorded, masked


# --------------------------------------------------------------------------- errors
BAD = [
    (["--storage", "foo://u:p@host/db"], "unknown scheme"),
    (["--storage", "postgresql+psycopg2://u:secret@127.0.0.1:1/db"], "cannot open the study storage"),
    (["--storage", "somewhere.txt"], "journal file ending .log"),
    (["--sampler", "cmaes"], "unknown sampler"),
    (["--timeout", "soon"], "--timeout"),
]


@pytest.mark.parametrize("extra,text", BAD)
def test_bad_options_one_line_exit_2(extra, text, tmp_path, capsys):
    rc, _, err = _cli(["search", QS, "--trials", "2", "--out", str(tmp_path), "--no-progress", *extra], capsys)
    assert rc == 2 and err.count("\n") == 1 and text in err and "secret" not in err


@pytest.mark.parametrize("edit,key", [
    (("constraints: {max_actuators: 6}", "objectives: [-primitives_met, foo]"), "objectives[1]"),
    (("primitives: [twist, lift]", "primitives: [twist, nosuch]"), "primitives[1]"),
    (("{min: 30, max: 45}", "{min: 45, max: 30}"), "finger.length"),
])
def test_bad_space_one_line_exit_2(edit, key, tmp_path, capsys):
    f = tmp_path / "bad.yaml"
    f.write_text(CONT.replace(*edit))
    rc, _, err = _cli(["search", str(f), "--trials", "2", "--out", str(tmp_path / "o"), "--no-progress"], capsys)
    assert rc == 2 and err.count("\n") == 1 and f"{f}: {key}:" in err


def test_another_seed_does_not_continue_a_study(reference, tmp_path, capsys):
    out, _ = reference
    run = tmp_path / "run"
    run.mkdir()
    shutil.copy(out / "study.log", run / "study.log")
    rc, _, err = _cli(["search", QS, "--trials", "48", "--seed", "4", "--top", "1", "--batch", "8",
                       "--out", str(run), "--no-progress"], capsys)
    assert rc == 2 and "seed 3 (now 4)" in err and err.count("\n") == 1
    assert len(_study(run).trials) == 40  # nothing lost, nothing added


@pytest.mark.slow
def test_a_search_that_saw_every_layout_ranks_its_top_as_enumerate_does(tmp_path):
    from handsearch.design.exhaustive import enumerate_space

    top = 3
    enum = enumerate_space(QS, tmp_path / "e", top=top, progress=False, report=False).table
    res = search(QS, trials=480, seed=0, sampler="random", out=tmp_path / "s", top=top, report=False)
    assert set(enum.head(top)["key"]) <= set(res.table["key"])  # the search drew enumerate's top
    cols = ["key", "object_dof", "uncontrollable_dof", "n_actuators", "primitives_met", "primitives", "motion"]
    # same judge, same meets, same places; within an exact tie enumerate lists by key, a search by trial
    assert enum.head(top)["place"].tolist() == res.table.head(top)["place"].tolist()
    a = enum.head(top)[cols + ["place"]].sort_values(["place", "key"]).reset_index(drop=True)
    b = res.table.head(top)[cols + ["place"]].sort_values(["place", "key"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b)
    tied = res.table.head(top)
    for _, grp in tied.groupby("place"):
        assert grp["trial"].is_monotonic_increasing


@pytest.mark.parametrize("edit,key,rule", [
    (("  tilt: {min: -10, max: 10}\n", "  tilt: 5\n"), "finger.tilt", "range of degrees"),
    (("{min: 30, max: 45}", "{min: 30, max: 45, num: 2, step: 5}"), "finger.length", "num or step"),
    (("{min: 30, max: 45}", "{min: 30, max: 70}"), "finger.length", "below the contact height"),
    (("radius: 30}}", "radius: {min: 20, max: 30, num: 3}}}"), "palm.bases.radius", "not num"),
    (("pattern: opposed, radius: 30", "pattern: opposed, radius: 30, offset: {min: 0, max: 10}"),
     "palm.bases.offset", "circle"),
])
def test_bad_search_parameters(edit, key, rule):
    from handsearch.errors import SpecError

    with pytest.raises(SpecError, match=rule) as e:
        loads(CONT.replace(*edit), "c.yaml", search=True)
    assert e.value.key == key


def test_objectives_parse_and_drive_the_directions(tmp_path):
    sp = loads(CONT + "objectives: [-primitives_met, n_actuators]\n", search=True)
    assert [str(k) for k in sp.objectives] == ["-primitives_met", "n_actuators"]
    row = {"primitives_met": 2, "n_actuators": 5}
    assert objective_values(sp, row) == [2.0, 5.0]
    sp1 = loads(CONT, search=True)  # default: one score from rank_by, best rank = best score
    a = dict.fromkeys(["primitives_met", "controllable_dof", "uncontrollable_dof", "n_actuators", "n_joints",
                       "dexterity"], 0)
    b = dict(a, primitives_met=1, n_actuators=30)
    assert objective_values(sp1, b)[0] > objective_values(sp1, a)[0]
