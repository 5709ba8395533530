"""Motion expressions: paper notation and ASCII parse to the same values."""

import pytest

from handsearch.algebra import subgroups as sg
from handsearch.algebra.expr import parse
from handsearch.model.handfile import load_hand


@pytest.fixture
def hand():
    return load_hand("search_spaces/hands/3F-2UR1RR.yaml")


def test_paper_and_ascii_agree(hand):
    a = parse("{T(z)}·{R(C3, y)}·{R(C1, c1c2)}", hand)
    b = parse("T(z)*R(C3,y)*R(C1,c1c2)", hand)
    assert a == b and str(a) == "{T(z)}·{R(C3, y)}·{R(C1, c1c2)}"


def test_every_subgroup_form(hand):
    p = parse("I*R(A3,x)*T(y)*H(A3,x,2)*C(B3,x)*T2(z)*T3*G(x)*Y(z,1/2)*S(C1)*X(z)*D*S2(C3,y,z)", hand)
    kinds = [f.kind for f in p.factors if isinstance(f, sg.Subgroup)]
    assert kinds == [sg.Kind.R, sg.Kind.T, sg.Kind.H, sg.Kind.C, sg.Kind.T2, sg.Kind.T3,
                     sg.Kind.G, sg.Kind.Y, sg.Kind.S, sg.Kind.X, sg.Kind.D]
    assert isinstance(p.factors[-1], sg.S2)


def test_points_lines_and_joint_axes(hand):
    r = parse("R(C1, c1c2)", hand).factors[0]
    assert r == sg.R((0, 0, 60), (1, 0, 0))
    assert parse("R((0, 0, 60), x)", hand).factors[0] == r
    assert parse("R(O, z)", hand).factors[0] == sg.R((0, 0, 60), (0, 0, 1))
    assert parse("R(C3, U1.2)", hand).factors[0] == sg.R((0, 15, 50), (0, 1, 0))
    assert parse("R(C3, A3)", hand).factors[0] == sg.R((0, 15, 50), (1, 0, 0))
    assert parse("{T}", hand) == parse("T3", hand)
    assert str(parse("T(-z)", hand)) == "{T(z)}"


def test_ascii_round_trip(hand):
    for text in ["G(x)*S2(C3,U1.2,c3c1)", "T(z)*R(C3,y)*R(C1,c1c2)", "H(A3,x,1/2)", "I"]:
        p = parse(text, hand)
        assert parse(p.ascii(), hand) == p
