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
from handsearch.report import tables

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
    ranked = judge_top(sp, rows, designs, pool, top, seed) if judge and top > 0 else \
        ranking.rank(pd.DataFrame(list(rows.values())), sp.rank_by, sp.constraints)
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
    ranked = ranking.rank(df, sp.rank_by, sp.constraints)
    ranked = ranked.sort_values(["feasible", "pareto"], ascending=[False, False], kind="mergesort")
    ranked = ranked.reset_index(drop=True)
    ranked["rank"] = np.arange(1, len(ranked) + 1)
    cols = [c for c in ranked.columns if c not in EXTRA] + list(EXTRA)
    counts = {"trials": n_done, "distinct": len(rows), "repeats": n_done - len(rows),
              "failed": len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.FAIL,))),
              "feasible": int(ranked["feasible"].sum()), "pareto": int(ranked["pareto"].sum()),
              "judged": judged, "full": int((ranked["stage"] == "full").sum())}
    extra = {"full": full, "designs": designs, "first": first, "values": vals, "maximise": maxi}
    return ranked[cols], counts, extra


def _plots(out: Path, ranked: pd.DataFrame, sp: Space, extra: dict) -> None:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    names = objective_names(sp)
    maxi = extra["maximise"]
    order = ranked.sort_values("trial", kind="mergesort")
    vals = np.array([objective_values(sp, r) for r in order.to_dict("records")]) if len(order) else np.zeros((0, 1))
    feas = order["feasible"].to_numpy(bool) if len(order) else np.zeros(0, bool)
    # pareto.png: the first two objectives (or the first two rank_by columns)
    cols = [k.column for k in (sp.objectives or sp.rank_by)][:2]
    if len(cols) < 2:
        cols = cols + ["n_actuators" if cols[0] != "n_actuators" else "object_dof"]
    fig, ax = plt.subplots(figsize=(6, 4.5), dpi=90)
    if len(ranked):
        rng = np.random.default_rng(0)
        jit = lambda s: s.to_numpy(float) + rng.uniform(-0.15, 0.15, len(s)) * (s.dtype != float)
        f = ranked["feasible"].to_numpy(bool)
        p = ranked["pareto"].to_numpy(bool)
        ax.scatter(jit(ranked[cols[0]][~f]), jit(ranked[cols[1]][~f]), s=8, c="0.8", label="infeasible")
        ax.scatter(jit(ranked[cols[0]][f & ~p]), jit(ranked[cols[1]][f & ~p]), s=10, c="C0", label="feasible")
        ax.scatter(ranked[cols[0]][p], ranked[cols[1]][p], s=40, c="C3", marker="*", label="Pareto front")
        ax.legend(fontsize=8)
    ax.set_xlabel(cols[0])
    ax.set_ylabel(cols[1])
    ax.set_title(f"{sp.name}: distinct layouts (objectives {', '.join(names)})", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "pareto.png")
    plt.close(fig)
    # convergence.png: best (first objective, feasible) and hypervolume vs distinct evaluations
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.8), dpi=90)
    if len(vals):
        sgn = 1.0 if maxi[0] else -1.0
        v0 = np.where(feas, sgn * vals[:, 0], -np.inf)
        best = np.maximum.accumulate(v0) * sgn
        a1.plot(np.arange(1, len(best) + 1), np.where(np.isfinite(best), best, np.nan))
        fv = np.where(feas[:, None], vals, np.nan)
        ok = ~np.isnan(fv).any(1)
        if ok.any():
            g, hv = hypervolume_curve(vals[ok], maxi)
            a2.plot(np.flatnonzero(ok)[g - 1] + 1, hv)
    a1.set_xlabel("distinct evaluations")
    a1.set_ylabel(f"best {names[0]} (feasible)")
    a2.set_xlabel("distinct evaluations")
    a2.set_ylabel("hypervolume (feasible)")
    fig.suptitle(f"{sp.name}: convergence", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "convergence.png")
    plt.close(fig)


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


def _summary(o: Outputs, counts: dict) -> str:
    """The report's one-paragraph summary of the search."""
    return (f"{counts.get('trials', 0)} trials ({o.sampler}), {counts.get('distinct', 0)} distinct layouts evaluated "
            f"({counts.get('repeats', 0)} repeats cost nothing), {counts.get('feasible', 0)} feasible, "
            f"{counts.get('pareto', 0)} on the Pareto front of {', '.join(objective_names(o.space))}; "
            f"{counts.get('judged', 0)} judged, top {counts.get('full', 0)} fully analysed.")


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
    md = {"raw": "-", "candidates": "-", "unique": "-", "screened": counts.get("distinct", 0),
          "feasible": counts.get("feasible", 0), "full": counts.get("full", 0)}
    details: list[dict] = []
    full_report = o.report and len(ranked) > 0
    if full_report:
        _plots(out, ranked, sp, extra)
        head = ranked.head(o.top)
        hands = _top_hands(o, head, extra["designs"])
        queued = pool.queue(export.draw, export.draw_tasks(head, hands, out))
        details = export.write_top(head, hands, extra["full"], sp, o.seed, out, command="handsearch search")
    export.write_outputs(ranked, out, f"handsearch search {sp.name}", md, details, summary=_summary(o, counts),
                         images=(("pareto.png", "Pareto front"), ("convergence.png", "convergence")),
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
