"""The reduction engine against the numeric judge, and its derivations as golden files.

Regenerate the golden files after a reviewed change with
``HANDSEARCH_UPDATE_GOLDEN=1 pytest tests/test_reduce.py``.
"""

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings

from handsearch.algebra import subgroups as sg
from handsearch.algebra.expr import parse
from handsearch.analysis.analyze import analyze
from handsearch.analysis.reduce import constraint_graph, finger_factors, reduce_hand, serial_reduce
from handsearch.engine import numeric
from handsearch.engine.check import check
from handsearch.model.handfile import load_hand
from handsearch.report.derivation import latex_expr, render_derivation
from tests.paths import ROOT
from tests.strategies import hands

GOLDEN = ROOT / "tests" / "golden"
PAPER = ["2F-2RR", "3F-3RR", "3F-2UR1RR"]
MECHS = sorted(p.stem for p in (ROOT / "search_spaces" / "mechanisms").glob("*.yaml"))


def _hand(name):
    p = ROOT / "search_spaces" / "hands" / f"{name}.yaml"
    if not p.exists():
        p = ROOT / "search_spaces" / "mechanisms" / f"{name}.yaml"
    return load_hand(p)


@pytest.mark.parametrize("name", PAPER + MECHS)
def test_symbolic_agrees_with_numeric(name):
    hand = _hand(name)
    red = reduce_hand(hand)
    fig = numeric.figures(hand)
    motion_steps = [s for s in red.steps if not s.locked]
    # the final symbolic dimension is the numeric object DOF
    assert motion_steps[-1].dim == fig.reference.object_dof == fig.object_dof
    # no printed step is rejected by the numeric check (that would be a bug)
    assert all(s.verdict != "no" for s in red.steps), [(s.label, s.result) for s in red.steps if s.verdict == "no"]
    # the printed composition carries a verdict the numeric engine confirms independently
    if red.verdict != "numeric":
        assert check(hand, parse(red.motion, hand)).verdict == red.verdict
    if red.uncontrollable is not None:
        assert check(hand, parse(red.uncontrollable, hand), locked=hand.actuated).verdict == red.uncontrollable_verdict
        locked_dim = [s for s in red.steps if s.locked][-1].dim
        assert locked_dim == fig.reference.uncontrollable_dof


def test_paper_results():
    r = reduce_hand(_hand("2F-2RR"))
    assert (r.motion, r.verdict) == ("{G(y)}·{R(C1, c1c2)}", "finite")
    assert [s.result for s in r.steps[:2]] == ["{G(y)}·{S(C1)}", "{G(y)}·{S(C2)}"]
    assert r.uncontrollable == "{R(C1, c1c2)}"
    r = reduce_hand(_hand("3F-2UR1RR"))
    assert (r.motion, r.verdict) == ("{G(x)}·{S(C3)}", "finite")
    assert r.steps[0].result == "{D}"  # a UR finger with a point contact constrains nothing
    assert r.uncontrollable == "{I}"
    # 3F-3RR: no exact product found; the paper-like product is labelled first-order
    r = reduce_hand(_hand("3F-3RR"))
    assert r.verdict == "first-order"
    assert r.motion.startswith("{T(z)}·")


def test_graph_matches_paper_figures():
    for name, (nodes, edges) in {"2F-2RR": (6, 6), "3F-3RR": (8, 9), "3F-2UR1RR": (8, 9)}.items():
        g = constraint_graph(_hand(name))
        assert (g.number_of_nodes(), g.number_of_edges()) == (nodes, edges)
        assert g.nodes["palm"]["index"] == 1
    g = constraint_graph(_hand("2F-2RR"))
    labels = sorted(d["label"] for *_, d in g.edges(data=True))
    assert "{S(C1)}" in labels and "{R(A1, y)}" in labels


def test_serial_rules():
    h = _hand("2F-2RR")
    fs, chain = serial_reduce(finger_factors(h.fingers[0]), h.length_scale())
    assert [str(f) for f in fs] == ["{G(y)}", "{S(C1)}"]
    assert any("⊂ {S(C1)}" in rule for _, rule in chain)
    # locked finger: only the contact remains
    fs, _ = serial_reduce(finger_factors(h.fingers[0], locked=("A1", "B1")), h.length_scale())
    assert [str(f) for f in fs] == ["{S(C1)}"]
    # a planar RRR chain welded to the object is {G(z)}
    z = (0, 0, 1)
    fs, _ = serial_reduce([sg.R((0, 0, 0), z), sg.R((10, 0, 0), z), sg.R((10, 5, 0), z)], 10.0)
    assert fs == [sg.G(z)]


GOLDEN_CASES = [(n, "text") for n in PAPER] + [("2F-2RR", "md"), ("2F-2RR", "latex")]


@pytest.mark.parametrize("name,fmt", GOLDEN_CASES)
def test_golden_derivations(name, fmt):
    out = render_derivation(analyze(_hand(name)), fmt) + "\n"
    path = GOLDEN / f"{name}.{ {'text': 'txt', 'md': 'md', 'latex': 'tex'}[fmt] }"
    if os.environ.get("HANDSEARCH_UPDATE_GOLDEN"):
        path.write_text(out, encoding="utf-8")
    assert path.exists(), f"golden file {path} missing: run with HANDSEARCH_UPDATE_GOLDEN=1 and review it"
    assert out == path.read_text(encoding="utf-8")


def test_latex_notation():
    assert latex_expr("{S(C3)}") == r"\{\mathbf{S}(C_{3})\}"
    assert r"\cap" in latex_expr("{S(C1)} ∩ {S(C2)}")
    assert latex_expr("{T2(z)}").startswith(r"\{\mathbf{T}_{2}")


def test_graph_png(tmp_path):
    from handsearch.cli import main

    png = tmp_path / "g.png"
    assert main(["analyze", "search_spaces/hands/3F-3RR.yaml", "--graph", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("fmt", ["text", "md", "latex"])
def test_cli_derivation_formats(capsys, fmt):
    from handsearch.cli import main

    assert main(["analyze", "search_spaces/hands/2F-2RR.yaml", "--derivation", "--format", fmt]) == 0
    out = capsys.readouterr().out
    assert ("P1" in out) or ("P}_{1}" in out) or ("_{1}" in out)


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(hands(max_fingers=3))
def test_random_hands_symbolic_never_contradicted(hand):
    """On random hands every printed step passes the numeric check (never 'no') and the
    final symbolic dimension is the numeric object DOF at the reference.

    Hands whose reference pose (or a finger's) is singular are left out: there the
    motion set near the reference is only part of the generic one (a workspace
    boundary), which the reduction's verdicts report as such (tested elsewhere)."""
    assume(not numeric.figures(hand, samples=3).reference_singular)
    for f in hand.fingers:
        assume(not numeric.figures(hand.subhand([f.name]), samples=3).reference_singular)
    red = reduce_hand(hand)
    ref = numeric.figures_at(numeric.build(hand), numeric.reference_config(numeric.build(hand)))
    assert [s for s in red.steps if not s.locked][-1].dim == ref.object_dof
    bad = [(s.label, s.result) for s in red.steps if s.verdict == "no"]
    assert not bad, bad
    assert np.isfinite(ref.object_dof)


def _soft_nearly_normal_hand(point_finger: bool):
    """A P finger with a soft contact whose normal is ``(0, 1, 1e-8)`` (found by hypothesis):
    its tangent axis ``(0, 1e-8, -1)`` once became the direction ``(0, 1, -1e8)``, which made
    every tolerance 1e8 times too loose and ``{T(x)}·{R}·{R}`` an ``{S(C1)}``."""
    from fractions import Fraction as Fr

    from handsearch.model.spec import Contact, ContactType, Finger, HandSpec, Joint, JointType

    x, o = (Fr(1), Fr(0), Fr(0)), (Fr(0), Fr(0), Fr(0))
    soft = Finger("f2", (Joint("J2_1", JointType.P, (x,)),),
                  Contact("C2", ContactType.SOFT, (Fr(10), Fr(0), Fr(0)), (0.0, 1.0, 1e-8)))
    fingers = (Finger("f1", (), Contact("C1", ContactType.POINT, o)), soft) if point_finger else (soft,)
    return HandSpec("random", fingers, (), reference=(Fr(5 if point_finger else 10), Fr(0), Fr(0)))


@pytest.mark.parametrize("point_finger", [False, True])
def test_soft_contact_with_a_nearly_axial_normal(point_finger):
    res = analyze(_soft_nearly_normal_hand(point_finger))
    assert res.motion_verdict != "no"
    assert all(s.verdict != "no" for s in res.derivation)


@pytest.mark.slow
@settings(max_examples=30, deadline=None, suppress_health_check=list(HealthCheck))
@given(hands(max_fingers=3, max_joints=3, joint_types="RPUHCS", contact_types=("point", "rigid", "sliding", "soft")))
def test_analyze_any_hand_never_fails_nor_prints_a_rejected_step(hand):
    """Every joint and contact type: analyze runs, and no printed composition is one the
    numeric check rejects ('no'); the motion it prints parses back (exactly when exact)."""
    res = analyze(hand)
    assert res.motion_verdict != "no"
    assert all(s.verdict != "no" for s in res.derivation), [(s.label, s.result) for s in res.derivation
                                                             if s.verdict == "no"]
    if res.motion_verdict in ("finite", "first-order"):
        parse(res.motion, hand)
