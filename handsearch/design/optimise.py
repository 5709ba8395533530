"""``handsearch search SPACE``: a guided (optuna) search of a design space, resumable.

How a run goes
--------------
Trials are asked in **batches** of :data:`BATCH`; trial ``i`` of batch ``b`` holds the *slot*
``b·BATCH + i`` (its logical number) and is drawn by a sampler made afresh with a seed from
``(seed, slot)``, so what it draws depends only on the trials completed before the batch
(the storage is the single source of truth: nothing else is carried from one batch to the
next; TPE runs without the constant liar, which would make a draw depend on the batch's
running trials).  Each drawn layout (:mod:`handsearch.design.params`) is looked up by its
canonical key: a layout scored before is **never scored again** (its trial is told the same
values and counted as a repeat).  New layouts are screened one by one (seed ``(seed, crc32
(key))``, so a row depends only on its layout), then every new layout whose screen row
enters the top ``top`` of the ranking gets the numeric **judge**
(:func:`handsearch.design.score.full_scores`: generic figures, finite primitive checks), until the
top holds judged rows only -- the same screen → judge path as ``enumerate``, so a layout's
reported row is the judge's whenever it is in the top.  The trials are then told, in trial
order, with their objective values and constraints (``trial.set_constraint``: a value ``<= 0``
is feasible); the layout's row is stored in the trial's user attributes.

A killed run started again with the same command continues the same study: trials left
``RUNNING`` by the dead worker are failed and their parameters queued again
(:func:`handsearch.design.storage.recover_stale`), and the interrupted batch is completed with the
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
"""

from __future__ import annotations

import json
import logging
import math
import re
import sys
import time
import zlib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import optuna
import pandas as pd
from optuna.trial import TrialState

from handsearch.core import kernels
from handsearch.design import score
from handsearch.design.defaults import BATCH
from handsearch.design.finite import finite_refuted
from handsearch.design.local import LOCAL_SHARE, LOCAL_START, neighbours
from handsearch.design.params import Layout, Plan, layout_catalog, search_plan, suggest_layout
from handsearch.design.samplers import SAMPLERS, FitCache, make_sampler
from handsearch.design.screen import SCREEN_VERSION, screen
from handsearch.design.space import Space, load_space
from handsearch.design.storage import (
    DRAWN_ATTR,
    LOCAL_ATTR,
    REDRAWN_ATTR,
    RETRY_ATTR,
    SLOT_ATTR,
    WORKER_ATTR,
    Heartbeat,
    Store,
    open_storage,
    recover_stale,
)
from handsearch.errors import HandsearchError

__all__ = [
    "BATCH",
    "SAMPLERS",
    "SearchResult",
    "distinct_rows",
    "first_trials",
    "make_sampler",
    "objective_names",
    "objective_values",
    "parse_duration",
    "search",
]

log = logging.getLogger(__name__)
CONFIG_ATTR = "handsearch"  #: study user attribute: what must match to continue a study


@dataclass(frozen=True, slots=True)
class SearchResult:
    """What :func:`search` returns: the optuna study, the ranked table and the counts."""

    study: optuna.Study
    table: pd.DataFrame
    out: Path
    counts: dict
    timings: dict
    storage: str  #: printable (masked) storage label


# --------------------------------------------------------------------- small parsers
def parse_duration(text: str | float | None) -> float | None:
    """Seconds of ``8h``, ``30m``, ``90s``, ``1h30m`` or a plain number of seconds.

    >>> parse_duration("1h30m"), parse_duration("90"), parse_duration(None)
    (5400.0, 90.0, None)
    """
    if text is None:
        return None
    s = str(text).strip().lower()
    try:
        v = float(s)
    except ValueError:
        parts = re.fullmatch(r"(?:(\d+(?:\.\d+)?)h)?(?:(\d+(?:\.\d+)?)m)?(?:(\d+(?:\.\d+)?)s)?", s)
        if not s or parts is None or not any(parts.groups()):
            raise HandsearchError(f"--timeout: must be a duration such as 8h, 30m, 90s or 1h30m, got {text!r}") from None
        h, m, sec = (float(x) if x else 0.0 for x in parts.groups())
        v = 3600 * h + 60 * m + sec
    if not v > 0 or not math.isfinite(v):
        raise HandsearchError(f"--timeout: must be positive, got {text!r}")
    return v


def objective_names(space: Space) -> list[str]:
    """Printable objectives: ``score(rank_by)`` or the columns (``-col``: maximised)."""
    if not space.objectives:
        return ["score(" + ",".join(str(k) for k in space.rank_by) + ")"]
    return [str(k) for k in space.objectives]


def _directions(space: Space) -> list[str]:
    if not space.objectives:
        return ["maximize"]
    return ["maximize" if k.descending else "minimize" for k in space.objectives]


def objective_values(space: Space, row: dict) -> list[float]:
    """Objective values of a row: the ``rank_by`` score or the objective columns.

    The score reads the ``rank_by`` columns as the digits of one number in base 100
    (largest-first columns count up, others down), so a larger score ranks first.
    """
    if space.objectives:
        return [float(row[k.column]) for k in space.objectives]
    n = len(space.rank_by)
    return [float(sum((1 if k.descending else -1) * float(row[k.column]) * 100.0 ** (n - 1 - i)
                      for i, k in enumerate(space.rank_by)))]


def _constraints(space: Space, row: dict) -> dict[str, float]:
    c = space.constraints
    out: dict[str, float] = {}
    for name, col, sign in (("max_actuators", "n_actuators", 1), ("max_joints", "n_joints", 1),
                            ("min_object_dof", "object_dof", -1), ("min_controllable_dof", "controllable_dof", -1),
                            ("max_uncontrollable_dof", "uncontrollable_dof", 1), ("max_idle_dof", "idle_dof", 1),
                            ("min_primitives_met", "primitives_met", -1)):
        bound = getattr(c, name)
        if bound is not None:
            out[name] = float(sign * (row[col] - bound))
    if c.required_primitives:
        out["required_primitives"] = float(len([x for x in str(row["required_missing"]).split(";") if x]))
    if not c.allow_reference_singular:
        out["allow_reference_singular"] = float(bool(row["reference_singular"]))
    return out


def _slot_seed(seed: int, slot: int, others: int) -> int:
    return int(np.random.SeedSequence([seed, slot, others]).generate_state(1)[0] & 0x7FFFFFFF)


def _free_slots(trials, complete: int, batch: int) -> list[int]:
    """Slots (logical trial numbers) of the first batch, from the one holding the
    ``complete``-th trial on, that no trial holds (complete, running or queued)."""
    taken = {t.user_attrs.get(SLOT_ATTR) for t in trials
             if t.state in (TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING)}
    b = complete // batch
    while True:
        free = [s for s in range(b * batch, (b + 1) * batch) if s not in taken]
        if free:
            return free
        b += 1


# ----------------------------------------------------------------------- evaluation
_SPACE: Space | None = None


def _init(space: Space) -> None:
    global _SPACE
    _SPACE = space
    optuna.logging.set_verbosity(optuna.logging.WARNING)


def _plain(v):
    if isinstance(v, np.generic):
        return v.item()
    return v


SCREEN_PART = 8  #: layouts screened per task (a fixed split: it never depends on --jobs)
#: single objective: a new row gets the batched finite test only when its screen score could
#: place it among this many best told values (what a sampler learns from: TPE's good set is at
#: most 25 trials, NSGA-II's population 50).  The test only lowers a score, so a row below
#: that line would stay below it; it keeps stage 'screen' and costs nothing more.
FINITE_GOOD = 50


def _screen_task(task) -> list[tuple[str, dict]]:
    """Screen rows of layouts with the same finger count, after the batched finite test.

    One catalog holds every layout's designs; each row has its own walk generator, seeded
    from ``(seed, crc32(key))``, and the finite test's rows are independent of each other,
    so a row's figures depend on its layout and the seed only.
    """
    items, seed, line = task
    m = len(items[0][1])
    cat = layout_catalog(_SPACE, tuple(d for _, designs, _ in items for d in designs))
    L = np.arange(m * len(items), dtype=np.int64).reshape(len(items), m)
    res = screen(cat, L, row_seeds=[[seed, zlib.crc32(key.encode())] for key, _, _ in items])
    df = score.screen_table(cat, L, res)
    mask = df[score.primitive_columns(_SPACE)].to_numpy(bool)
    worth = np.ones(len(df), bool) if line is None else \
        np.array([objective_values(_SPACE, r)[0] >= line for r in df.to_dict("records")])
    tested = np.flatnonzero(mask.any(1) & worth)
    if len(tested):  # the batched finite test clears first-order false positives, as in enumerate
        score.apply_refuted(df, tested, finite_refuted(cat, L[tested], seed=seed, mask=mask[tested]), _SPACE)
    out = []
    for (key, _, choices), row in zip(items, df.to_dict("records")):
        row = {k: _plain(v) for k, v in row.items()}
        row["key"] = key
        row["choices"] = " ".join(map(str, choices)) if choices is not None else ""
        out.append((key, row))
    return out


def finite_line(space: Space, rows: dict[str, dict]) -> float | None:
    """The score a new row must reach to get the batched finite test (:data:`FINITE_GOOD`);
    ``None`` (test every row) with several objectives."""
    if space.objectives:
        return None
    vals = sorted((objective_values(space, r)[0] for r in rows.values() if _constraints_ok(space, r)), reverse=True)
    return vals[FINITE_GOOD - 1] if len(vals) >= FINITE_GOOD else -math.inf


def screen_layouts(new: dict[str, Layout], ev: Evaluator, seed: int, line: float | None = None) -> dict[str, dict]:
    """Screen rows of the ``new`` layouts, by finger count in parts of :data:`SCREEN_PART`,
    in the workers; rows scoring at least ``line`` (:func:`finite_line`) get the finite test."""
    tasks = []
    for m in sorted({len(lay.designs) for lay in new.values()}):
        items = [(k, lay.designs, lay.choices) for k, lay in new.items() if len(lay.designs) == m]
        tasks += [(items[i:i + SCREEN_PART], seed, line) for i in range(0, len(items), SCREEN_PART)]
    return {k: row for part in ev.map(_screen_task, tasks) for k, row in part}


def _judge_task(task) -> tuple[str, dict]:
    key, designs, row, seed, analyse = task
    cat = layout_catalog(_SPACE, designs)
    r = dict(row, choices=" ".join(str(i) for i in range(len(designs))))
    vals = score.full_scores(cat, pd.Series(r), seed=seed, analyse=analyse)
    return key, json.loads(json.dumps(vals, default=_plain))


class Evaluator:
    """Screens and judges layouts, in this process or in a pool of ``jobs`` workers."""

    def __init__(self, space: Space, jobs: int) -> None:
        self.jobs = jobs
        _init(space)  # single tasks run here
        self._pool = ProcessPoolExecutor(max_workers=jobs, initializer=_init, initargs=(space,)) if jobs > 1 else None

    def map(self, fn, tasks):
        if self._pool is None or len(tasks) <= 1:
            return [fn(t) for t in tasks]
        return list(self._pool.map(fn, tasks, chunksize=1))

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None


def judge_top(space: Space, rows: dict[str, dict], designs: dict[str, tuple], ev: Evaluator,
              top: int, seed: int) -> pd.DataFrame:
    """Judge the rows entering the top ``top`` until it holds judged rows only; ranked table."""
    while True:
        df = score.rank(pd.DataFrame(list(rows.values())), space.rank_by, space.constraints)
        need = [k for k in df.head(top)["key"] if rows[k]["stage"] in score.UNJUDGED]
        if not need:
            return df
        log.info("judging %d layout(s) entering the top %d", len(need), top)
        for k, vals in ev.map(_judge_task, [(k, designs[k], rows[k], seed, False) for k in need]):
            vals.pop("primitive_results", None)
            rows[k] = {**rows[k], **{c: v for c, v in vals.items() if c in rows[k]}}


# ------------------------------------------------------------------------- the study
def _config(space: Space, seed: int, sampler: str, batch: int, top: int, local: bool = True) -> dict:
    return {"space_sha256": space.digest, "seed": seed, "sampler": sampler, "batch": batch, "top": top,
            "objectives": objective_names(space), "directions": _directions(space), "local": local,
            "screen": SCREEN_VERSION, "kernels": kernels.path()}


def _open_study(st: Store, name: str, space: Space, text: str, config: dict, toml: bool) -> optuna.Study:
    try:
        study = optuna.create_study(study_name=name, storage=st.storage, directions=config["directions"],
                                    load_if_exists=True)
    except ValueError as exc:  # directions differ from the stored study's
        raise HandsearchError(f"study {name!r} in {st.label}: {exc}") from None
    old = study.user_attrs.get(CONFIG_ATTR)
    if old is None:
        study.set_user_attr(CONFIG_ATTR, config)
        study.set_user_attr("space_text", text)
        study.set_user_attr("space_source", space.source)
        study.set_user_attr("space_toml", toml)
    elif old != config:
        diff = ", ".join(f"{k} {old.get(k)!r} (now {v!r})" for k, v in config.items() if old.get(k) != v)
        hint = (" (the screen's kernel path: numba gives 'compiled', HANDSEARCH_KERNELS=numpy forces 'numpy')"
                if old.get("kernels") != config.get("kernels") else "")
        raise HandsearchError(f"study {name!r} in {st.label} was started with another {diff}{hint}: "
                              "run with the same settings to continue it, or give --study NAME or --out DIR")
    return study


def _logical(t) -> tuple[int, int]:
    """A trial's place in the run: its slot (kept by a retry), then its number."""
    return (t.user_attrs.get(SLOT_ATTR, -1 - t.number), t.number)


def first_trials(done) -> dict[str, optuna.trial.FrozenTrial]:
    """Per key, the completed trial of the lowest slot that drew it (the same after a kill and
    resume: the trial number of a retry is not)."""
    out: dict = {}
    for t in done:
        k = t.user_attrs.get("key")
        if k is not None and (k not in out or _logical(t) < _logical(out[k])):
            out[k] = t
    return out


def distinct_rows(study: optuna.Study) -> tuple[dict[str, dict], dict[str, int], int]:
    """Rows of the distinct layouts of a study, the slot (logical trial number) of the first
    trial that drew each, and the number of completed trials."""
    rows: dict[str, dict] = {}
    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    for t in done:
        k = t.user_attrs.get("key")
        if k is not None and k not in rows and "row" in t.user_attrs:
            rows[k] = t.user_attrs["row"]
    first = {k: _logical(t)[0] for k, t in first_trials(done).items()}
    return rows, first, len(done)


def _fixed_layout(plan: Plan, params: dict) -> Layout:
    return suggest_layout(optuna.trial.FixedTrial(params), plan)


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
    report : write the outputs (:mod:`handsearch.design.outputs`) at the end.
    judge : judge the layouts entering the top (off only for benchmarks of the sampler).
    distinct : also stop once the study holds this many distinct layouts (benchmarks).
    local : give part of each batch to neighbours of the best judged layouts
        (:mod:`handsearch.design.local`); default on with ``tpe``, off with the others.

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
    config = _config(sp, seed, sampler, batch, top, local)
    make_sampler(sampler, 0)  # a missing optional dependency fails before any work
    st = open_storage(storage, out, heartbeat)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    ev = None
    hb = Heartbeat(st)
    try:
        study_obj = _open_study(st, study or sp.name, sp, path.read_text(encoding="utf-8"), config,
                                path.suffix == ".toml")
        recover_stale(study_obj, st)
        ev = Evaluator(sp, jobs)
        parts = _loop(study_obj, sp, plan, st, hb, ev, trials, timeout_s, t0, seed, sampler, batch, top, progress,
                      judge, distinct, local)
        t_search = time.perf_counter() - t0
        from handsearch.design.outputs import finish

        table, counts, t_out = finish(study_obj, sp, plan, ev, out, top, seed, sampler, report=report,
                                      judge=judge, storage_label=st.label)
    finally:
        hb.stop()
        if ev is not None:
            ev.close()
        st.close()
    timings = {"search_s": round(t_search, 3), "outputs_s": round(t_out, 3),
               "total_s": round(time.perf_counter() - t0, 3), **{k: round(v, 3) for k, v in parts.items()}}
    return SearchResult(study_obj, table, out, counts, timings, st.label)


def _loop(study, sp, plan, st, hb, ev, trials, timeout_s, t0, seed, sampler, batch, top, progress, judge,
          distinct=None, local=True) -> dict:
    """The ask → screen → judge → tell loop; returns seconds spent asking (the sampler's
    overhead: drawing, and choosing the local moves), screening, judging and telling."""
    from tqdm import tqdm

    spent = {"ask_s": 0.0, "screen_s": 0.0, "judge_s": 0.0, "tell_s": 0.0}
    fits = FitCache()  # the batch's samplers share one fit of the completed trials
    moves: dict[str, list] = {}  # neighbours of the incumbents (design/local.py), by key

    rows, _, n_done = distinct_rows(study)
    designs: dict[str, tuple] = {}
    topk = _top_keys(sp, rows, top) if judge else []
    bar = tqdm(total=trials, initial=n_done, unit="trial", file=sys.stderr, disable=not progress,
               desc=f"search {sp.name}", dynamic_ncols=True)
    try:
        while True:
            if timeout_s is not None and time.perf_counter() - t0 >= timeout_s:
                break
            if distinct is not None and len(rows) >= distinct:
                break
            recover_stale(study, st)
            everything = study.get_trials(deepcopy=False)
            done = [t for t in everything if t.state == TrialState.COMPLETE]
            others = sum(1 for t in everything if t.state == TrialState.RUNNING)
            c = len(done)
            waiting = sum(1 for t in everything if t.state == TrialState.WAITING)
            room = batch if trials is None else trials - c - others - waiting
            if room <= 0 and not waiting:
                if others:  # other workers are finishing the last trials
                    time.sleep(0.5)
                    continue
                break
            slots = _free_slots(everything, c, batch)
            fresh_slots = slots[: max(0, room)]
            queued = [t.user_attrs.get(SLOT_ATTR) for t in everything if t.state == TrialState.WAITING]
            queued = [q for q in queued if q is not None and q >= 0]
            if queued:  # queued trials (retries, local moves) finish their own batch first: a
                # later batch's slots are drawn only once this one is told, as in a run never killed
                fresh_slots = [q for q in fresh_slots if q // batch == min(queued) // batch]
            # rows other workers told since the last batch
            for t in done:
                key = t.user_attrs.get("key")
                if key is not None and key not in rows and "row" in t.user_attrs:
                    rows[key] = t.user_attrs["row"]
            if local and judge and top > 0 and not waiting:
                tl = time.perf_counter()
                queued = _queue_local(study, plan, rows, topk, slots, room, batch, done, moves)
                spent["ask_s"] += time.perf_counter() - tl  # choosing local moves is the sampler's work
                if queued:
                    continue  # ask the queued neighbours with the batch
            asked: list[tuple[optuna.Trial, Layout]] = []
            plan_asks = [None] * waiting + fresh_slots  # queued trials first (optuna pops them first)
            capped = False
            ta = time.perf_counter()
            for slot in plan_asks:
                if slot is not None:  # one sampler per slot: a draw depends on the completed trials only
                    study.sampler = make_sampler(sampler, _slot_seed(seed, slot, others), fits)
                tr = study.ask()
                hb.add(tr._trial_id)  # first the heartbeat, then the worker's name (see recover_stale)
                study._storage.set_trial_system_attr(tr._trial_id, WORKER_ATTR, st.worker)
                if slot is None:
                    slot = tr.user_attrs.get(SLOT_ATTR)
                if slot is None:  # a queued trial without a slot (enqueued by hand)
                    slot = -1 - tr.number
                tr.set_user_attr(SLOT_ATTR, int(slot))
                if trials is not None and trials - c - others <= 4 * batch and _over_cap(study, tr, trials):
                    tr.set_user_attr("over_cap", True)  # another worker took the last places
                    study.tell(tr, state=TrialState.FAIL)
                    hb.remove(tr._trial_id)
                    capped = True
                    break
                asked.append((tr, suggest_layout(tr, plan)))
                tr.set_user_attr(DRAWN_ATTR, True)  # a killed trial is queued again only when drawn
            if capped and not asked and not others:  # every place is held by a trial that will not run here
                log.warning("the study holds its %d places (some by trials that failed and were not retried): "
                            "stopping with %d complete", trials, c)
                break
            asked.sort(key=lambda a: a[0].user_attrs[SLOT_ATTR])
            tb = time.perf_counter()
            spent["ask_s"] += tb - ta
            new: dict[str, Layout] = {}
            for _, lay in asked:
                if lay.key not in rows and lay.key not in new:
                    new[lay.key] = lay
            for key, lay in new.items():
                designs[key] = lay.designs
            fresh = screen_layouts(new, ev, seed, finite_line(sp, rows))
            tc = time.perf_counter()
            spent["screen_s"] += tc - tb
            if fresh and judge and top > 0:
                pool = {k2: rows[k2] for k2 in topk}
                missing = [k2 for k2 in pool if k2 not in designs]
                if missing:
                    params = _params_by_key(done)
                    for k2 in missing:
                        designs[k2] = _fixed_layout(plan, params[k2]).designs
                pool.update(fresh)
                topk = list(judge_top(sp, pool, designs, ev, top, seed).head(top)["key"])
                fresh = {k2: pool[k2] for k2 in fresh}
            td = time.perf_counter()
            spent["judge_s"] += td - tc
            first_told: set[str] = set()
            for tr, lay in asked:
                row = fresh.get(lay.key) or rows[lay.key]
                try:  # another worker may have failed it as stale (a starved heartbeat)
                    for name, v in _constraints(sp, row).items():
                        tr.set_constraint(name, v)
                    tr.set_user_attr("key", lay.key)
                    if lay.key in fresh and lay.key not in first_told:
                        tr.set_user_attr("row", row)
                    else:
                        tr.set_user_attr("repeat", True)
                    study.tell(tr, objective_values(sp, row))
                    if lay.key in fresh:
                        first_told.add(lay.key)
                except (optuna.exceptions.UpdateFinishedTrialError, RuntimeError) as exc:
                    log.warning("trial %d was finished elsewhere (%s): its result is dropped", tr.number, exc)
                hb.remove(tr._trial_id)
            rows.update(fresh)
            spent["tell_s"] += time.perf_counter() - td
            bar.update(len(asked))
            bar.set_postfix(distinct=len(rows), best=_fmt_best(sp, rows, top), refresh=False)
    finally:
        bar.close()
    return spent


def _queue_local(study, plan: Plan, rows: dict, incumbents: list[str], slots: list[int], room: int, batch: int,
                 done, moves: dict) -> int:
    """Queue neighbours of the incumbents (:mod:`handsearch.design.local`) into the batch's
    first :data:`~handsearch.design.local.LOCAL_SHARE` free slots; returns how many.

    The incumbents are the judged rows of the top, best first; a neighbour already
    evaluated is passed over, and an incumbent whose neighbours all are gives way to the
    next.  Everything here follows from the completed trials: a seeded run stays
    reproducible.
    """
    b = slots[0] // batch
    if b < LOCAL_START:
        return 0
    mine = [s for s in slots if s - b * batch < int(batch * LOCAL_SHARE)][: max(0, room)]
    if not mine:
        return 0
    params = _params_by_key(done)
    picked: list[dict] = []
    taken: set[str] = set()
    for key in incumbents:
        if len(picked) == len(mine):
            break
        if rows[key]["stage"] in score.UNJUDGED or key not in params:
            continue
        if key not in moves:
            moves[key] = [(nb, _fixed_layout(plan, nb).key) for nb in neighbours(plan, params[key])]
        for nb, k in moves[key]:
            if k not in rows and k not in taken:
                taken.add(k)
                picked.append(nb)
                if len(picked) == len(mine):
                    break
    for slot, nb in zip(mine, picked):
        study.enqueue_trial(nb, user_attrs={SLOT_ATTR: slot, LOCAL_ATTR: True}, skip_if_exists=False)
    return len(picked)


def _fmt_best(sp: Space, rows: dict, top: int) -> str:
    if not rows:
        return "-"
    r = max(rows.values(), key=lambda r: (_constraints_ok(sp, r), objective_values(sp, r)))
    return f"{r['primitives_met']} prim, {r['n_actuators']} act"


def _constraints_ok(sp: Space, row: dict) -> bool:
    return all(v <= 0 for v in _constraints(sp, row).values())


def _top_keys(sp: Space, rows: dict, top: int) -> list[str]:
    if not rows or top <= 0:
        return []
    df = score.rank(pd.DataFrame(list(rows.values())), sp.rank_by, sp.constraints)
    return list(df.head(top)["key"])


def _root(t, by_number: dict) -> int:
    """The number of the first trial of ``t``'s retry chain (``t`` itself when not a retry)."""
    seen = set()
    while t.number not in seen:
        seen.add(t.number)
        first = t.system_attrs.get("failed_trial", t.user_attrs.get(RETRY_ATTR))
        if first is None or first not in by_number:
            return t.number
        t = by_number[first]
    return t.number


def _over_cap(study, tr, cap: int) -> bool:
    """The study-wide trial cap: ``tr`` is beyond it when ``cap`` *places* that come before
    its own are taken.

    A place is a trial's retry chain, numbered by its first trial: a retry takes the place of
    the trial it repeats (so a worker killed mid-trial has its trials retried even when other
    workers asked fresh trials meanwhile), and a trial failed as stale holds its place until
    its retry is queued.  Trials failed over the cap, or failed to be drawn afresh
    (:data:`~handsearch.design.storage.REDRAWN_ATTR`), hold none.
    """
    everything = study.get_trials(deepcopy=False)
    by_number = {t.number: t for t in everything}
    mine = _root(by_number.get(tr.number, tr), by_number)
    held = set()
    for t in everything:
        if t.number == tr.number:
            continue
        if t.state == TrialState.FAIL and (t.user_attrs.get("over_cap") or t.user_attrs.get(REDRAWN_ATTR)):
            continue
        if t.state in (TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING, TrialState.FAIL):
            r = _root(t, by_number)
            if r < mine:
                held.add(r)
    return len(held) >= cap


def _params_by_key(done) -> dict[str, dict]:
    """Per key, the parameters of :func:`first_trials`' trial: several parameter sets can give
    one canonical layout (palm symmetries), and this choice -- with what is built from it,
    the judge's hand and the local moves -- is the same after a kill and resume."""
    return {k: t.params for k, t in first_trials(done).items()}


__all__ += ["RETRY_ATTR", "Evaluator", "judge_top"]
