"""Real hands: URDF import, couplings, and the library in search_spaces/hands/real/.

The library hands and the URDF import are checked against the Pinocchio closed chain (tip
frames held to a free-flyer object by point constraints, couplings as extra rows), at the
reference and at the numeric engine's generic configurations; couplings against hand
calculations on the paper's 2F-2RR hand.
"""

from __future__ import annotations

import dataclasses
import glob
import importlib.util
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from handsearch.analysis.actuators import actuator_sets
from handsearch.analysis.analyze import analyze
from handsearch.cli import main
from handsearch.design import layouts
from handsearch.design.space import load_space
from handsearch.engine import numeric
from handsearch.engine.pinocchio_bridge import (
    build_pinocchio,
    configuration,
    constraint_residual,
    pinocchio_figures,
)
from handsearch.errors import SpecError
from handsearch.model.handfile import dump_hand, hand_from_mapping, load_hand, loads
from handsearch.model.reader import read_mapping
from handsearch.model.spec import Coupling, CouplingType, HandSpec
from handsearch.model.urdf import import_hand, import_text, sanitize
from tests.engine.test_pinocchio import numeric_g, numeric_joint_values
from tests.paths import ROOT
from tests.strategies import hands, span_equal

REAL = ROOT / "search_spaces" / "hands" / "real"
LIBRARY = sorted(glob.glob(str(REAL / "*.yaml")))
FIGS = ("config_dof", "object_dof", "idle_dof", "uncontrollable_dof")


def key(f) -> tuple[int, ...]:
    return tuple(f[k] for k in FIGS) if isinstance(f, dict) else f.key()


def agrees_with_pinocchio(hand: HandSpec, samples: int = 3) -> None:
    """Reference and generic configurations: the closed chain in Pinocchio gives the same figures."""
    fig = numeric.figures(hand, samples=samples)
    model = numeric.build(hand)
    ph = build_pinocchio(hand)
    L = hand.length_scale()
    pf = pinocchio_figures(hand)
    assert key(pf) == key(fig.reference)
    assert span_equal(pf["object_twists"], fig.reference.object_twists, L)
    for cfg, f in zip(fig.configs, fig.samples):
        q = configuration(ph, numeric_joint_values(model, cfg), numeric_g(model, cfg))
        assert constraint_residual(ph, q) < 1e-8 * L
        assert key(pinocchio_figures(hand, q=q)) == key(f)


# ---------------------------------------------------------------- couplings, by hand
def two_finger(coupling_type: str | None, actuated=None) -> HandSpec:
    d = read_mapping(ROOT / "search_spaces" / "hands" / "2F-2RR.yaml")
    d.pop("actuated")
    if coupling_type:
        d["couplings"] = [{"name": "M1", "joints": ["A1", "B1"], "type": coupling_type}]
    if actuated is not None:
        d["actuated"] = actuated
    return hand_from_mapping(d, "2F-2RR+M1.yaml")


def unc(hand: HandSpec, size: int) -> dict[tuple[str, ...], int]:
    rep = actuator_sets(hand, size)
    out = {r: 0 for r in rep.rigid}
    out.update({tuple(d["joints"]): d["uncontrollable_dof"] for d in rep.not_rigid})
    return out


def test_linkage_coupling_changes_controllability_as_by_hand():
    """2F-2RR with A1 = B1 (one motor M1).

    Planar part: two RR fingers and the object close a loop of mobility 3; the coupling
    takes one away (2), the rotation about c1c2 stays: object DOF 3.  Locking M1 locks
    finger 1 (C1 fixed): the object turns about C1 in the plane, and about c1c2: 2 left
    (uncoupled, locking A1 alone leaves 3).  Locking any two actuators: planar rigid, 1 left.
    """
    plain, hand = two_finger(None), two_finger("linkage")
    assert hand.actuable == ("M1", "A2", "B2") and hand.actuated == ("M1", "A2", "B2")
    fig = numeric.figures(hand)
    assert key(fig.generic) == (3, 3, 0, 1)
    assert hand.cgk_mobility() == plain.cgk_mobility() - 1 == 3
    assert unc(hand, 1) == {("M1",): 2, ("A2",): 2, ("B2",): 2}
    assert unc(plain, 1)[("A1",)] == 3
    assert set(unc(hand, 2).values()) == {1}
    res = analyze(hand)
    assert res.uncontrollable_motion == "{R(C1, c1c2)}" and res.motion_verdict == "numeric"
    assert any("coupled joints (M1)" in n for n in res.notes)
    agrees_with_pinocchio(hand)


def test_tendon_coupling_keeps_the_mechanism_and_locks_one_combination():
    """A tendon M1 over A1, B1: the joints stay free (object DOF 4, as uncoupled), and
    locking M1 holds only A1 + B1: finger 1 keeps one freedom, 3 left (as locking A1)."""
    hand = two_finger("tendon")
    assert key(numeric.figures(hand).generic) == (4, 4, 0, 1)
    assert hand.cgk_mobility() == 4
    assert unc(hand, 1)[("M1",)] == 3
    assert set(unc(hand, 2).values()) == {2}
    agrees_with_pinocchio(hand)


def test_passive_coupling_and_ratios():
    """A linkage nobody drives: the mechanism is coupled, nothing is actuated by it."""
    d = read_mapping(ROOT / "search_spaces" / "hands" / "2F-2RR.yaml")
    d["couplings"] = [{"name": "K", "joints": ["A1", "A2"], "ratios": [2, "-1/2"]}]
    d["actuated"] = ["B1", "B2"]
    hand = hand_from_mapping(d, "k.yaml")
    assert hand.couplings[0].ratios == (Fraction(2), Fraction(-1, 2))
    assert key(numeric.figures(hand).generic)[1] == 3
    agrees_with_pinocchio(hand)
    assert loads(dump_hand(hand)) == hand


@pytest.mark.parametrize(
    ("couplings", "actuated", "match"),
    [
        ([{"name": "M", "joints": ["A1", "Q"]}], None, r"couplings\[0\]\.joints\[1\]: unknown joint 'Q'"),
        ([{"name": "M", "joints": ["A1"]}], None, r"couplings\[0\]\.joints: must be a list of at least 2"),
        ([{"name": "M", "joints": ["A1", "B1"], "ratios": [1, 0]}], None, r"ratios\[1\]: must be non-zero"),
        ([{"name": "M", "joints": ["A1", "B1"], "ratios": [1]}], None, r"ratios: must be a list of 2 numbers"),
        ([{"name": "M", "joints": ["A1", "B1"], "type": "gear"}], None, r"type: must be linkage or tendon"),
        ([{"name": "M", "joints": ["A1", "B1"]}, {"name": "N", "joints": ["B1", "A2"]}], None,
         r"couplings\[1\]\.joints\[0\]: joint 'B1' is already coupled"),
        ([{"name": "A2", "joints": ["A1", "B1"]}], None, r"duplicate name 'A2'"),
        ([{"name": "M", "joints": ["A1", "B1"]}], ["B1"], r"actuated\[0\]: joint 'B1' is driven by coupling 'M'"),
    ],
)
def test_bad_couplings_name_the_key(couplings, actuated, match):
    d = read_mapping(ROOT / "search_spaces" / "hands" / "2F-2RR.yaml")
    d["couplings"] = couplings
    if actuated is not None:
        d["actuated"] = actuated
    with pytest.raises(SpecError, match=match):
        hand_from_mapping(d, "c.yaml")


@pytest.mark.parametrize(
    ("limits", "match"),
    [([1, 2], r"limits: must be \[lower, upper\] with lower <= 0 <= upper"), ([0], "limits: must be"),
     (["a", 1], r"limits\[0\]: must be a number")],
)
def test_bad_limits(limits, match):
    text = f"""
fingers:
  - joints: [{{name: A1, type: R, axis: z, point: [0, 0, 0], limits: {limits}}}]
    contact: {{name: C1, point: [1, 0, 0]}}
"""
    with pytest.raises(SpecError, match=match):
        loads(text, "l.yaml")


# ---------------------------------------------------------------- URDF import
def urdf(tmp_path, body: str, name: str = "t.urdf") -> Path:
    p = tmp_path / name
    p.write_text(f'<robot name="t">\n{body}\n</robot>\n')
    return p


def rev(name, parent, child, xyz="0 0 0", axis="0 1 0", extra="", kind="revolute"):
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}"/><axis xyz="{axis}"/>'
            f'<limit lower="-1" upper="1.5" effort="1" velocity="1"/>{extra}</joint>')


def links(*names):
    return "".join(f'<link name="{n}"/>' for n in names)


#: a planar two-finger hand like 2F-2RR (metres), finger 2's joints mimicking finger 1's
TWO = links("palm", "a1", "b1", "t1", "a2", "b2", "t2") + "".join([
    rev("f1.A", "palm", "a1", "-0.03 0 0"), rev("f1.B", "a1", "b1", "0 0 0.04"),
    '<joint name="tip1" type="fixed"><parent link="b1"/><child link="t1"/><origin xyz="0 0 0.03"/></joint>',
    rev("f2.A", "palm", "a2", "0.03 0 0", extra="MIMIC_A"), rev("f2.B", "a2", "b2", "0 0 0.04", extra="MIMIC_B"),
    '<joint name="tip2" type="fixed"><parent link="b2"/><child link="t2"/><origin xyz="0 0 0.03"/></joint>',
])


def two_urdf(tmp_path, mimic_a="", mimic_b="", name="two.urdf") -> Path:
    return urdf(tmp_path, TWO.replace("MIMIC_A", mimic_a).replace("MIMIC_B", mimic_b), name)


def test_import_reads_axes_points_limits_and_names(tmp_path):
    p = two_urdf(tmp_path)
    imp = import_text(p, "palm", ["t1", "t2"], q={"f1.A": 0.0, "f1.B": 0.5})
    hand = imp.hand
    j = {x.source_name: x for x in hand.joints}
    assert [x.name for x in hand.joints] == ["f1_A", "f1_B", "f2_A", "f2_B"]
    assert j["f1.A"].point == (-30, 0, 0) and j["f1.A"].axes == ((0, 1, 0),)
    assert j["f1.A"].limits == (-1, 1.5)
    np.testing.assert_allclose([float(x) for x in j["f1.B"].point], [-30, 0, 40])
    lo, hi = (float(x) for x in j["f1.B"].limits)
    assert (lo, hi) == pytest.approx((-1.5, 1.0))
    # the contact of finger 1 sits 30 mm along the link turned 0.5 rad about y
    c = [float(x) for x in hand.fingers[0].contact.point]
    np.testing.assert_allclose(c, [-30 + 30 * np.sin(0.5), 0, 40 + 30 * np.cos(0.5)], atol=1e-6)
    assert hand.fingers[0].contact.source_name == "t1" and hand.fingers[0].contact.name == "C1"
    assert imp.q["f1.B"] == 0.5
    # the default pose is inside the limits and not the neutral one
    default = import_text(p, "palm", ["t1", "t2"])
    assert all(-1 <= v <= 1.5 for v in default.q.values()) and len(set(default.q.values())) == 4
    agrees_with_pinocchio(default.hand)


def test_mimic_becomes_a_linkage_coupling(tmp_path):
    p = two_urdf(tmp_path, mimic_a='<mimic joint="f1.A" multiplier="-1"/>',
                 mimic_b='<mimic joint="f2.A" multiplier="2" offset="0.1"/>')
    imp = import_text(p, "palm", ["t1", "t2"], q={"f1.A": 0.2})
    hand = imp.hand
    assert imp.q["f2.A"] == pytest.approx(-0.2) and imp.q["f2.B"] == pytest.approx(2 * -0.2 + 0.1)
    (k,) = hand.couplings
    assert k.type is CouplingType.LINKAGE and k.joints == ("f1_A", "f2_A", "f2_B")
    assert [float(r) for r in k.ratios] == [1, -1, -2]  # chains of mimics followed to the root
    assert hand.actuated == (k.name, "f1_B")  # a coupling stands where its first joint is
    agrees_with_pinocchio(hand)


@pytest.mark.parametrize("path", ["two.urdf", "t.urdf"])
def test_import_round_trips_through_the_hand_file(tmp_path, path):
    """Analysing the written hand file gives what analysing the URDF directly gives."""
    p = two_urdf(tmp_path, mimic_b='<mimic joint="f1.B"/>' if path == "t.urdf" else "", name=path)
    out = tmp_path / "hand.yaml"
    argv = ["import-urdf", str(p), "--palm", "palm", "--tip", "t1", "--tip", "t2", "--q", "f1.B=0.3",
            "--tip-offset=0,0,0.005", "-o", str(out)]
    assert main(argv) == 0
    direct = import_hand(p, "palm", ["t1", "t2"], q={"f1.B": 0.3}, tip_offsets=[(0, 0, 0.005)])
    loaded = load_hand(out)
    assert loaded == direct
    assert analyze(loaded).to_dict() == analyze(direct).to_dict()
    assert "# command: handsearch import-urdf" in out.read_text()


def test_cli_analyzes_urdf_directly(tmp_path, capsys):
    p = two_urdf(tmp_path, mimic_b='<mimic joint="f1.B"/>')
    src = [str(p), "--palm", "palm", "--tip", "t1", "--tip", "t2"]
    assert main(["analyze", *src, "--json"]) == 0
    import json

    d = json.loads(capsys.readouterr().out)
    assert d["object_dof"] == 3 and d["actuated"] == ["f1_A", "mimic_f1_B", "f2_A"]
    assert main(["actuators", *src, "--size", "1"]) == 0
    assert "mimic_f1_B" in capsys.readouterr().out
    assert main(["check", *src, "--motion", "R(C1,c1c2)", "--locked", "--json"]) == 0
    assert '"verdict": "finite"' in capsys.readouterr().out


def test_soft_contacts_get_a_normal_towards_the_centroid(tmp_path):
    hand = import_hand(two_urdf(tmp_path), "palm", ["t1", "t2"], contact="soft", q={"f1.A": 0, "f2.A": 0,
                                                                                    "f1.B": 0, "f2.B": 0})
    n1 = np.array([float(x) for x in hand.fingers[0].contact.normal])
    np.testing.assert_allclose(n1, [1, 0, 0], atol=1e-9)  # from (-30, 0, 70) towards (0, 0, 70)


BAD = [
    # (body, palm, tips, q, message)
    (links("palm", "a") + rev("j", "palm", "nowhere"), "palm", ["a"], {}, "is not a URDF file Pinocchio can read"),
    (links("palm", "a", "b") + rev("j", "palm", "a") + rev("k", "palm", "b"), "a", ["b"], {},
     "--tip: 'b' is not a descendant of the palm 'a'"),
    (links("palm", "a") + rev("j", "palm", "a"), "a", ["palm"], {},
     "--tip: 'palm' is not a descendant of the palm 'a'"),
    (links("palm", "a"), "palm", ["a"], {}, "Two root links found"),
    (links("palm", "a") + rev("j", "palm", "a"), "hand", ["a"], {}, "--palm: no link or frame 'hand'"),
    (links("palm", "a") + rev("j", "palm", "a"), "palm", ["tip"], {}, "--tip: no link or frame 'tip'"),
    (links("palm", "a", "b") + rev("j", "palm", "a", extra='<mimic joint="k"/>')
     + rev("k", "a", "b", extra='<mimic joint="j"/>'), "palm", ["b"], {}, "joints.j.mimic: is cyclic: j -> k -> j"),
    (links("palm", "a") + rev("j", "palm", "a", extra='<mimic joint="ghost"/>'), "palm", ["a"], {},
     "joints.j.mimic: names joint 'ghost', which does not exist"),
    (links("palm", "a", "b") + rev("j", "palm", "a", kind="planar") + rev("k", "a", "b"), "palm", ["b"], {},
     "joints.j: is a Pinocchio JointModelPlanar joint, which has no hand-file equivalent"),
    (links("palm", "a", "b", "c") + rev("j", "palm", "a") + rev("k", "a", "b") + rev("m", "a", "c"), "palm",
     ["b", "c"], {}, "joint 'j' lies on the paths to both 'b' and 'c'"),
    (links("palm", "a") + rev("j", "palm", "a"), "palm", ["a"], {"q": 1}, "--q: unknown joint 'q'"),
    (links("palm", "a") + rev("j", "palm", "a"), "palm", ["a"], {"j": 2}, r"--q: j=2 is outside the joint limits"),
    (links("palm", "a", "b") + rev("j", "palm", "a") + rev("k", "a", "b", extra='<mimic joint="j"/>'), "palm",
     ["b"], {"k": 0.1}, "--q: joint 'k' mimics 'j': give that joint's value instead"),
]


@pytest.mark.parametrize(("body", "palm", "tips", "q", "message"), BAD, ids=[b[-1][:40] for b in BAD])
def test_bad_urdf_gets_one_line_error(tmp_path, capsys, body, palm, tips, q, message):
    p = urdf(tmp_path, body)
    with pytest.raises(SpecError) as info:
        import_hand(p, palm, tips, q=q)
    assert message in str(info.value) and str(p) in str(info.value)
    argv = ["import-urdf", str(p), "--palm", palm, *[w for t in tips for w in ("--tip", t)],
            *[w for k, v in q.items() for w in ("--q", f"{k}={v}")]]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("handsearch: error: ") and message in err


def test_bad_cli_values(tmp_path, capsys):
    p = two_urdf(tmp_path)
    src = [str(p), "--palm", "palm", "--tip", "t1"]
    for extra, msg in ((["--q", "f1.A"], "--q: must be NAME=VALUE"),
                       (["--tip-offset=1,2"], "--tip-offset: must be X,Y,Z"),
                       (["--tip-offset=0,0,0", "--tip-offset=0,0,1"], "--tip-offset: give one X,Y,Z offset")):
        assert main(["analyze", *src, *extra]) == 2
        assert msg in capsys.readouterr().err
    assert main(["analyze", str(ROOT / "search_spaces/hands/2F-2RR.yaml"), "--palm", "palm"]) == 2
    assert "apply only to .urdf and .xml" in capsys.readouterr().err
    assert main(["analyze", str(p)]) == 2
    assert "needs --palm LINK and at least one --tip" in capsys.readouterr().err


def test_sanitize_is_deterministic_and_valid():
    from handsearch.model.handfile import NAME_RE

    taken: set[str] = set()
    names = [sanitize(n, taken) for n in ("joint_0.0", "joint_0 0", "0.0", "O", "", "x-1")]
    assert names == ["joint_0_0", "joint_0_0_2", "j_0_0", "O_", "_", "x_1"]
    assert all(NAME_RE.match(n) for n in names)


def test_drawing_and_report_of_an_imported_hand(tmp_path):
    from handsearch.report.derivation import render_derivation
    from handsearch.report.drawings import draw_hand

    hand = import_hand(two_urdf(tmp_path, mimic_b='<mimic joint="f1.B"/>'), "palm", ["t1", "t2"])
    draw_hand(hand, tmp_path / "hand.png", title=hand.name)
    assert (tmp_path / "hand.png").stat().st_size > 1000
    res = analyze(hand)
    for fmt in ("text", "md", "latex"):
        assert isinstance(render_derivation(res, fmt), str)


# ---------------------------------------------------------------- random coupled layouts
@settings(max_examples=25, deadline=None)
@given(hands(min_fingers=2, max_fingers=3, joint_types="RP"), st.data())
def test_random_coupled_hands_match_pinocchio_at_the_reference(hand, data):
    coords = [c for j in hand.joints for c in j.coordinates]
    assume(len(coords) >= 2)
    pair = data.draw(st.lists(st.sampled_from(coords), min_size=2, max_size=3, unique=True))
    ratios = tuple(Fraction(data.draw(st.sampled_from([-2, -1, 1, 3]))) for _ in pair)
    kind = data.draw(st.sampled_from(list(CouplingType)))
    k = Coupling("M", tuple(pair), ratios, kind)
    actuated = tuple(a for a in hand.actuated if a not in pair) + ("M",)
    hand = dataclasses.replace(hand, couplings=(k,), actuated=actuated)
    keys = {key(pinocchio_figures(hand, rtol=r)) for r in (1e-5, 1e-8, 1e-11)}
    assume(len(keys) == 1)  # well conditioned
    model = numeric.build(hand)
    assert keys.pop() == key(numeric.figures_at(model, numeric.reference_config(model)))


def test_generated_layouts_with_a_coupled_finger_match_pinocchio():
    """Layouts of the quickstart space, finger 1's joints coupled 1:1, at generic configurations."""
    cat = layouts.catalog(load_space(ROOT / "search_spaces" / "quickstart.yaml"))
    rows = [r for g in layouts.sample_layouts(cat, 6, seed=5).values() for r in g][:4]
    assert rows
    for row in rows:
        hand = layouts.build_hand(cat, row)
        f1 = hand.fingers[0].coordinates
        k = Coupling("M", f1, (1,) * len(f1))
        hand = dataclasses.replace(hand, couplings=(k,), actuated=tuple(a for a in hand.actuable if a not in f1))
        hand = dataclasses.replace(hand, actuated=hand.actuable)
        agrees_with_pinocchio(hand, samples=2)


# ---------------------------------------------------------------- the library
def test_library_is_complete():
    names = {Path(p).stem for p in LIBRARY}
    assert {"allegro", "trifinger-edu", "franka-hand", "barrett-like", "robotiq-2f85-like"} <= names


@pytest.mark.parametrize("path", LIBRARY, ids=lambda p: Path(p).stem)
def test_library_hand_agrees_with_pinocchio(path):
    agrees_with_pinocchio(load_hand(path), samples=2)


#: the README table's figures: (object DOF, idle DOF, uncontrollable DOF)
EXPECTED = {
    "allegro": (6, 4, 0),
    "trifinger-edu": (6, 0, 0),
    "franka-hand": (1, 0, 1),
    "barrett-like": (1, 0, 0),
    "robotiq-2f85-like": (1, 0, 1),
}


@pytest.mark.parametrize("path", LIBRARY, ids=lambda p: Path(p).stem)
def test_library_figures_match_the_readme(path):
    fig = numeric.figures(load_hand(path))
    assert (fig.object_dof, fig.idle_dof, fig.uncontrollable_dof) == EXPECTED[Path(path).stem]


def test_barrett_couplings_matter():
    """Uncoupled, the Barrett-like layout's 8 joints give the object 5 DOF; coupled, 1."""
    hand = load_hand(REAL / "barrett-like.yaml")
    free = dataclasses.replace(hand, couplings=(), actuated=tuple(c for j in hand.joints for c in j.coordinates))
    assert numeric.figures(free).object_dof == 5
    assert unc(hand, 1) == {("spread",): 1, ("M1",): 0, ("M2",): 0, ("M3",): 0}


IMPORTS = {  # library file -> (package, import-urdf arguments)
    "allegro": ("example-robot-data", ["example-robot-data:allegro_hand_description/urdf/allegro_right_hand.urdf",
                                       "--palm", "palm_link", "--tip", "link_3.0_tip", "--tip", "link_7.0_tip",
                                       "--tip", "link_11.0_tip", "--tip", "link_15.0_tip"]),
    "trifinger-edu": ("robot-properties-fingers", ["robot-properties-fingers:urdf/edu/trifingeredu.urdf",
                                                   "--palm", "base_link", "--tip", "finger_tip_link_0",
                                                   "--tip", "finger_tip_link_120", "--tip", "finger_tip_link_240"]),
    "franka-hand": ("example-robot-data", ["example-robot-data:panda_description/urdf/panda.urdf",
                                           "--palm", "panda_hand", "--tip", "panda_leftfinger",
                                           "--tip", "panda_rightfinger", "--tip-offset=0,0,0.045"]),
}


def _installed(dist: str) -> bool:
    from importlib import metadata

    try:
        metadata.distribution(dist)
    except metadata.PackageNotFoundError:
        return False
    return True


@pytest.mark.parametrize("stem", sorted(IMPORTS))
def test_library_file_is_what_import_urdf_writes(tmp_path, stem):
    dist, args = IMPORTS[stem]
    if not _installed(dist):
        pytest.skip(f"{dist} is not installed (pip install '.[hands]'): the {stem} URDF ships with it")
    assert importlib.util.find_spec("pinocchio")
    out = f"search_spaces/hands/real/{stem}.yaml"
    assert main(["import-urdf", *args, "-o", str(tmp_path / "h.yaml")]) == 0
    fresh = (tmp_path / "h.yaml").read_text().replace(str(tmp_path / "h.yaml"), out)
    assert fresh == (REAL / f"{stem}.yaml").read_text()


MJCF = """<mujoco model="mj"><compiler angle="radian"/><worldbody><body name="palm">
  <body name="a1" pos="-0.03 0 0"><joint name="A1" type="hinge" axis="0 1 0" range="-1 1" limited="true"/>
    <geom type="sphere" size="0.01"/>
    <body name="b1" pos="0 0 0.04"><joint name="B1" type="hinge" axis="0 1 0" range="-1 1.5" limited="true"/>
      <geom type="sphere" size="0.01"/><site name="tip1" pos="0 0 0.03"/></body></body>
  <body name="a2" pos="0.03 0 0"><joint name="A2" type="slide" axis="1 0 0" range="-0.01 0.01" limited="true"/>
    <geom type="sphere" size="0.01"/>
    <body name="b2" pos="0 0 0.04"><joint name="B2" type="ball"/><geom type="sphere" size="0.01"/></body></body>
</body></worldbody></mujoco>"""


def test_mjcf_through_pinocchio(tmp_path):
    p = tmp_path / "m.xml"
    p.write_text(MJCF)
    hand = import_hand(p, "palm", ["tip1", "b2"], q={"A1": 0, "B1": 0, "A2": 0.005})
    kinds = {j.name: j.type.value for j in hand.joints}
    assert kinds == {"A1": "R", "B1": "R", "A2": "P", "B2": "S"}
    a2 = next(j for j in hand.joints if j.name == "A2")
    assert a2.point == (35, 0, 0) and a2.limits == (-15, 5)  # mm, travel from the pose
    assert hand.fingers[0].contact.point == (-30, 0, 70)
    agrees_with_pinocchio(hand)


def test_mjcf_joint_equality_becomes_a_coupling(tmp_path):
    p = tmp_path / "m.xml"
    p.write_text(MJCF.replace("</worldbody>", '</worldbody><equality><joint joint1="B1" joint2="A1" '
                              'polycoef="0.1 -2 0 0 0"/></equality>'))
    imp = import_text(p, "palm", ["tip1", "b2"], q={"A1": 0.2})
    (k,) = imp.hand.couplings
    assert k.joints == ("A1", "B1") and [float(r) for r in k.ratios] == [1, -2]
    assert imp.q["B1"] == pytest.approx(0.1 - 2 * 0.2)
    agrees_with_pinocchio(imp.hand)
    p.write_text(MJCF.replace("</worldbody>", '</worldbody><equality><joint joint1="B1" joint2="A1" '
                              'polycoef="0 1 0.5 0 0"/></equality>'))
    with pytest.raises(SpecError, match="equality.joint.B1: is a nonlinear coupling"):
        import_hand(p, "palm", ["tip1"])


@pytest.mark.parametrize(("stem", "size", "rigid"), [("trifinger-edu", 6, 81), ("franka-hand", 1, 0),
                                                     ("robotiq-2f85-like", 1, 0), ("barrett-like", 2, 6)])
def test_library_actuator_sets_match_the_readme(stem, size, rigid):
    assert len(actuator_sets(load_hand(REAL / f"{stem}.yaml"), size).rigid) == rigid


def test_graph_of_a_coupled_hand_is_refused_after_the_analysis(tmp_path, capsys):
    assert main(["analyze", str(REAL / "robotiq-2f85-like.yaml"), "--graph", str(tmp_path / "g.png")]) == 2
    out = capsys.readouterr()
    assert "object DOF          1" in out.out and "--graph: no graph of kinematic constraints" in out.err


def test_check_solves_coupled_limbs_together():
    """The Franka fingers close together (mimic): the object cannot slide along y between
    them, though it can with the fingers uncoupled; its rotation about c1c2 stays finite."""
    from handsearch.algebra.expr import parse
    from handsearch.engine.check import check

    hand = load_hand(REAL / "franka-hand.yaml")
    free = dataclasses.replace(hand, couplings=(), actuated=tuple(j.name for j in hand.joints))
    assert check(hand, parse("T(y)", hand)).contained == "no"
    assert check(free, parse("T(y)", free)).contained == "finite"
    assert check(hand, parse("R(C1,c1c2)", hand)).verdict == "finite"
    res = analyze(two_finger("tendon"))  # a locked tendon holds one combination: check holds it too
    assert (res.uncontrollable_motion, res.uncontrollable_verdict) == ("{R(C1, c1c2)}", "finite")


def test_check_of_a_claim_with_every_linkage_locked(capsys):
    """Locked, a linkage group is removed whole, so check can judge the uncontrollable motion."""
    hand = str(REAL / "robotiq-2f85-like.yaml")
    assert main(["check", hand, "--motion", "R(C1,c1c2)", "--locked", "--json"]) == 0
    assert '"verdict": "finite"' in capsys.readouterr().out


@pytest.mark.parametrize(("stem", "motion", "verdict"), [
    ("franka-hand", "{R(C1, c1c2)}", "finite"),
    ("robotiq-2f85-like", "{R(C1, c1c2)}", "finite"),
    ("barrett-like", "{R((0, 0, 156.666667), x)}", "first-order"),
])
def test_coupled_library_motions_as_the_readme_says(stem, motion, verdict):
    res = analyze(load_hand(REAL / f"{stem}.yaml"))
    assert (res.motion, res.motion_verdict, res.derivation) == (motion, verdict, ())


def test_subhand_keeps_the_couplings_it_contains():
    hand = two_finger("linkage")
    assert hand.subhand(["f1"]).couplings == hand.couplings and hand.subhand(["f1"]).actuated == ("M1",)
    assert hand.subhand(["f2"]).couplings == () and hand.subhand(["f2"]).actuated == ("A2", "B2")
    d = read_mapping(ROOT / "search_spaces" / "hands" / "2F-2RR.yaml")
    d["couplings"] = [{"name": "K", "joints": ["A1", "A2"]}]
    d["actuated"] = ["K", "B1", "B2"]
    cross = hand_from_mapping(d, "k.yaml")
    sub = cross.subhand(["f1"])  # one joint of K left: an ordinary actuated joint
    assert sub.couplings == () and sub.actuated == ("B1", "A1")


@pytest.mark.slow
def test_allegro_actuator_sets_match_the_readme():
    hand = load_hand(REAL / "allegro.yaml")
    assert actuator_sets(hand, 6).rigid == ()
    assert actuator_sets(hand, 7).rigid == (("joint_0_0", "joint_4_0", "joint_8_0", "joint_12_0", "joint_13_0",
                                             "joint_14_0", "joint_15_0"),)
