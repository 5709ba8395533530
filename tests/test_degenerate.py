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
    assert "not rigid at the reference pose (10):" in capsys.readouterr().out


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
