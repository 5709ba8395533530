"""Degenerate geometry and singular reference poses: reported, never silently the singular figure."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from handsearch.cli import main

STRAIGHT_2F = """
name: 2F-2RR-straight
fingers:
  - name: f1
    joints:
      - {name: A1, type: R, axis: y, point: [-30, 0, 0]}
      - {name: B1, type: R, axis: y, point: [-30, 0, 40]}
    contact: {name: C1, point: [-30, 0, 60]}
  - name: f2
    joints:
      - {name: A2, type: R, axis: y, point: [30, 0, 0]}
      - {name: B2, type: R, axis: y, point: [30, 0, 40]}
    contact: {name: C2, point: [30, 0, 60]}
"""


def _json(argv, capsys) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.fixture
def straight(tmp_path):
    p = tmp_path / "straight.yaml"
    p.write_text(STRAIGHT_2F)
    return str(p)


def test_check_agrees_with_analyze_at_a_singular_reference(straight, capsys):
    """analyze's motion pasted into check gets analyze's verdict, labelled, with both figures."""
    a = _json(["analyze", straight, "--json"], capsys)
    assert a["reference_singular"] and a["object_dof"] == 4 and a["reference"]["object_dof"] == 2
    assert a["motion_verdict"] == "finite"
    c = _json(["check", straight, "--motion", a["motion"], "--json"], capsys)
    assert c["reference_singular"] is True
    assert c["at"] == "reference" and c["generic"]["at"] == "generic"
    assert c["generic"]["verdict"] == a["motion_verdict"]
    assert c["generic"]["object_dof"] == a["object_dof"]
    assert c["object_dof"] == a["reference"]["object_dof"]  # the reference figure, labelled
    assert c["verdict"] == "no"  # at the singular pose itself the 4-DOF claim fails
    assert c["figures"] == {"reference": 2, "generic": 4, "of": "object_dof"}
    assert any("singular" in n for n in c["notes"]) and any("differ" in n for n in c["notes"])
    # the text output says both, each labelled
    assert main(["check", straight, "--motion", a["motion"]]) == 0
    out = capsys.readouterr().out
    assert "at the generic configuration analyze uses (reference pose singular): finite" in out
    assert "at the singular reference pose itself: no" in out


def test_check_locked_agrees_with_analyze(straight, capsys):
    a = _json(["analyze", straight, "--json"], capsys)
    c = _json(["check", straight, "--motion", a["uncontrollable_motion"], "--locked", "--json"], capsys)
    assert c["generic"]["verdict"] == a["uncontrollable_verdict"] == "finite"


def test_check_at_a_regular_reference_is_unchanged(capsys):
    c = _json(["check", "search_spaces/hands/2F-2RR.yaml", "--motion", "G(y)*R(C1,c1c2)", "--json"], capsys)
    assert c["reference_singular"] is False and c["generic"] is None and c["verdict"] == "finite"


def test_actuators_reports_reference_singularities(capsys):
    """3F-3RR: all 20 3-subsets rigid generically; 10 lose control at the reference (first
    order), 4 of them finitely -- locking two joints of f1 and one of f2 (or the reverse)
    leaves the rotation about c1c2 with the thumb following."""
    d = _json(["actuators", "search_spaces/hands/3F-3RR.yaml", "--size", "3", "--json"], capsys)
    assert len(d["rigid"]) == 20 and d["not_rigid"] == []
    ref = d["reference_not_rigid"]
    assert len(ref) == 10
    for e in ref:  # shaped like not_rigid, plus finite/verdict
        assert {"joints", "uncontrollable_dof", "motion", "description", "finite", "verdict"} <= set(e)
        assert e["uncontrollable_dof"] == 1 and e["motion"] == "{R(C1, c1c2)}"
    finite = sorted(tuple(e["joints"]) for e in ref if e["finite"])
    assert finite == [("A1", "A2", "B2"), ("A1", "B1", "A2"), ("A1", "B1", "B2"), ("B1", "A2", "B2")]
    assert all(e["verdict"] == "first-order" for e in ref if not e["finite"])
    assert main(["actuators", "search_spaces/hands/3F-3RR.yaml", "--size", "3"]) == 0
    out = capsys.readouterr().out
    assert "rigid when locked: 20 (generic), 10 at the reference pose" in " ".join(out.split())
    assert out.count(" rigid    1 DOF, finite ") == 4 and out.count(" rigid    1 DOF, first order ") == 6


def test_a_weld_needs_no_point():
    """A rigid contact's point defaults to the last joint's point (the palm origin for an
    empty finger): sarrus written without its weld points is the same hand."""
    from handsearch.model.handfile import load_hand, loads

    text = Path("search_spaces/mechanisms/sarrus.yaml").read_text(encoding="utf-8")
    bare = text.replace(", point: [0, -40, 60]}\n  - name: L2", "}\n  - name: L2").replace(
        "type: rigid, point: [40, 0, 60]}", "type: rigid}"
    )
    assert bare.count("type: rigid}") == 2
    assert loads(bare, "sarrus.yaml") == load_hand("search_spaces/mechanisms/sarrus.yaml")
    palm = loads("fingers: [{name: f1, contact: {name: C1, type: rigid}}]", "weld.yaml")
    assert palm.fingers[0].contact.point == (0, 0, 0)


# ------------------------------------------------------------------ degenerate layouts
def _variant(old: str, new: str) -> str:
    assert old in STRAIGHT_2F, old
    return STRAIGHT_2F.replace(old, new)


THIRD = ("  - name: f3\n    joints: [{name: A3, type: R, axis: x, point: [0, 30, 0]}]\n"
         "    contact: {name: C3, point: [0, 0, 60]}\n")
DEGENERATE = {
    "coincident contacts": (
        _variant("point: [-30, 0, 60]", "point: [0, 0, 60]").replace("point: [30, 0, 60]", "point: [0, 0, 60]"),
        "contacts C1 and C2 coincide",
    ),
    "collinear contacts": (STRAIGHT_2F + THIRD, "contacts C1, C2 and C3 are collinear"),
    "coincident axes": (
        _variant("{name: B1, type: R, axis: y, point: [-30, 0, 40]}",
                 "{name: B1, type: R, axis: y, point: [-30, 5, 0]}"),
        "joints A1 and B1 are dependent at the reference pose (they share one axis line)",
    ),
    "parallel translations": (
        _variant("{name: B1, type: R, axis: y, point: [-30, 0, 40]}", "{name: B1, type: P, axis: [0, 0, 2]}").replace(
            "{name: A1, type: R, axis: y, point: [-30, 0, 0]}", "{name: A1, type: P, axis: z}"
        ),
        "joints A1 and B1 are dependent at the reference pose (their translations are parallel)",
    ),
    "four parallel axes": (
        _variant(
            "      - {name: B1, type: R, axis: y, point: [-30, 0, 40]}\n",
            "      - {name: B1, type: R, axis: y, point: [-30, 0, 40]}\n"
            "      - {name: E1, type: R, axis: y, point: [-20, 0, 45]}\n"
            "      - {name: F1, type: R, axis: y, point: [-25, 0, 50]}\n",
        ),
        "finger f1: its 4 joint coordinates span only 3 twists",
    ),
    "contact on a joint axis": (
        _variant("{name: C1, point: [-30, 0, 60]}", "{name: C1, point: [-30, 10, 40]}"),
        "contact C1 lies on the axis of joint B1",
    ),
    "rank within a hair": (
        _variant("point: [-30, 0, 60]", "point: [-29.99996, 0, 60]"),
        "rank decision within a hair of the tolerance at the reference pose",
    ),
    "singular reference": (STRAIGHT_2F, "the reference pose is singular"),
}


@pytest.mark.parametrize("case", sorted(DEGENERATE))
def test_degenerate_geometry_is_noted(case):
    from handsearch.analysis.analyze import analyze
    from handsearch.model.handfile import loads

    text, fragment = DEGENERATE[case]
    res = analyze(loads(text, f"{case}.yaml"), samples=3, symbolic=False)
    assert any(fragment in n for n in res.notes), res.notes


@pytest.mark.parametrize("path", ["search_spaces/hands/2F-2RR.yaml", "search_spaces/hands/3F-3RR.yaml"])
def test_regular_hands_have_no_degeneracy_notes(path):
    from handsearch.analysis.degenerate import geometry_notes, rank_notes
    from handsearch.engine import numeric
    from handsearch.model.handfile import load_hand

    hand = load_hand(path)
    model = numeric.build(hand)
    assert geometry_notes(hand) == []
    assert rank_notes(model, numeric.sample_configs(model, 2, 0), model.actuated) == []


# ------------------------------------------------------- stability under tiny perturbations
from hypothesis import given, settings
from hypothesis import strategies as st


def _perturbed(hand, eps: list[float]):
    """Every point of the hand moved by ``eps`` (scaled by the length scale)."""
    import dataclasses

    L = hand.length_scale()
    it = iter(eps * 100)

    def move(p):
        return tuple(float(c) + next(it) * L for c in p)

    fingers = tuple(
        dataclasses.replace(
            f,
            joints=tuple(dataclasses.replace(j, point=move(j.point)) if j.point is not None else j for j in f.joints),
            contact=dataclasses.replace(f.contact, point=move(f.contact.point)),
        )
        for f in hand.fingers
    )
    return dataclasses.replace(hand, fingers=fingers)


@settings(max_examples=6, deadline=None, derandomize=True)
@given(
    st.sampled_from(["search_spaces/hands/3F-3RR.yaml", "straight"]),
    st.lists(st.floats(min_value=-1e-12, max_value=1e-12), min_size=3, max_size=3),
)
def test_figures_stable_far_below_the_tolerance(which, eps):
    """Moving every point by at most 1e-12·L (far below GEOM_TOL and RANK_TOL) changes no
    figure and no note: the straight hand stays singular at the reference."""
    from handsearch.analysis.degenerate import geometry_notes
    from handsearch.engine import numeric
    from handsearch.model.handfile import load_hand, loads

    hand = loads(STRAIGHT_2F, "straight.yaml") if which == "straight" else load_hand(which)
    moved = _perturbed(hand, eps)
    a, b = numeric.figures(hand, samples=2), numeric.figures(moved, samples=2)
    assert (a.generic.key(), a.reference.key(), a.reference_singular) == (
        b.generic.key(), b.reference.key(), b.reference_singular,
    )
    assert geometry_notes(hand) == geometry_notes(moved)
