"""pareto.png and convergence.png (handsearch.report.plots): physical axes, integer ticks on
counts, no jitter, labels inside the figure, legend entries only for classes present, and
one objective drawn against trials instead of as a front."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from matplotlib.text import Text

from handsearch.design.search.hypervolume import hypervolume
from handsearch.report import plots

RANK_BY = ["-primitives_met", "-controllable_dof", "uncontrollable_dof", "n_actuators", "-dexterity"]
OBJECTIVES = ["-primitives_met", "n_actuators", "-dexterity"]


def _table(infeasible: bool = False) -> pd.DataFrame:
    """A ranked table like a search's: 8 distinct layouts first drawn at trials 0..11 (the
    others repeats), two sharing every figure, ranked as the search ranks them."""
    rows = [  # trial, primitives_met, controllable_dof, uncontrollable_dof, n_actuators, dexterity
        (3, 3, 5, 1, 6, 0.105), (7, 3, 5, 1, 6, 0.105), (1, 1, 4, 1, 5, 0.078), (5, 0, 3, 1, 4, 0.081),
        (0, 0, 4, 1, 5, 0.125), (2, 0, 3, 1, 5, 0.070), (9, 0, 2, 1, 5, 0.056), (11, 0, 2, 2, 6, 0.050),
    ]
    df = pd.DataFrame(rows, columns=["trial", "primitives_met", "controllable_dof", "uncontrollable_dof",
                                     "n_actuators", "dexterity"])
    df["feasible"] = True
    if infeasible:
        df.loc[7, "feasible"] = False
    df["pareto"] = [True, True, True, True, True, False, False, False]
    df["rank"] = np.arange(1, len(df) + 1)
    df["key"] = [f"layout-{i}" for i in range(len(df))]
    return df


def _texts(fig) -> list[Text]:
    return [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()]


def _assert_fits(fig):
    """The tight box of everything drawn lies inside the figure, and so does every visible
    text other than tick labels (whose off-view ones are not drawn) -- 1 px of slack."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    W, H = fig.bbox.width, fig.bbox.height
    tight = fig.get_tightbbox(r).transformed(fig.dpi_scale_trans)
    assert tight.x0 >= -1 and tight.y0 >= -1 and tight.x1 <= W + 1 and tight.y1 <= H + 1, (tight, (W, H))
    ticks = {id(t) for a in fig.axes for t in a.get_xticklabels() + a.get_yticklabels()}
    for t in _texts(fig):
        if id(t) in ticks:
            continue
        b = t.get_window_extent(r)
        assert b.x0 >= -1 and b.y0 >= -1 and b.x1 <= W + 1 and b.y1 <= H + 1, (t.get_text(), b, (W, H))


def _legend_labels(fig) -> list[str]:
    return [t.get_text() for leg in fig.legends + [a.get_legend() for a in fig.axes if a.get_legend()]
            for t in leg.get_texts()]


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def test_one_objective_is_the_best_layout_against_trials_not_a_front():
    df = _table()
    fig = plots.pareto_figure(df, (), RANK_BY, "demo")
    title = fig._suptitle.get_text()
    assert "Pareto front" not in title and "against trials" in title and "no front" in title
    axes = [a for a in fig.axes if a.get_visible()]
    assert len(axes) == len(RANK_BY)  # one panel per rank_by figure, never the encoded score
    assert "trial" in axes[-1].get_xlabel()
    words = " ".join(a.get_title(loc="left") for a in axes)
    assert "primitives met" in words and "dexterity" in words and "score" not in words
    # the best feasible layout after each trial: layout-4 (trial 0), then layout-2 (trial 1), layout-0 (trial 3)
    assert plots.best_so_far(df, (), 12).tolist()[:4] == [4, 2, 2, 0]
    # repeats marked: the trials that drew no new layout
    assert plots.repeats(df, 12).tolist() == [4, 6, 8, 10]
    assert any("repeat" in s and "(4 trials)" in s for s in _legend_labels(fig))
    # the convergence of one objective: two different curves, neither the score
    conv = plots.convergence_figure(df, (), RANK_BY, "demo")
    ylabels = [a.get_ylabel() for a in conv.axes]
    assert "final rank of the best layout so far" in ylabels and "layouts found" in ylabels


def test_several_objectives_draw_the_front_labelled_by_rank():
    df = _table()
    fig = plots.pareto_figure(df, OBJECTIVES, RANK_BY, "demo")
    assert "Pareto front of 3 objectives" in fig._suptitle.get_text()
    axes = [a for a in fig.axes if a.get_visible()]
    assert len(axes) == 3  # every pair of the three objectives
    labels = [t.get_text() for a in axes for t in a.texts]
    assert "#1,2" in labels  # the two layouts sharing a point: one star labelled by both ranks
    assert {"#3", "#4", "#5"} <= set(labels)
    assert axes[0].get_xlabel().startswith("primitives met") and axes[0].get_ylabel().startswith("actuators")


def test_no_jitter_and_shared_points_counted():
    df = _table()
    fig = plots.pareto_figure(df, OBJECTIVES[:2], RANK_BY, "demo")
    ax = fig.axes[0]
    pts = np.vstack([c.get_offsets() for c in ax.collections if len(c.get_offsets())])
    data = set(map(tuple, df[["primitives_met", "n_actuators"]].to_numpy(float)))
    assert set(map(tuple, pts)) <= data  # every point on its exact values
    # (0, 5) holds three layouts: two feasible dominated ones counted beside it, and the front's #5
    assert "×2" in [t.get_text() for t in ax.texts]


@pytest.mark.parametrize("objectives", [(), OBJECTIVES[:2], OBJECTIVES])
def test_labels_fit_and_count_axes_have_integer_ticks(objectives):
    df = _table(infeasible=True)
    for fig in (plots.pareto_figure(df, objectives, RANK_BY, "a_long_space_name_for_the_title"),
                plots.convergence_figure(df, objectives, RANK_BY, "a_long_space_name_for_the_title",
                                         hypervolume=hypervolume)):
        _assert_fits(fig)
        for ax in fig.axes:
            if not ax.get_visible():
                continue
            words = ax.get_xlabel() + ax.get_ylabel() + ax.get_title(loc="left")
            for axis, label in ((ax.yaxis, ax.get_ylabel() + ax.get_title(loc="left")), (ax.xaxis, ax.get_xlabel())):
                if any(w in label for w in ("primitives met", "actuators", "DOF", "trial", "layouts found")):
                    lo, hi = sorted(axis.get_view_interval())
                    ticks = [t for t in axis.get_ticklocs() if lo <= t <= hi]
                    assert ticks and all(float(t).is_integer() for t in ticks), (words, ticks)


def test_legend_lists_only_the_classes_present():
    fig = plots.pareto_figure(_table(), OBJECTIVES[:2], RANK_BY, "demo")
    labels = " ".join(_legend_labels(fig))
    assert "Pareto front" in labels and "feasible, dominated" in labels and "infeasible" not in labels
    fig = plots.pareto_figure(_table(infeasible=True), OBJECTIVES[:2], RANK_BY, "demo")
    assert "infeasible" in " ".join(_legend_labels(fig))
    fig = plots.pareto_figure(_table(), (), RANK_BY, "demo")
    assert "infeasible" not in " ".join(_legend_labels(fig))


def test_search_plots_write_both_files(tmp_path):
    p, c = plots.search_plots(_table(), tmp_path, OBJECTIVES, RANK_BY, "demo", hypervolume=hypervolume)
    assert p == tmp_path / "pareto.png" and c == tmp_path / "convergence.png"
    assert p.stat().st_size > 1000 and c.stat().st_size > 1000


def test_a_trial_without_a_slot_is_placed_after_the_slotted_ones():
    """Two workers: one may take a queued trial the other counted; it gets no slot, its
    ``trial`` is ``-1 - number`` (seen: -49), and the plots still place it (once crashed)."""
    df = pd.DataFrame({"rank": [1, 2, 3, 4], "trial": [4, 0, -49, 2], "feasible": [True, True, True, False],
                       "object_dof": [3, 2, 4, 1]})
    assert plots._trials(df).tolist() == [4, 0, 5, 2]
    assert plots.best_so_far(df, ["-object_dof"], 6).tolist() == [1, 1, 1, 1, 0, 2]
    assert plots.repeats(df, 6).tolist() == [1, 3]
