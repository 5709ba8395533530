"""The ranked top is the verified top (issue 12), on a space the first-order screen overrates.

The space: two fingers on a five-base palm (bases at irrational coordinates), RR, UR, RU or
RRR chains over six axis words, point or soft contacts, four primitives -- 13 million
candidate layouts (about 1.3 million after palm symmetries), sampled here so the run takes
seconds.  Most layouts the screen credits with a primitive follow it only to first order.
"""

import json
import re

import pandas as pd
import pytest

from handsearch.algebra.expr import parse
from handsearch.analysis.analyze import analyze
from handsearch.cli import enumerate as enumerate_cli
from handsearch.design import exhaustive as pipeline
from handsearch.design import ranking
from handsearch.design.exhaustive import _refine
from handsearch.design.space import load_space
from handsearch.design.space import primitives as prim
from handsearch.engine import check
from handsearch.model.handfile import load_hand

SPACE = """\
name: overrated
fingers: 2
palm:
  bases: {pattern: circle, radius: 30, count: 5}
finger:
  topologies: [RR, UR, RU, RRR]
  axes: [x, y, z, radial, tangential, parallel]
  length: [30, 40]
  contact: {type: [point, soft], radius: 15, height: 60}
object: {reference: [0, 0, 60]}
actuation: all
primitives: [twist, lift, writing, key_insertion]
constraints:
  max_actuators: 6
rank_by: [-primitives_met, -controllable_dof, uncontrollable_dof, n_actuators, -dexterity]
top: 4
sample: 1500
"""
TOP = 4


@pytest.fixture(scope="module")
def space_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("space") / "overrated.yaml"
    p.write_text(SPACE)
    return p


@pytest.fixture(scope="module")
def run(space_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    return pipeline.enumerate_space(space_file, out, top=TOP, progress=False, report=False)


def test_space_is_large_and_overrated(run):
    c = run.counts
    assert c["candidates"] >= 10**6
    # the screen credits many layouts with primitives they meet only to first order
    assert c["finite_refuted"] >= 200 and c["finite_refuted"] > 10 * c["judged"]


def test_top_is_full_and_stable(run):
    c, df = run.counts, run.table
    assert c["top_stable"] and c["stopped_by"] is None and run.warning is None
    head = df.head(TOP)
    assert list(head["stage"]) == ["full"] * TOP and head["verified"].all()
    assert (head["motion"] != "").all()
    # the full analysis ran only on rows that end in the top
    assert c["full"] == TOP
    # stage and verified agree on every row
    assert (df["verified"] == df["stage"].isin(["verified", "full"])).all()
    assert set(df["stage"]) <= set(ranking.STAGES)


def test_top_primitives_agree_with_check(run, space_file):
    space = load_space(space_file)
    for _, r in run.table.head(TOP).iterrows():
        hand = load_hand(run.out / "hands" / f"rank-{int(r['rank']):04d}.yaml")
        met = []
        for spec in space.primitives:
            res = prim.meets(hand, spec, seed=space.seed)
            contained = check.check(hand, prim.product(spec, hand), seed=space.seed).contained
            assert res.contained == contained or not res.met
            if res.met:
                assert contained == "finite"
                met.append(spec.name)
        assert ";".join(met) == r["primitives"], r["key"]


def test_motion_prints_short_and_round_trips(run):
    """A hand file with float geometry (decimals) prints short decimals, never p/q from floats,
    and ``check`` of the printed motion gives the verdict ``analyze`` printed."""
    seen = 0
    for k in range(1, TOP + 1):
        hand = load_hand(run.out / "hands" / f"rank-{k:04d}.yaml")
        res = analyze(hand)
        text = str(res.motion)
        assert not re.search(r"\d{7,}/\d", text), text
        if res.motion_verdict != "finite" or "(" not in text.replace("{R(", "").replace("{", ""):
            continue
        assert check.check(hand, parse(text, hand)).verdict == "finite", text
        seen += 1
    assert seen >= 1


def test_limited_run_says_so_everywhere(space_file, tmp_path, capsys):
    out = tmp_path / "limited"
    rc = enumerate_cli.main([str(space_file), "--out", str(out), "--top", str(TOP), "--judge-limit", "2",
                             "--no-progress"])
    assert rc == 0
    term = capsys.readouterr().out
    assert "WARNING" in term and "--judge-limit 2" in term
    man = json.loads((out / "manifest.json").read_text())
    assert man["counts"]["top_stable"] is False and man["counts"]["stopped_by"] == "--judge-limit 2"
    assert "--judge-limit 2" in man["warning"] and man["judge_limit"] == 2
    assert "Warning" in (out / "ranked.md").read_text() and "--judge-limit 2" in (out / "ranked.md").read_text()
    html = (out / "report.html").read_text()
    assert "class='warning'" in html and "--judge-limit 2" in html
    df = pd.read_csv(out / "ranked.csv", keep_default_na=False)
    head = df.head(TOP)
    assert not head["verified"].all() and man["counts"]["judged"] == 2
    # unverified rows of the top are not analysed in full (and say so)
    assert (head.loc[~head["verified"], "stage"] != "full").all()
    assert (head.loc[head["stage"] == "full", "verified"]).all()


def test_small_window_gives_the_same_top(run, space_file, tmp_path, monkeypatch):
    """Refinement re-ranks a window at the front; one that must grow many times changes nothing on top."""
    monkeypatch.setattr(_refine, "WINDOW", 2)
    small = pipeline.enumerate_space(space_file, tmp_path, top=TOP, progress=False, report=False)
    cols = ["key", "stage", "primitives", "object_dof", "uncontrollable_dof", "motion"]
    assert small.table.head(TOP)[cols].equals(run.table.head(TOP)[cols])
    assert small.counts["top_stable"]


def test_time_limit_stops_and_says_so(tmp_path):
    run = pipeline.enumerate_space("search_spaces/quickstart.yaml", tmp_path, top=3, time_limit=0,
                                   progress=False, report=False)
    c = run.counts
    assert c["stopped_by"] == "--time-limit 0" and not c["top_stable"] and c["judged"] == 0
    assert "--time-limit 0" in run.warning and not run.table.head(3)["verified"].any()
    assert "--time-limit 0" in (tmp_path / "ranked.md").read_text()
    assert json.loads((tmp_path / "manifest.json").read_text())["counts"]["top_full"] == 0
