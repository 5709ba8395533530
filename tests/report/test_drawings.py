"""The drawings of the top layouts (handsearch.report.drawings): resolution, legend, units,
a U joint's axis order, an arrow for each primitive met, the uncontrollable axis."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import LineCollection, PolyCollection
from PIL import Image

from handsearch.design import export
from handsearch.model.handfile import load_hand
from handsearch.report import drawings

U_HAND = "search_spaces/hands/3F-2UR1RR.yaml"
RR_HAND = "search_spaces/hands/2F-2RR.yaml"


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def _texts(fig) -> list[str]:
    return [t.get_text() for ax in fig.axes for t in ax.texts] + [t.get_text() for t in fig.texts]


def _colours(ax, kind) -> set[tuple]:
    """The colours of a panel's line collections (``kind`` LineCollection) or arrowheads."""
    out = set()
    for c in ax.collections:
        if isinstance(c, kind):
            cols = c.get_edgecolor() if kind is LineCollection else c.get_facecolor()
            out |= {tuple(np.round(x, 3)) for x in cols}
    return out


def _rgb(hex_colour: str) -> tuple:
    return tuple(np.round(matplotlib.colors.to_rgba(hex_colour), 3))


def test_png_at_150_dpi_or_more(tmp_path):
    hand = load_hand(RR_HAND)
    path = tmp_path / "rank-0001.png"
    drawings.draw_hand(hand, path, "#1 2F-2RR", uncontrollable="")
    with Image.open(path) as im:
        assert im.info["dpi"][0] >= 149.9
        assert im.size[0] >= 9 * 150 - 1  # 9 in wide at 150 dpi


def test_legend_units_and_u_axis_order():
    hand = load_hand(U_HAND)
    fig = drawings.hand_figure(hand, "3F-2UR1RR", uncontrollable="")
    texts = _texts(fig)
    legend = "\n".join(t for t in texts if "\n" in t)  # the legend: one text of many lines
    for kind in ("joint R revolute", "joint U universal", "fingertip contact", "object reference point",
                 "finger f1", "joint axis"):
        assert kind in legend
    assert "joint P" not in legend  # kinds the hand lacks are not listed
    # units: the top view's axes and the 3-D panel's scale bar
    top = [ax for ax in fig.axes if ax.get_xlabel()]
    assert top and top[0].get_xlabel() == "x (mm)" and top[0].get_ylabel() == "y (mm)"
    assert any(t.endswith(" mm") and t[0].isdigit() for t in texts)
    # a U joint's two axes labelled 1 and 2 (palm side first), for each of the hand's two U joints
    n_u = sum(j.type.value == "U" for j in hand.joints)
    assert n_u == 2 and texts.count("1") >= n_u and texts.count("2") >= n_u


def test_primitive_arrows_and_uncontrollable_axis_drawn():
    hand = load_hand(RR_HAND)
    prims = [("twist", "R(O,z)"), ("lift", "T(z)")]
    fig = drawings.hand_figure(hand, "2F-2RR", prims, "{R(C1, c1c2)}")
    ax3 = fig.axes[0]
    heads = _colours(ax3, PolyCollection)
    for k in range(len(prims)):  # an arrowhead in each primitive's colour
        assert _rgb(drawings.PRIMITIVE_COLOURS[k]) in heads
    assert _rgb(drawings.UNCONTROLLABLE_COLOUR) in _colours(ax3, LineCollection)
    texts = _texts(fig)
    assert " twist " in texts and " lift " in texts  # the arrows' labels
    legend = "\n".join(t for t in texts if "\n" in t)
    assert "met: twist = R(O,z)" in legend and "met: lift = T(z)" in legend
    assert "C1–C2" in legend  # the uncontrollable axis named by the points on it
    # none given: no arrow in a primitive's colour
    bare = drawings.hand_figure(hand, "2F-2RR", (), "")
    assert _rgb(drawings.PRIMITIVE_COLOURS[0]) not in _colours(bare.axes[0], PolyCollection)


def test_marks_of_the_motions():
    hand = load_hand(RR_HAND)
    O = tuple(float(x) for x in hand.reference)
    (lift,) = drawings.motion_marks(hand, "{T(z)}", "lift")
    assert lift == drawings.Mark("T", O, (0.0, 0.0, 1.0), 0.0, "lift")
    # planar gliding: two translations and the rotation about the normal, put through O
    kinds = sorted((m.kind, m.point == O) for m in drawings.motion_marks(hand, "{G(z)}"))
    assert kinds == [("R", True), ("T", True), ("T", True)]
    # a rotation about a fixed axis stays on it: the line through both contacts
    (m,) = drawings.uncontrollable_marks(hand, "{R(C1, c1c2)}")
    assert drawings.describe(hand, m) == "rotation about the line C1–C2"
    # without the analysis' expression: found at the reference pose, the same axis
    (n,) = drawings.uncontrollable_marks(hand, None)
    assert n.kind == "R" and abs(abs(np.dot(n.axis, m.axis)) - 1) < 1e-9 and "C1–C2" in n.label
    assert drawings.uncontrollable_marks(hand, "{I}") == [] and drawings.motion_marks(hand, "R(C9, y)") == []


def test_draw_tasks_carry_what_the_layout_does(tmp_path):
    hand = load_hand(RR_HAND)
    head = pd.DataFrame([{"rank": 1, "key": "k1", "primitives": "twist;lift;mine", "uncontrollable_motion": "",
                          "uncontrollable_dof": 1, "object_dof": 4, "controllable_dof": 3, "n_actuators": 4},
                         {"rank": 2, "key": "k2", "primitives": "", "uncontrollable_motion": "{R(C1, c1c2)}",
                          "uncontrollable_dof": 1, "object_dof": 4, "controllable_dof": 3, "n_actuators": 4}])
    t1, t2 = export.draw_tasks(head, {"k1": hand, "k2": hand}, tmp_path, motions={"mine": "T(x)"})
    assert t1.primitives == (("twist", "R(O,z)"), ("lift", "T(z)"), ("mine", "T(x)"))
    # the axis from the hand, whether the row's full analysis is done or not: one drawing either way
    assert t1.uncontrollable is None and t2.uncontrollable is None and t2.primitives == ()
    t3, = export.draw_tasks(head.head(1).assign(uncontrollable_dof=0), {"k1": hand}, tmp_path)
    assert t3.uncontrollable == ""
    assert t1.path == tmp_path / "figures" / "rank-0001.png" and "object DOF 4" in t1.note
    export.draw(t1)
    assert t1.path.stat().st_size > 10_000
    # an old caller's task (hand, path, title) still draws
    export.draw(export.DrawTask(hand, tmp_path / "old.png", "old"))
    assert (tmp_path / "old.png").exists()
