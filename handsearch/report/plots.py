"""Plots of a search (matplotlib, Agg): ``pareto.png`` and ``convergence.png``.

Pure functions of the ranked table (columns of ``ranked.csv``: the figures, ``rank``,
``feasible``, ``pareto``, ``trial``), the space's objectives and ``rank_by`` (each a
``RankKey`` or its text, ``-col`` for a maximised column) and the output folder.  Every axis
is a physical figure of the layouts (object DOF, primitives met, actuators, dexterity …),
never the search's encoded score; count axes have integer ticks; points are never jittered:
layouts that share a point make it larger and are counted beside it (``×3``).

* several objectives: ``pareto.png`` is the front (every pair of the first four objectives),
  each front point labelled by the ranks of its layouts; ``convergence.png`` the best value
  of each objective and the hypervolume of the feasible front against trials;
* one objective (one column, or the ``rank_by`` score): there is no front, so
  ``pareto.png`` shows the figures of the best feasible layout so far against trials (a
  layout's first trial marked where it took the lead, the repeats -- trials that drew a
  layout seen before -- marked on the axis), and ``convergence.png`` the final rank of the
  best layout so far and the distinct layouts found against trials.

Examples
--------
>>> import pandas as pd
>>> df = pd.DataFrame({"rank": [1, 2, 3], "trial": [4, 0, 2], "feasible": [True, True, False],
...                    "pareto": [True, False, False], "primitives_met": [2, 1, 0], "n_actuators": [4, 4, 6]})
>>> objective_keys(["-primitives_met", "n_actuators"])
[('primitives_met', True), ('n_actuators', False)]
>>> best_so_far(df, [("primitives_met", True)], trials=6).tolist()  # row of the best after each trial
[1, 1, 1, 1, 0, 0]
>>> repeats(df, 6).tolist()
[1, 3, 5]
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from handsearch.core.files import atomic_savefig

__all__ = ["COUNT_COLUMNS", "LABELS", "best_so_far", "convergence_figure", "convergence_plot", "figure_label",
           "objective_keys", "pareto_figure", "pareto_plot", "repeats", "search_plots"]

#: columns whose values are counts: integer ticks
COUNT_COLUMNS = frozenset({"object_dof", "controllable_dof", "uncontrollable_dof", "idle_dof", "cgk_mobility",
                           "n_fingers", "n_joints", "n_actuators", "primitives_met", "ref_object_dof",
                           "ref_uncontrollable_dof", "ref_idle_dof"})
#: axis words of the figures
LABELS = {"object_dof": "object DOF", "controllable_dof": "controllable DOF",
          "uncontrollable_dof": "uncontrollable DOF", "idle_dof": "idle DOF", "cgk_mobility": "CGK mobility",
          "n_fingers": "fingers", "n_joints": "joints", "n_actuators": "actuators", "primitives_met": "primitives met",
          "dexterity": "dexterity (σmin/σmax)"}
DPI = 150
_FRONT, _FEAS, _INFEAS = "#d62728", "#1f77b4", "0.72"


def objective_keys(keys) -> list[tuple[str, bool]]:
    """``(column, maximise)`` of each key: a ``RankKey`` (``column``, ``descending``), its text
    (``-col``: maximised) or a pair."""
    out = []
    for k in keys:
        if hasattr(k, "column"):
            out.append((str(k.column), bool(k.descending)))
        elif isinstance(k, str):
            out.append((k.lstrip("-"), k.startswith("-")))
        else:
            out.append((str(k[0]), bool(k[1])))
    return out


def figure_label(column: str, maximise: bool | None = None) -> str:
    """An axis label: the figure's words, and which way is better."""
    words = LABELS.get(column, column.replace("_", " "))
    return words if maximise is None else f"{words} ({'↑' if maximise else '↓'} better)"


def _is_count(df: pd.DataFrame, column: str) -> bool:
    s = df[column]
    if column in COUNT_COLUMNS or pd.api.types.is_integer_dtype(s) or pd.api.types.is_bool_dtype(s):
        return True
    v = pd.to_numeric(s, errors="coerce").dropna().to_numpy(float)
    return bool(len(v)) and bool(np.all(v == np.round(v))) and column != "dexterity"


def _integer_ticks(axis) -> None:
    from matplotlib.ticker import MaxNLocator

    axis.set_major_locator(MaxNLocator(integer=True, min_n_ticks=2))


def _count_axis(ax, values) -> None:
    """Integer ticks on a count axis, half a unit of room about its values (a constant: ±1)."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    _integer_ticks(ax.yaxis)
    if len(v):
        lo, hi = float(v.min()), float(v.max())
        pad = 0.5 if hi - lo >= 1 else 1.0
        ax.set_ylim(lo - pad, hi + pad)


def _trials(df: pd.DataFrame) -> np.ndarray:
    """Each row's place on the trial axis (0-based): its ``trial`` (the logical slot), or, for
    a trial that got no slot (``-1 - number``: a worker took a queued trial another had
    counted), a place after every slotted one, in the order they were asked."""
    t = df["trial"].to_numpy(int) if len(df) else np.zeros(0, int)
    neg = t < 0
    if neg.any():
        t = t.copy()
        start = int(t[~neg].max()) + 1 if (~neg).any() else 0
        order = np.argsort(-t[neg], kind="stable")  # -1 - number: the later asked, the more negative
        places = np.empty(int(neg.sum()), int)
        places[order] = start + np.arange(len(order))
        t[neg] = places
    return t


def _trial_count(df: pd.DataFrame, trials: int | None) -> int:
    last = int(_trials(df).max()) + 1 if len(df) else 0
    return max(last, int(trials or 0))


def repeats(df: pd.DataFrame, trials: int | None = None) -> np.ndarray:
    """Trials (0-based) that drew no new layout: a layout seen before (or a failed draw)."""
    seen = np.zeros(_trial_count(df, trials), bool)
    seen[_trials(df)] = True
    return np.flatnonzero(~seen)


def _order(df: pd.DataFrame, objectives: list[tuple[str, bool]]) -> np.ndarray:
    """Position of each row in best-first order: the table's rank, or with one objective
    column, that column then the rank."""
    rank = df["rank"].to_numpy(float) if "rank" in df else np.arange(len(df), dtype=float)
    if len(objectives) == 1 and objectives[0][0] in df:
        col, maxi = objectives[0]
        v = pd.to_numeric(df[col], errors="coerce").to_numpy(float) * (-1.0 if maxi else 1.0)
        idx = np.lexsort((rank, np.nan_to_num(v, nan=np.inf)))
    else:
        idx = np.argsort(rank, kind="mergesort")
    pos = np.empty(len(df), int)
    pos[idx] = np.arange(len(df))
    return pos


def best_so_far(df: pd.DataFrame, objectives, trials: int | None = None) -> np.ndarray:
    """Row (position in ``df``) of the best feasible layout after each trial, -1 before any."""
    objectives = objective_keys(objectives)
    T = _trial_count(df, trials)
    pos = _order(df, objectives)
    feas = df["feasible"].to_numpy(bool)
    at = np.full(T, -1)
    at[_trials(df)] = np.arange(len(df))
    out, best = np.full(T, -1), -1
    for t in range(T):
        i = at[t]
        if i >= 0 and feas[i] and (best < 0 or pos[i] < pos[best]):
            best = i
        out[t] = best
    return out


def _figure(plt, n_panels: int, rows: int, cols: int, height: float, width: float = 7.5):
    fig, axes = plt.subplots(rows, cols, figsize=(width, height), dpi=DPI, layout="constrained", squeeze=False)
    for ax in axes.flat[n_panels:]:
        ax.set_visible(False)
    return fig, list(axes.flat[:n_panels])


def _titles(fig, title: str, subtitle: str) -> None:
    """The figure's title, and under it the subtitle wrapped to the figure's width (one
    suptitle: constrained layout makes room for all its lines)."""
    import textwrap

    width = int(fig.get_figwidth() * 72 / (8.5 * 0.55))  # characters of 8.5 pt that fit
    lines = [title] + (textwrap.wrap(subtitle, width) if subtitle else [])
    fig.suptitle("\n".join(lines), fontsize=8.5)


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    try:
        atomic_savefig(fig, path)
    finally:
        plt.close(fig)
    return path


def _pyplot():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _columns(df: pd.DataFrame, objectives: list[tuple[str, bool]], rank_by: list[tuple[str, bool]]):
    """The figures a one-objective plot shows: the objective column, then ``rank_by``'s."""
    out, seen = [], set()
    for col, maxi in objectives + rank_by:
        if col in df and col not in seen and pd.api.types.is_numeric_dtype(df[col]):
            out.append((col, maxi))
            seen.add(col)
    return out


def _ranks_text(ranks: Sequence[int]) -> str:
    r = sorted(int(x) for x in ranks)
    return "#" + ",".join(map(str, r)) if len(r) <= 3 else f"#{r[0]},{r[1]},… ({len(r)})"


# ------------------------------------------------------------------------ one objective
def _best_per_trial(df: pd.DataFrame, objectives, rank_by, name: str, trials: int | None):
    plt = _pyplot()
    from matplotlib.lines import Line2D

    cols = _columns(df, objectives, rank_by) or [("rank", False)]
    T = _trial_count(df, trials)
    best = best_so_far(df, objectives, trials)
    reps = repeats(df, trials)
    x = np.arange(1, T + 1)
    tr = _trials(df) + 1
    feas = df["feasible"].to_numpy(bool)
    fig, axes = _figure(plt, len(cols), len(cols), 1, 1.0 + 1.15 * len(cols), 7.5)
    lead = [t for t in range(T) if best[t] >= 0 and (t == 0 or best[t] != best[t - 1])]
    for k, (ax, (col, maxi)) in enumerate(zip(axes, cols)):
        v = pd.to_numeric(df[col], errors="coerce").to_numpy(float)
        ax.plot(tr[feas], v[feas], "o", ms=3.5, color=_FEAS, alpha=0.45, mew=0, zorder=2)
        if (~feas).any():
            ax.plot(tr[~feas], v[~feas], "o", ms=3.5, mfc="none", mec=_INFEAS, mew=0.8, zorder=2)
        bv = np.where(best >= 0, v[np.maximum(best, 0)], np.nan)
        ax.step(x, bv, where="post", color="k", lw=1.6, zorder=3)
        ax.plot(x[lead], bv[lead], "o", ms=5, color="k", zorder=4)
        if len(reps) and k == len(cols) - 1:  # the repeats on the trial axis
            ax.plot(reps + 1, np.zeros(len(reps)), "|", ms=7, color="0.45", mew=0.9, clip_on=False,
                    transform=ax.get_xaxis_transform(), zorder=5)
        if k == 0:  # who took the lead (the last ones, none crowding the next)
            last = np.inf
            for t in reversed(lead):
                if last - x[t] >= 0.04 * T:
                    ax.annotate(f"#{int(df['rank'].iloc[best[t]])}", (x[t], bv[t]), xytext=(2, 4),
                                textcoords="offset points", fontsize=6.5)
                    last = x[t]
        ax.set_title(figure_label(col, maxi), fontsize=7.5, loc="left", pad=2)
        ax.tick_params(labelsize=7)
        ax.margins(x=0.02, y=0.18)
        if _is_count(df, col):
            _count_axis(ax, v)
        ax.grid(alpha=0.25, lw=0.5)
    _integer_ticks(axes[-1].xaxis)
    axes[-1].set_xlabel("trial (completed trials in order)", fontsize=8)
    for ax in axes[:-1]:
        ax.sharex(axes[-1])
        ax.tick_params(labelbottom=False)
    handles = [Line2D([], [], color="k", lw=1.6, marker="o", ms=4,
                      label="best feasible layout so far (#rank: took the lead)"),
               Line2D([], [], ls="", marker="o", ms=4, color=_FEAS, alpha=0.6, label="the trial's new layout")]
    if (~feas).any():
        handles.append(Line2D([], [], ls="", marker="o", ms=4, mfc="none", mec=_INFEAS, label="… infeasible"))
    if len(reps):
        handles.append(Line2D([], [], ls="", marker="|", ms=6, color="0.45",
                              label=f"repeat: layout seen before ({len(reps)} trials)"))
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=7, frameon=False)
    what = ("the rank_by order: " + ", ".join(figure_label(c, m) for c, m in rank_by)) if not objectives else \
        figure_label(*objectives[0])
    _titles(fig, (f"{name}: " if name else "") + "the best layout's figures against trials",
            f"one objective ({what}), so no front; {len(df)} distinct layouts in {T} trials")
    return fig


def _rank_per_trial(df: pd.DataFrame, objectives, name: str, trials: int | None):
    plt = _pyplot()

    T = _trial_count(df, trials)
    best = best_so_far(df, objectives, trials)
    x = np.arange(1, T + 1)
    fig, (a1, a2) = _figure(plt, 2, 1, 2, 3.4, 8.0)
    rk = np.where(best >= 0, df["rank"].to_numpy(float)[np.maximum(best, 0)], np.nan)
    a1.step(x, rk, where="post", color="k", lw=1.5)
    a1.set_yscale("log")
    a1.invert_yaxis()
    from matplotlib.ticker import FuncFormatter, LogLocator

    a1.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    a1.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    a1.yaxis.set_minor_formatter(FuncFormatter(lambda v, _: ""))
    a1.set_ylabel("final rank of the best layout so far", fontsize=7.5)
    a1.set_title("when the search found its final best", fontsize=8)
    found = np.zeros(T)
    found[_trials(df)] = 1
    feas = np.zeros(T)
    feas[_trials(df)[df["feasible"].to_numpy(bool)]] = 1
    a2.plot(x, x, ":", color="0.6", lw=1, label="every trial a new layout")
    every = bool(df["feasible"].all())
    a2.step(x, np.cumsum(found), where="post", color=_FEAS, lw=1.5,
            label="distinct layouts" + (" (all feasible)" if every else ""))
    if not every:
        a2.step(x, np.cumsum(feas), where="post", color="#2ca02c", lw=1.5, label="feasible layouts")
    a2.set_ylabel("layouts found", fontsize=7.5)
    a2.set_title("new layouts against trials (the rest are repeats)", fontsize=8)
    a2.legend(fontsize=7, frameon=False)
    for ax in (a1, a2):
        ax.set_xlabel("trial", fontsize=8)
        _integer_ticks(ax.xaxis)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.25, lw=0.5)
    _integer_ticks(a2.yaxis)
    _titles(fig, f"{name}: convergence" if name else "convergence", "")
    return fig


# ------------------------------------------------------------------------ several objectives
def _front(df: pd.DataFrame, objectives, name: str):
    plt = _pyplot()
    from matplotlib.lines import Line2D

    objs = [(c, m) for c, m in objectives if c in df][:4]
    pairs = [(i, j) for i in range(len(objs)) for j in range(i + 1, len(objs))]
    cols = min(3, len(pairs))
    rows = -(-len(pairs) // cols)
    fig, axes = _figure(plt, len(pairs), rows, cols, 1.2 + 3.1 * rows, 3.0 + 2.7 * cols if cols > 1 else 6.4)
    feas = df["feasible"].to_numpy(bool)
    front = df["pareto"].to_numpy(bool) & feas if "pareto" in df else np.zeros(len(df), bool)
    cls = np.where(front, 2, np.where(feas, 1, 0))
    rank = df["rank"].to_numpy(int) if "rank" in df else np.arange(1, len(df) + 1)
    present, shared = set(cls.tolist()), False
    style = {0: {"c": _INFEAS, "marker": "o", "zorder": 2}, 1: {"c": _FEAS, "marker": "o", "zorder": 3},
             2: {"c": _FRONT, "marker": "*", "zorder": 4}}
    base = {0: 14, 1: 16, 2: 70}
    for ax, (i, j) in zip(axes, pairs):
        (cx, mx), (cy, my) = objs[i], objs[j]
        g = pd.DataFrame({"x": pd.to_numeric(df[cx], errors="coerce").round(9),
                          "y": pd.to_numeric(df[cy], errors="coerce").round(9), "c": cls, "r": rank})
        g = g.dropna(subset=["x", "y"])
        groups = g.groupby(["c", "x", "y"], sort=True)["r"].agg(list).reset_index()
        for c in (0, 1, 2):
            sub = groups[groups["c"] == c]
            if not len(sub):
                continue
            n = sub["r"].map(len).to_numpy()
            shared |= bool((n > 1).any())
            ax.scatter(sub["x"], sub["y"], s=base[c] * np.sqrt(n), edgecolors="k" if c == 2 else "none",
                       linewidths=0.4, **style[c])
            for (_, row), k in zip(sub.iterrows(), n):
                if c == 2:
                    text = _ranks_text(row["r"])
                    ax.annotate(text, (row["x"], row["y"]), xytext=(4, 3), textcoords="offset points", fontsize=6.5,
                                color="#8b0000", zorder=6)
                elif k > 1:
                    ax.annotate(f"×{k}", (row["x"], row["y"]), xytext=(3, -7), textcoords="offset points",
                                fontsize=6, color="0.35", zorder=5)
        if len(objs) == 2 and front.any():  # the front's staircase
            fx, fy = g[g["c"] == 2].sort_values("x")[["x", "y"]].to_numpy(float).T
            # the boundary of the region the front dominates (x maximised: it rises before each point)
            ax.step(fx, fy, where="pre" if mx else "post", color=_FRONT, lw=0.8, alpha=0.5, zorder=1)
        ax.set_xlabel(figure_label(cx, mx), fontsize=8)
        ax.set_ylabel(figure_label(cy, my), fontsize=8)
        ax.tick_params(labelsize=7)
        for axis, col in ((ax.xaxis, cx), (ax.yaxis, cy)):
            if _is_count(df, col):
                _integer_ticks(axis)
        ax.margins(0.12)
        ax.grid(alpha=0.25, lw=0.5)
    handles = []
    if 2 in present:
        handles.append(Line2D([], [], ls="", marker="*", ms=9, mfc=_FRONT, mec="k", mew=0.4,
                              label="Pareto front (#rank of its layouts)"))
    if 1 in present:
        handles.append(Line2D([], [], ls="", marker="o", ms=5, color=_FEAS, label="feasible, dominated"))
    if 0 in present:
        handles.append(Line2D([], [], ls="", marker="o", ms=5, color=_INFEAS, label="infeasible"))
    if shared:
        handles.append(Line2D([], [], ls="", marker="o", ms=7, mfc="none", mec="0.4",
                              label="larger: layouts sharing the point (×n)"))
    fig.legend(handles=handles, loc="outside lower center", ncols=min(4 if cols > 1 else 2, len(handles)), fontsize=7,
               frameon=False)
    k = int(front.sum())
    sub = (f"{k} layouts on the front of {int(feas.sum())} feasible ({len(df)} distinct)"
           + ("; each panel a pair of objectives, the front taken over all of them" if len(objs) > 2 else ""))
    _titles(fig, (f"{name}: " if name else "") + f"Pareto front of {len(objectives)} objectives", sub)
    return fig


def _best_objectives(df: pd.DataFrame, objectives, name: str, trials: int | None, hypervolume: Callable | None):
    plt = _pyplot()

    objs = [(c, m) for c, m in objectives if c in df]
    T = _trial_count(df, trials)
    x = np.arange(1, T + 1)
    tr = _trials(df)
    feas = df["feasible"].to_numpy(bool)
    n = len(objs) + (hypervolume is not None)
    cols = 2 if n > 1 else 1
    rows = -(-n // cols)
    fig, axes = _figure(plt, n, rows, cols, 0.9 + 2.3 * rows, 8.0)
    V = np.full((T, len(objs)), np.nan)  # each trial's new feasible layout's objectives
    for k, (c, _) in enumerate(objs):
        v = pd.to_numeric(df[c], errors="coerce").to_numpy(float)
        V[tr[feas], k] = v[feas]
    for k, (ax, (c, m)) in enumerate(zip(axes, objs)):
        col = V[:, k]
        run = (np.fmax.accumulate if m else np.fmin.accumulate)(col)
        ax.step(x, run, where="post", color="k", lw=1.5)
        ax.plot(x, col, "o", ms=3, color=_FEAS, alpha=0.45, mew=0)
        ax.set_ylabel(figure_label(c, m), fontsize=7.5)
        ax.set_title(f"best {figure_label(c)} (feasible) so far", fontsize=8)
        if _is_count(df, c):
            _integer_ticks(ax.yaxis)
        ax.margins(y=0.15)
    if hypervolume is not None:
        ax = axes[-1]
        sgn = np.array([-1.0 if m else 1.0 for _, m in objs])  # minimisation form
        mins = V * sgn
        ok = ~np.isnan(mins).any(1)
        hv = np.full(T, np.nan)
        if ok.any():
            ref = np.nanmax(mins[ok], 0) + 1.0
            grid = np.unique(np.linspace(1, T, min(100, T)).astype(int))
            for t in grid:
                pts = mins[:t][ok[:t]]
                hv[t - 1] = hypervolume(pts, ref) if len(pts) else 0.0
        good = ~np.isnan(hv)
        ax.plot(x[good], hv[good], color="#9467bd", lw=1.5)
        ax.set_ylabel("hypervolume", fontsize=7.5)
        ax.set_title("hypervolume of the feasible front\n(objectives in their units; reference: worst + 1)",
                     fontsize=8)
    for ax in axes:
        ax.set_xlabel("trial", fontsize=8)
        _integer_ticks(ax.xaxis)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.25, lw=0.5)
    _titles(fig, f"{name}: convergence" if name else "convergence",
            "black: best so far; dots: each trial's new feasible layout")
    return fig


# ------------------------------------------------------------------------ entry points
def pareto_figure(ranked: pd.DataFrame, objectives=(), rank_by=(), name: str = "", trials: int | None = None):
    """The figure of ``pareto.png``: the front (two objectives or more), else the figures of
    the best layout against trials (``objectives`` empty: the ``rank_by`` score, or one column)."""
    objs, rb = objective_keys(objectives), objective_keys(rank_by)
    if len(objs) >= 2:
        return _front(ranked, objs, name)
    return _best_per_trial(ranked, objs, rb, name, trials)


def convergence_figure(ranked: pd.DataFrame, objectives=(), rank_by=(), name: str = "", trials: int | None = None,
                       hypervolume: Callable | None = None):
    """The figure of ``convergence.png``: the best of each objective and the hypervolume (two
    or more; ``hypervolume(points, reference)``, every objective minimised, when given), else
    the final rank of the best layout so far and the layouts found, against trials."""
    objs = objective_keys(objectives)
    if len(objs) >= 2:
        return _best_objectives(ranked, objs, name, trials, hypervolume)
    return _rank_per_trial(ranked, objs, name, trials)


def pareto_plot(ranked: pd.DataFrame, out: Path, objectives=(), rank_by=(), name: str = "",
                trials: int | None = None) -> Path:
    """Write ``out/pareto.png`` (:func:`pareto_figure`)."""
    return _save(pareto_figure(ranked, objectives, rank_by, name, trials), Path(out) / "pareto.png")


def convergence_plot(ranked: pd.DataFrame, out: Path, objectives=(), rank_by=(), name: str = "",
                     trials: int | None = None, hypervolume: Callable | None = None) -> Path:
    """Write ``out/convergence.png`` (:func:`convergence_figure`)."""
    return _save(convergence_figure(ranked, objectives, rank_by, name, trials, hypervolume),
                 Path(out) / "convergence.png")


def search_plots(ranked: pd.DataFrame, out: Path, objectives=(), rank_by=(), name: str = "",
                 trials: int | None = None, hypervolume: Callable | None = None) -> tuple[Path, Path]:
    """Both plots of a search (``trials``: completed trials, when more than the table shows)."""
    return (pareto_plot(ranked, out, objectives, rank_by, name, trials),
            convergence_plot(ranked, out, objectives, rank_by, name, trials, hypervolume))
