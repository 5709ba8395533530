"""The search itself: :func:`search` opens the study and runs :class:`_Search`, whose
:meth:`~_Search.run` repeats its steps -- take stock of the study, queue local moves, ask a
batch, screen and judge its new layouts, tell -- until the study is full or time is up."""

from __future__ import annotations

import logging
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import optuna
import pandas as pd
from optuna.trial import TrialState

from handsearch.core import kernels
from handsearch.design import ranking
from handsearch.design.defaults import BATCH, SAMPLERS
from handsearch.design.search._evaluate import finite_line, judge_top, screen_layouts, top_keys
from handsearch.design.search._optuna import internals
from handsearch.design.search._optuna.samplers import FitCache, make_sampler
from handsearch.design.search._optuna.storage import (
    DRAWN_ATTR,
    LOCAL_ATTR,
    SLOT_ATTR,
    WORKER_ATTR,
    Heartbeat,
    Store,
    open_storage,
    recover_stale,
)
from handsearch.design.search._study import (
    distinct_rows,
    figure_attrs,
    fixed_layout,
    free_slots,
    open_study,
    over_cap,
    params_by_key,
    slot_seed,
    study_config,
)
from handsearch.design.search.durations import parse_duration
from handsearch.design.search.local import LOCAL_SHARE, LOCAL_START, neighbours
from handsearch.design.search.objectives import (
    constraint_values,
    constraints_ok,
    objective_values,
)
from handsearch.design.search.outputs import Outputs, finish
from handsearch.design.search.params import Layout, Plan, search_plan, suggest_layout
from handsearch.design.space import Space, load_space
from handsearch.design.workers import Pool
from handsearch.errors import HandsearchError

__all__ = ["SearchConfig", "SearchResult", "search"]

log = logging.getLogger("handsearch.design.search")


@dataclass(frozen=True, slots=True)
class SearchResult:
    """What :func:`search` returns: the optuna study, the ranked table and the counts."""

    study: optuna.Study
    table: pd.DataFrame
    out: Path
    counts: dict
    timings: dict
    storage: str  #: printable (masked) storage label

    def to_dict(self) -> dict:
        """The run's folder, study, storage, counts and timings (the table is :attr:`table`,
        the study :attr:`study`)."""
        return {"out": str(self.out), "study": self.study.study_name, "storage": self.storage,
                "counts": dict(self.counts), "timings": dict(self.timings)}


@dataclass(frozen=True, slots=True)
class SearchConfig:
    """How a search runs: what it stops at, how it draws and how far it judges."""

    trials: int | None
    timeout_s: float | None
    seed: int
    sampler: str
    batch: int
    top: int
    progress: bool
    judge: bool
    distinct: int | None
    local: bool


@dataclass
class _Batch:
    """One pass of the loop: the study as it stands, and what this pass asks."""

    everything: list
    done: list
    others: int  #: trials running in other workers
    waiting: int  #: queued trials (retries, local moves)
    room: int  #: trials the cap leaves
    slots: list = field(default_factory=list)
    fresh_slots: list = field(default_factory=list)


class _Search:
    """The ask → screen → judge → tell loop over one study (the module docstring)."""

    def __init__(self, study: optuna.Study, sp: Space, plan: Plan, st: Store, hb: Heartbeat, pool: Pool,
                 cfg: SearchConfig, t0: float) -> None:
        self.study, self.sp, self.plan, self.st, self.hb, self.pool, self.cfg, self.t0 = \
            study, sp, plan, st, hb, pool, cfg, t0
        self.spent = {"ask_s": 0.0, "screen_s": 0.0, "judge_s": 0.0, "tell_s": 0.0}
        self.fits = FitCache()  # the batch's samplers share one fit of the completed trials
        self.moves: dict[str, list] = {}  # neighbours of the incumbents (design/local.py), by key
        self.rows, _, self.n_done = distinct_rows(study)
        self.designs: dict[str, tuple] = {}
        self.topk = top_keys(sp, self.rows, cfg.top) if cfg.judge else []

    # -- the steps
    def _stopped(self) -> bool:
        c = self.cfg
        return ((c.timeout_s is not None and time.perf_counter() - self.t0 >= c.timeout_s)
                or (c.distinct is not None and len(self.rows) >= c.distinct))

    def _stock(self) -> _Batch:
        """The study as it stands now (other workers' trials told since are read in)."""
        recover_stale(self.study, self.st)
        everything = self.study.get_trials(deepcopy=False)
        done = [t for t in everything if t.state == TrialState.COMPLETE]
        others = sum(1 for t in everything if t.state == TrialState.RUNNING)
        waiting = sum(1 for t in everything if t.state == TrialState.WAITING)
        c = len(done)
        room = self.cfg.batch if self.cfg.trials is None else self.cfg.trials - c - others - waiting
        for t in done:
            key = t.user_attrs.get("key")
            if key is not None and key not in self.rows and "row" in t.user_attrs:
                self.rows[key] = t.user_attrs["row"]
        return _Batch(everything, done, others, waiting, room)

    def _plan_slots(self, b: _Batch) -> None:
        b.slots = free_slots(b.everything, len(b.done), self.cfg.batch)
        b.fresh_slots = b.slots[: max(0, b.room)]
        queued = [t.user_attrs.get(SLOT_ATTR) for t in b.everything if t.state == TrialState.WAITING]
        queued = [q for q in queued if q is not None and q >= 0]
        if queued:  # queued trials (retries, local moves) finish their own batch first: a later
            # batch's slots are drawn only once this one is told, as in a run never killed
            b.fresh_slots = [q for q in b.fresh_slots if q // self.cfg.batch == min(queued) // self.cfg.batch]

    def _ask(self, b: _Batch) -> tuple[list, bool]:
        """Ask the batch's trials (queued ones first) and draw their layouts; returns them
        and whether the cap stopped the asking."""
        c, cfg = len(b.done), self.cfg
        asked: list[tuple[optuna.Trial, Layout]] = []
        for slot in [None] * b.waiting + b.fresh_slots:  # queued trials first (optuna pops them first)
            if slot is not None:  # one sampler per slot: a draw depends on the completed trials only
                self.study.sampler = make_sampler(cfg.sampler, slot_seed(cfg.seed, slot, b.others), self.fits)
            with warnings.catch_warnings():  # optuna warns of heartbeats outside Study.optimize: these are ours
                warnings.filterwarnings("ignore", r"Heartbeat of storage is supposed to be used with Study\.optimize",
                                        UserWarning)
                tr = self.study.ask()
            tid = internals.trial_id(tr)
            self.hb.add(tid)  # first the heartbeat, then the worker's name (see recover_stale)
            internals.study_storage(self.study).set_trial_system_attr(tid, WORKER_ATTR, self.st.worker)
            if slot is None:
                slot = tr.user_attrs.get(SLOT_ATTR)
            if slot is None:  # a queued trial without a slot (enqueued by hand)
                slot = -1 - tr.number
            tr.set_user_attr(SLOT_ATTR, int(slot))
            if cfg.trials is not None and cfg.trials - c - b.others <= 4 * cfg.batch and \
                    over_cap(self.study, tr, cfg.trials):
                tr.set_user_attr("over_cap", True)  # another worker took the last places
                self.study.tell(tr, state=TrialState.FAIL)
                self.hb.remove(internals.trial_id(tr))
                return asked, True
            asked.append((tr, suggest_layout(tr, self.plan)))
            tr.set_user_attr(DRAWN_ATTR, True)  # a killed trial is queued again only when drawn
        return asked, False

    def _evaluate(self, asked: list, done: list) -> dict[str, dict]:
        """Screen the batch's new layouts, then judge those entering the top; their rows."""
        tb = time.perf_counter()
        new: dict[str, Layout] = {}
        for _, lay in asked:
            if lay.key not in self.rows and lay.key not in new:
                new[lay.key] = lay
        for key, lay in new.items():
            self.designs[key] = lay.designs
        fresh = screen_layouts(new, self.pool, self.cfg.seed, finite_line(self.sp, self.rows))
        tc = time.perf_counter()
        self.spent["screen_s"] += tc - tb
        if fresh and self.cfg.judge and self.cfg.top > 0:
            pool = {k2: self.rows[k2] for k2 in self.topk}
            missing = [k2 for k2 in pool if k2 not in self.designs]
            if missing:
                params = params_by_key(done)
                for k2 in missing:
                    self.designs[k2] = fixed_layout(self.plan, params[k2]).designs
            pool.update(fresh)
            self.topk = list(judge_top(self.sp, pool, self.designs, self.pool, self.cfg.top, self.cfg.seed)
                             .head(self.cfg.top)["key"])
            fresh = {k2: pool[k2] for k2 in fresh}
        self.spent["judge_s"] += time.perf_counter() - tc
        return fresh

    def _tell(self, asked: list, fresh: dict[str, dict]) -> None:
        td = time.perf_counter()
        first_told: set[str] = set()
        for tr, lay in asked:
            row = fresh.get(lay.key) or self.rows[lay.key]
            try:  # another worker may have failed it as stale (a starved heartbeat)
                with warnings.catch_warnings():  # a retry of a stale trial told halfway inherits its
                    # constraints (optuna's retry callback copies them): the same values, as the same layout
                    warnings.filterwarnings("ignore", r"The constraint value is ignored because this constraint",
                                            UserWarning)
                    for name, v in constraint_values(self.sp, row).items():
                        tr.set_constraint(name, v)
                tr.set_user_attr("key", lay.key)
                for name, v in figure_attrs(row).items():  # each figure on its own, for optuna-dashboard
                    tr.set_user_attr(name, v)
                if lay.key in fresh and lay.key not in first_told:
                    tr.set_user_attr("row", row)
                else:
                    tr.set_user_attr("repeat", True)
                self.study.tell(tr, objective_values(self.sp, row))
                if lay.key in fresh:
                    first_told.add(lay.key)
            except (optuna.exceptions.UpdateFinishedTrialError, RuntimeError) as exc:
                log.warning("trial %d was finished elsewhere (%s): its result is dropped", tr.number, exc)
            self.hb.remove(internals.trial_id(tr))
        self.rows.update(fresh)
        self.spent["tell_s"] += time.perf_counter() - td

    def _queue_local(self, b: _Batch) -> int:
        """Queue neighbours of the incumbents (:mod:`handsearch.design.search.local`) into the
        batch's first :data:`~handsearch.design.search.local.LOCAL_SHARE` free slots; returns
        how many.

        The incumbents are the judged rows of the top, best first; a neighbour already
        evaluated is passed over, and an incumbent whose neighbours all are gives way to the
        next.  Everything here follows from the completed trials: a seeded run stays
        reproducible.
        """
        batch = self.cfg.batch
        first = b.slots[0] // batch
        if first < LOCAL_START:
            return 0
        mine = [s for s in b.slots if s - first * batch < int(batch * LOCAL_SHARE)][: max(0, b.room)]
        if not mine:
            return 0
        params = params_by_key(b.done)
        picked: list[dict] = []
        taken: set[str] = set()
        for key in self.topk:
            if len(picked) == len(mine):
                break
            if self.rows[key]["stage"] in ranking.UNJUDGED or key not in params:
                continue
            if key not in self.moves:
                self.moves[key] = [(nb, fixed_layout(self.plan, nb).key) for nb in neighbours(self.plan, params[key])]
            for nb, k in self.moves[key]:
                if k not in self.rows and k not in taken:
                    taken.add(k)
                    picked.append(nb)
                    if len(picked) == len(mine):
                        break
        for slot, nb in zip(mine, picked):
            self.study.enqueue_trial(nb, user_attrs={SLOT_ATTR: slot, LOCAL_ATTR: True}, skip_if_exists=False)
        return len(picked)

    def _best(self) -> str:
        if not self.rows:
            return "-"
        r = max(self.rows.values(), key=lambda r: (constraints_ok(self.sp, r), objective_values(self.sp, r)))
        return f"{r['primitives_met']} prim, {r['n_actuators']} act"

    # -- the loop
    def run(self) -> dict:
        """Until the study is full or time is up; returns the seconds spent asking (the
        sampler's overhead: drawing, and choosing the local moves), screening, judging and
        telling."""
        from handsearch.design.progress import Bar  # its rate (ETA) excludes the first batch: compilation

        cfg = self.cfg
        bar = Bar(total=cfg.trials, initial=self.n_done, unit="trial", file=sys.stderr, disable=not cfg.progress,
                  desc=f"search {self.sp.name}", dynamic_ncols=True)
        try:
            while not self._stopped():
                b = self._stock()
                if b.room <= 0 and not b.waiting:
                    if b.others:  # other workers are finishing the last trials
                        time.sleep(0.5)
                        continue
                    break
                self._plan_slots(b)
                if cfg.local and cfg.judge and cfg.top > 0 and not b.waiting:
                    tl = time.perf_counter()
                    queued = self._queue_local(b)
                    self.spent["ask_s"] += time.perf_counter() - tl  # choosing local moves is the sampler's work
                    if queued:
                        continue  # ask the queued neighbours with the batch
                ta = time.perf_counter()
                asked, capped = self._ask(b)
                if capped and not asked and not b.others:  # every place is held by a trial that will not run here
                    log.warning("the study holds its %d places (some by trials that failed and were not retried): "
                                "stopping with %d complete", cfg.trials, len(b.done))
                    break
                asked.sort(key=lambda a: a[0].user_attrs[SLOT_ATTR])
                self.spent["ask_s"] += time.perf_counter() - ta
                fresh = self._evaluate(asked, b.done)
                self._tell(asked, fresh)
                bar.update(len(asked))
                bar.set_postfix(distinct=len(self.rows), best=self._best(), refresh=False)
        finally:
            bar.close()
        return self.spent


def search(
    space: str | Path,
    trials: int | None = None,
    timeout: float | str | None = None,
    seed: int | None = None,
    sampler: str = "tpe",
    storage: str | None = None,
    study: str | None = None,
    out: str | Path | None = None,
    jobs: int = 1,
    progress: bool = False,
    top: int | None = None,
    report: bool = True,
    batch: int = BATCH,
    heartbeat: int = 30,
    judge: bool = True,
    distinct: int | None = None,
    local: bool | None = None,
    repair: bool = False,
    storage_retry: float | str = "10m",
) -> SearchResult:
    """Run (or continue) a guided search of the design space file ``space``.

    Parameters
    ----------
    space : path of a design-space file (``.yaml`` or ``.toml``).
    trials : completed trials the study should hold (study-wide cap); default 200 when
        neither ``trials`` nor ``timeout`` is given.
    timeout : stop asking new batches after this long (seconds or ``"8h"``).
    seed : seeds the sampler's batches, the screen and the judge (default: the space's).
    sampler : ``tpe`` (grouped multivariate TPE), ``nsga2``, ``random`` or ``gp``.
    storage : an RDB URL (``postgresql+psycopg2://USER@HOST/DB``) or a journal file; default
        ``OUT/study.log``.
    study : study name (default: the space's name).
    out : output folder (default ``results/<space name>``).
    jobs : worker processes evaluating layouts.
    top : layouts judged into the top and analysed in full (default: the space's ``top``).
    report : write the outputs (:mod:`handsearch.design.search.outputs`) at the end.
    judge : judge the layouts entering the top (off only for benchmarks of the sampler).
    distinct : also stop once the study holds this many distinct layouts (benchmarks).
    local : give part of each batch to neighbours of the best judged layouts
        (:mod:`handsearch.design.search.local`); default on with ``tpe``, off with the others.
    repair : cut a journal broken before its end off at its last good record (a copy is
        kept) and resume; without it such a journal stops the search.  A torn last record
        is always cut off (:mod:`~handsearch.design.search._optuna.journal`).
    storage_retry : how long (seconds or ``"10m"``) to wait for an RDB server that went away
        before stopping with :class:`~handsearch.errors.StorageUnavailable`, no trial half
        told (:class:`~handsearch.design.search._optuna.storage.RetryingStorage`).

    Returns
    -------
    SearchResult
        ``study`` (the optuna study), ``table`` (ranked, one row per distinct layout),
        ``counts``, ``timings``.
    """
    t0 = time.perf_counter()
    if sampler not in SAMPLERS:
        raise HandsearchError(f"--sampler: unknown sampler {sampler!r} (expected one of {', '.join(SAMPLERS)})")
    if jobs < 1:
        raise HandsearchError(f"--jobs must be >= 1, got {jobs}")
    if trials is not None and trials < 1:
        raise HandsearchError(f"--trials must be >= 1, got {trials}")
    timeout_s = parse_duration(timeout)
    retry_s = parse_duration(storage_retry, key="--storage-retry")
    if trials is None and timeout_s is None:
        trials = 200
    path = Path(space)
    sp = load_space(path, search=True)
    seed = sp.seed if seed is None else seed
    top = sp.top if top is None else top
    out = Path(out) if out is not None else Path("results") / sp.name
    out.mkdir(parents=True, exist_ok=True)
    plan = search_plan(sp)
    local = sampler == "tpe" if local is None else bool(local)
    if kernels.fallback_notice():
        log.warning("%s", kernels.fallback_notice())
    config = study_config(sp, seed, sampler, batch, top, local)
    make_sampler(sampler, 0)  # a missing optional dependency fails before any work
    st = open_storage(storage, out, heartbeat, write=True, repair=repair, retry=retry_s)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    cfg = SearchConfig(trials, timeout_s, seed, sampler, batch, top, progress, judge, distinct, local)
    pool = None
    hb = Heartbeat(st)
    try:
        study_obj = open_study(st, study or sp.name, sp, path.read_text(encoding="utf-8"), config,
                               path.suffix == ".toml")
        recover_stale(study_obj, st)
        pool = Pool(jobs, sp, None)
        parts = _Search(study_obj, sp, plan, st, hb, pool, cfg, t0).run()
        t_search = time.perf_counter() - t0
        table, counts, t_out = finish(study_obj, Outputs(sp, plan, out, top, seed, sampler, st.label, report, judge),
                                      pool)
    finally:
        hb.stop()
        if pool is not None:
            pool.close()
        st.close()
    timings = {"search_s": round(t_search, 3), "outputs_s": round(t_out, 3),
               "total_s": round(time.perf_counter() - t0, 3), **{k: round(v, 3) for k, v in parts.items()}}
    return SearchResult(study_obj, table, out, counts, timings, st.label)
