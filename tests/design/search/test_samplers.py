"""The contract of the batch TPE sampler: it draws exactly what optuna's TPE draws with the
same seeds, on every optuna version ``internals.VERSIONS`` lists (and the pin allows).

Nothing here is skipped: the contract runs :class:`BatchTPESampler` itself (``_batch``
refuses optuna's plain TPE, which would pass it trivially), and on an optuna the internals
do not know, ``test_the_installed_optuna_is_a_known_version`` fails and says what to do.
"""

import logging
import warnings

import optuna
import pytest

from handsearch.design.search._optuna import internals
from handsearch.design.search._optuna.samplers import (
    BatchTPESampler,
    FitCache,
    _warn_unknown,
    in_run_order,
    make_sampler,
)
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


def _batch(cache=None, lazy=False):
    """Seed -> the search's batch TPE sampler, built as make_sampler builds it on a known optuna."""
    def make(seed):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return BatchTPESampler(multivariate=True, group=True, seed=seed, constant_liar=False,
                                   cache=FitCache() if cache is None else cache, lazy=lazy,
                                   order=in_run_order)
    return make


def test_the_installed_optuna_is_a_known_version():
    assert internals.known(), (
        f"optuna {optuna.__version__} is not in internals.VERSIONS {internals.VERSIONS}: the search falls back "
        "to plain TPE on it. If the other tests of this file pass on it, add it there and widen the pin")
    assert type(make_sampler("tpe", 0, FitCache())) is BatchTPESampler


def test_shared_fit_draws_what_optuna_draws():
    cache = FitCache()
    assert _run(_batch(cache)) == _run(_plain)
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
    assert _run(_batch(), constraint=False) == _run(_plain, constraint=False)
    assert _run_two_objectives(_batch()) == _run_two_objectives(_plain)


def test_lazy_draws_are_reproducible_and_read_only_the_groups_used():
    first = _run(_batch(lazy=True))
    assert first == _run(_batch(lazy=True))
    assert first != _run(_plain)  # lazy draws are not optuna's eager ones
    study = optuna.create_study(direction="maximize")
    for i in range(20):
        study.sampler = _batch(lazy=True)(i)
        t = study.ask()
        study.tell(t, _conditional(t))
    t = study.ask()
    v = _conditional(t)  # reads one chain's axis group of the three
    rel = t.relative_params
    assert 0 < rel.drawn < len(rel._groups) and all(k in t.params for k in dict.keys(rel))
    study.tell(t, v)


def test_constant_liar_is_refused_and_unknown_samplers_named():
    with pytest.raises(ValueError, match="constant liar"):
        BatchTPESampler(constant_liar=True)
    with pytest.raises(HandsearchError, match="unknown sampler 'cmaes'"):
        make_sampler("cmaes", 0)


def test_an_unknown_optuna_gets_plain_tpe_and_one_warning(monkeypatch, caplog):
    monkeypatch.setattr(optuna, "__version__", "9.1.0")
    _warn_unknown.cache_clear()
    with caplog.at_level(logging.WARNING, logger="handsearch"):
        samplers = [make_sampler("tpe", s, FitCache()) for s in range(3)]
        assert _run(lambda s: make_sampler("tpe", s, FitCache())) == _run(_plain)  # same seeds, same draws
    _warn_unknown.cache_clear()
    assert all(type(s) is optuna.samplers.TPESampler for s in samplers)
    assert not internals.known() and internals.known(internals.VERSIONS[-1])
    lines = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(lines) == 1 and "\n" not in lines[0], lines
    assert "optuna 9.1.0" in lines[0] and "results stay correct" in lines[0] and "slower" in lines[0]
