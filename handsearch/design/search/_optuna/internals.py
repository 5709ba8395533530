"""Every use the search makes of optuna's private API, and the optuna versions it was written for.

Optuna changes its private names (``_``) without notice, so they are all here, behind one
check: :data:`VERSIONS` lists the releases this code was verified on
(``tests/design/search/test_samplers.py``: the draws of :class:`BatchTPESampler` equal
optuna's TPE's, parameter for parameter) and :func:`known` says whether the installed optuna
is one of them.  On another version
:func:`~handsearch.design.search._optuna.samplers.make_sampler` falls back to optuna's own
TPE (correct, slower); nothing else changes.  To add a version: run that test file on it,
then add it to :data:`VERSIONS` (and widen the pin in ``pyproject.toml``).

What is here:

* :class:`BatchTPESampler`: optuna's grouped multivariate TPE with the work that depends only
  on the completed trials held in a :class:`FitCache` (why: the docstring of
  :mod:`~handsearch.design.search._optuna.samplers`).  It overrides ``TPESampler._sample``
  (a copy of its body around the cache), reads the sampler's private state (``_gamma``,
  ``_rng``, ``_group``, ``_search_space_group``, ``_n_startup_trials``, ``_n_ei_candidates``)
  and calls its private steps (``_sample_relative``, ``_build_parzen_estimator``,
  ``_compute_acquisition_func``, ``_compare``), the module functions ``_split_trials``,
  ``default_gamma`` and ``default_gamma_multiobjective`` of ``optuna.samplers._tpe.sampler``,
  the group decomposition ``_SearchSpaceGroup`` (and its ``_search_spaces``) and the study's
  cached trials (``Study._get_trials(use_cache=True)``).
* :func:`trial_id` and :func:`study_storage`: a trial's storage id and a study's storage,
  which optuna's public API does not give (optuna's own samplers read them the same way);
  the stale-trial recovery writes through them.  Used on every version.
* :func:`cached_storage` and :data:`BaseHeartbeat`: optuna's trial cache in front of an RDB
  storage (``optuna.storages._CachedStorage``, what ``optuna.create_study(storage=rdb)``
  reads through) and the heartbeat interface of ``optuna.storages._heartbeat``, whose private
  ``_get_stale_trial_ids`` the heartbeat check calls: the RDB storage of a search sits behind
  :class:`~handsearch.design.search._optuna.storage.RetryingStorage`.  Used on every version.

Examples
--------
>>> import optuna, warnings
>>> optuna.logging.set_verbosity(optuna.logging.WARNING)
>>> cache, study = FitCache(), optuna.create_study()
>>> def tpe(seed):
...     with warnings.catch_warnings():  # group=True is "experimental" in optuna
...         warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
...         return BatchTPESampler(seed=seed, cache=cache, multivariate=True, group=True, constant_liar=False)
>>> for b in range(6):                      # batches of 4 asks, as the search asks them
...     asked = []
...     for i in range(4):
...         study.sampler = tpe(4 * b + i)
...         asked.append(study.ask())
...         _ = asked[-1].suggest_float("x", -1, 1)
...     for t in asked:
...         _ = study.tell(t, t.params["x"] ** 2)
>>> cache.fits > 0 and cache.reused == 3 * cache.fits   # each fit of a batch serves its other 3 asks
True
>>> known("5.1.0"), known("9.0.0")
(True, False)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import optuna
from optuna.storages._heartbeat import BaseHeartbeat
from optuna.trial import TrialState

try:  # the private names used below; an optuna without them is not known()
    from optuna.samplers._tpe.sampler import (
        _split_trials,
        default_gamma,
        default_gamma_multiobjective,
    )
    from optuna.search_space.group_decomposed import _SearchSpaceGroup
except ImportError:  # pragma: no cover - an optuna this module was not written for
    _split_trials = default_gamma = default_gamma_multiobjective = _SearchSpaceGroup = None

__all__ = ["VERSIONS", "BaseHeartbeat", "BatchTPESampler", "FitCache", "cached_storage", "known", "study_storage",
           "trial_id"]

#: the optuna releases this module was verified on (``tests/design/search/test_samplers.py``)
VERSIONS = ("5.0.0", "5.1.0")
_STATES = (TrialState.COMPLETE, TrialState.PRUNED)


def known(version: str | None = None) -> bool:
    """Whether this module was written for optuna ``version`` (default: the installed one).

    A release outside :data:`VERSIONS` is unknown, patch releases included: a private name
    may change in any release, and only the contract test tells.
    """
    version = optuna.__version__ if version is None else version
    return version in VERSIONS and _SearchSpaceGroup is not None


def trial_id(trial: optuna.Trial | optuna.trial.FrozenTrial) -> int:
    """The storage's id of ``trial`` (not its number)."""
    return trial._trial_id


def study_storage(study: optuna.Study) -> optuna.storages.BaseStorage:
    """The storage ``study`` reads and writes through (optuna's cached wrapper of an RDB)."""
    return study._storage


def cached_storage(rdb: optuna.storages.RDBStorage) -> optuna.storages.BaseStorage:
    """``rdb`` behind optuna's trial cache, as ``optuna.create_study(storage=rdb)`` would wrap it."""
    return optuna.storages._CachedStorage(rdb)


def _completed(study: optuna.Study) -> list[optuna.trial.FrozenTrial]:
    """The study's completed and pruned trials, from its trial cache (what TPE fits)."""
    return study._get_trials(deepcopy=False, states=_STATES, use_cache=True)


class FitCache:
    """What TPE fits from the completed trials, kept for the asks that see the same trials.

    Holds the entries of one set of completed trials; a new set drops them.  The set is
    keyed by its size: a study's completed (or pruned) trials never change state again, so
    of two sets seen by one search the later holds the earlier, and equal sizes mean equal
    sets.  Use one cache per study.  ``fits`` counts the entries computed, ``reused`` the
    ones served again.
    """

    def __init__(self) -> None:
        self._key: int | None = None
        self._entries: dict[Any, Any] = {}
        self.fits = 0
        self.reused = 0
        # the group decomposition, updated with each newly completed trial (not dropped)
        self._groups = _SearchSpaceGroup() if _SearchSpaceGroup is not None else None
        self._grouped: set[int] = set()

    def groups(self, trials) -> list[dict]:
        """The group decomposition of the search space of ``trials`` (optuna's), kept up to
        date incrementally: each completed trial is added once.  The partition does not
        depend on the order trials are added in; the order of the groups may, which only the
        eager draw reads."""
        for t in trials:
            if t.number not in self._grouped:
                self._grouped.add(t.number)
                self._groups.add_distributions(t.distributions)
        return self._groups.search_spaces

    def get(self, trials, what, compute):
        """The entry ``what`` for the completed ``trials``, computed by ``compute()`` once."""
        key = len(trials)
        if key != self._key:
            self._key, self._entries = key, {}
        if what in self._entries:
            self.reused += 1
            return self._entries[what]
        self.fits += 1
        value = self._entries[what] = compute()
        return value


class _LazyGroups(dict):
    """The relative parameters of a trial, each group drawn when a parameter of it is first read.

    Optuna's grouped TPE draws every group of the study's search space for every trial, but
    a layout reads only the groups of its own chains (3 or 4 of the 40 of ``two_finger``).
    ``name in`` answers from the groups' names without drawing; reading a name draws its
    whole group.  The draws follow the order in which the trial reads its parameters, which
    is fixed by the parameters themselves, so a seeded search stays reproducible.
    """

    def __init__(self, groups: list[dict], draw) -> None:
        super().__init__()
        self._where = {name: i for i, g in enumerate(groups) for name in g}
        self._groups, self._draw, self._done = groups, draw, set()
        self.drawn = 0  #: groups drawn so far

    def __contains__(self, name) -> bool:
        return name in self._where

    def __getitem__(self, name):
        i = self._where[name]
        if i not in self._done:
            self._done.add(i)
            self.drawn += 1
            self.update(self._draw(self._groups[i]))
        return dict.__getitem__(self, name)


class BatchTPESampler(optuna.samplers.TPESampler):
    """Optuna's TPE (grouped, multivariate, no constant liar) with its fit in a :class:`FitCache`.

    Only ``constant_liar=False`` is supported: the fit then depends on the completed trials
    alone (running trials are not part of it), which is what makes it shareable.  With
    ``lazy`` (the search's choice) a trial draws only the parameter groups it reads
    (:class:`_LazyGroups`); without it, the draws are optuna's, parameter for parameter.
    ``order`` puts the completed trials in the order the fit reads them (the search's:
    :func:`~handsearch.design.search._optuna.samplers.in_run_order`; default: as they are).
    Only for the optuna :data:`VERSIONS` (:func:`known`).
    """

    def __init__(self, *args, cache: FitCache | None = None, lazy: bool = False,
                 order: Callable[[list], list] | None = None, **kwargs) -> None:
        if kwargs.get("constant_liar"):
            raise ValueError("BatchTPESampler: the constant liar makes a fit depend on running trials")
        super().__init__(*args, **kwargs)
        self._cache = cache if cache is not None else FitCache()
        self._lazy = lazy
        self._order = order if order is not None else list

    def sample_relative(self, study, trial, search_space):
        if not (self._lazy and self._group and self._search_space_group is not None):
            return super().sample_relative(study, trial, search_space)
        if not search_space or len(_completed(study)) < self._n_startup_trials:
            return {}
        groups = []
        for sub in self._search_space_group.search_spaces:
            g = {name: d for name, d in sorted(sub.items()) if not d.single() and name in search_space}
            if g:
                groups.append(g)
        return _LazyGroups(groups, lambda g: self._sample_relative(study, trial, g))

    def infer_relative_search_space(self, study, trial):
        if self._lazy and self._group:
            trials = _completed(study)
            spaces = self._cache.get(trials, "groups", lambda: self._cache.groups(trials))
            group = _SearchSpaceGroup()
            group._search_spaces = spaces  # a snapshot: add_distributions builds a new list
            self._search_space_group = group
            return {name: d for sub in spaces for name, d in sorted(sub.items()) if not d.single()}

        def compute():
            space = super(BatchTPESampler, self).infer_relative_search_space(study, trial)
            return space, self._search_space_group

        space, group = self._cache.get(_completed(study), "space", compute)
        self._search_space_group = group  # only read (iterated) by sample_relative
        return dict(space)

    def _sample(self, study, trial, search_space):
        # the body of optuna's TPESampler._sample (constant_liar=False) around the cache
        trials = _completed(study)
        if self._gamma is None:
            self._gamma = default_gamma if len(study.directions) <= 1 else default_gamma_multiobjective
        ordered = self._cache.get(trials, "ordered", lambda: self._order(trials))
        below, above = self._cache.get(trials, "split",
                                       lambda: _split_trials(study, ordered, self._gamma(len(ordered))))
        names = tuple((k, repr(v)) for k, v in search_space.items())
        mpe_below, mpe_above = self._cache.get(trials, ("parzen", names), lambda: (
            self._build_parzen_estimator(study, search_space, below, handle_below=True),
            self._build_parzen_estimator(study, search_space, above, handle_below=False)))
        samples = mpe_below.sample(self._rng.rng, self._n_ei_candidates)
        acq = self._compute_acquisition_func(samples, mpe_below, mpe_above)
        ret = optuna.samplers.TPESampler._compare(samples, acq)
        for name, dist in search_space.items():
            ret[name] = dist.to_external_repr(ret[name])
        return ret
