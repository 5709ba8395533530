"""Faults of a night's run: a chunk whose batched screen raises (enumerate's chunks, the search's
parts), and a disk that fills while the checkpoint or the outputs are written."""

from __future__ import annotations

import errno
import json
import logging
import os
from pathlib import Path

import optuna
import pandas as pd
import pytest

from handsearch.cli import main
from handsearch.design import exhaustive as ec
from handsearch.design import layouts, ranking, workers
from handsearch.design.exhaustive import _tasks
from handsearch.design.screen import screen
from handsearch.design.search._evaluate import screen_layouts
from handsearch.design.search.params import search_plan, suggest_layout
from handsearch.design.space import load_space

QS = "search_spaces/quickstart.yaml"
ARGV = ["enumerate", QS, "--top", "1", "--chunk-size", "8", "--no-progress"]


@pytest.fixture(scope="module")
def clean(tmp_path_factory) -> Path:
    """An uninterrupted run without faults (the table every other run is compared with)."""
    out = tmp_path_factory.mktemp("clean")
    assert main([*ARGV, "--out", str(out)]) == 0
    return out


def _table(out: Path) -> pd.DataFrame:
    return pd.read_csv(out / "ranked.csv", keep_default_na=False)


# ----------------------------------------------------------------- a failing chunk
def test_a_failing_chunk_is_screened_row_by_row_and_its_bad_row_is_failed(clean, tmp_path, monkeypatch, capsys):
    ref = _table(clean)
    bad = ref["key"].iloc[10]  # in chunk 1 of 8 (of 7 distinct layouts)
    monkeypatch.setenv(workers.FAULT_ENV, bad)
    out = tmp_path / "f"
    capsys.readouterr()
    assert main([*ARGV, "--out", str(out), "--jobs", "2"]) == 0  # the workers read the hook too
    said = capsys.readouterr().out
    assert "1 layout(s) failed (1 in the screen; see manifest.json)" in said
    got = _table(out)
    assert list(got.columns) == list(ref.columns) and sorted(got["key"]) == sorted(ref["key"])  # complete
    row = got.set_index("key").loc[bad]
    assert (row["stage"], row["motion_verdict"], row["converged"], row["verified"]) == ("failed", "failed", False,
                                                                                        False)
    assert row["rank"] == len(got)  # last: its figures are the worse end of every order (no constraints here)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["failed"] == [{"key": bad, "failure": f"screen: RuntimeError: injected fault: "
                                   f"{workers.FAULT_ENV} names layout {bad}"}]
    assert (manifest["counts"]["failed"], manifest["counts"]["screen_failed"]) == (1, 1)
    # the chunk's other rows, screened one by one, keep their figures here (and their order)
    same = [c for c in ref.columns if c not in ("rank", "place", "tie_note")]
    assert got[got["key"] != bad][same].reset_index(drop=True).equals(ref[ref["key"] != bad][same]
                                                                     .reset_index(drop=True))
    # the checkpoint keeps the failure: a resume gives the same table and manifest list
    before = (out / "ranked.csv").read_bytes()
    assert main([*ARGV, "--out", str(out)]) == 0
    assert (out / "ranked.csv").read_bytes() == before
    assert json.loads((out / "manifest.json").read_text())["failed"] == manifest["failed"]


def test_a_fault_of_the_batch_alone_loses_no_row(clean, tmp_path, monkeypatch, caplog):
    bad = _table(clean)["key"].iloc[10]
    monkeypatch.setenv(workers.FAULT_ENV, "batch:" + bad)
    with caplog.at_level(logging.WARNING):
        run = ec.enumerate_space(QS, tmp_path, top=1, chunk_size=8, report=False)
    assert "chunk 1: the batched screen of 7 layouts failed" in caplog.text
    assert run.counts["failed"] == run.counts["screen_failed"] == 0
    assert (tmp_path / "ranked.csv").read_bytes() == (clean / "ranked.csv").read_bytes()


def test_the_hook_unset_costs_one_lookup(monkeypatch):
    monkeypatch.delenv(workers.FAULT_ENV, raising=False)
    workers.fault_hook(["a"], True)  # no raise, nothing built
    monkeypatch.setenv(workers.FAULT_ENV, "a")
    with pytest.raises(RuntimeError, match="injected fault"):
        workers.fault_hook(pd.Series(["b", "a"]), False)


def test_a_failing_search_part_fails_only_its_bad_row(monkeypatch):
    sp = load_space(QS)
    plan = search_plan(sp)
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=4))
    new = {}
    while len(new) < 12:
        t = study.ask()
        lay = suggest_layout(t, plan)
        new.setdefault(lay.key, lay)
        study.tell(t, 0.0)
    with workers.Pool(1, sp, None) as pool:
        ref = screen_layouts(new, pool, 3)
        bad = sorted(new)[5]
        monkeypatch.setenv(workers.FAULT_ENV, "batch:" + bad)
        assert screen_layouts(new, pool, 3) == ref  # rows alone get the batch's figures: per-row seeds
        monkeypatch.setenv(workers.FAULT_ENV, bad)
        got = screen_layouts(new, pool, 3)
    assert {k: r for k, r in got.items() if k != bad} == {k: r for k, r in ref.items() if k != bad}
    row = got[bad]
    assert (row["stage"], row["motion_verdict"]) == ("failed", "failed")
    assert row["failure"].startswith("screen: RuntimeError: injected fault")
    ranked = ranking.rank(pd.DataFrame(list(got.values())), sp.rank_by, sp.constraints)
    assert ranked["key"].iloc[-1] == bad


def test_a_failed_row_has_the_table_columns_and_the_worst_figures():
    sp = load_space("search_spaces/two_finger.yaml")  # max_actuators: 5 (a known column), rank_by five figures
    cat = layouts.catalog(sp)
    L = layouts.chunk_layouts(cat, layouts.chunks(cat, 64)[0])[:3]
    real = ranking.screen_table(cat, L, screen(cat, L))
    df = workers.failed_rows(cat, L)
    assert list(df.columns) == list(real.columns) and (df.dtypes == real.dtypes).all()
    assert df[["key", "n_joints", "n_actuators", "choices"]].equals(real[["key", "n_joints", "n_actuators", "choices"]])
    assert (df["stage"] == "failed").all() and (df["primitives_met"] == -1).all()
    assert (df["uncontrollable_dof"] == 999).all() and (df["controllable_dof"] == -1).all()
    assert (df["dexterity"] == -1.0).all() and not df["converged"].any()


# ----------------------------------------------------------------- a full disk
def _no_temporaries(out: Path) -> None:
    assert not list(out.rglob("*.tmp")), "a temporary file was left"
    for p in out.rglob("*.parquet"):  # every file under its final name is whole
        pd.read_parquet(p)


@pytest.mark.parametrize("how", ["wrapped", "raw"])
def test_a_disk_full_mid_checkpoint_stops_with_one_line_and_resumes(clean, tmp_path, monkeypatch, capsys, how):
    """The disk fills at the fourth chunk: one line, exit 2, the chunks before it intact, none
    half written; freed, the same command resumes to the uninterrupted table.  ``wrapped``: the
    write dies inside the atomic writer (its OutputError); ``raw``: a bare ENOSPC OSError
    reaches the command's guard."""
    out = tmp_path / "o"
    real_parquet, real_atomic = pd.DataFrame.to_parquet, _tasks.atomic_parquet

    def full_disk(self, path, *a, **k):  # a write that dies half way
        if Path(path).name.startswith("chunk-000003.parquet."):
            Path(path).write_bytes(b"PAR1 half")
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_parquet(self, path, *a, **k)

    def raw(df, path):
        if Path(path).name == "chunk-000003.parquet":
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real_atomic(df, path)

    if how == "wrapped":
        monkeypatch.setattr(pd.DataFrame, "to_parquet", full_disk)
    else:
        monkeypatch.setattr(_tasks, "atomic_parquet", raw)
    capsys.readouterr()
    assert main([*ARGV, "--out", str(out)]) == 2
    err = capsys.readouterr().err.splitlines()
    chunk = out / "checkpoint" / "chunk-000003.parquet"
    assert err == [f"handsearch: error: {chunk}: " + ("cannot write: " if how == "wrapped" else "")
                   + "no space left on device; free some space and run the same command again: it resumes"]
    assert sorted(p.name for p in (out / "checkpoint").glob("chunk-*")) == [f"chunk-{i:06d}.parquet" for i in range(3)]
    _no_temporaries(out)
    assert not (out / "ranked.csv").exists()
    monkeypatch.setattr(pd.DataFrame, "to_parquet", real_parquet)
    monkeypatch.setattr(_tasks, "atomic_parquet", real_atomic)
    assert main([*ARGV, "--out", str(out)]) == 0
    assert (out / "ranked.csv").read_bytes() == (clean / "ranked.csv").read_bytes()


@pytest.mark.parametrize("name", ["ranked.parquet", "manifest.json"])
def test_a_disk_full_in_the_outputs_stops_with_one_line_and_resumes(clean, tmp_path, monkeypatch, capsys, name):
    out = tmp_path / "o"
    real_parquet, real_text = pd.DataFrame.to_parquet, Path.write_text

    def parquet(self, path, *a, **k):
        if Path(path).name.startswith(name + "."):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_parquet(self, path, *a, **k)

    def text(self, data, *a, **k):
        if self.name.startswith(name + "."):
            real_text(self, data[:10], *a, **k)
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_text(self, data, *a, **k)

    monkeypatch.setattr(pd.DataFrame, "to_parquet", parquet)
    monkeypatch.setattr(Path, "write_text", text)
    capsys.readouterr()
    assert main([*ARGV, "--out", str(out)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and f"{out / name}: cannot write: no space left on device" in err[0], err
    assert not (out / name).exists()
    _no_temporaries(out)
    monkeypatch.setattr(pd.DataFrame, "to_parquet", real_parquet)
    monkeypatch.setattr(Path, "write_text", real_text)
    assert main([*ARGV, "--out", str(out)]) == 0
    assert (out / "ranked.csv").read_bytes() == (clean / "ranked.csv").read_bytes()
    got, ref = (json.loads((d / "manifest.json").read_text())["counts"] for d in (out, clean))
    assert {k: v for k, v in got.items() if not k.endswith("_now")} == {k: v for k, v in ref.items()
                                                                         if not k.endswith("_now")}


def test_a_killed_writers_temporaries_are_swept_on_resume(tmp_path):
    ck = tmp_path / "checkpoint"
    meta = {"space": "x", "seed": 0}
    _tasks.prepare_checkpoint(ck, meta)
    (ck / "judge").mkdir()
    dead = [ck / "chunk-000009.parquet.999999999-0badf00d.tmp", ck / "judge" / "k.json.999999999-00.tmp"]  # no such pid
    live = ck / f"chunk-000009.parquet.{os.getpid()}-0badf00d.tmp"  # a writer still at work
    for p in [*dead, live]:
        p.write_bytes(b"half")
    _tasks.prepare_checkpoint(ck, meta)  # the same run: resumed
    assert not any(p.exists() for p in dead) and live.exists()
