"""The Pinocchio bridge against the numeric engine: paper hands and random hands."""

from __future__ import annotations

import glob
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings

from handsearch.engine import numeric
from handsearch.engine.pinocchio_bridge import (
    build_pinocchio,
    configuration,
    constraint_jacobian,
    constraint_residual,
    pinocchio_figures,
    to_handsearch_twist,
)
from handsearch.errors import HandsearchError
from handsearch.model.handfile import load_hand, loads
from tests.paths import ROOT
from tests.strategies import hands, span_equal

PAPER_HANDS = sorted(glob.glob(str(ROOT / "search_spaces" / "hands" / "*.yaml")))
FIGS = ("config_dof", "object_dof", "idle_dof", "uncontrollable_dof")
RANDOM = settings(
    max_examples=80,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


def pin_key(fig: dict) -> tuple[int, ...]:
    return tuple(fig[k] for k in FIGS)


def num_key(f: numeric.Figures) -> tuple[int, ...]:
    return (f.config_dof, f.object_dof, f.idle_dof, f.uncontrollable_dof)


def well_conditioned(hand) -> bool:
    """The bridge's figures do not depend on the rank tolerance over 6 decades."""
    keys = {pin_key(pinocchio_figures(hand, rtol=r)) for r in (1e-5, 1e-8, 1e-11)}
    return len(keys) == 1


def numeric_joint_values(model: numeric.Model, cfg: numeric.Config) -> dict:
    """Joint coordinates of a numeric configuration, palm units (for the bridge)."""
    out = {name: float(cfg.theta[i]) for i, name in enumerate(model.names) if model.is_joint[i]}
    # prismatic coordinates are scaled lengths in the numeric engine
    for f in model.hand.fingers:
        for j in f.joints:
            if j.type.value == "P":
                out[j.name] *= model.scale
            elif j.type.value == "C":
                out[j.coordinates[1]] *= model.scale
    return out


def numeric_g(model: numeric.Model, cfg: numeric.Config) -> np.ndarray:
    g = np.array(cfg.g, dtype=float)
    g[:3, 3] *= model.scale
    return g


# ------------------------------------------------------------------ the paper's hands
@pytest.mark.parametrize("path", PAPER_HANDS, ids=lambda p: Path(p).stem)
def test_paper_hands_match_numeric_reference_and_generic(path):
    hand = load_hand(path)
    fig = numeric.figures(hand)
    pf = pinocchio_figures(hand)
    assert pf["object_dof"] == fig.reference.object_dof
    assert pf["uncontrollable_dof"] == fig.reference.uncontrollable_dof
    assert pin_key(pf) == num_key(fig.reference)
    assert fig.reference_singular is False
    assert pin_key(pf) == num_key(fig.generic)
    L = hand.length_scale()
    assert span_equal(pf["object_twists"], fig.reference.object_twists, L)
    assert span_equal(pf["uncontrollable_twists"], fig.reference.uncontrollable_twists, L)


@pytest.mark.parametrize("path", PAPER_HANDS, ids=lambda p: Path(p).stem)
def test_paper_hands_known_figures(path):
    expected = {"2F-2RR": (4, 1), "3F-3RR": (3, 0), "3F-2UR1RR": (5, 0)}
    pf = pinocchio_figures(load_hand(path))
    assert (pf["object_dof"], pf["uncontrollable_dof"]) == expected[Path(path).stem]


@pytest.mark.parametrize("path", PAPER_HANDS, ids=lambda p: Path(p).stem)
def test_frames_jacobian_equals_constraint_jacobian(path):
    ph = build_pinocchio(load_hand(path))
    Jc = constraint_jacobian(ph, method="constraints")
    Jf = constraint_jacobian(ph, method="frames")
    assert Jc.shape == Jf.shape
    np.testing.assert_allclose(Jc, Jf, atol=1e-12)


@pytest.mark.parametrize("path", PAPER_HANDS, ids=lambda p: Path(p).stem)
def test_paper_hands_at_numeric_generic_configs(path):
    """The bridge, placed at the numeric engine's generic configurations, closes and agrees."""
    hand = load_hand(path)
    fig = numeric.figures(hand)
    model = numeric.build(hand)
    ph = build_pinocchio(hand)
    for cfg, f in zip(fig.configs, fig.samples):
        q = configuration(ph, numeric_joint_values(model, cfg), numeric_g(model, cfg))
        assert constraint_residual(ph, q) < 1e-8 * hand.length_scale()
        pf = pinocchio_figures(hand, q=q)
        assert pin_key(pf) == num_key(f)
        assert span_equal(pf["object_twists"], f.object_twists, hand.length_scale())


# ------------------------------------------------------------------ conventions
SLIDER = """
name: slider
fingers:
  - name: f1
    joints: [{name: P1, type: P, axis: [1, 2, 2]}]
    contact: {name: C1, type: rigid, point: [0, 0, 10]}
actuated: []
"""


def test_twist_order_is_omega_v():
    """A prismatic limb welded to the object: one pure translation (0, u) in (ω, v)."""
    pf = pinocchio_figures(loads(SLIDER))
    assert pf["object_dof"] == 1 and pf["config_dof"] == 1
    tw = pf["object_twists"][0]
    tw = tw / tw[np.argmax(np.abs(tw))] * np.sign(tw[np.argmax(np.abs(tw))])
    assert np.allclose(tw[:3], 0)
    assert np.allclose(np.abs(np.cross(tw[3:], [1, 2, 2])), 0)


def test_revolute_twist_matches_screws():
    text = """
name: hinge
fingers:
  - name: f1
    joints: [{name: A1, type: R, axis: z, point: [10, 0, 0]}]
    contact: {name: C1, type: rigid, point: [10, 5, 0]}
"""
    pf = pinocchio_figures(loads(text))
    tw = pf["object_twists"][0]
    tw = tw / tw[2]
    np.testing.assert_allclose(tw, [0, 0, 1, 0, -10, 0], atol=1e-12)  # v = q × ω


def test_to_handsearch_twist_swaps_halves():
    M = np.arange(12.0).reshape(6, 2)
    np.testing.assert_array_equal(to_handsearch_twist(M)[:3], M[3:])


@pytest.mark.parametrize("kind", ["sliding", "soft"])
def test_unsupported_contacts_raise(kind):
    text = f"""
fingers:
  - joints: [{{name: A1, type: R, axis: z, point: [0, 0, 0]}}]
    contact: {{name: C1, type: {kind}, point: [1, 0, 0], normal: x}}
"""
    with pytest.raises(HandsearchError, match="only point and rigid"):
        pinocchio_figures(loads(text))


ZOO = """
name: zoo
fingers:
  - name: f1
    joints:
      - {name: A1, type: C, axis: z, point: [-20, 0, 0]}
      - {name: B1, type: H, axis: [0, 1, 1], point: [-20, 0, 20], pitch: 3}
    contact: {name: C1, point: [-10, 0, 40]}
  - name: f2
    joints:
      - {name: A2, type: S, point: [20, 0, 0]}
      - {name: B2, type: R, axis: y, point: [20, 10, 30]}
    contact: {name: C2, point: [10, 0, 40]}
  - name: f3
    joints:
      - {name: U3, type: U, axes: [x, [0, 1, 2]], point: [0, 25, 0]}
      - {name: P3, type: P, axis: [1, 1, 3]}
    contact: {name: C3, type: rigid, point: [0, 10, 40]}
actuated: [A1.1, B1, U3.2]
"""


def test_all_joint_types_against_numeric():
    """H, C and S joints too (the random hands use R, P, U, H)."""
    hand = loads(ZOO)
    model = numeric.build(hand)
    ref = numeric.figures_at(model, numeric.reference_config(model))
    pf = pinocchio_figures(hand)
    assert pin_key(pf) == num_key(ref)
    assert span_equal(pf["object_twists"], ref.object_twists, hand.length_scale())
    assert pin_key(pinocchio_figures(hand, method="frames")) == pin_key(pf)


# ------------------------------------------------------------------ random hands
@RANDOM
@given(hands(joint_types="RPUH"))
def test_random_point_contact_hands_match_numeric(hand):
    assume(well_conditioned(hand))
    model = numeric.build(hand)
    ref = numeric.figures_at(model, numeric.reference_config(model))
    pf = pinocchio_figures(hand)
    assert pf["object_dof"] == ref.object_dof
    assert pf["uncontrollable_dof"] == ref.uncontrollable_dof
    assert pf["config_dof"] == ref.config_dof
    L = hand.length_scale()
    assert span_equal(pf["object_twists"], ref.object_twists, L)
    assert span_equal(pf["uncontrollable_twists"], ref.uncontrollable_twists, L)


@settings(RANDOM, max_examples=50)
@given(hands(joint_types="RPU", contact_types=("point", "rigid")))
def test_random_mixed_contact_hands_match_numeric(hand):
    assume(well_conditioned(hand))
    model = numeric.build(hand)
    ref = numeric.figures_at(model, numeric.reference_config(model))
    pf = pinocchio_figures(hand)
    assert pin_key(pf) == num_key(ref)


@settings(RANDOM, max_examples=50)
@given(hands(joint_types="RPUH", contact_types=("point", "rigid")))
def test_random_frames_method_equals_constraints(hand):
    ph = build_pinocchio(hand)
    np.testing.assert_allclose(
        constraint_jacobian(ph, method="frames"), constraint_jacobian(ph), atol=1e-10
    )


@pytest.mark.slow
@settings(RANDOM, max_examples=40)
@given(hands(min_fingers=2, max_fingers=3, joint_types="RPUH"))
def test_random_hands_at_numeric_generic_configs(hand):
    """Numeric's sampled configurations close in Pinocchio, and the figures agree there."""
    try:
        fig = numeric.figures(hand, samples=2)
    except HandsearchError:
        assume(False)
    model = numeric.build(hand)
    ph = build_pinocchio(hand)
    L = hand.length_scale()
    for cfg, f in zip(fig.configs, fig.samples):
        q = configuration(ph, numeric_joint_values(model, cfg), numeric_g(model, cfg))
        assert constraint_residual(ph, q) < 1e-8 * L
        keys = {pin_key(pinocchio_figures(hand, rtol=r, q=q)) for r in (1e-5, 1e-8, 1e-11)}
        assume(len(keys) == 1)
        assert keys.pop() == num_key(f)


def test_zoo_at_numeric_generic_configs():
    """C, H, S, U, P joints and a rigid contact away from the reference pose."""
    hand = loads(ZOO)
    fig = numeric.figures(hand)
    model = numeric.build(hand)
    ph = build_pinocchio(hand)
    for cfg, f in zip(fig.configs, fig.samples):
        assert np.abs(cfg.theta).max() > 1e-3  # really away from the reference
        q = configuration(ph, numeric_joint_values(model, cfg), numeric_g(model, cfg))
        assert constraint_residual(ph, q) < 1e-8 * hand.length_scale()
        assert pin_key(pinocchio_figures(hand, q=q)) == num_key(f)
