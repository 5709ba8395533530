"""The samplers of ``handsearch search``, and one fit of TPE shared by a batch of asks.

:func:`make_sampler` builds the sampler a search asks with.  The search makes a fresh one,
seeded from ``(seed, slot)``, for every trial of a batch (:mod:`handsearch.design.search`),
so that a draw depends only on the trials completed before the batch.  Optuna's TPE then
redoes, for every ask, the work that depends only on those trials: the group decomposition
of the search space (a pass over every trial), the split of the trials into good and bad
(a sort, and the constraints of every trial, once per parameter group) and the Parzen
estimators of every group.  On ``two_finger`` (about 40 parameter groups) that was 250 ms
per ask after 800 trials, ten times the cost of screening the layout.

:class:`BatchTPESampler` is optuna's TPE with that work held in a :class:`FitCache` that
the samplers of one search share: the fit is computed once per set of completed trials and
reused by every ask until a trial completes.  Only the draw (the candidates and the
acquisition function) uses the sampler's own random state, so the draws are the same as an
uncached sampler's with the same seed, parameter for parameter
(``tests/test_samplers.py`` checks it).  The search also draws lazily (:class:`_LazyGroups`):
a trial draws only the parameter groups its layout reads, a tenth of them on ``two_finger``
-- other draws than optuna's eager ones, as reproducible.

Examples
--------
>>> import optuna
>>> optuna.logging.set_verbosity(optuna.logging.WARNING)
>>> cache, study = FitCache(), optuna.create_study()
>>> for b in range(6):                      # batches of 4 asks, as the search asks them
...     asked = []
...     for i in range(4):
...         study.sampler = make_sampler("tpe", seed=4 * b + i, cache=cache)
...         asked.append(study.ask())
...         _ = asked[-1].suggest_float("x", -1, 1)
...     for t in asked:
...         _ = study.tell(t, t.params["x"] ** 2)
>>> cache.fits > 0 and cache.reused == 3 * cache.fits   # each fit of a batch serves its other 3 asks
True
"""

from __future__ import annotations

import copy
import itertools
import warnings
from typing import Any

import optuna
from optuna.samplers._tpe.sampler import _split_trials
from optuna.search_space.group_decomposed import _SearchSpaceGroup
from optuna.trial import TrialState

from handsearch.design.defaults import SAMPLERS
from handsearch.design.search._optuna.storage import SLOT_ATTR
from handsearch.errors import HandsearchError

__all__ = ["SAMPLERS", "BatchTPESampler", "FitCache", "in_run_order", "make_sampler"]

_STATES = (TrialState.COMPLETE, TrialState.PRUNED)


def in_run_order(trials: list) -> list:
    """``trials`` in the order of the run: by slot (the logical number a retry keeps), then
    number; renumbered ``0, 1, …`` in that order when it is not the numbers' own.

    TPE reads the order of its observations (ties in the good/bad split, the weights of
    older trials), and a trial retried after a kill gets a later number than the one it
    replaces: ordered by slot, a resumed run fits what the uninterrupted one fits.
    """
    key = [(t.user_attrs.get(SLOT_ATTR, t.number), t.number) for t in trials]
    if all(a <= b for a, b in itertools.pairwise(key)):
        return trials
    out = []
    for i, (_, t) in enumerate(sorted(zip(key, trials), key=lambda kt: kt[0])):
        c = copy.copy(t)
        c._number = i
        out.append(c)
    return out


class FitCache:
    """What TPE fits from the completed trials, kept for the asks that see the same trials.

    Holds the entries of one set of completed trials; a new set drops them.  The set is
    keyed by its size: a study's completed (or pruned) trials never change state again, so
    of two sets seen by one search the later holds the earlier, and equal sizes mean equal
    sets.  Use one cache per study.  ``fits`` counts the entries computed, ``reused`` the
    ones served again.
    """

    def __init__(self) -> None:
        self._key: tuple | None = None
        self._entries: dict[Any, Any] = {}
        self.fits = 0
        self.reused = 0
        # the group decomposition, updated with each newly completed trial (not dropped)
        self._groups = _SearchSpaceGroup()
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
    """

    def __init__(self, *args, cache: FitCache | None = None, lazy: bool = False, **kwargs) -> None:
        if kwargs.get("constant_liar"):
            raise ValueError("BatchTPESampler: the constant liar makes a fit depend on running trials")
        super().__init__(*args, **kwargs)
        self._cache = cache if cache is not None else FitCache()
        self._lazy = lazy

    def sample_relative(self, study, trial, search_space):
        if not (self._lazy and self._group and self._search_space_group is not None):
            return super().sample_relative(study, trial, search_space)
        if not search_space or len(self._completed(study)) < self._n_startup_trials:
            return {}
        groups = []
        for sub in self._search_space_group.search_spaces:
            g = {name: d for name, d in sorted(sub.items()) if not d.single() and name in search_space}
            if g:
                groups.append(g)
        return _LazyGroups(groups, lambda g: self._sample_relative(study, trial, g))

    def _completed(self, study):
        return study._get_trials(deepcopy=False, states=_STATES, use_cache=True)

    def infer_relative_search_space(self, study, trial):
        if self._lazy and self._group:
            trials = self._completed(study)
            spaces = self._cache.get(trials, "groups", lambda: self._cache.groups(trials))
            group = _SearchSpaceGroup()
            group._search_spaces = spaces  # a snapshot: add_distributions builds a new list
            self._search_space_group = group
            return {name: d for sub in spaces for name, d in sorted(sub.items()) if not d.single()}

        def compute():
            space = super(BatchTPESampler, self).infer_relative_search_space(study, trial)
            return space, self._search_space_group

        space, group = self._cache.get(self._completed(study), "space", compute)
        self._search_space_group = group  # only read (iterated) by sample_relative
        return dict(space)

    def _sample(self, study, trial, search_space):
        trials = self._completed(study)
        if self._gamma is None:
            self._gamma = optuna.samplers._tpe.sampler.default_gamma if len(study.directions) <= 1 \
                else optuna.samplers._tpe.sampler.default_gamma_multiobjective
        ordered = self._cache.get(trials, "ordered", lambda: in_run_order(trials))
        below, above = self._cache.get(trials, "split", lambda: _split_trials(study, ordered, self._gamma(len(ordered))))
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


def make_sampler(name: str, seed: int, cache: FitCache | None = None, lazy: bool = True) -> optuna.samplers.BaseSampler:
    """The sampler ``name`` (one of :data:`SAMPLERS`) seeded with ``seed``.

    ``tpe`` is grouped multivariate TPE (:class:`BatchTPESampler`; give the samplers of one
    search the same ``cache``; ``lazy``: draw only the groups a trial reads), ``nsga2``
    NSGA-II, ``random`` uniform draws, ``gp`` optuna's Gaussian-process sampler (it needs
    ``torch``).
    """
    if name == "tpe":
        with warnings.catch_warnings():  # group and multivariate are "experimental" in optuna
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return BatchTPESampler(multivariate=True, group=True, seed=seed, constant_liar=False, cache=cache,
                                   lazy=lazy)
    if name == "nsga2":
        return optuna.samplers.NSGAIISampler(seed=seed)
    if name == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    if name == "gp":
        try:
            import torch  # noqa: F401
        except ImportError:
            raise HandsearchError("--sampler gp: optuna's GPSampler needs torch (pip install torch); "
                                  "use tpe, nsga2 or random") from None
        return optuna.samplers.GPSampler(seed=seed)
    raise HandsearchError(f"--sampler: unknown sampler {name!r} (expected one of {', '.join(SAMPLERS)})")
