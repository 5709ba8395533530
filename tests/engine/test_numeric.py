"""Numeric engine: contact models, idle motions, locking, membership."""

import numpy as np
import pytest
from hypothesis import given, settings

from handsearch.analysis.analyze import analyze
from handsearch.core import screws
from handsearch.engine import numeric
from handsearch.engine.repose import repose
from handsearch.model.handfile import loads
from tests.strategies import hands, span_equal


def one_finger(joints: str, contact: str) -> str:
    return f"""
name: one
fingers:
  - name: f1
    joints: [{joints}]
    contact: {contact}
"""


@pytest.mark.parametrize(
    "contact,dof",
    [
        ("{name: C1, type: point, point: [0, 0, 50]}", 3),
        ("{name: C1, type: rigid, point: [0, 0, 50]}", 0),
        ("{name: C1, type: sliding, point: [0, 0, 50], normal: z}", 5),
        ("{name: C1, type: soft, point: [0, 0, 50], normal: z}", 2),
    ],
)
def test_contact_models_on_a_fixed_fingertip(contact, dof):
    hand = loads(one_finger("", contact), "c.yaml")
    assert numeric.figures(hand).object_dof == dof


def test_soft_contact_has_no_spin_about_its_normal():
    hand = loads(one_finger("", "{name: C1, type: soft, point: [0, 0, 50], normal: z}"), "c.yaml")
    spin = screws.exp6(screws.rotation_twist([0, 0, 1], [0, 0, 50]) * 0.1)
    tilt = screws.exp6(screws.rotation_twist([1, 0, 0], [0, 0, 50]) * 0.1)
    assert not numeric.contains(hand, spin)[0]
    assert numeric.contains(hand, tilt)[0]


def test_idle_motion_spin_about_an_axis_through_the_contact():
    """A revolute whose axis passes through the contact point only spins the object about
    a line it can already rotate about: one idle DOF."""
    hand = loads(one_finger("{name: A1, type: R, axis: z, point: [0, 0, 0]}", "{name: C1, point: [0, 0, 50]}"),
                 "i.yaml")
    r = analyze(hand)
    assert (r.object_dof, r.idle_dof, r.config_dof) == (3, 1, 4)


def test_prismatic_and_helical_fingers():
    hand = loads(one_finger("{name: P1, type: P, axis: x}", "{name: C1, point: [0, 0, 50]}"), "p.yaml")
    assert numeric.figures(hand).object_dof == 4  # T(x)·S(C1)
    hand = loads(
        one_finger("{name: H1, type: H, axis: z, point: [0, 0, 0], pitch: 2}",
                   "{name: C1, type: rigid, point: [0, 0, 50]}"),
        "h.yaml",
    )
    f = numeric.figures(hand)
    assert f.object_dof == 1
    tw = f.reference.object_twists[0]
    assert abs(tw[5] / tw[2] - 2.0) < 1e-9  # pitch of the object's screw motion


def test_locking_removes_motion_and_rejects_unknown_names():
    hand = loads(one_finger("{name: A1, type: R, axis: y, point: [0, 0, 0]}",
                            "{name: C1, type: rigid, point: [0, 0, 50]}"), "l.yaml")
    assert numeric.figures(hand).uncontrollable_dof == 0
    assert numeric.figures(hand, locked=()).uncontrollable_dof == 1
    with pytest.raises(ValueError, match="unknown joint coordinates"):
        numeric.build(hand, locked=["B7"])


def test_membership_is_local_and_exact():
    hand = loads(one_finger("{name: A1, type: R, axis: y, point: [0, 0, 0]}",
                            "{name: C1, type: rigid, point: [0, 0, 50]}"), "m.yaml")
    ok, res = numeric.contains(hand, screws.exp6(screws.rotation_twist([0, 1, 0], [0, 0, 0]) * 0.3))
    assert ok and res < 1e-12
    ok, res = numeric.contains(hand, screws.exp6(np.array([0, 0, 0, 0, 0, 1.0])))
    assert not ok and res > 1e-3


def test_generic_samples_are_on_the_closure_manifold():
    hand = loads(
        """
fingers:
  - joints: [{name: A1, type: R, axis: y, point: [-30, 0, 0]}, {name: B1, type: R, axis: y, point: [-30, 0, 40]}]
    contact: {name: C1, point: [-15, 0, 60]}
  - joints: [{name: A2, type: R, axis: y, point: [30, 0, 0]}, {name: B2, type: R, axis: y, point: [30, 0, 40]}]
    contact: {name: C2, point: [15, 0, 60]}
""",
        "g.yaml",
    )
    model = numeric.build(hand)
    for cfg in numeric.sample_configs(model, 4, seed=7):
        _, r = numeric.closure_matrix(model, cfg)
        assert np.abs(r).max() < 1e-9
        assert np.abs(cfg.theta).max() > 1e-3  # moved away from the reference


def test_near_singular_hand_is_inconclusive_not_rejected():
    """A limb within σmin/σmax ≈ 3e-4 of a singular pose: {D} is its motion set (rank 6),
    but samples small enough to show it are below the solver's resolution."""
    from handsearch.algebra.subgroups import D, Product
    from handsearch.engine.check import check, conditioning

    hand = loads(
        """
fingers:
  - joints:
      - {name: S1, type: S, point: [41, 35, -11]}
      - {name: U1, type: U, axes: [[-0.44211045443671915, 0.01913267007929376, 0.8967565372013715],
                                   [-0.6259820323796544, 0.7798374799519687, 0]], point: [44, 42, -29.5]}
      - {name: H1, type: H, axis: y, point: [15, -21, 26.5], pitch: -5}
    contact: {name: C1, type: rigid, point: [-49.5, 34, 23.5]}
""",
        "near.yaml",
    )
    assert numeric.figures(hand).object_dof == 6
    r = check(hand, Product((D(),)))
    assert conditioning(numeric.build(hand)) < 1e-3
    assert r.verdict == "inconclusive" and r.includes == "finite"


@settings(max_examples=40, deadline=None)
@given(hands(max_fingers=3, max_joints=3, joint_types="RPUHCS", contact_types=("point", "rigid", "sliding", "soft")))
def test_reposed_hand_at_its_reference_is_the_hand_at_that_configuration(hand):
    """repose() carries every point and axis along: the reposed hand's reference figures and
    object twist space are those of the original hand at the configuration."""
    model = numeric.build(hand)
    cfg = numeric.sample_configs(model, 1, seed=3)[0]
    at = numeric.figures_at(model, cfg)
    moved = numeric.build(repose(hand, cfg))
    ref = numeric.figures_at(moved, numeric.reference_config(moved))
    assert ref.key() == at.key()
    if not len(at.object_twists):
        return
    assert span_equal(at.object_twists, ref.object_twists, hand.length_scale())


def test_batched_limb_solver_matches_the_scalar_one():
    """solve_limbs (one Levenberg–Marquardt per row, all rows at once) gives the scalar
    solver's residuals on reachable and unreachable targets, limbs padded to one size."""
    from handsearch.model.handfile import load_hand

    rng = np.random.default_rng(4)
    hand = load_hand("search_spaces/hands/3F-2UR1RR.yaml")
    model = numeric.build(hand)
    G = [screws.exp6(rng.standard_normal(6) * s) for s in (1e-3, 1e-2, 0.1, 0.3) for _ in range(3)]
    ref_cfg = numeric.reference_config(model)
    G += [numeric.walk(model, ref_cfg, rng, steps=1, step=s).g for s in (0.01, 0.05, 0.1, 0.2)]
    G = np.stack(G)
    ref = np.array([numeric.member_residual(model, g) for g in G])
    got = numeric.member_residual(model, G)
    assert np.allclose(got, ref, rtol=1e-8, atol=1e-13)
    assert (ref[-4:] < 1e-10).all() and (ref[:-4] > 1e-6).any()
