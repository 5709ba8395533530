"""Hand files: schema, exact numbers, and one-line errors naming file and key."""

from fractions import Fraction

import pytest

from handsearch.cli import main
from handsearch.errors import SpecError
from handsearch.model.handfile import dump_hand, load_hand, loads
from handsearch.model.spec import ContactType, JointType

GOOD = """
name: demo
fingers:
  - name: f1
    joints:
      - {name: A1, type: R, axis: y, point: [-30, 0, 0]}
      - {name: B1, type: R, axis: y, point: [-30, 0, 40]}
    contact: {name: C1, type: point, point: [-15, 0, 60]}
  - name: f2
    joints:
      - {name: U2, type: U, axes: [z, y], point: [30, 0, 0]}
      - {name: B2, type: R, axis: y, point: [30, 0, 40]}
    contact: {name: C2, point: [15, 0, 60]}
"""


def test_defaults_and_exact_numbers():
    hand = loads(GOOD.replace("[-15, 0, 60]", '[-15.5, "1/3", 6e1]'), "demo.yaml")
    c = hand.fingers[0].contact.point
    assert c == (Fraction(-31, 2), Fraction(1, 3), Fraction(60))
    assert all(isinstance(x, Fraction) for x in c)
    # default actuation: every R and both rotations of every U
    assert hand.actuated == ("A1", "B1", "U2.1", "U2.2", "B2")
    assert hand.fingers[1].contact.type is ContactType.POINT
    assert hand.fingers[1].joints[0].type is JointType.U
    # default reference: centroid of contacts
    assert hand.reference == (Fraction(1, 4) * 0 + Fraction(-1, 4), Fraction(1, 6), Fraction(60))


def test_toml_same_schema(tmp_path):
    p = tmp_path / "h.toml"
    p.write_text(
        """
name = "t"
actuated = ["A1"]
[[fingers]]
name = "f1"
joints = [{name = "A1", type = "R", axis = "y", point = [0, 0, 0.5]}]
contact = {name = "C1", point = [0, 0, 1]}
"""
    )
    hand = load_hand(p)
    assert hand.fingers[0].joints[0].point == (0, 0, Fraction(1, 2))
    assert hand.actuated == ("A1",)


def test_actuated_names_u_means_both_rotations():
    hand = loads(GOOD + "actuated: [U2, A1]\n", "x.yaml")
    assert hand.actuated == ("U2.1", "U2.2", "A1")
    hand = loads(GOOD + "actuated: [U2.2]\n", "x.yaml")
    assert hand.actuated == ("U2.2",)


def test_roundtrip_dump():
    hand = loads(GOOD.replace("[-15, 0, 60]", '[-15.5, "1/3", 60]'), "demo.yaml")
    again = loads(dump_hand(hand, header="round trip"), "again.yaml")
    assert again == hand


BAD = [
    ("fingers: 3", "fingers", "non-empty list"),
    ("fingers: []", "fingers", "non-empty list"),
    (GOOD.replace("type: R, axis: y, point: [-30, 0, 0]", "type: Q, axis: y, point: [-30, 0, 0]"),
     "fingers[0].joints[0].type", "one of R, P, H, C, U, S"),
    (GOOD.replace("axis: y, point: [-30, 0, 0]", "axis: [0, 0, 0], point: [-30, 0, 0]"),
     "fingers[0].joints[0].axis", "non-zero"),
    (GOOD.replace("axis: y, point: [-30, 0, 0]", "axis: w, point: [-30, 0, 0]"),
     "fingers[0].joints[0].axis", "x, y, z"),
    (GOOD.replace("[-30, 0, 0]", "[.nan, 0, 0]"), "fingers[0].joints[0].point[0]", "finite"),
    (GOOD.replace("[-30, 0, 0]", "[.inf, 0, 0]"), "fingers[0].joints[0].point[0]", "finite"),
    (GOOD.replace("[-30, 0, 0]", "[1, 2]"), "fingers[0].joints[0].point", "3 numbers"),
    (GOOD.replace("[-30, 0, 0]", "[a, 2, 3]"), "fingers[0].joints[0].point[0]", "number"),
    (GOOD.replace("name: B1", "name: A1"), "fingers[0].joints[1].name", "duplicate name 'A1'"),
    (GOOD.replace("name: C2", "name: A1"), "fingers[1].contact.name", "duplicate name 'A1'"),
    (GOOD.replace("name: B1", "name: 1B"), "fingers[0].joints[1].name", "name of letters"),
    (GOOD.replace("name: B1", "name: x"), "fingers[0].joints[1].name", "reserved"),
    (GOOD + "actuated: [Z9]\n", "actuated[0]", "unknown joint 'Z9'"),
    (GOOD + "actuated: [A1, A1]\n", "actuated[1]", "listed twice"),
    (GOOD.replace("axes: [z, y]", "axes: [z, [0, 0, -2]]"), "fingers[1].joints[0].axes", "must not be parallel"),
    (GOOD.replace("axes: [z, y]", "axes: [z]"), "fingers[1].joints[0].axes", "2 axes"),
    (GOOD.replace("{name: C2, point: [15, 0, 60]}", "{name: C2, type: sliding, point: [15, 0, 60]}"),
     "fingers[1].contact.normal", "required for a sliding"),
    (GOOD.replace("{name: C2, point: [15, 0, 60]}", "{name: C2, type: soft, point: [15, 0, 60]}"),
     "fingers[1].contact.normal", "required for a soft"),
    (GOOD.replace("{name: C2, point: [15, 0, 60]}", "{name: C2, type: glue, point: [15, 0, 60]}"),
     "fingers[1].contact.type", "point, rigid, sliding, soft"),
    (GOOD.replace("{name: C2, point: [15, 0, 60]}", "{name: C2}"), "fingers[1].contact.point", "required"),
    (GOOD.replace("type: R, axis: y, point: [-30, 0, 0]", "type: R, axis: y"),
     "fingers[0].joints[0].point", "required"),
    (GOOD.replace("type: R, axis: y, point: [-30, 0, 0]", "type: H, axis: y, point: [-30, 0, 0]"),
     "fingers[0].joints[0].pitch", "required"),
    (GOOD.replace("type: R, axis: y, point: [-30, 0, 0]", "type: H, axis: y, point: [-30, 0, 0], pitch: 0"),
     "fingers[0].joints[0].pitch", "non-zero"),
    (GOOD.replace("type: R, axis: y, point: [-30, 0, 0]", "type: R, axs: y, point: [-30, 0, 0]"),
     "fingers[0].joints[0].axs", "unknown key"),
    (GOOD + "colour: red\n", "colour", "unknown key"),
    (GOOD + "object: {reference: [0, 0]}\n", "object.reference", "3 numbers"),
    ("- 1\n- 2\n", "", "mapping at top level"),
    ("fingers: [\n", "", "not valid YAML"),
]


@pytest.mark.parametrize("text,key,rule", BAD)
def test_bad_input_names_file_key_rule(text, key, rule):
    with pytest.raises(SpecError) as ei:
        loads(text, "bad.yaml")
    e = ei.value
    assert e.source == "bad.yaml"
    assert e.key == key
    assert rule in e.rule
    msg = str(e)
    assert msg.startswith("bad.yaml: ") and "\n" not in msg


@pytest.mark.parametrize("text,key,rule", BAD[:6])
def test_cli_bad_file_one_line_exit_2(tmp_path, capsys, text, key, rule):
    p = tmp_path / "broken.yaml"
    p.write_text(text)
    rc = main(["analyze", str(p)])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert str(p) in err and key in err


def test_cli_missing_file(capsys):
    assert main(["analyze", "no/such/hand.yaml"]) == 2
    assert "no/such/hand.yaml: file not found" in capsys.readouterr().err


def test_bad_toml(tmp_path, capsys):
    p = tmp_path / "h.toml"
    p.write_text("name = [\n")
    assert main(["analyze", str(p)]) == 2
    assert "not valid TOML" in capsys.readouterr().err


def test_errors_pickle():
    import pickle

    e = SpecError("a.yaml", "fingers[0]", "must be x")
    e2 = pickle.loads(pickle.dumps(e))
    assert str(e2) == str(e)
