"""Textbook parallel mechanisms written as hand files (rigid contacts), checked end to end.

Each file in ``search_spaces/mechanisms/`` is a parallel mechanism whose limbs are
"fingers" welded to the moving platform (the "object").  For each one the tests check
the numeric engine's generic object DOF, that the reference pose is not singular, the
kind of motion (the object's twist space at the reference *and* at every sampled
configuration on the closure manifold equals the Lie algebra of the expected
subgroup, which is what a finite subgroup motion must give), finite membership of a
few displacements, the CGK number, and agreement with the Pinocchio bridge.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from handsearch.core import screws
from handsearch.engine import numeric
from handsearch.engine.pinocchio_bridge import (
    build_pinocchio,
    configuration,
    constraint_residual,
    pinocchio_figures,
)
from handsearch.model.handfile import load_hand
from handsearch.model.spec import ContactType
from tests.paths import ROOT as REPO
from tests.strategies import span_equal

MECH = REPO / "search_spaces" / "mechanisms"
EX, EY, EZ = np.eye(3)


# ------------------------------------------------------------------ twist helpers
def rot(axis, point) -> np.ndarray:
    return screws.rotation_twist(axis, point)


def tr(axis) -> np.ndarray:
    return screws.translation_twist(axis)


def algebra(kind: str, **kw) -> np.ndarray:
    """Basis (rows, ``(ω, v)``) of a subgroup's Lie algebra."""
    if kind == "T":  # all translations
        return np.stack([tr(e) for e in np.eye(3)])
    if kind == "T(u)":
        return tr(kw["u"])[None]
    if kind == "S":  # rotations about a point
        return np.stack([rot(e, kw["p"]) for e in np.eye(3)])
    if kind == "G":  # planar motion normal to u
        u = np.asarray(kw["u"], float)
        t = [e for e in np.eye(3) if abs(e @ u) < 0.9]
        return np.stack([rot(u, kw.get("p", (0, 0, 0))), *(tr(np.cross(u, e)) for e in t[:2])])
    if kind == "X":  # Schoenflies: rotation about u + all translations
        return np.concatenate([rot(kw["u"], (0, 0, 0))[None], algebra("T")])
    raise ValueError(kind)


def T(v) -> np.ndarray:
    g = np.eye(4)
    g[:3, 3] = v
    return g


def R(axis, point, angle) -> np.ndarray:
    return screws.exp6(rot(axis, point) * angle)


# ------------------------------------------------------------------ the catalogue
CASES = {
    # file: (generic object DOF, CGK, subgroup algebra or None, members, non-members)
    "planar-3RRR": {
        "dof": 3,
        "cgk": -3,
        "algebra": algebra("G", u=EZ),
        "members": [R(EZ, (50, 30, 0), 0.1) @ T((3, -2, 0)), T((4, 1, 0))],
        "others": [T((0, 0, 2)), R(EX, (50, 30, 0), 0.05)],
    },
    "spherical-3RRR": {
        "dof": 3,
        "cgk": -3,
        "algebra": algebra("S", p=(0, 0, 0)),
        "members": [R((1, 2, 3), (0, 0, 0), 0.3), R((-2, 1, 0.5), (0, 0, 0), -0.25)],
        "others": [R(EZ, (5, 0, 0), 0.1), T((1, 0, 0))],
    },
    "tsai-3UPU": {
        "dof": 3,
        "cgk": 3,
        "algebra": algebra("T"),
        "members": [T((5, -3, 4)), T((-6, 2, -5))],
        "others": [R(EZ, (0, 0, 60), 0.05), R(EX, (0, 0, 60), 0.05)],
    },
    "schoenflies-4RRRRR": {
        "dof": 4,
        "cgk": 2,
        "algebra": algebra("X", u=EZ),
        "members": [R(EZ, (10, -5, 0), 0.1) @ T((4, 2, -3)), T((0, 0, 5))],
        "others": [R(EX, (0, 0, 60), 0.05), R(EY, (0, 0, 60), 0.05)],
    },
    "sarrus": {
        "dof": 1,
        "cgk": 0,
        "algebra": algebra("T(u)", u=EZ),
        "members": [T((0, 0, 5)), T((0, 0, -8))],
        "others": [T((3, 0, 0)), R(EZ, (0, 0, 60), 0.05)],
    },
    "bennett": {
        "dof": 1,
        "cgk": -2,
        "algebra": None,  # the coupler curve of a Bennett linkage is not a subgroup
        "members": [],  # taken from the closure manifold in the test
        "others": [T((0, 0, 1)), R(EZ, (0, 0, 35), 0.05)],
    },
}
NAMES = sorted(CASES)


@functools.cache
def hand_and_figures(name: str):
    hand = load_hand(MECH / f"{name}.yaml")
    return hand, numeric.figures(hand)


def test_every_mechanism_file_is_covered():
    assert sorted(p.stem for p in MECH.glob("*.yaml")) == NAMES


@pytest.mark.parametrize("name", NAMES)
def test_file_has_explaining_header(name):
    text = (MECH / f"{name}.yaml").read_text(encoding="utf-8")
    head = [ln for ln in text.splitlines() if ln.startswith("#")]
    assert head and head[0].startswith(f"# {name}:")
    assert len(head) >= 5
    assert any("Expected" in ln for ln in head)


@pytest.mark.parametrize("name", NAMES)
def test_limbs_are_welded_to_the_platform(name):
    hand, _ = hand_and_figures(name)
    assert all(f.contact.type is ContactType.RIGID for f in hand.fingers)


@pytest.mark.parametrize("name", NAMES)
def test_generic_dof_and_nonsingular_reference(name):
    _hand, fig = hand_and_figures(name)
    case = CASES[name]
    assert fig.object_dof == case["dof"]
    assert fig.idle_dof == 0
    assert fig.reference_singular is False
    assert fig.samples_agree
    # the samples really are away from the reference, on the closure manifold
    moved = [np.linalg.norm(screws.log6(c.g)) for c in fig.configs]
    assert max(moved) > 1e-2
    assert max(c.residual for c in fig.configs) < 1e-9


@pytest.mark.parametrize("name", NAMES)
def test_actuators_control_every_dof(name):
    _, fig = hand_and_figures(name)
    assert fig.uncontrollable_dof == 0
    assert fig.reference.uncontrollable_dof == 0


@pytest.mark.parametrize("name", NAMES)
def test_cgk_number(name):
    hand, fig = hand_and_figures(name)
    cgk = hand.cgk_mobility()
    assert cgk == CASES[name]["cgk"]
    if name == "tsai-3UPU":
        assert cgk == fig.object_dof  # right in number (silent on the kind of motion)
    else:
        assert cgk < fig.object_dof  # overconstrained: the count is wrong


@pytest.mark.parametrize("name", [n for n in NAMES if CASES[n]["algebra"] is not None])
def test_kind_of_motion(name):
    """The twist space is the subgroup's algebra at the reference and at every sample."""
    hand, fig = hand_and_figures(name)
    L = hand.length_scale()
    alg = CASES[name]["algebra"]
    assert span_equal(fig.reference.object_twists, alg, L)
    for f in fig.samples:
        assert span_equal(f.object_twists, alg, L)


def test_tsai_is_pure_translation():
    _hand, fig = hand_and_figures("tsai-3UPU")
    for f in (fig.reference, *fig.samples):
        assert f.object_twists.shape[0] == 3
        assert np.abs(f.object_twists[:, :3]).max() < 1e-9
    for c in fig.configs:  # finite: the platform never turns
        assert np.abs(c.g[:3, :3] - np.eye(3)).max() < 1e-9


def test_sarrus_translates_along_z():
    _hand, fig = hand_and_figures("sarrus")
    for f in (fig.reference, *fig.samples):
        tw = f.object_twists[0] / np.linalg.norm(f.object_twists[0])
        np.testing.assert_allclose(np.abs(tw), [0, 0, 0, 0, 0, 1], atol=1e-9)
    for c in fig.configs:
        np.testing.assert_allclose(c.g[:3, :3], np.eye(3), atol=1e-9)
        np.testing.assert_allclose(c.g[:2, 3], 0, atol=1e-9)


def test_schoenflies_rotates_only_about_z():
    _hand, fig = hand_and_figures("schoenflies-4RRRRR")
    for f in (fig.reference, *fig.samples):
        assert np.abs(f.object_twists[:, :2]).max() < 1e-9
    for c in fig.configs:  # finite: the platform keeps z vertical
        np.testing.assert_allclose(c.g[:3, 2], [0, 0, 1], atol=1e-9)


def test_spherical_fixes_the_centre():
    _hand, fig = hand_and_figures("spherical-3RRR")
    for f in (fig.reference, *fig.samples):
        for tw in f.object_twists:
            np.testing.assert_allclose(screws.point_velocity(tw, (0, 0, 0)), 0, atol=1e-9)
    for c in fig.configs:
        np.testing.assert_allclose(c.g[:3, 3], 0, atol=1e-9)


def test_bennett_is_mobile_though_cgk_says_minus_two():
    """The paradox: a finite 1-DOF motion, not a screw motion (the twist axis moves)."""
    hand, fig = hand_and_figures("bennett")
    assert hand.cgk_mobility() == -2 and fig.object_dof == 1
    L = hand.length_scale()
    ref = fig.reference.object_twists
    far = max(fig.configs, key=lambda c: np.linalg.norm(screws.log6(c.g)))
    assert np.linalg.norm(screws.log6(far.g)) > 0.05
    model = numeric.build(hand)
    assert not span_equal(numeric.figures_at(model, far).object_twists, ref, L, tol=1e-3)
    # the sampled displacement is a finite member, reached limb by limb from the reference
    g = far.g.copy()
    g[:3, 3] *= model.scale
    ok, res = numeric.contains(hand, g)
    assert ok, res


@pytest.mark.parametrize("name", NAMES)
def test_finite_membership(name):
    hand, _ = hand_and_figures(name)
    for g in CASES[name]["members"]:
        ok, res = numeric.contains(hand, g)
        assert ok, (name, res)
    for g in CASES[name]["others"]:
        ok, res = numeric.contains(hand, g)
        assert not ok and res > 1e-4, (name, res)


@pytest.mark.parametrize("name", NAMES)
def test_pinocchio_agrees_at_reference(name):
    hand, fig = hand_and_figures(name)
    pf = pinocchio_figures(hand)
    ref = fig.reference
    assert (pf["config_dof"], pf["object_dof"], pf["idle_dof"], pf["uncontrollable_dof"]) == (
        ref.key()
    )
    assert pf["object_dof"] == fig.object_dof  # reference not singular: equals generic
    assert span_equal(pf["object_twists"], ref.object_twists, hand.length_scale())
    assert pinocchio_figures(hand, method="frames")["object_dof"] == fig.object_dof


@pytest.mark.parametrize("name", NAMES)
def test_pinocchio_agrees_at_generic_configs(name):
    hand, fig = hand_and_figures(name)
    model = numeric.build(hand)
    ph = build_pinocchio(hand)
    L = hand.length_scale()
    for cfg, f in zip(fig.configs, fig.samples):
        values = {n: float(cfg.theta[i]) for i, n in enumerate(model.names) if model.is_joint[i]}
        for j in hand.joints:  # numeric prismatic coordinates are scaled lengths
            if j.type.value == "P":
                values[j.name] *= L
        g = cfg.g.copy()
        g[:3, 3] *= L
        q = configuration(ph, values, g)
        assert constraint_residual(ph, q) < 1e-8 * L
        pf = pinocchio_figures(hand, q=q)
        assert pf["object_dof"] == f.object_dof
        assert pf["uncontrollable_dof"] == f.uncontrollable_dof
        assert span_equal(pf["object_twists"], f.object_twists, L)
