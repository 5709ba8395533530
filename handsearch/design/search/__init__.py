"""``handsearch search SPACE`` (stage 7b of design/: space → layouts → screen → ranking → judge
→ export → exhaustive | **search**): a guided (optuna) search of a design space, resumable.

How a run goes
--------------
Trials are asked in **batches** of :data:`BATCH`; trial ``i`` of batch ``b`` holds the *slot*
``b·BATCH + i`` (its logical number) and is drawn by a sampler made afresh with a seed from
``(seed, slot)``, so what it draws depends only on the trials completed before the batch
(the storage is the single source of truth: nothing else is carried from one batch to the
next; TPE runs without the constant liar, which would make a draw depend on the batch's
running trials).  Each drawn layout (:mod:`handsearch.design.search.params`) is looked up by its
canonical key: a layout scored before is **never scored again** (its trial is told the same
values and counted as a repeat).  New layouts are screened one by one (seed ``(seed, crc32
(key))``, so a row depends only on its layout), then every new layout whose screen row
enters the top ``top`` of the ranking gets the numeric **judge**
(:func:`handsearch.design.judge.full_scores`: generic figures, finite primitive checks), until the
top holds judged rows only -- the same screen → judge path as ``enumerate``, so a layout's
reported row is the judge's whenever it is in the top.  The trials are then told, in trial
order, with their objective values and constraints (``trial.set_constraint``: a value ``<= 0``
is feasible); the layout's row is stored in the trial's user attributes.

A killed run started again with the same command continues the same study: trials left
``RUNNING`` by the dead worker are failed and their parameters queued again
(:func:`handsearch.design.search._optuna.storage.recover_stale`), and the interrupted batch is completed with the
same seed.  So, for one worker, the ranked table is byte-identical across runs, for any
``--jobs`` (worker processes evaluate; one process asks and tells) and after a SIGKILL and
resume.  Several workers sharing a study (two commands on one journal, or many machines on
PostgreSQL) all draw from the trials completed so far: the study is shared, the order in
which workers finish is not reproducible.

Objectives (space key ``objectives``): one score built from ``rank_by`` (the default: the
``rank_by`` columns as digits of one number, best first), or several columns, ``-col`` to
maximise.

Examples
--------
>>> import tempfile
>>> with tempfile.TemporaryDirectory() as d:
...     res = search("search_spaces/quickstart.yaml", trials=24, seed=1, out=d, top=2, report=False)
...     print(len(res.study.trials), res.counts["distinct"] <= 24, res.table["rank"].iloc[0])
24 True 1

Modules: ``_loop`` (:func:`search` and its loop), ``_evaluate`` (screening and judging drawn
layouts in the workers), ``_study`` (the study's configuration, slots, distinct rows),
:mod:`~handsearch.design.search.objectives`, :mod:`~handsearch.design.search.params` (the
search's parameters and the layouts they draw), :mod:`~handsearch.design.search.local`
(neighbours of the incumbents), :mod:`~handsearch.design.search.outputs` (tables, plots,
report; ``handsearch report``), ``_optuna`` (everything that touches optuna's internals).
"""

from __future__ import annotations

from handsearch.design.defaults import BATCH, SAMPLERS
from handsearch.design.search._loop import SearchConfig, SearchResult, search
from handsearch.design.search._study import distinct_rows, first_trials
from handsearch.design.search.durations import parse_duration
from handsearch.design.search.objectives import objective_names, objective_values
from handsearch.design.search.outputs import finish, rebuild

__all__ = ["BATCH", "SAMPLERS", "SearchConfig", "SearchResult", "distinct_rows", "finish", "first_trials",
           "objective_names", "objective_values", "parse_duration", "rebuild", "search"]
