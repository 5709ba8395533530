"""Local refinement: neighbours are valid layouts one change away, and the search uses them."""

import optuna
import pytest

from handsearch.design.search import search
from handsearch.design.search.local import NUMERIC_STEPS, complete, neighbours
from handsearch.design.search.params import search_plan, suggest_layout
from handsearch.design.space import load_space

optuna.logging.set_verbosity(optuna.logging.WARNING)


def _key(plan, params):
    return suggest_layout(optuna.trial.FixedTrial(params), plan).key


@pytest.mark.parametrize("space", ["search_spaces/two_finger.yaml", "search_spaces/three_finger_continuous.yaml"])
def test_neighbours_are_valid_distinct_and_one_change_away(space):
    plan = search_plan(load_space(space, search=True))
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=4))
    for _ in range(3):
        t = study.ask()
        suggest_layout(t, plan)
        params = complete(plan, t.params)
        assert params == t.params  # a drawn set is complete already
        moves = neighbours(plan, params)
        assert moves and params not in moves
        assert len({tuple(sorted(m.items())) for m in moves}) == len(moves)
        for m in moves:
            _key(plan, m)  # a complete, valid parameter set (FixedTrial raises otherwise)
            changed = [k for k in m if k in params and m[k] != params[k]]
            new = [k for k in m if k not in params]
            # one parameter moved; the names it makes meaningful are completed (an axis word
            # of a new chain, a U's second axis named after its first)
            assert len(changed) <= 1 and (changed or new)
            for k in changed:
                dist = t.distributions[k]
                if isinstance(dist, optuna.distributions.FloatDistribution):
                    moved = abs(m[k] - params[k]) / (dist.high - dist.low)
                    assert min(abs(moved - f) for f in NUMERIC_STEPS) < 1e-9


def test_chain_change_keeps_the_incumbents_axis_words():
    plan = search_plan(load_space("search_spaces/two_finger.yaml"))
    params = complete(plan, {"bases|n=2": "0,1", "f0.chain": "RRR", "f0.RRR.a0": "x", "f0.RRR.a1": "y",
                             "f0.RRR.a2": "z", "f1.chain": "RR", "f1.RR.a0": "z", "f1.RR.a1": "x"})
    moved = [m for m in neighbours(plan, params) if m["f0.chain"] == "RR"]
    assert len(moved) == 1 and (moved[0]["f0.RR.a0"], moved[0]["f0.RR.a1"]) == ("x", "y")


def test_search_spends_part_of_its_batches_on_neighbours(tmp_path):
    on = search("search_spaces/quickstart.yaml", trials=96, seed=2, out=tmp_path / "on", top=2, report=False, batch=8)
    off = search("search_spaces/quickstart.yaml", trials=96, seed=2, out=tmp_path / "off", top=2, report=False,
                 batch=8, local=False)
    assert (on.table["sampler"] == "local").sum() > 0
    assert set(off.table["sampler"]) == {"tpe"}
    assert on.study.user_attrs["handsearch"]["local"] and not off.study.user_attrs["handsearch"]["local"]
    local = [t for t in on.study.trials if t.user_attrs.get("hs:local")]
    assert all(t.user_attrs["hs:slot"] % 8 < 4 for t in local)  # the first half of a batch's slots
