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
(``tests/design/search/test_samplers.py`` checks it).  The search also draws lazily: a trial
draws only the parameter groups its layout reads, a tenth of them on ``two_finger`` -- other
draws than optuna's eager ones, as reproducible.

Both live in :mod:`~handsearch.design.search._optuna.internals`, written against optuna's
private TPE code for the releases it lists.  On any other optuna, ``tpe`` is optuna's own
``TPESampler(multivariate=True, group=True)`` with the same seeds: results stay correct,
the search runs slower, and one warning says so.

Examples
--------
>>> import optuna
>>> sampler = make_sampler("tpe", seed=0, cache=FitCache())
>>> isinstance(sampler, optuna.samplers.TPESampler)   # BatchTPESampler on a known optuna
True
"""

from __future__ import annotations

import copy
import functools
import itertools
import logging
import warnings

import optuna

from handsearch.design.defaults import SAMPLERS
from handsearch.design.search._optuna.internals import VERSIONS, BatchTPESampler, FitCache, known
from handsearch.design.search._optuna.storage import SLOT_ATTR
from handsearch.errors import HandsearchError

__all__ = ["SAMPLERS", "BatchTPESampler", "FitCache", "in_run_order", "make_sampler"]

log = logging.getLogger(__name__)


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
        c.number = i
        out.append(c)
    return out


@functools.cache
def _warn_unknown(version: str) -> None:
    """Say once per process that optuna ``version`` gets optuna's own TPE."""
    log.warning("optuna %s is not a version handsearch's batch TPE was written for (%s): --sampler tpe "
                "runs optuna's own TPESampler instead; results stay correct, the search runs slower",
                version, ", ".join(VERSIONS))


def make_sampler(name: str, seed: int, cache: FitCache | None = None, lazy: bool = True) -> optuna.samplers.BaseSampler:
    """The sampler ``name`` (one of :data:`SAMPLERS`) seeded with ``seed``.

    ``tpe`` is grouped multivariate TPE (:class:`BatchTPESampler`; give the samplers of one
    search the same ``cache``; ``lazy``: draw only the groups a trial reads; on an optuna
    :func:`~handsearch.design.search._optuna.internals.known` does not know, optuna's own
    ``TPESampler`` with the same seed, ``cache`` and ``lazy`` unused), ``nsga2`` NSGA-II,
    ``random`` uniform draws, ``gp`` optuna's Gaussian-process sampler (it needs ``torch``).
    """
    if name == "tpe":
        tpe = {"multivariate": True, "group": True, "seed": seed, "constant_liar": False}
        with warnings.catch_warnings():  # group and multivariate are "experimental" in optuna
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            if known():
                return BatchTPESampler(**tpe, cache=cache, lazy=lazy, order=in_run_order)
            _warn_unknown(optuna.__version__)
            return optuna.samplers.TPESampler(**tpe)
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
