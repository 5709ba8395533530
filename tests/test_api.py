"""The public Python API returns what the CLI prints."""

import importlib
import json

import pandas as pd

import handsearch
from handsearch.cli import main

HAND = "search_spaces/hands/2F-2RR.yaml"


def test_api_analyze_is_the_cli_json(capsys):
    assert main(["analyze", HAND, "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)
    assert handsearch.analyze(HAND).to_dict() == cli


def test_api_check_and_actuators_are_the_cli_json(capsys):
    assert main(["check", HAND, "--motion", "G(y)*R(C1,c1c2)", "--json"]) == 0
    assert handsearch.check(HAND, "G(y)*R(C1,c1c2)").to_dict() == json.loads(capsys.readouterr().out)
    assert main(["actuators", HAND, "--size", "3", "--json"]) == 0
    assert handsearch.actuator_sets(HAND, 3).to_dict() == json.loads(capsys.readouterr().out)


def test_api_check_accepts_a_hand_or_a_path_and_a_string_or_a_product():
    hand = handsearch.load_hand(HAND)
    product = handsearch.parse_motion("{R(C1, c1c2)}", hand)
    a = handsearch.check(hand, product, locked=True)
    b = handsearch.check(HAND, "R(C1,c1c2)", locked=True)
    assert a == b and a.verdict == "finite" and a.locked == hand.actuated


def test_api_enumerate_returns_the_ranked_table(tmp_path):
    run = handsearch.enumerate_space("search_spaces/quickstart.yaml", out=tmp_path, top=2)
    assert isinstance(run.table, pd.DataFrame)
    on_disk = pd.read_csv(tmp_path / "ranked.csv")
    assert list(on_disk["key"]) == list(run.table["key"])
    assert run.to_dict()["counts"]["screened"] == len(run.table)


def test_import_is_light():
    import subprocess
    import sys

    code = "import sys, handsearch; print(sorted(m for m in ('pandas', 'pinocchio', 'networkx') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_api_search_returns_the_study_and_the_ranked_table(tmp_path):
    res = handsearch.search("search_spaces/quickstart.yaml", trials=6, seed=2, out=tmp_path, report=False)
    assert len(res.study.trials) == 6
    assert isinstance(res.table, pd.DataFrame) and {"trial", "pareto", "sampler"} <= set(res.table.columns)
    importlib.import_module("handsearch.design.space")  # importing the subpackage must not hide the function

    assert callable(handsearch.search)
