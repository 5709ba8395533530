"""The outputs of a search, built from its study alone (``handsearch report RUN`` reruns this).

Files in the run folder (``results/README.md`` documents them): ``ranked.csv``,
``ranked.parquet``, ``ranked.md``, ``report.html``, ``pareto.png``, ``convergence.png``,
``figures/rank-0001.png`` …, ``hands/rank-0001.yaml`` …, ``manifest.json`` and the study
itself (``study.log`` unless ``--storage`` put it elsewhere).  ``full/`` caches the full
analyses of the top (delete it freely).

The table has the columns of ``enumerate`` plus ``trial`` (the position, among completed
trials, of the first trial that drew the layout), ``pareto`` (on the Pareto front of the
objectives among feasible layouts) and ``sampler``; rows are ranked feasible first, then the
Pareto front, then ``rank_by``, then the key.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import optuna
import pandas as pd

from handsearch.core import kernels
from handsearch.design import export, layouts, ranking
from handsearch.design.judge.cache import JudgeCache
from handsearch.design.search._evaluate import JudgeTask, judge_task, judge_top
from handsearch.design.search._optuna.storage import LOCAL_ATTR, mask_url, open_storage
from handsearch.design.search._study import distinct_rows, first_trials, fixed_layout, params_by_key
from handsearch.design.search.hypervolume import hypervolume
from handsearch.design.search.objectives import objective_names, objective_values
from handsearch.design.search.params import Plan, layout_catalog, search_plan
from handsearch.design.space import Space, loads
from handsearch.design.workers import Pool
from handsearch.errors import HandsearchError
from handsearch.report import plots, tables

__all__ = ["finish", "hypervolume_curve", "pareto_mask", "rebuild"]

log = logging.getLogger(__name__)
EXTRA = ("trial", "pareto", "sampler")


def pareto_mask(values: np.ndarray, maximise: list[bool]) -> np.ndarray:
    """Rows of ``values`` (n, k) that no other row dominates.

    >>> pareto_mask(np.array([[1, 1], [2, 0], [0, 0], [1, 1]]), [True, True]).tolist()
    [True, True, False, True]
    """
    v = np.asarray(values, dtype=float) * np.where(maximise, 1.0, -1.0)
    n = len(v)
    keep = np.ones(n, bool)
    for i in range(n):
        dom = (v >= v[i]).all(1) & (v > v[i]).any(1)
        keep[i] = not dom.any()
    return keep


def hypervolume_curve(values: np.ndarray, maximise: list[bool], points: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """Hypervolume of the front of the first ``n`` rows, for ``n`` on a grid of ``points``."""
    v = -np.asarray(values, dtype=float) * np.where(maximise, 1.0, -1.0)  # minimisation
    if not len(v):
        return np.zeros(0, int), np.zeros(0)
    ref = v.max(0) + 1.0
    grid = np.unique(np.linspace(1, len(v), min(points, len(v))).astype(int))
    hv = [hypervolume(v[:n], ref) for n in grid]
    return grid, np.array(hv)


def _table(study: optuna.Study, sp: Space, plan: Plan, pool: Pool, top: int, seed: int, sampler: str,
           judge: bool, cache: JudgeCache | None) -> tuple[pd.DataFrame, dict, dict]:
    rows, first, n_done = distinct_rows(study)
    if not rows:
        return pd.DataFrame(columns=list(ranking.COLUMNS) + list(EXTRA)), {}, {"trials": n_done}
    done = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    params = params_by_key(done)
    designs = {k: fixed_layout(plan, params[k]).designs for k in rows}
    ranked = judge_top(sp, rows, designs, pool, top, seed, first) if judge and top > 0 else \
        ranking.rank(pd.DataFrame(list(rows.values())), sp.rank_by, sp.constraints, ties=False)
    judged = int((~ranked["stage"].isin(ranking.UNJUDGED)).sum())
    # the full analysis of the final top (cached per key and seed)
    full: dict[str, dict] = {}
    keys = list(ranked.head(top)["key"]) if judge else []
    todo = []
    for k in keys:
        got = cache.get("full", seed, k) if cache is not None else None
        if got is not None:
            full[k] = got
        else:
            todo.append(k)
    for k, vals in pool.map(judge_task, [JudgeTask(k, designs[k], rows[k], seed, True) for k in todo]):
        full[k] = cache.put("full", seed, k, vals) if cache is not None else vals
    for k, vals in full.items():
        rows[k] = {**rows[k], **{c: v for c, v in vals.items() if c in rows[k]}}
    df = pd.DataFrame(list(rows.values()))
    df["trial"] = [first[k] for k in df["key"]]
    feas, _ = ranking.feasibility(df, sp.constraints)
    maxi = [k.descending for k in sp.objectives] if sp.objectives else [True]
    vals = np.array([objective_values(sp, r) for r in df.to_dict("records")])
    par = np.zeros(len(df), bool)
    idx = np.flatnonzero(feas.values)
    if len(idx):
        par[idx] = pareto_mask(vals[idx], maxi)
    df["pareto"] = par
    # who drew the layout first: the sampler, or a local move (design/local.py)
    firsts = first_trials(done)
    df["sampler"] = ["local" if firsts[k].user_attrs.get(LOCAL_ATTR) else sampler for k in df["key"]]
    # exact ties in the order the search first drew them (optuna's best trial is the first of its ties)
    ranked = ranking.rank(df, sp.rank_by, sp.constraints, ties=False, tiebreak="trial")
    ranked = ranked.sort_values(["feasible", "pareto"], ascending=[False, False], kind="mergesort")
    ranked = ranked.reset_index(drop=True)
    ranked["rank"] = np.arange(1, len(ranked) + 1)
    cols = [c for c in ranked.columns if c not in EXTRA] + list(EXTRA)
    counts = {"trials": n_done, "distinct": len(rows), "repeats": n_done - len(rows),
              "failed": len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.FAIL,))),
              "feasible": int(ranked["feasible"].sum()), "pareto": int(ranked["pareto"].sum()),
              "judged": judged, "full": int((ranked["stage"] == "full").sum())}
    extra = {"full": full, "designs": designs, "first": first, "values": vals, "maximise": maxi, "trials": n_done}
    return ranked[cols], counts, extra


def _plots(out: Path, ranked: pd.DataFrame, sp: Space, extra: dict) -> None:
    """``pareto.png`` and ``convergence.png`` (:mod:`handsearch.report.plots`)."""
    plots.search_plots(ranked, out, sp.objectives, sp.rank_by, sp.name, trials=extra.get("trials"),
                       hypervolume=hypervolume)


@dataclass(frozen=True, slots=True)
class Outputs:
    """What :func:`finish` builds: the space and its plan, the run folder and the study's
    settings (``top``, ``seed``, ``sampler``); ``report``: the hand files, drawings, plots and
    report (else only the tables and the manifest); ``judge``: judge and analyse the top."""

    space: Space
    plan: Plan
    out: Path
    top: int
    seed: int
    sampler: str
    storage_label: str = ""
    report: bool = True
    judge: bool = True


UNIQUE_COUNT_MAX = 1_000_000  #: candidate layouts up to which a search counts the space's unique layouts (~1 s)


def _space_counts(o: Outputs) -> dict:
    """The space's ``raw`` option combinations and ``candidates`` (a discrete space's catalog
    has them), and its ``unique`` layouts after palm symmetries when the catalog is small
    enough to stream (:data:`UNIQUE_COUNT_MAX` candidates); nothing for a continuous space."""
    cat = o.plan.catalog
    if cat is None:
        return {}
    out = {"raw": int(cat.raw), "candidates": int(sum(cat.segment_sizes))}
    if out["candidates"] <= UNIQUE_COUNT_MAX:
        out["unique"] = int(layouts.counts(cat).unique)
    return out


def _coverage(counts: dict) -> str:
    """How much of the space the search saw: its distinct layouts out of the space's."""
    n = counts.get("distinct", 0)
    if "unique" in counts:
        u = counts["unique"]
        return f"{n:,} of the space's {u:,} layouts ({100.0 * n / u:.0f} %) evaluated" if u else "an empty space"
    if "candidates" in counts:
        return (f"{n:,} of at most {counts['candidates']:,} candidate layouts evaluated (the count after palm "
                f"symmetries is not computed for a space of more than {UNIQUE_COUNT_MAX:,} candidates)")
    return f"{n:,} distinct layouts evaluated, out of an unknown number (the space has continuous parameters)"


def _summary(o: Outputs, counts: dict) -> str:
    """The report's one-paragraph summary of the search (``counts`` with the space's, :func:`_space_counts`)."""
    front = ", ".join(objective_names(o.space)) if o.space.objectives else "the rank_by score (one objective)"
    return (f"{counts.get('trials', 0)} trials ({o.sampler}), {counts.get('distinct', 0)} distinct layouts evaluated "
            f"({counts.get('repeats', 0)} repeats cost nothing), {counts.get('feasible', 0)} feasible, "
            f"{counts.get('pareto', 0)} on the Pareto front of {front}; "
            f"{counts.get('judged', 0)} judged, top {counts.get('full', 0)} fully analysed. "
            f"Coverage: {_coverage(counts)}.")


def _top_hands(o: Outputs, head: pd.DataFrame, designs: dict) -> dict:
    """The hands of the top rows, by key, named by rank (each from its own drawn designs)."""
    hands = {}
    for _, r in head.iterrows():
        d = designs[r["key"]]
        hands[r["key"]] = layouts.build_hand(layout_catalog(o.space, d), list(range(len(d))),
                                             actuated=tuple(str(r["actuated"]).split()),
                                             name=f"{o.space.name}-rank-{int(r['rank']):04d}")
    return hands


def _manifest(o: Outputs, study: optuna.Study, ranked: pd.DataFrame, counts: dict) -> dict:
    """``manifest.json`` of a search (documented in ``results/README.md``)."""
    sp = o.space
    return {
        "command": "search", "space": sp.source, "space_name": sp.name, "space_sha256": sp.digest, "seed": o.seed,
        "top": o.top, "sampler": o.sampler, "objectives": objective_names(sp), "study": study.study_name,
        "storage": mask_url(o.storage_label), "counts": counts, "columns": list(ranked.columns),
        "rank_by": [str(k) for k in sp.rank_by], "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "kernels": kernels.path(),
    }


def finish(study: optuna.Study, o: Outputs, pool: Pool) -> tuple[pd.DataFrame, dict, float]:
    """Build the ranked table from the study and write every output; returns table, counts, seconds."""
    t0 = time.perf_counter()
    sp, out = o.space, Path(o.out)
    ranked, counts, extra = _table(study, sp, o.plan, pool, o.top, o.seed, o.sampler, o.judge,
                                   JudgeCache(out) if o.report else None)
    counts.update(_space_counts(o))
    # exact ties among rows equal on every criterion of the search's order (feasible, pareto, rank_by)
    ranking.mark_ties(ranked, [("feasible", True), ("pareto", True)] + [(k.column, k.descending) for k in sp.rank_by],
                      by="trial")
    attrs = ranked.attrs
    ranked = ranked[[c for c in ranking.COLUMNS if c in ranked.columns]
                    + [c for c in ranked.columns if c not in ranking.COLUMNS and c not in EXTRA] + list(EXTRA)]
    ranked.attrs = attrs
    ranked.attrs["run"] = ranking.run_context(sp, o.seed)
    md = {**{k: counts[k] for k in ("raw", "candidates", "unique") if k in counts},
          "trials": counts.get("trials", 0), "distinct": counts.get("distinct", 0),
          "screened": counts.get("distinct", 0), "feasible": counts.get("feasible", 0), "full": counts.get("full", 0)}
    details: list[dict] = []
    full_report = o.report and len(ranked) > 0
    if full_report:
        _plots(out, ranked, sp, extra)
        head = ranked.head(o.top)
        hands = _top_hands(o, head, extra["designs"])
        queued = pool.queue(export.draw, export.draw_tasks(head, hands, out, export.motions(sp)))
        details = export.write_top(head, hands, extra["full"], sp, o.seed, out, command="handsearch search")
    export.write_outputs(ranked, out, f"handsearch search {sp.name}", md, details, summary=_summary(o, counts),
                         images=(("pareto.png", "Pareto front" if len(sp.objectives) > 1 else "best against trials"),
                                 ("convergence.png", "convergence")),
                         report=full_report)
    if full_report:
        pool.finish(queued)
    tables.write_manifest(out, _manifest(o, study, ranked, counts))
    return ranked, counts, time.perf_counter() - t0


def rebuild(run: str | Path, storage: str | None = None, study: str | None = None, jobs: int = 1,
            top: int | None = None) -> tuple[pd.DataFrame, dict, Path]:
    """``handsearch report RUN``: rebuild a search's outputs from its study alone."""
    out = Path(run)
    if storage is None and not (out / "study.log").exists():
        raise HandsearchError(f"{out}: no study.log here (give the run folder of a search, "
                              "or --storage URL --study NAME)")
    st = open_storage(storage, out)
    try:
        names = [s.study_name for s in optuna.get_all_study_summaries(st.storage, include_best_trial=False)]
        if study is None:
            if len(names) != 1:
                raise HandsearchError(f"{st.label}: holds {len(names)} studies ({', '.join(names) or 'none'}): "
                                      "give --study NAME")
            study = names[0]
        if study not in names:
            raise HandsearchError(f"{st.label}: no study {study!r} (studies: {', '.join(names) or 'none'})")
        s = optuna.load_study(study_name=study, storage=st.storage)
        cfg = s.user_attrs.get("handsearch")
        if cfg is None:
            raise HandsearchError(f"study {study!r} in {st.label} was not made by handsearch search")
        sp = loads(s.user_attrs["space_text"], s.user_attrs.get("space_source", "<study>"),
                   toml=bool(s.user_attrs.get("space_toml")), search=True)
        with Pool(jobs, sp, None) as pool:
            o = Outputs(sp, search_plan(sp), out, cfg["top"] if top is None else top, cfg["seed"], cfg["sampler"],
                        st.label)
            table, counts, _ = finish(s, o, pool)
    finally:
        st.close()
    return table, counts, out
