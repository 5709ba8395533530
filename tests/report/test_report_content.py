"""What report.html and ranked.md say: the answer, the ranking rule, the primitives matrix,
shared places for exact ties, the legend, 'not analysed', provisional rows, 'first K of N
rows', and a search's counts without placeholders (quickstart: enumerate's #1-#3 tie)."""

import json
import re

import pandas as pd
import pytest

from handsearch.design import ranking
from handsearch.design.exhaustive import enumerate_space
from handsearch.design.search import search
from handsearch.design.search.outputs import _coverage
from handsearch.design.space import load_space
from handsearch.engine import check
from handsearch.report import html as report_html
from handsearch.report import tables

QS = "search_spaces/quickstart.yaml"
RULE = ("Ranked feasible layouts first (feasible: at most 6 actuators), then more primitives met, then more "
        "controllable DOF, then fewer uncontrollable DOF, then fewer actuators, then higher dexterity; rows equal on "
        "all of these are exact ties: they share a place (=1), and their order, alphabetical by key, is arbitrary.")


@pytest.fixture(scope="module")
def enum(tmp_path_factory):
    out = tmp_path_factory.mktemp("enum")
    run = enumerate_space(QS, out, top=5, progress=False, report=True)
    return out, run, (out / "report.html").read_text(), (out / "ranked.md").read_text()


@pytest.fixture(scope="module")
def srch(tmp_path_factory):
    out = tmp_path_factory.mktemp("search")
    res = search(QS, out=out, trials=64, top=5, report=True)
    return out, res, (out / "report.html").read_text(), (out / "ranked.md").read_text()


def _csv(out):
    return pd.read_csv(out / "ranked.csv", keep_default_na=False)


def test_the_answer_comes_first(enum):
    out, _, page, md = enum
    df = _csv(out)
    assert df.loc[df["p_twist"] & df["verified"], "rank"].tolist() == [1, 2, 3]
    line = re.compile(r"twist[^;<]{0,80}? is met by 3 of all 36 layouts of the space: #1–#3")
    assert line.search(page) and line.search(md)
    assert page.index("<h2>Answer</h2>") < page.index("<h2>Ranked layouts</h2>")
    assert "which layouts control a twist" in page  # the space's own question, from enumerate's run context
    # roll: not verified anywhere; #7 passes only the screen; the analysed top can roll but not drive it
    assert "the numeric judge verified none of all 36 layouts of the space to meet it" in md
    assert "1 more, not verified, passes only the screen&#x27;s test (an upper bound): #7" in page
    assert "in #1–#5 the object can make this motion but the motors cannot drive it" in page


def test_the_rule_in_one_sentence(enum, srch):
    assert RULE in enum[3] and RULE in enum[2]
    assert "then layouts on the Pareto front first (one objective: the score of rank_by), then more primitives" \
        in srch[3]


def test_primitives_matrix(enum):
    _, _, page, md = enum
    matrix = page[page.index("<table class='matrix'>"):]
    matrix = matrix[: matrix.index("</table>")]
    assert "<th>twist</th><th>lift</th><th>roll</th><th>writing</th>" in matrix
    rows = re.findall(r"<tr>(.*?)</tr>", matrix)[1:]
    marks = [re.findall(r"class='m-(\w+)'", r) for r in rows]
    assert marks[0] == ["met", "met", "uncontrollable", "met"]  # #1: the object rolls, the motors cannot drive it
    assert ["no", "screen", "no", "no"] in marks  # #6: lift passes only the screen
    assert len(rows) == 7  # the analysed top 5 and #6, #7 (the other 23 of the first 30 meet none)
    head = next(line for line in md.splitlines() if line.startswith("| place |"))
    assert "| primitives_met | twist | lift | roll | writing |" in head
    assert "| ✓ | ✓ | ✗ | ✓ |" in md and "| ✗ | ✓? | ✗ | ✗ |" in md


def test_exact_ties_share_a_place(enum, srch):
    out, run, page, md = enum
    df = _csv(out)
    assert df["rank"].tolist() == list(range(1, 37))  # ranks and file names stay
    assert sorted(p.name for p in (out / "hands").glob("*.yaml"))[:3] == ["rank-0001.yaml", "rank-0002.yaml",
                                                                           "rank-0003.yaml"]
    assert df["place"].head(5).tolist() == [1, 1, 1, 4, 4]
    assert df.loc[0, "tie_note"].startswith("tied with #2–#3 (equal on every ranking criterion")
    assert df.loc[1, "tie_note"] == "ties #1; differs from it only in the axis order of A2's U joint"
    assert df.loc[5, "tie_note"] == "" and df.loc[5, "place"] == 6
    for k in (1, 2, 3):
        assert f"| =1 | {k} |" in md
    assert "| =4 | 4 |" in md and "| 6 | 6 |" in md
    assert "#2 (place =1)" in page and "differs from it only in the axis order of A2&#x27;s U joint" in page
    assert list(run.table["place"]) == df["place"].tolist()
    sdf = _csv(srch[0])
    assert sdf["place"].head(2).tolist() == [1, 1]  # the search's #1 and #2 tie too
    assert list(sdf.columns[-3:]) == ["trial", "pareto", "sampler"]


def test_legend_stages_and_not_analysed(enum):
    _, _, page, md = enum
    for stage, text in tables.stage_legend()[:4]:
        assert f"<b>{stage}</b>: {text}" in page.replace("&#x27;", "'")
        assert f"- stage `{stage}`: {text}" in md
    assert "the most frequent over 5 sampled configurations" in md
    row6 = next(line for line in md.splitlines() if line.startswith("| 6 | 6 |"))
    assert "| finite-screen |" in row6 and "| not analysed |" in row6
    sc = check.SCALES
    assert f"in 6 random directions at {len(sc)} shrinking sizes ({sc[0]:g} to {sc[-1]:g}" in page
    assert "(verdict finite: holds for finite displacements, checked numerically)" in page


def test_plain_sentences_of_the_analysed_top(srch):
    out, _, page, _ = srch
    analyses = [json.loads(p.read_text())["analysis"] for p in (out / "full").glob("*.json")]
    assert analyses
    for a in analyses:
        assert f"The object can make <b>{a['motion_description']}</b>" in page
        if a["uncontrollable_dof"]:
            assert f"With the actuators locked it can still make <b>{a['uncontrollable_description']}</b>" in page
    assert "the object can make this motion, but the motors cannot drive it (1 of its directions" in page


def test_provisional_rows_are_marked(enum, tmp_path):
    df = _csv(enum[0])
    df.loc[1, ["verified", "stage"]] = [False, "screen"]  # unverified, ranked above verified #3
    tables.write_markdown(df, tmp_path, "t", {}, rows=5)
    md = (tmp_path / "ranked.md").read_text()
    assert "| =1 | 2 | 0:UR(n,t,t)/40/point\\|1:UR(t,n,t)/40/point | screen, provisional |" in md
    assert "| =1 | 3 | 0:UR(t,n,t)/40/point\\|1:UR(t,n,t)/40/point | full |" in md
    assert "The first 5 of 36 rows" in md
    report_html.write_report(df, tmp_path, "t", {}, [])
    assert "<td class='provisional'>screen, provisional</td>" in (tmp_path / "report.html").read_text()
    assert tables.provisional(df).tolist()[:3] == [False, True, False]


def test_first_k_of_n_rows(enum, srch):
    assert "The first 30 of 36 rows" in enum[3] and "The first 30 of 36 rows" in enum[2]
    n = srch[1].counts["distinct"]
    assert n <= 30 and f"All {n} rows." in srch[3] and f"All {n} rows." in srch[2]


def test_search_counts_have_no_placeholders(srch):
    out, res, page, md = srch
    assert "- raw option" not in page and "- candidates" not in page and "- unique" not in page
    n = res.counts["distinct"]
    assert (f"2,592 raw option combinations, 64 candidates, 36 unique layouts; {n} distinct layouts evaluated"
            in page)
    assert f"Coverage: {n} of the space&#x27;s 36 layouts ({100 * n / 36:.0f} %) evaluated." in page
    assert f"Coverage: {n} of the space's 36 layouts" in md
    counts = json.loads((out / "manifest.json").read_text())["counts"]
    assert (counts["raw"], counts["candidates"], counts["unique"]) == (2592, 64, 36)
    assert f"of the {n} distinct layouts evaluated: #1–#" in md
    question = "**Question** (the space's description): Two opposed fingers (RR or UR) -- which layouts control"
    assert question in md and "<b>Question</b> (the space's description): Two opposed fingers" in page


def test_coverage_of_large_and_continuous_spaces():
    assert "unknown number (the space has continuous parameters)" in _coverage({"distinct": 7})
    assert "of at most 10,000,000 candidate layouts" in _coverage({"distinct": 7, "candidates": 10**7})


def test_the_question_from_the_run_context(enum, tmp_path):
    """A table carrying its run's context (``attrs['run']``) opens with the space's question."""
    df = enum[1].table.copy()
    df.attrs["run"] = ranking.run_context(load_space(QS), 0)
    report_html.write_report(df, tmp_path, "t", {"unique": 36}, [])
    page = (tmp_path / "report.html").read_text()
    assert "which layouts control a twist about the palm normal?" in page
    assert "twist (turn about the palm normal through O (screwdriver)) is met by 3 of all 36 layouts" in page
    assert "(generic, seed 0)" in page
