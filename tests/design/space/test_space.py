"""Design-space files: loading, schema rules, one-line errors naming file and key."""

from pathlib import Path

import pytest

from handsearch.design.space import load_space, loads
from handsearch.errors import SpecError

SPACES = sorted(Path("search_spaces").glob("*.yaml")) if Path("search_spaces").exists() else []

BASE = """
name: t
fingers: 2
palm: {bases: {pattern: opposed, radius: 30}}
finger:
  topologies: [RR]
  axes: [tangential]
  length: 40
  contact: {radius: 15, height: 60}
"""


def test_shipped_spaces_load():
    names = {p.stem for p in Path("search_spaces").glob("*.yaml")}
    assert {"quickstart", "two_finger", "three_finger", "paper_2F-2RR", "paper_3F-3RR", "paper_3F-2UR1RR"} <= names
    for p in Path("search_spaces").glob("*.yaml"):
        sp = load_space(p, search=True)
        assert sp.name and sp.rank_by
    with pytest.raises(SpecError, match="handsearch search"):  # continuous: not for enumerate
        load_space("search_spaces/three_finger_continuous.yaml")


def test_patterns():
    sp = loads(BASE.replace("pattern: opposed, radius: 30", "pattern: circle, radius: 10, count: 4"))
    assert [tuple(float(c) for c in b) for b in sp.bases] == [(10, 0, 0), (0, 10, 0), (-10, 0, 0), (0, -10, 0)]
    sp = loads(BASE.replace("pattern: opposed, radius: 30", "points: [[1, 2, 0], [3, 4, 0]]"))
    assert len(sp.bases) == 2
    sp = loads(BASE.replace("length: 40", "length: {min: 20, max: 40, num: 3}"))
    assert [float(x) for x in sp.finger_options[0].lengths] == [20, 30, 40]


def test_fixed_slot_form():
    sp = load_space("search_spaces/paper_3F-3RR.yaml")
    assert sp.fixed_slots and len(sp.bases) == 3 and sp.finger_counts == (3,)


@pytest.mark.parametrize(
    "old,new,key,rule",
    [
        ("fingers: 2", "fingers: 0", "fingers", "must be a positive integer"),
        ("fingers: 2", "fingers: 3", "fingers", "at most 2 fingers fit"),
        ("topologies: [RR]", "topologies: [RQ]", "finger.topologies[0]", "joint letters"),
        ("topologies: [RR]", "topologies: []", "finger.topologies", "non-empty"),
        ("axes: [tangential]", "axes: [sideways]", "finger.axes[0]", "must be one of"),
        ("axes: [tangential]", "axes: [[0, 0, 0]]", "finger.axes[0]", "non-zero"),
        ("length: 40", "length: 70", "finger.length", "below the contact height"),
        ("length: 40", "length: -1", "finger.length[0]" if False else "finger.length", "> 0"),
        ("radius: 15", "radius: 15, kind: x", "finger.contact.kind", "unknown key"),
        ("pattern: opposed", "pattern: star", "palm.bases.pattern", "opposed or circle"),
        ("name: t", "name: t\nactuation: {policy: budget}", "actuation.max", "is required"),
        ("name: t", "name: t\nactuation: {policy: some}", "actuation.policy", "must be one of all, chosen, budget"),
        ("name: t", "name: t\nprimitives: [fly]", "primitives[0]", "unknown primitive"),
        ("name: t", "name: t\nrank_by: [speed]", "rank_by[0]", "must be a column"),
        ("name: t", "name: t\nconstraints: {max_actuators: -1}", "constraints.max_actuators", "integer >= 0"),
        ("name: t", "name: t\nconstraints: {max_motors: 3}", "constraints.max_motors", "unknown key"),
        ("name: t", "name: t\ncolour: red", "colour", "unknown key"),
        ("name: t", "name: t\nprimitives: [{name: p, motion: 'Q(O)'}]", "primitives[0].motion", "subgroup expression"),
    ],
)
def test_bad_space_one_line_error(old, new, key, rule):
    text = BASE.replace(old, new, 1)
    with pytest.raises(SpecError) as ei:
        loads(text, "bad.yaml")
    msg = str(ei.value)
    assert "\n" not in msg
    assert msg.startswith(f"bad.yaml: {key}: "), msg
    assert rule in msg


def test_bad_file_from_disk(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("name: b\nfingers: 2\nfinger: {topologies: [RR], axes: [up]}\n")
    with pytest.raises(SpecError, match=r"broken.yaml: finger.axes\[0\]: must be one of"):
        load_space(p)
    p.write_text("fingers: [1, 2\n")
    with pytest.raises(SpecError, match="is not valid YAML"):
        load_space(p)


def test_spec_error_pickles():
    import pickle

    e = SpecError("a.yaml", "fingers", "must be positive")
    assert str(pickle.loads(pickle.dumps(e))) == str(e)
