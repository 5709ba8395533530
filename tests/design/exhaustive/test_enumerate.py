"""End-to-end enumerate: counts, dedupe soundness, primitives, resume, --jobs, errors."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from handsearch.cli import enumerate as enumerate_cli
from handsearch.design import exhaustive as ec
from handsearch.design import layouts, screen
from handsearch.design.exhaustive import _tasks
from handsearch.design.space import PrimitiveSpec, load_space
from handsearch.design.space import primitives as prim
from handsearch.engine import numeric
from handsearch.model.handfile import load_hand

QS = "search_spaces/quickstart.yaml"


def _run(out, **kw):
    kw.setdefault("progress", False)
    kw.setdefault("report", False)
    return ec.enumerate_space(QS, out, **kw)


def test_quickstart_counts_by_hand(tmp_path):
    # per finger: RR over [t, n, p]: 3 x 3 = 9 raw, first joint t or n, second t, n or p
    # (p = the first): 4 designs; UR: 27 raw, U axes (t,n), (n,t) and R t, n, p: 2 x 3 -> 4
    # designs after merging p.  8 designs per base: 2 x 36^2 = 2592 raw, 8 x 8 = 64
    # candidates; rot180 swaps bases and designs (t, n are symmetric): 8 + C(8, 2) = 36.
    r = _run(tmp_path, top=0)
    assert (r.counts["raw"], r.counts["candidates"], r.counts["screened"]) == (2592, 64, 36)
    df = pd.read_csv(tmp_path / "ranked.csv", keep_default_na=False)
    assert len(df) == 36 and list(df["rank"]) == list(range(1, 37))
    assert {"rank", "key", "object_dof", "controllable_dof", "uncontrollable_dof", "idle_dof", "n_joints",
            "n_actuators", "primitives_met", "reference_singular", "dexterity", "motion",
            "motion_verdict"} <= set(df.columns)
    assert pd.read_parquet(tmp_path / "ranked.parquet").shape == df.shape


def test_dedupe_merges_only_equal_scores():
    """Every member of an orbit (the layouts merged into one row) scores like its representative."""
    cat = layouts.catalog(load_space("search_spaces/two_finger.yaml"))
    L = layouts.chunk_layouts(cat, layouts.chunks(cat, 1500)[9])
    L = L[layouts.canonical_mask(cat, L)][::5]
    r0 = screen.screen(cat, L, seed=0)
    cols = ["object_dof", "uncontrollable_dof", "idle_dof", "reference_singular", "n_joints"]
    checked = 0
    for g in cat.symmetries[1:]:
        img = g.choice_map[L]
        ok = (img >= 0).all(1)
        img = np.sort(img[ok], 1)
        assert (layouts.canonical_form(cat, img) == L[ok]).all()  # merged into the representative
        r1 = screen.screen(cat, img, seed=1)
        for c in cols:
            assert (getattr(r0, c)[ok] == getattr(r1, c)).all(), (g.name, c)
        assert (r0.primitives[ok] == r1.primitives).all(), g.name
        assert np.allclose(r0.dexterity[ok], r1.dexterity, rtol=1e-9, atol=1e-12)
        checked += int(ok.sum())
    assert checked > 100


def test_primitives_on_paper_hands():
    expect = {
        "2F-2RR": {"lift": True, "slide_x": True, "pitch": True, "roll": False, "writing": False, "twist": False},
        "3F-3RR": {"lift": True, "roll": True, "twist": False, "writing": False},
    }
    for name, exp in expect.items():
        hand = load_hand(f"search_spaces/hands/{name}.yaml")
        fig = numeric.figures(hand)
        got = {n: prim.meets(hand, PrimitiveSpec(n, prim.LIBRARY[n].motion), fig=fig).met for n in exp}
        assert got == exp, name
    # 2F-2RR: roll is in the motion set (finite) but it is the uncontrollable rotation
    hand = load_hand("search_spaces/hands/2F-2RR.yaml")
    r = prim.meets(hand, PrimitiveSpec("roll", "R(O,x)"))
    assert (r.contained, r.uncontrollable_overlap, r.met) == ("finite", 1, False)


def test_screen_primitives_agree_on_paper_space(tmp_path):
    r = ec.enumerate_space("search_spaces/paper_2F-2RR.yaml", tmp_path, top=1, progress=False, report=False)
    row = r.table.iloc[0]
    assert row["stage"] == "full" and row["object_dof"] == 4 and row["uncontrollable_dof"] == 1
    assert set(row["primitives"].split(";")) == {"lift", "slide_x", "pitch"}
    assert (tmp_path / "hands" / "rank-0001.yaml").exists()
    load_hand(tmp_path / "hands" / "rank-0001.yaml")


class _Killed(Exception):
    pass


def test_resume_after_kill_gives_same_table(tmp_path, monkeypatch):
    full = tmp_path / "full"
    _run(full, top=1, chunk_size=4)
    calls = {"n": 0}
    real = _tasks.screen_task

    def dying(task):
        calls["n"] += 1
        if calls["n"] > 5:
            raise _Killed
        return real(task)

    part = tmp_path / "part"
    monkeypatch.setattr(_tasks, "screen_task", dying)
    with pytest.raises(_Killed):
        _run(part, top=1, chunk_size=4)
    assert len(list((part / "checkpoint").glob("chunk-*.parquet"))) == 5
    monkeypatch.setattr(_tasks, "screen_task", real)
    _run(part, top=1, chunk_size=4)
    assert (part / "ranked.csv").read_bytes() == (full / "ranked.csv").read_bytes()


@pytest.mark.slow
def test_sigkill_and_resume(tmp_path):
    args = [sys.executable, "-m", "handsearch.cli.enumerate", "search_spaces/two_finger.yaml", "--limit", "30000",
            "--chunk-size", "1024", "--top", "0", "--no-progress"]
    ref = subprocess.run(args + ["--out", str(tmp_path / "ref")], check=True, capture_output=True)
    assert ref.returncode == 0
    out = tmp_path / "killed"
    p = subprocess.Popen(args + ["--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    while len(list((out / "checkpoint").glob("chunk-*.parquet"))) < 4 and time.time() - t0 < 120:
        time.sleep(0.05)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    assert not (out / "ranked.csv").exists()
    subprocess.run(args + ["--out", str(out)], check=True, capture_output=True)
    assert (out / "ranked.csv").read_bytes() == (tmp_path / "ref" / "ranked.csv").read_bytes()


def test_csv_and_drawings_identical_for_jobs_1_and_2(tmp_path):
    a = _run(tmp_path / "j1", top=2, jobs=1, chunk_size=8, report=True)
    b = _run(tmp_path / "j2", top=2, jobs=2, chunk_size=8, report=True)  # the pool draws
    assert (tmp_path / "j1" / "ranked.csv").read_bytes() == (tmp_path / "j2" / "ranked.csv").read_bytes()
    assert a.counts == b.counts
    figs = sorted(p.name for p in (tmp_path / "j1" / "figures").glob("*.png"))
    assert figs == ["rank-0001.png", "rank-0002.png"]
    for f in figs:
        assert (tmp_path / "j1" / "figures" / f).read_bytes() == (tmp_path / "j2" / "figures" / f).read_bytes()


def test_report_and_manifest(tmp_path):
    ec.enumerate_space(QS, tmp_path, top=1, progress=False, report=True)
    import json

    m = json.loads((tmp_path / "manifest.json").read_text())
    assert m["counts"]["candidates"] == 64 and m["seed"] == 0 and "numpy" in m["versions"]
    html = (tmp_path / "report.html").read_text()
    assert "figures/rank-0001.png" in html and "http" not in html
    assert (tmp_path / "figures" / "rank-0001.png").stat().st_size > 1000
    assert (tmp_path / "ranked.md").read_text().startswith("# handsearch enumerate quickstart")


def test_bad_space_file_cli_error(tmp_path, capsys):
    p = tmp_path / "bad.yaml"
    p.write_text("name: b\nfingers: 2\npalm: {bases: {pattern: opposed}}\nfinger: {topologies: [RZ], axes: [x]}\n")
    assert enumerate_cli.main([str(p), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "bad.yaml: finger.topologies[0]: must be a string of joint letters" in err


def test_full_stage_starts_from_the_judge(tmp_path, monkeypatch):
    """The full analysis of the top takes the judge's figures and primitive checks: the
    same scores as analysing from scratch, and the figures computed once per judged row."""
    import json

    from handsearch.design import judge

    calls = []
    real = numeric.figures
    monkeypatch.setattr(numeric, "figures", lambda *a, **k: calls.append(1) or real(*a, **k))
    run = _run(tmp_path, top=2, jobs=1, chunk_size=16)
    assert run.counts["top_full"] == 2 and len(calls) == run.counts["judged"]
    cat = layouts.catalog(load_space(QS))
    row = run.table.iloc[0]
    vals, fig = judge.judge_scores(cat, row, seed=0)
    judged = json.loads(json.dumps(vals))
    again = judge.full_scores(cat, row, 0, True, judged=judged, fig=fig)
    fresh = judge.full_scores(cat, row, 0, True)
    assert json.dumps(again, sort_keys=True, default=str) == json.dumps(fresh, sort_keys=True, default=str)


def test_drawings_are_of_the_final_top(tmp_path, monkeypatch):
    """The pool draws the top once it is final; were it another top, it is drawn again."""
    ref = _run(tmp_path / "ref", top=2, jobs=1, chunk_size=8, report=True)
    real = ec.Refiner.refine

    def wrong_top(self):  # the refined top in the wrong order: the final ranking restores it
        ranked = real(self)
        head = ranked.head(2)
        return pd.concat([head.iloc[::-1].assign(rank=head["rank"].to_numpy()), ranked.iloc[2:]])

    monkeypatch.setattr(ec.Refiner, "refine", wrong_top)
    run = _run(tmp_path / "b", top=2, jobs=1, chunk_size=8, report=True)
    assert list(run.table["key"][:2]) == list(ref.table["key"][:2])
    for f in ("rank-0001.png", "rank-0002.png"):
        assert (tmp_path / "b" / "figures" / f).read_bytes() == (tmp_path / "ref" / "figures" / f).read_bytes()


def test_a_checkpoint_of_another_screen_version_is_screened_afresh(tmp_path, monkeypatch):
    """Rows screened by another version of the screen are never mixed into this one's table."""
    import json

    from handsearch.design import exhaustive as pipeline
    from handsearch.design.screen import SCREEN_VERSION

    out = tmp_path / "q"
    pipeline.enumerate_space("search_spaces/quickstart.yaml", out=out, jobs=1, progress=False)
    meta = out / "checkpoint" / "meta.json"
    m = json.loads(meta.read_text())
    assert m["screen"] == SCREEN_VERSION
    m["screen"] = SCREEN_VERSION - 1
    meta.write_text(json.dumps(m))
    stale = out / "checkpoint" / "chunk-000000.parquet"
    stale.write_bytes(b"not the rows of this screen")
    run = pipeline.enumerate_space("search_spaces/quickstart.yaml", out=out, jobs=1, progress=False)
    assert json.loads(meta.read_text())["screen"] == SCREEN_VERSION
    assert len(run.table) > 0
