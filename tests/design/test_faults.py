"""Faults during a run: failing or hanging layouts, unwritable output, a full disk, SIGKILL."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from handsearch.cli import main
from handsearch.design import exhaustive as pipeline
from handsearch.design import judge
from handsearch.design.exhaustive import _refine
from tests.paths import ROOT

SPACE = "search_spaces/quickstart.yaml"


def test_a_failing_or_hanging_layout_does_not_stop_the_run(tmp_path, monkeypatch):
    real = judge.judge_scores
    bad: dict[str, str] = {}

    def flaky(cat, row, seed=0):
        key = row["key"]
        if not bad:
            bad[key] = "raise"
        elif len(bad) == 1 and key not in bad:
            bad[key] = "hang"
        if bad.get(key) == "raise":
            raise RuntimeError("boom")
        if bad.get(key) == "hang":
            time.sleep(60)
        return real(cat, row, seed=seed)

    def judge_only(cat, row, seed=0, analyse=True, judged=None, fig=None):
        return dict(judged)  # the full stage repeats the judge's result: well inside the limit

    monkeypatch.setattr(_refine, "judge_scores", flaky)
    monkeypatch.setattr(_refine, "full_scores", judge_only)
    t0 = time.perf_counter()
    run = pipeline.enumerate_space(SPACE, out=tmp_path, top=2, limit=6, progress=False, report=False,
                                   layout_timeout=2)
    assert time.perf_counter() - t0 < 50, "the hanging layout was not cut off"
    assert run.counts["failed"] == 2
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    reasons = {d["key"]: d["failure"] for d in manifest["failed"]}
    assert set(reasons) == set(bad)
    raised = next(k for k, v in bad.items() if v == "raise")
    hung = next(k for k, v in bad.items() if v == "hang")
    assert reasons[raised] == "RuntimeError: boom"
    assert reasons[hung].startswith("LayoutTimeout: ran past the per-layout time limit of 2 s")
    stages = dict(zip(run.table["key"], run.table["stage"]))
    assert stages[raised] == stages[hung] == "failed"
    assert (run.table["stage"] != "failed").sum() == len(run.table) - 2


def test_unwritable_results_folder_is_one_line(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    out = blocker / "results"
    assert main(["enumerate", SPACE, "--out", str(out), "--limit", "2", "--no-progress"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"handsearch: error: {out}: cannot create the folder: ")


def test_a_full_disk_keeps_the_checkpoints(tmp_path, capsys, monkeypatch):
    """The disk fills while the tables are written: one clear line, exit 2, every checkpoint
    intact and readable, no half-written file under a final name; a re-run then completes."""
    real = Path.write_text

    def full(self, *a, **k):
        if self.name.startswith("ranked.csv.") and self.name.endswith(".tmp"):
            real(self, "partial", encoding="utf-8")  # a write that dies half way
            raise OSError(28, "No space left on device")
        return real(self, *a, **k)

    monkeypatch.setattr(Path, "write_text", full)
    argv = ["enumerate", SPACE, "--out", str(tmp_path), "--limit", "4", "--top", "1", "--no-progress",
            "--chunk-size", "2"]
    assert main(argv) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "ranked.csv: cannot write: no space left on device" in err[0], err
    ck = tmp_path / "checkpoint"
    chunks = sorted(ck.glob("chunk-*.parquet"))
    assert len(chunks) == 2 and all(len(pd.read_parquet(c)) for c in chunks)
    assert json.loads((ck / "meta.json").read_text())["chunk_size"] == 2
    assert not (tmp_path / "ranked.csv").exists() and not list(tmp_path.rglob("*.tmp"))
    monkeypatch.setattr(Path, "write_text", real)
    assert main(argv) == 0
    assert len(pd.read_csv(tmp_path / "ranked.csv")) > 0


def _complete_files_only(out: Path) -> None:
    """Every file under its final name is whole (parquet and JSON parse)."""
    for p in out.rglob("*"):
        if p.suffix == ".parquet":
            pd.read_parquet(p)
        elif p.suffix == ".json":
            json.loads(p.read_text())


@pytest.mark.slow
def test_sigkill_at_several_moments_then_rerun_gives_the_same_tables(tmp_path):
    argv = [sys.executable, "-m", "handsearch", "enumerate", SPACE, "--limit", "16", "--top", "3",
            "--no-progress", "--chunk-size", "4", "--seed", "1"]
    env = dict(os.environ, PYTHONPATH=str(ROOT))

    def run(out, kill_after=None):
        p = subprocess.Popen([*argv, "--out", str(out)], cwd=ROOT, env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if kill_after is None:
            assert p.wait(timeout=600) == 0
            return None
        time.sleep(kill_after)
        os.kill(p.pid, signal.SIGKILL)
        return p.wait(timeout=60)

    t0 = time.perf_counter()
    run(tmp_path / "clean")
    duration = time.perf_counter() - t0
    killed = tmp_path / "killed"
    codes = [run(killed, kill_after=f * duration) for f in (0.3, 0.55, 0.8)]
    assert any(c == -signal.SIGKILL for c in codes), "no run was actually killed"
    _complete_files_only(killed)
    run(killed)
    clean, again = tmp_path / "clean", killed
    assert (again / "ranked.csv").read_bytes() == (clean / "ranked.csv").read_bytes()
    for h in sorted((clean / "hands").glob("*.yaml")):  # the same but for the folder its header names
        assert (again / "hands" / h.name).read_text() == h.read_text().replace(str(clean), str(again))


def test_two_writers_of_one_file_do_not_collide(tmp_path):
    """Each writer renames its own temporary file: two processes writing the same output at
    once (workers of one shared study) both succeed, and the file is one of theirs, whole."""
    import multiprocessing as mp

    target = tmp_path / "ranked.csv"
    ctx = mp.get_context("fork")
    procs = [ctx.Process(target=_write_many, args=(target, c)) for c in "ab"]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
    assert [p.exitcode for p in procs] == [0, 0]
    assert target.read_text() in ("a" * 100_000, "b" * 100_000)
    assert not list(tmp_path.glob("*.tmp"))


def _write_many(target, c):
    from handsearch.core.files import atomic_write

    for _ in range(200):
        atomic_write(target, c * 100_000)
