"""Design spaces and ranges (issue 21): joint limits in space files, primitives with a
required range, range columns in the tables, the judge's ranges and the search's."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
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
    R: [-90, 90]
    P: [-10, 10]
    topologies: {PRR: [[-5, 5], null, [-30, 30]]}
primitives: [twist, lift]
"""


# ------------------------------------------------------------------ joint limits
def test_limits_per_kind_and_per_topology():
    fo = loads(TWO_RR, "rr.yaml").finger_options[0]
    rr = fo.joint_limits("RR")
    assert rr == ((math.radians(-90), math.radians(90)),) * 2
    prr = fo.joint_limits("PRR")
    assert prr[0] == (Fraction(-5), Fraction(5)) and prr[1] is None
    assert prr[2] == pytest.approx((math.radians(-30), math.radians(30)))


def test_no_limits_means_unlimited():
    fo = loads(TWO_RR.replace("  limits:\n    R: [-90, 90]\n    P: [-10, 10]\n"
                              "    topologies: {PRR: [[-5, 5], null, [-30, 30]]}\n", ""), "rr.yaml").finger_options[0]
    assert fo.limits == () and fo.joint_limits("RR") is None


def test_topology_override_by_kind_keeps_other_defaults():
    text = TWO_RR.replace("topologies: {PRR: [[-5, 5], null, [-30, 30]]}", "topologies: {PRR: {P: [-3, 3]}}")
    prr = loads(text, "rr.yaml").finger_options[0].joint_limits("PRR")
    assert prr[0] == (Fraction(-3), Fraction(3))
    assert prr[1] == prr[2] == (math.radians(-90), math.radians(90))


def test_u_joint_limits_per_rotation():
    text = TWO_RR.replace("[RR, PRR]", "[UR]").replace(
        "    P: [-10, 10]\n    topologies: {PRR: [[-5, 5], null, [-30, 30]]}\n", "    U: [[-60, 60], [-30, 30]]\n")
    lim = loads(text, "u.yaml").finger_options[0].joint_limits("UR")
    assert lim[0][0] == pytest.approx((math.radians(-60), math.radians(60)))
    assert lim[0][1] == pytest.approx((math.radians(-30), math.radians(30)))
    assert lim[1] == (math.radians(-90), math.radians(90))


@pytest.mark.parametrize("limits, key, rule", [
    ("{R: [10, 90]}", "finger.limits.R", "lower <= 0 <= upper"),
    ("{R: [-90, 45]}", "finger.limits.R", "must be symmetric, [-a, a]"),
    ("{R: [-400, 400]}", "finger.limits.R", "within +-360 degrees"),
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
    assert got and all(lim == pytest.approx((math.radians(-90), math.radians(90))) for lim in got)


# ------------------------------------------------------------ primitives with a range
PLANAR = """
name: planar
fingers:
  - {base: [-30, 0, 0], topologies: [RR], axes: [y], length: 40, contact: {radius: 15, height: 60}}
  - {base: [30, 0, 0], topologies: [RR], axes: [y], length: 40, contact: {radius: 15, height: 60}}
object: {reference: [0, 0, 60]}
actuation: all
primitives: [{lift: {min_range: 1}}, slide_x, twist, writing]
rank_by: [-range_lift, -range_slide_x, -range_twist, -primitives_met]
top: 1
"""

#: the planar hand's closed-form lift reach: each fingertip stays at x = ±15 and reaches at
#: most 40 + 25 = 65 from its base at x = ±30, so 60 + t₊ = √(65² − 15²)
LIFT_REACH = math.sqrt(65**2 - 15**2) - 60


def test_primitive_requirements_parse():
    sp = loads(PLANAR, "planar.yaml")
    assert sp.primitives[0].min_range == 1.0 and sp.primitives[1].min_range is None
    assert [str(k) for k in sp.rank_by] == ["-range_lift", "-range_slide_x", "-range_twist", "-primitives_met"]
    one, multi = sp.range_needs()
    assert one == ("lift", "slide_x", "twist") and multi == ()
    only_lift = loads(PLANAR.replace("-range_slide_x, -range_twist, ", ""), "p.yaml")
    assert only_lift.range_needs() == (("lift",), ())  # slide_x and twist are not asked for: not computed
    assert only_lift.range_columns() == ("range_lift", "range_lift_minus", "range_lift_plus")
    assert "range_twist_minus" in sp.range_columns() and "workspace_writing" not in sp.range_columns()
    cons = loads(PLANAR + "constraints: {min_range_twist: 30, max_range_lift_minus: -2}\n", "p.yaml").constraints
    assert [(b.name, b.column, b.sign, b.bound) for b in cons.bounds()] == [
        ("max_range_lift_minus", "range_lift_minus", 1, -2.0), ("min_range_twist", "range_twist", -1, 30.0)]
    ws = loads(PLANAR.replace("writing]", "{writing: {min_workspace: 50}}]"), "p.yaml")
    assert ws.range_needs()[1] == ("writing",) and "workspace_writing" in ws.range_columns()


def test_a_space_asking_no_range_has_no_range_columns():
    sp = loads(PLANAR.replace("{lift: {min_range: 1}}", "lift").replace("-range_lift, -range_slide_x, -range_twist, ",
                                                                         ""), "p.yaml")
    assert sp.range_needs() == ((), ()) and sp.range_columns() == ()


@pytest.mark.parametrize("edit, key, rule", [
    (("{lift: {min_range: 1}}", "{writing: {min_range: 1}}"), "primitives[0].writing.min_range",
     "writing is a multi-dimensional primitive: give min_workspace"),
    (("{lift: {min_range: 1}}", "{lift: {min_workspace: 1}}"), "primitives[0].lift.min_workspace",
     "lift is a one-parameter primitive: give min_range"),
    (("{lift: {min_range: 1}}", "{lift: {min_range: -1}}"), "primitives[0].lift.min_range", "must be > 0"),
    (("{lift: {min_range: 1}}", "{lifts: {min_range: 1}}"), "primitives[0].lifts", "unknown primitive 'lifts'"),
    (("{lift: {min_range: 1}}", "{name: up, motion: 'T(z)', min_range: 3}"), "primitives[0].min_range",
     "needs a library primitive"),
    (("[-range_lift,", "[-range_writing,"), "rank_by[0]", "must be a column of"),
    (("[-range_lift,", "[-range_roll,"), "rank_by[0]", "must be a column of"),
])
def test_bad_range_requirements_name_the_key(edit, key, rule):
    with pytest.raises(SpecError) as e:
        loads(PLANAR.replace(*edit), "bad.yaml")
    assert str(e.value).startswith(f"bad.yaml: {key}: ") and rule in str(e.value)


def test_unknown_range_constraint_is_refused():
    with pytest.raises(SpecError, match="constraints.min_range_roll"):
        loads(PLANAR + "constraints: {min_range_roll: 3}\n", "bad.yaml")


# ------------------------------------------------------------------ the judge's ranges
def _judged(text: str, seed: int = 0) -> tuple[dict, object]:
    import pandas as pd

    from handsearch.design import ranking
    from handsearch.design.judge import judge_scores
    from handsearch.design.screen import screen

    sp = loads(text, "planar.yaml")
    cat = layouts.catalog(sp)
    L = np.array([[0, 1]], dtype=np.int64)
    row = ranking.screen_table(cat, L, screen(cat, L)).iloc[0]
    assert row["range_lift_minus"] <= 0 <= row["range_lift_plus"]  # the screen's estimate (the judge replaces it)
    vals, _ = judge_scores(cat, pd.Series(row), seed=seed)
    vals["screen_row"] = row
    return vals, layouts.build_hand(cat, [0, 1], actuated=tuple(str(row["actuated"]).split()))


def test_judge_gives_the_closed_form_lift_reach_with_its_witness():
    vals, _ = _judged(PLANAR)
    assert vals["range_lift_plus"] == pytest.approx(LIFT_REACH, abs=1e-4 * 75)
    # the screen's batched estimate finds the same closed form (from below, to its tolerance)
    assert vals["screen_row"]["range_lift_plus"] == pytest.approx(LIFT_REACH, abs=2e-4 * 75)
    res = vals["range_results"]["lift"]
    assert res["ends"]["plus"]["reason"] == "reach" and set(res["witness"]["plus"]) == {"A1", "B1", "A2", "B2"}
    assert vals["range_lift"] == pytest.approx(vals["range_lift_plus"] - vals["range_lift_minus"])
    assert vals["p_lift"] and "lift" in vals["primitives"].split(";")


def test_a_binding_limit_ends_the_range_and_is_named():
    vals, hand = _judged(PLANAR.replace("  - {base: [30", "  - {base: [30").replace(
        "contact: {radius: 15, height: 60}}\n  - ", "contact: {radius: 15, height: 60}, limits: {R: [-10, 10]}}\n  - "))
    plus = vals["range_results"]["lift"]["ends"]["plus"]
    assert plus["reason"] == "limit" and plus["joint"] in ("A1", "B1") and plus["bound"] in ("lower", "upper")
    assert 0 < vals["range_lift_plus"] < LIFT_REACH - 0.1
    w = vals["range_results"]["lift"]["witness"]["plus"]
    assert abs(abs(w[plus["joint"]]) - 10) < 0.2 and all(abs(w[j]) <= 10 + 1e-6 for j in ("A1", "B1"))
    assert hand.fingers[0].joints[0].limits == pytest.approx((math.radians(-10), math.radians(10)))


def test_a_required_range_not_reached_takes_the_primitive_away():
    vals, _ = _judged(PLANAR.replace("min_range: 1", "min_range: 500") +
                      "constraints: {required_primitives: [lift]}\n")
    assert vals["range_lift"] < 500 and not vals["p_lift"] and "lift" not in vals["primitives"].split(";")
    assert vals["required_missing"] == "lift"
    lift = next(r for r in vals["primitive_results"] if r["name"] == "lift")
    assert lift["met"] is False and lift["range_short"] is True


def test_judge_ranges_are_the_engines():
    from handsearch.engine.ranges import primitive_ranges

    vals, hand = _judged(PLANAR)
    got = primitive_ranges(hand, ["slide_x"], workspace=False)["slide_x"].generators[0]
    assert vals["range_slide_x_minus"] == pytest.approx(got.minus, rel=1e-5, abs=1e-9)
    assert vals["range_slide_x_plus"] == pytest.approx(got.plus, rel=1e-5, abs=1e-9)
    assert vals["range_twist"] == 0.0  # the planar hand cannot twist: not met, range 0


# ------------------------------------------------------- search trials and enumeration
def test_search_trials_carry_the_ranges_and_the_judge_confirms_them(tmp_path):
    from handsearch.design.search import search
    from handsearch.design.search._study import fixed_layout, params_by_key
    from handsearch.design.search.params import layout_catalog, search_plan
    from handsearch.design.space import load_space
    from handsearch.engine.ranges import primitive_ranges

    res = search("search_spaces/two_finger_continuous.yaml", trials=8, seed=3, out=tmp_path, top=2, report=False)
    df = res.table
    cols = ["range_lift", "range_lift_minus", "range_lift_plus", "range_slide_x"]
    assert "range_twist" not in df.columns  # twist is not asked a range of: not computed
    assert df[cols].notna().all().all()  # every trial has its ranges: the objectives are real numbers
    assert (df["range_lift_minus"] <= 0).all() and (df["range_lift_plus"] >= 0).all()
    # each trial was told its row's ranges: the screen's estimate; the judge replaced them on the
    # rows it judged by the engine's, which the estimate equals to its tolerance (mm)
    by_key = {r["key"]: r for r in df.to_dict("records")}
    told = [t for t in res.study.trials if t.values is not None]
    assert len(told) == 8
    for t in told:
        row = by_key[t.user_attrs["key"]]
        judged = row["stage"] in ("verified", "full")
        assert t.values == pytest.approx([-row["range_lift"], -row["range_slide_x"]], abs=0.05 if judged else 1e-12)
    top = df.iloc[0]
    assert top["stage"] in ("verified", "full")
    sp = load_space("search_spaces/two_finger_continuous.yaml", search=True)
    lay = fixed_layout(search_plan(sp), params_by_key(res.study.get_trials(deepcopy=False))[top["key"]])
    hand = layouts.build_hand(layout_catalog(sp, lay.designs), list(range(len(lay.designs))),
                              actuated=tuple(str(top["actuated"]).split()))
    assert all(j.limits is not None for f in hand.fingers for j in f.joints)
    lift = primitive_ranges(hand, ["lift"], workspace=False)["lift"].generators[0]
    assert top["range_lift_plus"] == pytest.approx(lift.plus, rel=1e-5, abs=1e-9)
    assert top["range_lift_minus"] == pytest.approx(lift.minus, rel=1e-5, abs=1e-9)


def test_enumerate_ranks_by_range_and_marks_the_estimates(tmp_path):
    from handsearch.cli import main

    space = tmp_path / "rr.yaml"
    space.write_text(TWO_RR.replace("[RR, PRR]", "[RR]").replace(
        "    topologies: {PRR: [[-5, 5], null, [-30, 30]]}\n", "").replace(
        "primitives: [twist, lift]", "primitives: [twist, lift]\nrank_by: [-range_lift, -primitives_met]"),
        encoding="utf-8")
    out = tmp_path / "out"
    assert main(["enumerate", str(space), "--out", str(out), "--no-progress", "--top", "3"]) == 0
    import pandas as pd

    df = pd.read_csv(out / "ranked.csv")
    judged = df["stage"].isin(["verified", "full"])
    assert judged.head(3).all() and df.loc[judged, "range_lift"].notna().all()
    assert df.loc[~judged, "range_lift"].notna().all()  # the screen's estimate, shown as one (≈)
    top = df.loc[judged, "range_lift"].tolist()
    assert top == sorted(top, reverse=True)
    md = (out / "ranked.md").read_text(encoding="utf-8")
    assert "lift range" in md and ("≈" in md or judged.all())


def test_a_symmetry_that_turns_a_ranked_range_end_is_not_used():
    """Ranked by the upper end of twist, a palm mirror (which turns twist's sense and so swaps
    its ends) no longer merges layouts; ranked by the extent, it does."""
    base = TWO_RR.replace("[RR, PRR]", "[RR]").replace("    topologies: {PRR: [[-5, 5], null, [-30, 30]]}\n", "")
    by_extent = layouts.catalog(loads(base + "rank_by: [-range_twist]\n", "a.yaml"))
    by_end = layouts.catalog(loads(base + "rank_by: [-range_twist_plus]\n", "b.yaml"))
    lift_end = layouts.catalog(loads(base + "rank_by: [-range_lift_plus]\n", "c.yaml"))
    mirrors = {s.name for s in by_extent.symmetries if np.linalg.det(s.matrix) < 0}
    assert mirrors and not {s.name for s in by_end.symmetries} & mirrors
    assert {s.name for s in lift_end.symmetries} == {s.name for s in by_extent.symmetries}  # lift keeps its sense


def test_u_joint_limits_round_trip_through_the_hand_file():
    import yaml

    from handsearch.model.handfile import hand_to_dict
    from handsearch.model.handfile import loads as load_hand_text

    text = TWO_RR.replace("[RR, PRR]", "[UR]").replace("[tangential, parallel]", "[tangential, radial]").replace(
        "    P: [-10, 10]\n    topologies: {PRR: [[-5, 5], null, [-30, 30]]}\n", "    U: [[-60, 60], [-30, 30]]\n")
    cat = layouts.catalog(loads(text, "u.yaml"))
    first = {d.base: i for i, d in reversed(list(enumerate(cat.designs)))}
    hand = layouts.build_hand(cat, [first[0], first[1]])
    back = load_hand_text(yaml.safe_dump(hand_to_dict(hand)), "u-hand.yaml")
    u = back.fingers[0].joints[0]
    assert u.type.value == "U" and u.limits[1] == pytest.approx((math.radians(-30), math.radians(30)))


def test_a_failed_trial_gets_the_worse_end_of_every_range_order():
    from handsearch.design.search._evaluate import _failed_ranges

    sp = loads(PLANAR + "objectives: [-range_slide_x]\nconstraints: {max_range_twist: 10}\n", "p.yaml")
    got = _failed_ranges(sp)
    assert got["range_lift"] == -1.0 and got["range_slide_x"] == -1.0  # maximised: lowest
    assert got["range_twist"] == 999.0  # an upper bound: broken
    assert got["range_lift_minus"] == 0.0  # the space says nothing about it
