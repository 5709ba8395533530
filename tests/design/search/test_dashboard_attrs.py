"""What optuna-dashboard reads from a search's study: the objectives' names, each figure as its
own numeric user attribute, the constraints, and the best trial against handsearch's #1."""

from pathlib import Path

import optuna
import pytest

from handsearch.design.search import search
from handsearch.design.search._study import FIGURE_ATTRS
from handsearch.design.search.objectives import constraint_values
from handsearch.design.space import load_space
from tests.paths import ROOT

QS = ROOT / "search_spaces" / "quickstart.yaml"
ARGS = {"trials": 32, "seed": 3, "top": 2, "batch": 8, "report": False}


def _load(out: Path) -> optuna.Study:
    st = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(out / "study.log")))
    return optuna.load_study(study_name="quickstart", storage=st)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A quickstart search whose actuator cap (5) makes the UR+UR layouts infeasible."""
    d = tmp_path_factory.mktemp("dash")
    space = d / "quickstart.yaml"
    space.write_text(QS.read_text(encoding="utf-8").replace("max_actuators: 6", "max_actuators: 5"),
                     encoding="utf-8")
    res = search(space, out=d / "out", **ARGS)
    return space, d / "out", res


def test_metric_names_set_once_and_kept_on_resume(run):
    space, out, _ = run
    assert _load(out).metric_names == ["score (rank_by encoded)"]
    search(space, out=out, **ARGS)  # resume: the study is full, nothing new is asked
    assert _load(out).metric_names == ["score (rank_by encoded)"]
    assert (out / "study.log").read_text(encoding="utf-8").count("study:metric_names") == 1


def test_each_figure_is_a_numeric_user_attr_equal_to_the_table(run):
    _, out, res = run
    table = res.table.set_index("key")
    done = _load(out).get_trials(states=(optuna.trial.TrialState.COMPLETE,))
    assert len(done) == ARGS["trials"]
    for t in done:
        row = table.loc[t.user_attrs["key"]]
        for c in FIGURE_ATTRS:
            v = t.user_attrs[c]
            assert isinstance(v, (int, float, bool)), (c, v)
            if c == "verified":
                assert bool(v) == bool(row[c])
            else:
                assert v == pytest.approx(float(row[c]), rel=1e-9), (t.number, c)
        if "row" in t.user_attrs:  # the JSON row the report rebuilds from stays
            assert t.user_attrs["row"]["key"] == t.user_attrs["key"]


def test_constraints_are_optunas_and_infeasible_trials_are_infeasible(run):
    space, out, res = run
    sp = load_space(space, search=True)
    names = set(constraint_values(sp, res.table.iloc[0].to_dict()))
    study = _load(out)
    done = study.get_trials(states=(optuna.trial.TrialState.COMPLETE,))
    feasible = dict(zip(res.table["key"], res.table["feasible"]))
    assert not all(feasible.values()) and any(feasible.values())
    for t in done:  # optuna >= 3.x stores each constraint as system attr "constraints:NAME"
        assert set(t.constraints) == names
        assert all(f"constraints:{n}" in t.system_attrs for n in names)
        assert all(v <= 0 for v in t.constraints.values()) == feasible[t.user_attrs["key"]]
    # optuna's own feasibility logic: best_trial / best_trials only among feasible trials
    assert feasible[study.best_trial.user_attrs["key"]]
    assert all(feasible[t.user_attrs["key"]] for t in study.best_trials)


@pytest.fixture(scope="module")
def tied(tmp_path_factory):
    """The quickstart search of docs/search.md (seed 0): three layouts tie at #1."""
    out = tmp_path_factory.mktemp("tied") / "out"
    return None, out, search(QS, out=out, **{**ARGS, "trials": 40, "seed": 0, "top": 5})


def test_best_trial_is_handsearch_first(tied):
    """One objective: optuna's best trial is the earliest feasible trial of the top score;
    handsearch lists the rows tied on every criterion in the order the search first drew
    them, so its #1 is that trial's layout (and its ties share #1's place)."""
    _, out, res = tied
    study = _load(out)
    best = study.best_trial
    t = res.table
    first = t.iloc[0]
    tied = t.loc[t["place"] == first["place"]]
    assert len(tied) > 1  # the quickstart search has ties at #1: the order among them is what is tested
    assert best.user_attrs["key"] == first["key"] and best.number == first["trial"]
    assert tied["trial"].is_monotonic_increasing
    assert "listed in the order the search first drew them" in first["tie_note"]
    tied = set(tied["key"])
    top = [x for x in study.get_trials(states=(optuna.trial.TrialState.COMPLETE,))
           if all(v <= 0 for v in x.constraints.values()) and x.value == best.value]
    assert best.number == min(x.number for x in top)
    assert {x.user_attrs["key"] for x in top} <= tied


def test_multi_objective_names_and_front_agree_with_handsearch(tmp_path):
    """Several objectives: the names are the columns, and optuna's best_trials (the Pareto
    front of the feasible trials) are the trials of handsearch's ``pareto`` rows."""
    space = tmp_path / "quickstart.yaml"
    space.write_text(QS.read_text(encoding="utf-8").replace("max_actuators: 6", "max_actuators: 5")
                     + "objectives: [-primitives_met, n_actuators]\n", encoding="utf-8")
    res = search(space, out=tmp_path / "out", **{**ARGS, "trials": 16})
    study = _load(tmp_path / "out")
    assert study.metric_names == ["primitives_met", "n_actuators"]
    front = set(res.table.loc[res.table["pareto"], "key"])
    assert front and {t.user_attrs["key"] for t in study.best_trials} == front
