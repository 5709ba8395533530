"""``handsearch analyze HAND --ranges [--primitive NAME ...] [--json]``, called in-process."""

import json
import re

from handsearch.cli import main

HAND = "search_spaces/hands/2F-2RR.yaml"


def run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_ranges_text_one_line_per_primitive(capsys):
    rc, out, err = run(capsys, "analyze", HAND, "--ranges")
    assert rc == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("2F-2RR: how far each primitive goes")
    by_name = {ln.split()[0]: ln for ln in lines[1:]}
    assert set(by_name) == {"lift", "slide_x", "pitch"}  # the library primitives 2F-2RR meets
    assert re.search(r"lift\s+−60 mm … \+3\.24\d mm  \(ends: singular; reach\)", by_name["lift"])
    assert re.search(r"pitch\s+−12\.\d° … \+12\.\d°  \(ends: reach; reach\)", by_name["pitch"])


def test_ranges_json_shape(capsys):
    rc, out, _ = run(capsys, "analyze", HAND, "--ranges", "--json")
    assert rc == 0
    d = json.loads(out)
    assert d["name"] == "2F-2RR" and d["units"] == "mm"
    lift = d["ranges"]["lift"]
    assert lift["unit"] == "mm" and lift["minus"] <= 0 <= lift["plus"]
    for key in ("minus", "plus"):
        assert set(lift["ends"][key]) == {"reason", "joint", "bound"}
        assert set(lift["witness"][key]) == {"A1", "B1", "A2", "B2"}
    assert d["ranges"]["pitch"]["unit"] == "deg"


def test_a_primitive_the_hand_cannot_do_is_zero_with_its_reason(capsys):
    rc, out, _ = run(capsys, "analyze", HAND, "--primitive", "twist", "--primitive", "roll", "--json")
    assert rc == 0
    d = json.loads(out)["ranges"]
    assert set(d) == {"twist", "roll"}
    for name in d:
        assert (d[name]["minus"], d[name]["plus"], d[name]["met"]) == (0.0, 0.0, False)
    assert d["roll"]["ends"]["plus"]["reason"] == "uncontrollable"  # R(C1, c1c2): no motor controls it
    assert d["twist"]["ends"]["plus"]["reason"] == "reach"  # the object cannot turn about z at all
    rc, out, _ = run(capsys, "analyze", HAND, "--primitive", "twist")
    assert rc == 0 and re.search(r"twist\s+0° … 0°  \(ends: reach; reach\)", out)


def test_a_multi_dimensional_primitive_lists_its_generators_and_workspace(capsys):
    rc, out, _ = run(capsys, "analyze", HAND, "--primitive", "writing", "--json")
    w = json.loads(out)["ranges"]["writing"]
    assert rc == 0 and [g["generator"] for g in w["generators"]] == ["T(x)", "T(y)", "R(O, z)"]
    assert w["workspace"]["unit"] == "mm^2*deg" and w["workspace"]["value"] == 0.0 and not w["met"]


def test_an_unknown_primitive_is_a_one_line_error(capsys):
    rc, out, err = run(capsys, "analyze", HAND, "--ranges", "--primitive", "twirl")
    assert rc == 2 and out == ""
    assert err.strip().count("\n") == 0
    assert "unknown primitive 'twirl'" in err and "lift" in err
