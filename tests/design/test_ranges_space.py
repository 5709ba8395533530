"""Design spaces and ranges (issue 21): joint limits in space files, primitives with a
required range, range columns in the tables, the judge's ranges and the search's."""

from __future__ import annotations

import math
from fractions import Fraction

import pytest

from handsearch.design import layouts
from handsearch.design.space import loads
from handsearch.errors import SpecError
from handsearch.model.handfile import load_hand

TWO_RR = """
name: rr
fingers: 2
palm: {bases: {pattern: opposed, radius: 30}}
finger:
  topologies: [RR, PRR]
  axes: [tangential, parallel]
  length: 40
  contact: {radius: 15, height: 60}
  limits:
    R: [-90, 45]
    P: [-10, 10]
    topologies: {PRR: [[-5, 5], null, [-30, 30]]}
primitives: [twist, lift]
"""


# ------------------------------------------------------------------ joint limits
def test_limits_per_kind_and_per_topology():
    fo = loads(TWO_RR, "rr.yaml").finger_options[0]
    rr = fo.joint_limits("RR")
    assert rr == ((math.radians(-90), math.radians(45)),) * 2
    prr = fo.joint_limits("PRR")
    assert prr[0] == (Fraction(-5), Fraction(5)) and prr[1] is None
    assert prr[2] == pytest.approx((math.radians(-30), math.radians(30)))


def test_no_limits_means_unlimited():
    fo = loads(TWO_RR.replace("  limits:\n    R: [-90, 45]\n    P: [-10, 10]\n"
                              "    topologies: {PRR: [[-5, 5], null, [-30, 30]]}\n", ""), "rr.yaml").finger_options[0]
    assert fo.limits == () and fo.joint_limits("RR") is None


def test_topology_override_by_kind_keeps_other_defaults():
    text = TWO_RR.replace("topologies: {PRR: [[-5, 5], null, [-30, 30]]}", "topologies: {PRR: {P: [-2, 3]}}")
    prr = loads(text, "rr.yaml").finger_options[0].joint_limits("PRR")
    assert prr[0] == (Fraction(-2), Fraction(3))
    assert prr[1] == prr[2] == (math.radians(-90), math.radians(45))


def test_u_joint_limits_per_rotation():
    text = TWO_RR.replace("[RR, PRR]", "[UR]").replace(
        "    P: [-10, 10]\n    topologies: {PRR: [[-5, 5], null, [-30, 30]]}\n", "    U: [[-60, 60], [-30, 30]]\n")
    lim = loads(text, "u.yaml").finger_options[0].joint_limits("UR")
    assert lim[0][0] == pytest.approx((math.radians(-60), math.radians(60)))
    assert lim[0][1] == pytest.approx((math.radians(-30), math.radians(30)))
    assert lim[1] == (math.radians(-90), math.radians(45))


@pytest.mark.parametrize("limits, key, rule", [
    ("{R: [10, 90]}", "finger.limits.R", "lower <= 0 <= upper"),
    ("{R: [-400, 90]}", "finger.limits.R", "within +-360 degrees"),
    ("{R: 90}", "finger.limits.R", "must be [lower, upper] in degrees"),
    ("{Q: [-1, 1]}", "finger.limits.Q", "unknown key"),
    ("{U: [-1, 1]}", "finger.limits.U", "one pair per rotation"),
    ("{topologies: {RRR: {R: [-1, 1]}}}", "finger.limits.topologies.RRR", "must be one of the finger's topologies"),
    ("{topologies: {RR: [[-1, 1]]}}", "finger.limits.topologies.RR", "one entry per joint of RR (2)"),
    ("[-90, 90]", "finger.limits", "must map joint kinds"),
])
def test_bad_limits_name_the_key(limits, key, rule):
    text = TWO_RR.split("  limits:")[0].replace("[RR, PRR]", "[RR]") + f"  limits: {limits}\nprimitives: [twist]\n"
    with pytest.raises(SpecError) as e:
        loads(text, "bad.yaml")
    assert str(e.value).startswith(f"bad.yaml: {key}: ") and rule in str(e.value)


def test_generated_hands_carry_the_limits():
    sp = loads(TWO_RR, "rr.yaml")
    cat = layouts.catalog(sp)
    by_top = {}
    for i, d in enumerate(cat.designs):
        by_top.setdefault(d.topology, i)
    hand = layouts.build_hand(cat, [by_top["PRR"], by_top["RR"] if cat.base_start[1] <= by_top["RR"] else
                                    next(i for i, d in enumerate(cat.designs) if d.base == 1)])
    f1 = hand.fingers[0]
    assert [j.type.value for j in f1.joints] == ["P", "R", "R"]
    assert f1.joints[0].limits == (-5, 5) and f1.joints[1].limits is None
    assert f1.joints[2].limits == pytest.approx((math.radians(-30), math.radians(30)))
    assert all(j.limits is not None for j in hand.fingers[1].joints)


def test_ranked_hand_files_write_the_limits(tmp_path):
    from handsearch.cli import main

    space = tmp_path / "rr.yaml"
    text = TWO_RR.replace("[RR, PRR]", "[RR]").replace("    topologies: {PRR: [[-5, 5], null, [-30, 30]]}\n", "")
    space.write_text(text, encoding="utf-8")
    assert main(["enumerate", str(space), "--out", str(tmp_path / "out"), "--no-progress", "--top", "2"]) == 0
    hand = load_hand(tmp_path / "out" / "hands" / "rank-0001.yaml")
    got = [j.limits for f in hand.fingers for j in f.joints]
    assert got and all(lim == pytest.approx((math.radians(-90), math.radians(45))) for lim in got)
