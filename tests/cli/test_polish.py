"""What the commands print: tables within the terminal's width (``--wide``: whole), one
actuators table, help for every subcommand and option, a ``wrote PATH`` line on stderr for
every file written, hand-file headers that run from where the run was started."""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import re
import shlex

import pytest

from handsearch.cli import EXAMPLES, build_parser, main
from handsearch.cli._text import Column, elide, table, wrap
from tests.paths import ROOT

QS = str(ROOT / "search_spaces" / "quickstart.yaml")
KEY = "0:UR(n,t,t)/40/point|1:UR(n,t,t)/40/point"  # quickstart's rank 1


def _run(*argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(argv))
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def enumerated(tmp_path_factory):
    """``enumerate quickstart`` at 80 columns, run from a folder of its own (``--out results/qs``)."""
    here = tmp_path_factory.mktemp("polish")
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(here)
        mp.setenv("COLUMNS", "80")
        rc, out, err = _run("enumerate", QS, "--out", "results/qs", "--no-progress")
    assert rc == 0, err
    return here, out, err


def _table_lines(out: str) -> list[str]:
    lines = out.splitlines()
    start = next(i for i, x in enumerate(lines) if x.startswith("rank "))
    return lines[start:]


# ------------------------------------------------------------------------- tables
def test_enumerate_table_fits_80_columns_its_keys_left_aligned(enumerated):
    _, out, _ = enumerated
    assert all(len(x) <= 80 for x in out.splitlines()[2:]), out  # the two summary lines are sentences
    head, *rows = _table_lines(out)
    assert head.startswith("rank key ") and "DOF" in head and "controllable_dof" not in head
    key_at = head.index("key")
    first = rows[0]
    assert first[key_at - 1] == " " and first[key_at] == "0"  # left-aligned under its header
    # quickstart's keys differ in their middles: elided they would look alike, so they wrap (after a "|")
    assert "…" not in out
    assert first[key_at:].split()[0] + rows[1][key_at:].split()[0] == KEY and rows[1][:key_at].strip() == ""
    assert "DOF: object DOF" in out  # the short labels said


def test_wide_prints_the_table_whole(enumerated, monkeypatch):
    here, _, _ = enumerated
    monkeypatch.chdir(here)
    monkeypatch.setenv("COLUMNS", "80")
    rc, out, _ = _run("enumerate", QS, "--out", "results/qs", "--no-progress", "--wide")  # from the checkpoint
    assert rc == 0
    head, first, *_ = _table_lines(out)
    assert "controllable_dof" in head and "uncontrollable_dof" in head and KEY in first and "…" not in out
    assert len(first) > 80


@pytest.mark.parametrize("width", [40, 60, 80, 100, 120])
def test_a_table_fits_any_width_its_minimums_allow(width):
    cols = [Column("rank"), Column("key", "<", fit="elide", min=12), Column("object_dof", ">", "DOF", "object DOF"),
            Column("motion", "<", fit="elide", min=10)]
    rows = [{"rank": i, "key": KEY * (i % 3 + 1), "object_dof": 6, "motion": "{T(z)}·{R(C1, x)}·{R(C3, y)}" * i}
            for i in range(1, 8)]
    lines = table(rows, cols, width)
    assert all(len(x) <= width for x in lines), lines
    assert lines[0].split()[:2] == ["rank", "key"]
    whole = table(rows, cols, wide=True)
    assert "object_dof" in whole[0] and all(r["key"] in x for r, x in zip(rows, whole[1:]))


def test_elide_keeps_both_ends():
    assert elide(KEY, 21) == "0:UR(n,t,t…)/40/point" and len(elide(KEY, 21)) == 21
    assert elide("short", 10) == "short" and elide("abcdef", 1) == "…"


def test_long_keys_are_elided_in_the_middle_while_they_stay_distinct():
    cols = [Column("rank"), Column("key", "<", fit="elide", min=12), Column("primitives_met", ">", "prims", "met")]
    rows = [{"rank": i, "key": f"{i}:" + "RR(t,t)/40/point|" * 4 + f"x{i}", "primitives_met": 1} for i in (1, 2)]
    lines = table(rows, cols, 30)
    assert [len(x) for x in lines[:3]] == [30, 30, 30] and lines[0] == "rank key" + " " * 17 + "prims"
    assert lines[1] == "   1 1:RR(t,t)…/point|x1     1" and lines[2] == "   2 2:RR(t,t)…/point|x2     1"
    assert " ".join(lines[3:]) == "prims: met; key elided (…): --wide prints the table whole"


def test_derivation_lines_wrap_with_a_hanging_indent_and_lose_nothing(monkeypatch):
    monkeypatch.setenv("COLUMNS", "1000")
    _, whole, _ = _run("analyze", "search_spaces/hands/3F-3RR.yaml", "--derivation")
    monkeypatch.setenv("COLUMNS", "80")
    _, narrow, _ = _run("analyze", "search_spaces/hands/3F-3RR.yaml", "--derivation")
    assert max(len(x) for x in whole.splitlines()) > 200
    assert max(len(x) for x in narrow.splitlines()) <= 80
    assert "".join(narrow.split()) == "".join(whole.split())  # only whitespace changed
    lines = narrow.splitlines()
    i = next(i for i, x in enumerate(lines) if x.lstrip().startswith("[left-acting"))
    assert lines[i + 1].startswith(" " * (len(lines[i]) - len(lines[i].lstrip()) + 1))  # inside the bracket


def test_wrap_never_cuts_a_piece_longer_than_the_width():
    line = "    S1 = " + "{R(finger_base_to_upper_joint_0, (1, 0, -0.187561495))}·" * 3
    out = wrap(line, 40)
    assert "".join("".join(out).split()) == "".join(line.split())
    assert all(x.startswith(" " * 9) for x in out[1:])  # under the expression


# ---------------------------------------------------------------------- actuators
def test_actuators_is_one_table_without_empty_headings(capsys):
    assert main(["actuators", "search_spaces/hands/3F-3RR.yaml", "--size", "3"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    heads = [x for x in lines if x.startswith("subset ")]
    assert len(heads) == 1 and re.fullmatch(r"subset +generic +at the reference +motion left", heads[0])
    assert "(0)" not in out and not any(x.rstrip().endswith(":") for x in lines)
    rows = lines[lines.index(heads[0]) + 1:][:20]
    assert len(rows) == 20 and all(re.match(r"[AB]\d, [AB]\d, [AB]\d  ", r) for r in rows)
    # rigid at generic configurations, not at the singular reference pose: said on one row
    assert any(re.match(r"A1, B1, A2 +rigid +1 DOF, finite +\{R\(C1, c1c2\)\}", r) for r in rows)
    assert any(re.match(r"A1, B1, B3 +rigid +rigid +-$", r) for r in rows)


def test_actuators_json_keeps_its_fields_and_adds_the_table(capsys):
    assert main(["actuators", "search_spaces/hands/3F-3RR.yaml", "--size", "3", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert {"hand", "size", "total", "rigid", "not_rigid", "reference_not_rigid"} <= set(d)
    assert len(d["rigid"]) == 20 and len(d["reference_not_rigid"]) == 10
    assert d["actuators"] == ["A1", "B1", "A2", "B2", "A3", "B3"] and len(d["subsets"]) == d["total"]
    at_ref = {tuple(x["joints"]): x for x in d["reference_not_rigid"]}
    for s in d["subsets"]:
        r = at_ref.get(tuple(s["joints"]))
        assert s["uncontrollable_dof"] == 0 and s["reference_dof"] == (r["uncontrollable_dof"] if r else 0)
        assert s["reference_finite"] == (r["finite"] if r else None)


# --------------------------------------------------------------------------- help
def _walk(parser: argparse.ArgumentParser, path: str = "handsearch"):
    yield path, parser
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            for name, sub in a.choices.items():
                yield from _walk(sub, f"{path} {name}")


def test_every_subcommand_has_a_description_and_every_option_help():
    missing = []
    for path, p in _walk(build_parser()):
        if path != "handsearch" and not p.description:
            missing.append(f"{path}: no description")
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                continue
            if not a.help:  # argparse.SUPPRESS (a hidden option) is help too
                missing.append(f"{path} {'/'.join(a.option_strings) or a.dest}: no help")
        assert "see above" not in p.format_help(), path
    assert not missing, "\n".join(missing)


def test_top_level_help_shows_examples():
    text = build_parser().format_help()
    assert "examples:" in text and EXAMPLES.splitlines()[1] in text  # RawDescription: as written
    assert issubclass(build_parser().formatter_class, argparse.RawDescriptionHelpFormatter)
    for line in EXAMPLES.splitlines():  # each example parses
        if line.startswith("  handsearch "):
            build_parser().parse_args(shlex.split(line)[1:])


# ----------------------------------------------------------------- files written
def test_enumerate_names_its_folder_on_stderr_only(enumerated):
    _, out, err = enumerated
    assert "wrote" not in out
    assert re.search(r"^wrote results/qs/: ranked\.csv, .*hands/", err, re.MULTILINE), err


def test_analyze_graph_says_it_wrote_the_png(tmp_path, capsys):
    png = tmp_path / "g.png"
    assert main(["analyze", "search_spaces/hands/2F-2RR.yaml", "--graph", str(png), "--json"]) == 0
    cap = capsys.readouterr()
    assert png.stat().st_size > 1000 and json.loads(cap.out)["object_dof"] == 4
    assert cap.err == f"wrote {png}: the graph of kinematic constraints\n"


def test_import_urdf_says_what_it_wrote_on_stderr(enumerated, monkeypatch):
    here, _, _ = enumerated
    monkeypatch.chdir(here)
    rc, out, err = _run("import-urdf", "results/qs/hands/rank-0001.urdf", "--palm", "palm", "--tip", "C1",
                        "--tip", "C2", "-o", "h.yaml")
    assert rc == 0 and out == "" and (here / "h.yaml").exists()
    assert err.startswith("wrote h.yaml: ") and "2 fingers" in err and err.count("\n") == 1


# ------------------------------------------------------------------- hand headers
def test_hand_header_command_runs_from_where_the_run_started(enumerated, monkeypatch, capsys):
    here, _, _ = enumerated
    text = (here / "results/qs/hands/rank-0001.yaml").read_text(encoding="utf-8")
    cmd = re.search(r"^# analyse again: (.*)$", text, re.MULTILINE).group(1)
    assert cmd == "handsearch analyze results/qs/hands/rank-0001.yaml"
    monkeypatch.chdir(here)
    assert main(shlex.split(cmd)[1:]) == 0
    assert "object DOF" in capsys.readouterr().out


def test_hand_header_outside_the_current_folder_is_absolute(tmp_path):
    from handsearch.design.export import hand_header
    from handsearch.design.space import load_space

    row = {"key": "k", "object_dof": 3, "uncontrollable_dof": 0, "primitives": ""}
    text = hand_header(load_space(QS), 0, 2, row, out=tmp_path / "run")  # the tests run at the repository root
    assert text.endswith(f"analyse again: handsearch analyze {tmp_path / 'run' / 'hands' / 'rank-0002.yaml'}")


# ------------------------------------------------------------------------ progress
def test_the_progress_rate_leaves_out_the_first_batch():
    from handsearch.design.progress import Bar

    t = [0.0]
    bar = Bar(total=100, file=io.StringIO(), mininterval=0)
    bar._time = lambda: t[0]
    t[0] = 30.0  # the first batch: 30 s, compilation included
    bar.update(10)
    assert "<?" in str(bar)  # no ETA from the first batch
    for _ in range(3):
        t[0] += 1.0
        bar.update(10)
    assert bar.format_dict["rate"] == pytest.approx(10.0)  # 10 per second after it, not 40/33
    assert "00:06" in str(bar)  # 60 left at 10/s
    bar._ema_dt = lambda: None  # what close() does for its last frame: the average after the first batch
    assert bar.format_dict["rate"] == pytest.approx(10.0)
    bar.close()


# ---------------------------------------------------------------------------- search
def _search_has_wide() -> bool:
    subs = dict(_walk(build_parser()))
    return all(any("--wide" in a.option_strings for a in subs[f"handsearch {c}"]._actions)
               for c in ("search", "report"))


@pytest.mark.skipif(not _search_has_wide(), reason="cli/search.py has no --wide yet (the lead applies it)")
def test_search_and_report_fit_the_width_and_name_their_files_on_stderr(tmp_path, monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")
    out = tmp_path / "s"
    rc, said, err = _run("search", QS, "--trials", "16", "--seed", "1", "--top", "1", "--out", str(out),
                         "--no-progress")
    assert rc == 0, err
    assert all(len(x) <= 80 for x in _table_lines(said)) and "wrote" not in said
    assert f"wrote {out}/: ranked.csv" in err
    rc, said, err = _run("report", str(out), "--wide")
    assert rc == 0 and "controllable_dof" in said and f"wrote {out}/: ranked.csv" in err
