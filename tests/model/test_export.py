"""URDF and MJCF export (:mod:`handsearch.model.urdf_export`) and the round trip through the import.

Every exported file, read back by :func:`handsearch.model.urdf.import_hand` with ``--palm palm
--tip C1 ...``, gives the hand file's figures: object, uncontrollable, idle DOF, CGK mobility,
reference singularity, and -- where the import rebuilds the same symbolic hand -- the motion
strings and verdicts.  Two things change names or the analysis path, by design:

* a U, C or S joint becomes one file joint per coordinate (``U1.1`` → imported ``U1_1``), so
  its point is named after its first coordinate in the motion strings (mapped back here);
* an H joint becomes a revolute joint and a prismatic one mimicking it: a linkage coupling,
  which is analysed numerically (figures equal, motion strings and verdicts not comparable).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from fractions import Fraction

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings

from handsearch.analysis.analyze import analyze
from handsearch.cli import main
from handsearch.errors import SpecError
from handsearch.model.handfile import load_hand, loads
from handsearch.model.spec import HandSpec, JointType
from handsearch.model.urdf import import_hand, import_text
from handsearch.model.urdf_export import UNLIMITED_SLIDE_M, tip_frames, to_mjcf, to_urdf
from handsearch.report.tables import write_hands
from tests.paths import HANDS, ROOT
from tests.strategies import hands

FIGURES = ("object_dof", "uncontrollable_dof", "idle_dof", "cgk_mobility", "reference_singular")
MOTIONS = ("motion", "motion_verdict", "uncontrollable_motion", "uncontrollable_verdict")
WRITERS = {".urdf": to_urdf, ".xml": to_mjcf}


def figures(hand: HandSpec, renames: dict | None = None) -> dict:
    d = analyze(hand).to_dict()
    out = {k: d[k] for k in FIGURES + MOTIONS}
    if renames:
        pat = re.compile(r"\b(" + "|".join(map(re.escape, sorted(renames, key=len, reverse=True))) + r")\b")
        for k in MOTIONS:
            out[k] = pat.sub(lambda m: renames[m.group(0)], out[k])
    return out


def renames(orig: HandSpec, back: HandSpec) -> dict[str, str]:
    """Imported names → the hand's: a multi-coordinate joint's file joints, and the contacts."""
    coord = {c: j.name for j in orig.joints for c in j.coordinates}
    out = {j.name: coord.get(j.source_name, j.source_name) for j in back.joints if j.source_name}
    out.update({b.contact.name: f.contact.name for f, b in zip(orig.fingers, back.fingers)})
    return {k: v for k, v in out.items() if k != v}


def exact(hand: HandSpec) -> bool:
    """The import rebuilds the same kind of analysis (no H turned into a coupling)."""
    return not any(j.type is JointType.H for j in hand.joints)


def round_trip(hand: HandSpec, tmp_path, suffix: str) -> HandSpec:
    p = tmp_path / f"hand{suffix}"
    p.write_text(WRITERS[suffix](hand))
    return import_hand(p, "palm", tip_frames(hand))


def assert_same(hand: HandSpec, back: HandSpec, expected: dict | None = None) -> None:
    a = expected or figures(hand)
    b = figures(back, renames(hand, back))
    keys = FIGURES + (MOTIONS if exact(hand) else ())
    assert {k: b[k] for k in keys} == {k: a[k] for k in keys}


# ------------------------------------------------------------------ library hands
@pytest.mark.parametrize("suffix", sorted(WRITERS))
@pytest.mark.parametrize("path", sorted(HANDS.glob("*.yaml")), ids=lambda p: p.stem)
def test_library_hands_round_trip(tmp_path, path, suffix):
    hand = load_hand(path)
    back = round_trip(hand, tmp_path, suffix)
    assert_same(hand, back)
    source = {j.name: j.source_name for j in back.joints}
    assert tuple(source[a] for a in back.actuated) == hand.actuated
    for f, b in zip(hand.fingers, back.fingers):
        assert b.contact.type is f.contact.type
        assert np.allclose([float(x) for x in b.contact.point], [float(x) for x in f.contact.point], atol=1e-6)


# ------------------------------------------------------------------ every joint and contact type
MIXED = """
name: mixed
object: {reference: [0, 5, 55]}
fingers:
  - joints:
      - {name: U1, type: U, axes: [z, y], point: [-30, 0, 0]}
      - {name: B1, type: R, axis: [0, 1, 1], point: [-30, 0, 40], limits: [-1, 0.5]}
    contact: {name: C1, type: soft, point: [-15, 0, 60], normal: [1, 0, 0.2]}
  - joints:
      - {name: K2, type: C, axis: z, point: [30, 0, 0]}
      - {name: B2, type: R, axis: y, point: [30, 0, 40]}
    contact: {name: C2, type: sliding, point: [15, 0, 60], normal: -x}
  - joints:
      - {name: S3, type: S, point: [0, 30, 0]}
      - {name: P3, type: P, axis: z, limits: [-5, "25/2"]}
      - {name: B3, type: R, axis: x, point: [0, 30, 40]}
    contact: {name: C3, type: point, point: [0, 15, 50]}
actuated: [U1.2, B1, B2, P3]
"""

HELICAL = """
name: helical
units: cm
fingers:
  - joints:
      - {name: H1, type: H, axis: z, point: [0, 0, 0], pitch: "1/2", limits: [-1, 2]}
      - {name: B1, type: R, axis: x, point: [0, 0, 3]}
    contact: {name: C1, type: rigid, point: [0, 1, 5]}
  - contact: {name: C2, type: point, point: [2, 0, 5]}
  - joints:
      - {name: A3, type: R, axis: y, point: [3, 0, 0]}
      - {name: B3, type: R, axis: y, point: [3, 0, 4]}
    contact: {name: C3, point: [1.5, 0, 6]}
couplings: [{name: M3, joints: [A3, B3], ratios: [1, 2]}]
actuated: [H1, M3]
"""


@pytest.mark.parametrize("suffix", sorted(WRITERS))
def test_every_joint_and_contact_type_round_trips(tmp_path, suffix):
    """U, C, S, P (limited, with and without a point), R (limited), soft, sliding and point
    contacts: the same figures and motions, and the same geometry (lengths to 1e-6 mm)."""
    hand = loads(MIXED, "mixed.yaml")
    back = round_trip(hand, tmp_path, suffix)
    assert_same(hand, back)
    names = renames(hand, back)
    assert back.actuated == ("U1_2", "B1", "B2", "P3")
    assert np.allclose([float(x) for x in back.reference], [0, 5, 55])
    for f, b in zip(hand.fingers, back.fingers):
        assert (b.contact.type, b.contact.normal is None) == (f.contact.type, f.contact.normal is None)
        if f.contact.normal is not None:
            n = np.array([float(x) for x in f.contact.normal])
            assert np.allclose([float(x) for x in b.contact.normal], n / np.linalg.norm(n), atol=1e-12)
    by_name = {j.name: j for j in hand.joints}
    unlimited_slide = (-1000 * UNLIMITED_SLIDE_M, 1000 * UNLIMITED_SLIDE_M) if suffix == ".urdf" else None
    for j in back.joints:
        orig = by_name[names.get(j.name, j.name)]
        want = None if orig.limits is None else tuple(Fraction(x) for x in orig.limits)
        assert j.limits == (unlimited_slide if want is None and j.type is JointType.P else want)
        if orig.point is not None:
            assert np.allclose([float(x) for x in j.point], [float(x) for x in orig.point], atol=1e-6)
    # S: three revolutes in a URDF, one ball (imported as S) in MJCF
    s_types = [j.type for j in back.joints if names.get(j.name, j.name) == "S3"]
    assert s_types == ([JointType.R] * 3 if suffix == ".urdf" else [JointType.S])


@pytest.mark.parametrize("suffix", sorted(WRITERS))
def test_helical_joint_reads_back_as_a_revolute_and_a_slide_coupled_by_its_pitch(tmp_path, suffix):
    """H (pitch 1/2 cm/rad) with a rigid contact, an empty finger, a linkage coupling, hand
    units cm: a coupling of ratio 5 mm/rad, the same figures (analysed numerically)."""
    hand = loads(HELICAL, "helical.yaml")
    back = round_trip(hand, tmp_path, suffix)
    assert_same(hand, back)
    k = {c.joints: c.ratios for c in back.couplings}
    assert k[("H1", "H1_slide")] == (1, 5)
    assert k[("A3", "B3")] == (1, 2)
    assert back.actuated == ("mimic_H1", "mimic_A3")
    assert [j.limits for j in back.joints[:2]] == [(-1, 2), (-5, 10)]  # the slide's: pitch × travel, mm
    assert np.allclose([float(x) for x in back.fingers[0].contact.point], [0, 10, 50])  # cm → mm


@settings(max_examples=12, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(hands(max_fingers=3, max_joints=3, joint_types="RPUHCS", contact_types=("point", "soft", "rigid", "sliding")))
def test_random_hands_round_trip(tmp_path_factory, hand):
    tmp = tmp_path_factory.mktemp("rt")
    expected = figures(hand)
    for suffix in WRITERS:
        assert_same(hand, round_trip(hand, tmp, suffix), expected)


# ------------------------------------------------------------------ what the files say
def test_urdf_joints_limits_and_element(tmp_path):
    text = to_urdf(loads(MIXED, "mixed.yaml"))
    root = ET.fromstring(text.split("?>", 1)[1])
    joints = {j.get("name"): j for j in root.iter("joint")}
    assert joints["B1"].get("type") == "revolute" and joints["B1"].find("limit").get("upper") == "0.5"
    assert joints["B2"].get("type") == "continuous" and joints["B2"].find("limit") is None
    assert joints["P3"].find("limit").attrib["upper"] == "0.0125"  # 25/2 mm in metres
    assert joints["K2.2"].get("type") == "prismatic"  # C: rotation, then slide
    assert float(joints["K2.2"].find("limit").get("upper")) == UNLIMITED_SLIDE_M
    assert [joints[f"S3.{i}"].find("axis").get("xyz") for i in (1, 2, 3)] == ["1 0 0", "0 1 0", "0 0 1"]
    assert {n for n, j in joints.items() if j.get("type") == "fixed"} == {"C1_fixed", "C2_fixed", "C3_fixed"}
    el = root.find("handsearch")
    assert el.get("analyze") == "handsearch analyze FILE.urdf --palm palm --tip C1 --tip C2 --tip C3"
    assert [(c.get("frame"), c.get("type")) for c in el.iter("contact")] == [
        ("C1", "soft"), ("C2", "sliding"), ("C3", "point")]
    links = {x.get("name") for x in root.iter("link")}
    assert {"palm", "C1", "C2", "C3", "U1.1_link", "U1.2_link"} <= links
    h = to_urdf(loads(HELICAL, "helical.yaml"))
    assert '<mimic joint="H1" multiplier="0.005" offset="0"/>' in h and "<!-- helical joint H1" in h


def test_mjcf_bodies_equalities_and_pinocchio(tmp_path):
    hand = loads(MIXED, "mixed.yaml")
    text = to_mjcf(hand)
    root = ET.fromstring(text)
    joints = {j.get("name"): j for j in root.find("worldbody").iter("joint")}
    limited = {n for n, j in joints.items() if j.get("limited") == "true"}
    assert limited == {"B1", "P3"} and joints["S3"].get("type") == "ball"
    assert joints["B1"].get("range") == "-1 0.5"
    obj = [b for b in root.find("worldbody") if b.get("name") == "object"]
    assert obj and obj[0].find("freejoint") is not None
    eq = root.find("equality")
    assert [(e.tag, e.get("name")) for e in eq] == [("connect", "C1"), ("connect", "C3")]  # sliding: none
    rigid = ET.fromstring(to_mjcf(loads(HELICAL, "helical.yaml"))).find("equality")
    assert [e.tag for e in rigid] == ["joint", "joint", "weld", "connect", "connect"]
    assert [m.get("joint") for m in root.find("actuator")] == ["U1.2", "B1", "B2", "P3"]
    p = tmp_path / "m.xml"
    p.write_text(text)
    model = pin.buildModelFromMJCF(str(p))  # the palm's tree (Pinocchio reads the first body only)
    assert model.nq == 2 + 2 + 4 + 1 + 1 + 1 + 1  # U; B1; C as two; S (quaternion); P3; B2, B3
    assert {"palm", "C1", "C2", "C3"} <= {f.name for f in model.frames}
    q = tmp_path / "u.urdf"
    q.write_text(to_urdf(hand))
    # continuous joints (cos, sin): U1 4, B1 1, K2 2 + 1, B2 2, S3 6, P3 1, B3 2
    assert pin.buildModelFromUrdf(str(q)).nq == 4 + 1 + 3 + 2 + 6 + 1 + 2


# ------------------------------------------------------------------ the import's element
def test_element_contact_override_and_errors(tmp_path):
    hand = load_hand(HANDS / "2F-2RR.yaml")
    p = tmp_path / "h.urdf"
    text = to_urdf(hand)
    p.write_text(text)
    soft = import_hand(p, "palm", ["C1", "C2"], contact="soft")  # another type than point: every tip
    assert {f.contact.type.value for f in soft.fingers} == {"soft"}
    # without the element: the import's old behaviour (generic pose, every joint actuated, point)
    p.write_text(re.sub(r"<handsearch .*?</handsearch>", "", text, flags=re.DOTALL))
    plain = import_text(p, "palm", ["C1", "C2"])
    assert all(v != 0 for v in plain.q.values())
    assert import_text(tmp_path / "h.urdf", "palm", ["C1", "C2"], q={"A1": 0.25}).q["A1"] == 0.25
    p.write_text(text.replace('type="point"', 'type="glue"', 1))
    with pytest.raises(SpecError, match=r"handsearch\.contact\.C1: must be one of point, soft"):
        import_hand(p, "palm", ["C1", "C2"])
    p.write_text(text.replace('reference="0 0 0.06"', 'reference="0 0"'))
    with pytest.raises(SpecError, match=r"handsearch\.reference: must be three numbers"):
        import_hand(p, "palm", ["C1", "C2"])


# ------------------------------------------------------------------ top layouts of a run
@pytest.fixture(scope="module")
def quickstart(tmp_path_factory):
    out = tmp_path_factory.mktemp("quickstart")
    assert main(["enumerate", str(ROOT / "search_spaces" / "quickstart.yaml"), "--out", str(out),
                 "--no-progress"]) == 0
    return out


def test_enumerate_writes_urdf_and_mjcf_beside_each_hand_file(quickstart):
    hands_dir = quickstart / "hands"
    yamls = sorted(hands_dir.glob("rank-*.yaml"))
    assert yamls and all(p.with_suffix(".urdf").is_file() and p.with_suffix(".xml").is_file() for p in yamls)
    assert not list(hands_dir.glob("*.tmp"))
    for p in yamls:
        hand = load_hand(p)
        expected = figures(hand)
        for suffix in WRITERS:
            assert_same(hand, import_hand(p.with_suffix(suffix), "palm", tip_frames(hand)), expected)
    assert 'analyze="handsearch analyze hands/rank-0001.urdf --palm palm --tip C1 --tip C2"' in (
        hands_dir / "rank-0001.urdf").read_text()


@pytest.mark.parametrize("suffix", sorted(WRITERS))
def test_analyze_cli_reads_the_exported_file(quickstart, capsys, suffix):
    """``handsearch analyze hands/rank-0001.urdf --palm palm --tip C1 --tip C2`` prints what
    analysing the hand file prints."""
    yaml = quickstart / "hands" / "rank-0001.yaml"
    assert main(["analyze", str(yaml)]) == 0
    want = capsys.readouterr().out
    assert main(["analyze", str(yaml.with_suffix(suffix)), "--palm", "palm", "--tip", "C1", "--tip", "C2"]) == 0
    got = capsys.readouterr().out
    line = [x for x in want.splitlines() if "object DOF" in x]
    assert line and line == [x for x in got.splitlines() if "object DOF" in x]
    # the rest too, but for the names of a U's coordinates (A1.1 is the file's joint A1.1, imported A1_1)
    back = import_hand(yaml.with_suffix(suffix), "palm", ["C1", "C2"])
    for j in back.joints:
        got = re.sub(rf"\b{j.name}\b", j.source_name, got)
    assert got == want


@pytest.mark.slow
def test_two_finger_top_layouts_round_trip(tmp_path):
    """two_finger's top: RP, PR, RU, RRR fingers (P joints without limits, U)."""
    assert main(["enumerate", str(ROOT / "search_spaces" / "two_finger.yaml"), "--out", str(tmp_path),
                 "--no-progress", "--jobs", "2", "--top", "8"]) == 0
    for p in sorted((tmp_path / "hands").glob("rank-*.yaml")):
        hand = load_hand(p)
        expected = figures(hand)
        for suffix in WRITERS:
            assert_same(hand, import_hand(p.with_suffix(suffix), "palm", tip_frames(hand)), expected)


def test_write_hands_returns_the_hand_files(tmp_path):
    hand = load_hand(HANDS / "2F-2RR.yaml")
    assert write_hands([(3, hand, "rank 3\nkey k")], tmp_path) == ["hands/rank-0003.yaml"]
    assert sorted(p.name for p in (tmp_path / "hands").iterdir()) == [
        "rank-0003.urdf", "rank-0003.xml", "rank-0003.yaml"]
    text = (tmp_path / "hands" / "rank-0003.xml").read_text()
    assert text.startswith("<!-- rank 3 -->") and "hands/rank-0003.xml --palm palm" in text
