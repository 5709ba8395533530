"""The search-quality bench runs end to end on a small space and refuses bad input cleanly."""

import pandas as pd

from handsearch.bench.search_quality import bench_search, metrics
from handsearch.cli import main
from handsearch.design.exhaustive import enumerate_space

QS = "search_spaces/quickstart.yaml"


def test_bench_search_against_an_exhaustive_truth(tmp_path):
    enumerate_space(QS, tmp_path / "truth", top=3, progress=False, report=False)
    truth = tmp_path / "truth" / "ranked.csv"
    df = bench_search(QS, str(truth), seeds=1, evals=12, top=3, batch=4)
    assert list(df["sampler"]) == ["tpe+local", "uniform"]
    keys = pd.read_csv(truth, keep_default_na=False)["key"]
    uni = df[df["sampler"] == "uniform"].iloc[0]
    # uniform walks the whole permutation: its evaluations to rank 1 are exact, never missing
    assert 1 <= uni["to_rank1"] <= len(keys) and "recall@12" in df.columns and "recall@300" not in df.columns
    run = df[df["sampler"] == "tpe+local"].iloc[0]
    assert run["distinct"] >= 12 and run["ask_s"] >= 0 and run["evaluate_s"] > 0


def test_metrics_count_ties_with_rank_1():
    m = metrics(["x", "b", "a"], ["a", "b", "c"], marks=(3,), need=2, first=["a", "b"])
    assert m["to_rank1"] == 2 and m["to_2of3"] == 3 and m["recall@3"] == round(2 / 3, 3)


def test_bench_commands_refuse_bad_input(tmp_path, capsys):
    assert main(["bench-search", QS, "--truth", str(tmp_path / "none.csv"), "--seeds", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "none.csv" in err[0] and "Traceback" not in err[0]
    assert main(["bench-front", "--samples", "0"]) == 2
    assert "--samples" in capsys.readouterr().err
    assert main(["bench-search", QS, "--sampler", "nope"]) == 2
    assert "unknown sampler 'nope'" in capsys.readouterr().err
