"""The paper's three hands, every figure checked numerically (the paper's claims are tested,
not copied): object DOF, motion compositions, uncontrollable motions, actuator subsets.

Independent checks use only screw maths and the hands' geometry: a point contact with an
RR planar finger keeps the contact point in the finger's plane, so the object's motion
set near the reference is exactly the set of displacements that keep every contact in its
finger's plane (UR fingers reach an open 3-D set: no constraint).
"""

import itertools

import numpy as np
import pytest

from handsearch.algebra.expr import parse
from handsearch.analysis.actuators import actuator_sets
from handsearch.analysis.analyze import analyze
from handsearch.core import screws
from handsearch.engine import numeric
from handsearch.engine.check import check
from handsearch.model.handfile import load_hand
from tests.paths import HANDS


def hand(name):
    return load_hand(HANDS / f"{name}.yaml")


def product_element(hand_, text, coeffs):
    """Element of a claimed product with the given parameters (palm units)."""
    p = parse(text, hand_)
    tw = [x for block in p.generators() for x in block]
    g = np.eye(4)
    for xi, c in zip(tw, coeffs):
        g = g @ screws.exp6(np.asarray(xi) * c)
    return g


def plane_violation(g, constraints):
    """Largest distance of a moved contact from its finger's plane (palm units)."""
    return max(abs(screws.act(g, np.array(c, float)) @ n - np.array(c, float) @ n) for c, n in constraints)


def _contacts(h):
    return {f.contact.name: np.array([float(x) for x in f.contact.point]) for f in h.fingers}


# --------------------------------------------------------------------------- 2F-2RR
def test_2f2rr_figures():
    r = analyze(hand("2F-2RR"))
    assert (r.object_dof, r.idle_dof, r.cgk_mobility, r.reference_singular) == (4, 0, 4, False)
    assert r.uncontrollable_dof == 1
    assert r.uncontrollable_motion == "{R(C1, c1c2)}"
    assert r.uncontrollable_verdict == "finite"


def test_2f2rr_paper_motion_is_finite_and_independently_in_planes():
    h = hand("2F-2RR")
    assert check(h, parse("{G(y)}·{R(C1, c1c2)}", h)).verdict == "finite"
    c = _contacts(h)
    y = np.array([0.0, 1.0, 0.0])
    rng = np.random.default_rng(1)
    for _ in range(5):
        g = product_element(h, "G(y)*R(C1,c1c2)", rng.uniform(-0.3, 0.3, 4) * [1, 5, 5, 1])
        assert plane_violation(g, [(c["C1"], y), (c["C2"], y)]) < 1e-9
    # and a motion the hand cannot do: translation along y moves both contacts off their plane
    assert not numeric.contains(h, screws.exp6(np.array([0, 0, 0, 0, 1.0, 0])))[0]
    assert numeric.contains(h, screws.exp6(np.array([0, 0, 0, 1.0, 0, 2.0])))[0]


def test_2f2rr_wrong_claims_rejected():
    h = hand("2F-2RR")
    assert check(h, parse("G(y)", h)).verdict == "no"  # too small: 3 of 4 DOF
    assert check(h, parse("G(y)", h)).contained == "finite"
    assert check(h, parse("G(y)*S(C1)", h)).contained == "no"  # too big
    # order matters: R(C1,c1c2)·G(y) is a different set that agrees only to first order
    assert check(h, parse("R(C1,c1c2)*G(y)", h)).verdict == "first-order"


def test_2f2rr_uncontrollable_is_rotation_about_c1c2():
    h = hand("2F-2RR")
    res = check(h, parse("R(C1,c1c2)", h), locked=h.actuated)
    assert res.verdict == "finite"
    # independently: rotating about the line through the contacts leaves both contacts fixed
    c = _contacts(h)
    g = screws.exp6(screws.rotation_twist(c["C2"] - c["C1"], c["C1"]) * 0.4)
    assert np.allclose(screws.act(g, c["C1"]), c["C1"]) and np.allclose(screws.act(g, c["C2"]), c["C2"])


def test_single_rr_finger_limb_is_five_dimensional_not_six():
    """The paper calls S1 = {G(y)}·{S(C1)} a 6-manifold; it has dimension 3 + 3 - 1 = 5."""
    h = hand("2F-2RR").subhand(["f1"])
    assert numeric.figures(h).object_dof == 5
    assert check(h, parse("G(y)*S(C1)", h)).verdict == "finite"


# --------------------------------------------------------------------------- 3F-3RR
def test_3f3rr_figures():
    r = analyze(hand("3F-3RR"))
    assert (r.object_dof, r.idle_dof, r.cgk_mobility, r.uncontrollable_dof) == (3, 0, 3, 0)
    assert r.reference_singular is False


def test_3f3rr_paper_composition_holds_only_to_first_order():
    h = hand("3F-3RR")
    claim = "{T(z)}·{R(C3, y)}·{R(C1, c1c2)}"
    assert check(h, parse(claim, h)).verdict == "first-order"
    # independent: elements of the claim leave the finger planes at second order
    c = _contacts(h)
    x, y = np.eye(3)[0], np.eye(3)[1]
    cons = [(c["C1"], y), (c["C2"], y), (c["C3"], x)]
    coeffs = np.array([1.0, 0.02, 0.02])
    v1 = plane_violation(product_element(h, claim, 10 * coeffs), cons)
    v2 = plane_violation(product_element(h, claim, 5 * coeffs), cons)
    assert v1 > 1e-3
    assert 3.0 < v1 / v2 < 5.0  # halving the size quarters the violation: O(t^2)
    # while T(z) and R(C3, y) alone are exact motions of the hand
    assert check(h, parse("T(z)", h)).contained == "finite"
    assert check(h, parse("R(C3,y)", h)).contained == "finite"


def test_3f3rr_any_three_joints_control_the_object():
    rep = actuator_sets(hand("3F-3RR"), 3)
    assert rep.total == 20 and len(rep.rigid) == 20


# ------------------------------------------------------------------------ 3F-2UR1RR
def test_3f2ur1rr_figures_and_composition():
    h = hand("3F-2UR1RR")
    r = analyze(h)
    assert (r.object_dof, r.idle_dof, r.cgk_mobility, r.uncontrollable_dof) == (5, 0, 5, 0)
    assert check(h, parse("{G(x)}·{S(C3)}", h)).verdict == "finite"
    # the paper's S2(C3) with axes u1 (here y) and c3c1
    assert check(h, parse("G(x)*S2(C3, U1.2, c3c1)", h)).verdict == "finite"
    # an S2 whose axes are coplanar with x does not cover the motion
    assert check(h, parse("G(x)*S2(C3, x, y)", h)).verdict == "no"


def test_3f2ur1rr_not_every_five_actuators_suffice():
    """The paper: 'any selection of five actuated pairs ... generates the identity'.
    Locking finger 1 and the thumb fixes C1 and C3, leaving rotation about c1c3."""
    h = hand("3F-2UR1RR")
    rep = actuator_sets(h, 5)
    assert rep.total == 56
    bad = sorted(tuple(d["joints"]) for d in rep.not_rigid)
    assert bad == [("U1.1", "U1.2", "B1", "A3", "B3"), ("U2.1", "U2.2", "B2", "A3", "B3")]
    assert {d["motion"] for d in rep.not_rigid} == {"{R(C1, c1c3)}", "{R(C2, c2c3)}"}
    # independent: with those joints held the rotation about c1c3 is still reachable
    c = _contacts(h)
    model = numeric.build(h, locked=bad[0])
    for angle in (0.05, 0.2):
        g = screws.exp6(screws.rotation_twist(c["C3"] - c["C1"], c["C1"]) * angle)
        assert numeric.member_residual(model, numeric.to_scaled_displacement(model, g)) < 1e-9


@pytest.mark.parametrize("name", ["2F-2RR", "3F-3RR", "3F-2UR1RR"])
def test_generic_figures_do_not_depend_on_seed(name):
    h = hand(name)
    keys = {numeric.figures(h, seed=s).generic.key() for s in range(3)}
    assert len(keys) == 1


def test_singular_reference_is_detected():
    """Straight fingers (A, B, C collinear) lose a DOF at the reference only."""
    text = ((HANDS / "2F-2RR.yaml").read_text()
            .replace("[-15, 0, 60]", "[-30, 0, 60]").replace("[15, 0, 60]", "[30, 0, 60]"))
    from handsearch.model.handfile import loads

    h = loads(text, "straight.yaml")
    f = numeric.figures(h)
    assert f.object_dof == 4
    assert f.reference_singular
    assert f.reference.object_dof != f.object_dof
    r = analyze(h)
    assert r.reference_singular and any("singular" in n for n in r.notes)


def test_locking_every_subset_is_consistent_with_full_lock():
    """Locking more joints never frees motion: uncontrollable DOF is monotone."""
    h = hand("3F-3RR")
    model = numeric.build(h)
    cfg = numeric.sample_configs(model, 1, seed=3)[0]
    joints = h.actuable
    prev = {(): numeric.figures_at(model, cfg, locked=()).uncontrollable_dof}
    for k in (1, 2):
        for sub in itertools.combinations(joints, k):
            d = numeric.figures_at(model, cfg, locked=sub).uncontrollable_dof
            assert all(d <= prev[s] for s in itertools.combinations(sub, k - 1))
            prev[sub] = d


def test_singular_reference_composition_is_derived_at_a_generic_configuration():
    text = ((HANDS / "2F-2RR.yaml").read_text()
            .replace("[-15, 0, 60]", "[-30, 0, 60]").replace("[15, 0, 60]", "[30, 0, 60]"))
    from handsearch.model.handfile import loads

    r = analyze(loads(text, "straight.yaml"))
    assert r.reference_singular
    assert (r.motion, r.motion_verdict) == ("{G(y)}·{R(C1, c1c2)}", "finite")
    assert r.uncontrollable_motion == "{R(C1, c1c2)}"
    assert any("generic configuration" in n for n in r.notes)
