"""The batch-shared TPE fit draws exactly what optuna's TPE draws with the same seeds."""

import warnings

import optuna
import pytest

from handsearch.design.search._optuna.samplers import BatchTPESampler, FitCache, make_sampler
from handsearch.errors import HandsearchError

optuna.logging.set_verbosity(optuna.logging.WARNING)


def _conditional(trial) -> float:
    """A small conditional space like a finger's: the axis names depend on the chain."""
    chain = trial.suggest_categorical("chain", ["RR", "UR", "RRR"])
    v = {"RR": 0.0, "UR": 1.0, "RRR": 2.0}[chain]
    for s in range(len(chain)):
        v += ["x", "y", "z"].index(trial.suggest_categorical(f"{chain}.a{s}", ["x", "y", "z"]))
    v -= (trial.suggest_float("length", 10, 50) - 30) ** 2 / 100
    trial.set_user_attr("v", v)
    return v


def _run(make, batches=12, batch=6, constraint=True):
    study = optuna.create_study(direction="maximize")
    for b in range(batches):
        asked = []
        for i in range(batch):  # a batch: every ask sees the same completed trials
            study.sampler = make(1000 * b + i)
            asked.append(study.ask())
        for t in asked:
            v = _conditional(t)
            if constraint:
                t.set_constraint("odd", float(int(v) % 2) - 0.5)
            study.tell(t, v)
    return [t.params for t in study.trials]


def _plain(seed):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return optuna.samplers.TPESampler(multivariate=True, group=True, seed=seed, constant_liar=False)


def test_shared_fit_draws_what_optuna_draws():
    cache = FitCache()
    assert _run(lambda s: make_sampler("tpe", s, cache, lazy=False)) == _run(_plain)
    assert cache.reused > 0  # the later asks of a batch reused its first ask's fit


def _run_two_objectives(make):
    study = optuna.create_study(directions=["maximize", "minimize"])
    for b in range(8):
        asked = []
        for i in range(4):
            study.sampler = make(10 * b + i)
            asked.append(study.ask())
        for t in asked:
            study.tell(t, [_conditional(t), t.params["length"]])
    return [t.params for t in study.trials]


def test_shared_fit_without_constraints_and_with_two_objectives():
    assert _run(lambda s: make_sampler("tpe", s, FitCache(), lazy=False), constraint=False) == \
        _run(_plain, constraint=False)
    assert _run_two_objectives(lambda s: make_sampler("tpe", s, FitCache(), lazy=False)) == \
        _run_two_objectives(_plain)


def test_lazy_draws_are_reproducible_and_read_only_the_groups_used():
    first = _run(lambda s: make_sampler("tpe", s, FitCache()))
    assert first == _run(lambda s: make_sampler("tpe", s, FitCache()))
    study = optuna.create_study(direction="maximize")
    for i in range(20):
        study.sampler = make_sampler("tpe", i, FitCache())
        t = study.ask()
        study.tell(t, _conditional(t))
    t = study.ask()
    v = _conditional(t)  # reads one chain's axis group of the three
    rel = t._relative_params
    assert 0 < rel.drawn < len(rel._groups) and all(k in t.params for k in dict.keys(rel))
    study.tell(t, v)


def test_constant_liar_is_refused_and_unknown_samplers_named():
    with pytest.raises(ValueError, match="constant liar"):
        BatchTPESampler(constant_liar=True)
    with pytest.raises(HandsearchError, match="unknown sampler 'cmaes'"):
        make_sampler("cmaes", 0)
