"""The ranges of primitives within the joint limits (handsearch.engine.ranges): closed forms,
limits that bind, witnesses checked by Pinocchio, symmetry and stability."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from handsearch.core import screws
from handsearch.engine import numeric
from handsearch.engine.ranges import ANGLE_TOL, LENGTH_TOL, basic_generators, primitive_ranges, range_of, to_json
from handsearch.engine.repose import repose
from handsearch.model.handfile import load_hand, loads

ROOT = Path(__file__).resolve().parents[2]
HANDS = ROOT / "search_spaces" / "hands"

# 2F-2RR's finger: A at (∓30, 0, 0), B 40 above it, the contact C at (∓15, 0, 60): links 40 and 25
L1, L2 = 40.0, 25.0

PLANAR = """
name: planar
units: mm
object: {reference: [0, 0, 60]}
fingers:
  - name: f1
    joints:
      - {name: A1, type: R, axis: y, point: [-30, 0, 0]%(a1)s}
      - {name: B1, type: R, axis: y, point: [-30, 0, 40]%(b1)s}
    contact: {name: C1, type: point, point: [-15, 0, 60]}
  - name: f2
    joints:
      - {name: A2, type: R, axis: y, point: [30, 0, 0]%(a2)s}
      - {name: B2, type: R, axis: y, point: [30, 0, 40]%(b2)s}
    contact: {name: C2, type: point, point: [15, 0, 60]}
"""


def planar(**limits) -> object:
    """The planar two-finger RR hand, with ``limits`` (radians) on named joints."""
    fill = {k: "" for k in ("a1", "b1", "a2", "b2")}
    for k, (lo, hi) in limits.items():
        fill[k.lower()] = f", limits: [{lo!r}, {hi!r}]"
    return loads(PLANAR % fill, "planar.yaml")


def tol_of(r) -> float:
    """The stated accuracy of an end, in the range's unit (twice the bisection's, for rounding)."""
    return 2 * (math.degrees(ANGLE_TOL) if r.unit == "deg" else LENGTH_TOL * 75.0)


def elbow(d: float) -> float:
    """Bend of a two-link finger whose base-to-tip distance is ``d`` (0 when straight)."""
    return math.acos((d * d - L1 * L1 - L2 * L2) / (2 * L1 * L2))


# --------------------------------------------------------------------------- closed forms
def test_planar_lift_and_slide_reach_the_closed_form():
    """Without limits: lift ends where the fingers are straight (|AC| = 65), or folded
    (|AC| = 15, a singular crossing at the palm); a slide where one finger is straight."""
    rs = primitive_ranges(planar(), ["lift", "slide_x"], workspace=False)
    lift, slide = rs["lift"].generators[0], rs["slide_x"].generators[0]
    assert lift.plus == pytest.approx(math.sqrt(65**2 - 15**2) - 60, abs=tol_of(lift))
    assert lift.ends["plus"].reason == "reach"
    assert lift.minus == pytest.approx(-60.0, abs=tol_of(lift))  # the contact height where |AC| = 15
    assert lift.ends["minus"].reason == "singular"
    # slide: C1 = (-15 + s, 0, 60) reaches |A1 C1| = 65 at s = 10, C2 symmetrically at s = -10
    assert slide.plus == pytest.approx(10.0, abs=tol_of(slide))
    assert slide.minus == pytest.approx(-10.0, abs=tol_of(slide))
    assert slide.ends["plus"].reason == slide.ends["minus"].reason == "reach"


def test_planar_lift_bounded_by_a_distal_limit_matches_the_closed_form():
    """B1 may unbend by 0.3 rad only: lift stops where the elbow bend is β₀ − 0.3."""
    d0 = math.hypot(15, 60)
    beta = elbow(d0) - 0.3
    d = math.sqrt(L1 * L1 + L2 * L2 + 2 * L1 * L2 * math.cos(beta))
    want = math.sqrt(d * d - 15**2) - 60
    r = primitive_ranges(planar(b1=(-0.3, 0.3), b2=(-0.5, 0.5)), ["lift"], workspace=False)["lift"]
    g = r.generators[0]
    assert g.plus == pytest.approx(want, abs=tol_of(g))
    end = g.ends["plus"]
    assert (end.reason, end.joint) == ("limit", "B1")
    # the end is located to 0.01 % of L in the lift; the joint there is within 0.25° of its bound
    assert abs(g.witness["plus"]["B1"]) == pytest.approx(math.degrees(0.3), abs=0.25)
    assert end.bound == ("upper" if g.witness["plus"]["B1"] > 0 else "lower")
    # without the binding limit the same hand reaches the straight finger
    free = primitive_ranges(planar(b1=(-1, 1), b2=(-1, 1)), ["lift"], workspace=False)["lift"].generators[0]
    assert free.plus == pytest.approx(math.sqrt(65**2 - 15**2) - 60, abs=tol_of(free))


def test_planar_slide_bounded_by_a_proximal_limit_matches_the_closed_form():
    """The slide turns A1 by the change of the direction of A1 C1 plus the change of the
    first link's angle inside the triangle A1 B1 C1; a limit of 0.05 rad on A1 binds first."""
    def a1_angle(s: float) -> float:
        dx, dz = 15 + s, 60.0
        d = math.hypot(dx, dz)
        inner = math.acos((L1 * L1 + d * d - L2 * L2) / (2 * L1 * d))  # between A1 C1 and the first link
        return math.atan2(dx, dz) - inner  # the first link's angle from z, about y

    lim = 0.05
    hand = planar(a1=(-lim, lim))
    g = primitive_ranges(hand, ["slide_x"], workspace=False)["slide_x"].generators[0]
    for key in ("minus", "plus"):
        end = g.ends[key]
        if end.reason != "limit":
            continue
        s = g.minus if key == "minus" else g.plus
        assert end.joint == "A1"
        assert abs(a1_angle(s) - a1_angle(0.0)) == pytest.approx(lim, abs=2 * ANGLE_TOL)
    assert {e.joint for e in g.ends.values()} == {"A1"}  # both senses stop at A1's limit


# ------------------------------------------------------------------ a limit on a chosen joint
@pytest.mark.parametrize(("path", "primitive"), [
    ("2F-2RR.yaml", "slide_x"), ("2F-2RR.yaml", "pitch"), ("3F-3RR.yaml", "roll"),
])
def test_a_limit_on_the_joint_that_moves_most_bounds_the_range(path, primitive):
    """Limit the joint that turns most on the way to the free end to half its travel there:
    the range ends at that joint's bound, on that side, with the witness at the bound."""
    hand = load_hand(HANDS / path)
    free = primitive_ranges(hand, [primitive], workspace=False)[primitive].generators[0]
    key = "plus" if free.plus >= -free.minus else "minus"
    joint, value = max(free.witness[key].items(), key=lambda kv: abs(kv[1]))
    half = math.radians(abs(value)) / 2
    limited = dataclasses.replace(hand, fingers=tuple(
        dataclasses.replace(f, joints=tuple(
            dataclasses.replace(j, limits=(-half, half)) if j.name == joint else j for j in f.joints))
        for f in hand.fingers))
    g = primitive_ranges(limited, [primitive], workspace=False)[primitive].generators[0]
    end = g.ends[key]
    assert (end.reason, end.joint) == ("limit", joint)
    assert end.bound == ("upper" if value > 0 else "lower")
    assert abs(g.witness[key][joint]) == pytest.approx(math.degrees(half), abs=0.25)
    assert abs(getattr(g, key)) < abs(getattr(free, key))


# -------------------------------------------------------------------------- a prismatic hand
PRISMATIC = """
name: slides
units: mm
object: {reference: [0, 0, 50]}
fingers:
  - name: f1
    joints: [{name: P1, type: P, axis: z, limits: [-5, 8]}]
    contact: {name: C1, type: point, point: [-20, 0, 50]}
  - name: f2
    joints: [{name: P2, type: P, axis: z, limits: [-7, 12]}]
    contact: {name: C2, type: point, point: [20, 0, 50]}
"""


def test_a_prismatic_hand_lifts_by_its_travel():
    r = primitive_ranges(loads(PRISMATIC, "slides.yaml"), ["lift"], workspace=False)["lift"]
    g = r.generators[0]
    assert r.met and g.unit == "mm"
    assert g.plus == pytest.approx(8.0, abs=tol_of(g))
    assert g.minus == pytest.approx(-5.0, abs=tol_of(g))
    assert (g.ends["plus"].reason, g.ends["plus"].joint, g.ends["plus"].bound) == ("limit", "P1", "upper")
    assert (g.ends["minus"].reason, g.ends["minus"].joint, g.ends["minus"].bound) == ("limit", "P1", "lower")
    assert g.witness["plus"]["P2"] == pytest.approx(g.plus, abs=1e-6)  # both slide with the object


def test_a_primitive_the_hand_cannot_do_has_range_zero_with_its_reason():
    r = primitive_ranges(load_hand(HANDS / "2F-2RR.yaml"), ["twist"])["twist"]
    assert not r.met
    g = r.generators[0]
    assert (g.minus, g.plus) == (0.0, 0.0)
    assert g.ends["plus"].reason in ("reach", "uncontrollable")


def test_uncontrollable_primitive_is_zero_and_says_so():
    """The gripper-like prismatic hand leaves the rotation about c1c2 (the x axis through
    both contacts, O on it) to no motor: roll is possible but not controlled."""
    g = primitive_ranges(loads(PRISMATIC, "slides.yaml"), ["roll"])["roll"].generators[0]
    assert (g.minus, g.plus) == (0.0, 0.0)
    assert g.ends["plus"].reason == g.ends["minus"].reason == "uncontrollable"


def test_range_of_caps_and_normalises():
    hand = planar()
    r = range_of(hand, [0, 0, 0, 0, 0, 3.0], cap=5.0, label="T(z)")
    assert r.minus == pytest.approx(-5.0) and r.ends["minus"].reason == "cap"
    rot = range_of(hand, basic_generators(hand)["R(O, y)"] * 2, cap=2.0)
    assert rot.unit == "deg" and rot.plus == pytest.approx(2.0) and rot.ends["plus"].reason == "cap"


def test_to_json_has_the_issue_shape():
    rs = primitive_ranges(load_hand(HANDS / "2F-2RR.yaml"), ["lift", "writing"])
    d = to_json(rs)["ranges"]
    lift = d["lift"]
    assert set(lift) >= {"unit", "minus", "plus", "ends", "witness"}
    assert set(lift["ends"]["plus"]) == {"reason", "joint", "bound"}
    assert set(lift["witness"]) == {"minus", "plus"} and set(lift["witness"]["plus"]) == {"A1", "B1", "A2", "B2"}
    w = d["writing"]
    assert [g["generator"] for g in w["generators"]] == ["T(x)", "T(y)", "R(O, z)"]
    assert set(w["workspace"]) == {"value", "unit", "grid"} and w["workspace"]["unit"] == "mm^2*deg"


# --------------------------------------------------------------------------------- witnesses
def _witness_residual(hand, g, key: str, xi: np.ndarray) -> tuple[float, np.ndarray]:
    """Pinocchio's check of one end: the largest contact mismatch with the object at
    ``exp(t·ξ)`` and the joints at the witness (palm units)."""
    from handsearch.engine.pinocchio_bridge import build_pinocchio, configuration, constraint_residual
    from handsearch.model.spec import ContactType

    # a soft contact keeps its points together as a point contact does: check it as one
    points = dataclasses.replace(hand, fingers=tuple(
        dataclasses.replace(f, contact=dataclasses.replace(f.contact, type=ContactType.POINT))
        if f.contact.type is ContactType.SOFT else f for f in hand.fingers))
    ph = build_pinocchio(points)
    t = g.minus if key == "minus" else g.plus
    rot = g.unit == "deg"
    unit = xi / np.linalg.norm(xi[:3] if rot else xi[3:])
    G = screws.exp6(unit * (math.radians(t) if rot else t))
    turns = {c: m.move.value != "T" for j in hand.joints for c, m in zip(j.coordinates, j.kind.motions)}
    values = {c: (math.radians(v) if turns[c] else v) for c, v in g.witness[key].items()}
    return constraint_residual(ph, configuration(ph, values, G)), G


def _limits_hold(hand, witness: dict) -> bool:
    for j in hand.joints:
        for c, m, lim in zip(j.coordinates, j.kind.motions, j.coordinate_limits()):
            if lim is None or c not in witness:
                continue
            v = witness[c] if m.move.value == "T" else math.radians(witness[c])
            if not float(lim[0]) - 1e-9 <= v <= float(lim[1]) + 1e-9:
                return False
    return True


def _generated_hands(n: int = 4, space: str = "two_finger") -> list:
    from handsearch.design.layouts import build_hand, catalog, sample_layouts
    from handsearch.design.space import load_space

    cat = catalog(load_space(ROOT / "search_spaces" / f"{space}.yaml"))
    rows = [r for block in sample_layouts(cat, n, seed=3).values() for r in block]
    return [build_hand(cat, r) for r in rows[:n]]


def _check_witnesses(hand, names=None):
    rs = primitive_ranges(hand, names, workspace=False)
    gens = basic_generators(hand)
    checked = 0
    for p in rs.values():
        for g in p.generators:
            for key in ("minus", "plus"):
                res, _ = _witness_residual(hand, g, key, gens[g.generator])
                assert res < 1e-6 * hand.length_scale(), (hand.name, p.name, g.generator, key, res)
                assert _limits_hold(hand, g.witness[key]), (hand.name, p.name, g.generator, key)
                checked += 1
    return checked


@pytest.mark.parametrize("path", ["2F-2RR.yaml", "3F-3RR.yaml", "3F-2UR1RR.yaml"])
def test_witnesses_hold_in_pinocchio_library_hands(path):
    assert _check_witnesses(load_hand(HANDS / path)) >= 4


@pytest.mark.parametrize("path", sorted(p.name for p in (HANDS / "real").glob("*.yaml")))
def test_witnesses_hold_in_pinocchio_real_hands(path):
    hand = load_hand(HANDS / "real" / path)
    _check_witnesses(hand, ["lift", "slide_x", "slide_y", "twist", "roll", "pitch"])


def _check_moving_witnesses(hand, names) -> int:
    """:func:`_check_witnesses` on the primitives that move the object; how many ends."""
    moving = [n for n, p in primitive_ranges(hand, names, workspace=False).items() if p.generators[0].extent > 0]
    return _check_witnesses(hand, moving) if moving else 0


@pytest.mark.parametrize("space", ["two_finger", "three_finger"])
def test_witnesses_hold_in_pinocchio_generated_layouts(space):
    """Generated layouts that can do some one-parameter library primitive: every end of it."""
    names = ["lift", "slide_x", "slide_y", "twist", "roll", "pitch"]
    checked = []
    for hand in _generated_hands(40, space):
        n = _check_moving_witnesses(hand, names)
        if n:
            checked.append(n)
        if len(checked) == 3:
            break
    assert len(checked) >= 2 and sum(checked) >= 6, checked


def test_a_witness_off_its_end_fails_the_check():
    """The check can fail: the witness of one end with the object at the other end."""
    hand = load_hand(HANDS / "2F-2RR.yaml")
    g = primitive_ranges(hand, ["slide_x"], workspace=False)["slide_x"].generators[0]
    wrong = dataclasses.replace(g, witness={"plus": g.witness["minus"], "minus": g.witness["plus"]})
    res, _ = _witness_residual(hand, wrong, "plus", basic_generators(hand)["T(x)"])
    assert res > 1.0


# ---------------------------------------------------------------------- symmetry, stability
def _mirrored(hand):
    """The hand mirrored in the palm's yz plane (x → −x): axes as vectors, so every joint
    value changes sign and its limits swap."""
    def m(v):
        return None if v is None else (-v[0], v[1], v[2])

    def joint(j):
        lim = j.limits
        if lim is not None:
            lim = (-lim[1], -lim[0]) if j.kind.motions[0].move.value == "R" else lim
        return dataclasses.replace(j, axes=tuple(m(a) for a in j.axes), point=m(j.point), limits=lim)

    fingers = tuple(dataclasses.replace(f, joints=tuple(joint(j) for j in f.joints),
                                        contact=dataclasses.replace(f.contact, point=m(f.contact.point),
                                                                    normal=m(f.contact.normal)))
                    for f in hand.fingers)
    return dataclasses.replace(hand, fingers=fingers, reference=m(hand.reference), name=hand.name + "-mirror")


def test_a_mirrored_hand_gives_mirrored_ranges():
    """x → −x maps slide_x, pitch and twist to their opposites, lift and roll to themselves."""
    text = (PLANAR % {"a1": ", limits: [-0.2, 0.4]", "b1": "", "a2": "", "b2": ", limits: [-0.1, 0.3]"})
    hand = loads(text.replace("[30, 0, 40]", "[31, 0, 42]").replace("[15, 0, 60]", "[14, 0, 61]"), "asym.yaml")
    names = ["lift", "slide_x", "pitch"]
    a = primitive_ranges(hand, names, workspace=False)
    b = primitive_ranges(_mirrored(hand), names, workspace=False)
    for n in names:
        ga, gb = a[n].generators[0], b[n].generators[0]
        flip = n != "lift"
        want = (-ga.plus, -ga.minus) if flip else (ga.minus, ga.plus)
        assert (gb.minus, gb.plus) == pytest.approx(want, abs=tol_of(ga)), n
        ea = (ga.ends["plus"], ga.ends["minus"]) if flip else (ga.ends["minus"], ga.ends["plus"])
        assert [e.reason for e in ea] == [gb.ends["minus"].reason, gb.ends["plus"].reason], n
        assert [e.joint for e in ea] == [gb.ends["minus"].joint, gb.ends["plus"].joint], n


@pytest.mark.parametrize("path", ["2F-2RR.yaml", "3F-3RR.yaml"])
def test_moving_the_reference_by_1e_9_moves_no_range(path):
    hand = load_hand(HANDS / path)
    model = numeric.build(hand)
    ref = numeric.reference_config(model)
    K = numeric.tangent(model, ref)
    d = K @ np.random.default_rng(0).standard_normal(K.shape[1])
    cfg = numeric.project(model, numeric.advance(model, ref, 1e-9 * d / np.linalg.norm(d)))
    moved = repose(hand, cfg, model)
    names = ["lift", "slide_x", "pitch", "roll"]
    a = primitive_ranges(hand, names, workspace=False)
    b = primitive_ranges(moved, names, workspace=False)
    for n in names:
        for ga, gb in zip(a[n].generators, b[n].generators):
            assert gb.minus == pytest.approx(ga.minus, abs=tol_of(ga)), n
            assert gb.plus == pytest.approx(ga.plus, abs=tol_of(ga)), n
            assert [e.reason for e in ga.ends.values()] == [e.reason for e in gb.ends.values()], n


# ------------------------------------------------------------------------------- workspace
def test_writing_workspace_on_a_planar_gliding_hand():
    """The 2F-2RR hand glides in its xz plane: G(y) is its motion, not G(z); writing fails
    and has workspace 0; its plane's motions (slide_x, lift) are met."""
    rs = primitive_ranges(load_hand(HANDS / "2F-2RR.yaml"), ["writing"])
    w = rs["writing"]
    assert not w.met and w.workspace.value == 0.0
    assert w.workspace.grid["cells_per_axis"] == 9


CARTESIAN = """
name: cartesian
units: mm
object: {reference: [0, 0, 50]}
fingers:
%s
"""


def _cartesian(boxes) -> object:
    """Three PPP fingers: the object translates with every fingertip, so its translate
    workspace is the intersection of the fingers' travel boxes."""
    out = []
    for i, (box, base) in enumerate(zip(boxes, ([-20, 0, 50], [20, 0, 50], [0, 20, 50])), start=1):
        js = ", ".join(f"{{name: P{i}{a}, type: P, axis: {a}, limits: [{lo}, {hi}]}}"
                       for a, (lo, hi) in zip("xyz", box))
        out.append(f"  - name: f{i}\n    joints: [{js}]\n    contact: {{name: C{i}, type: point, point: {base}}}")
    return loads(CARTESIAN % "\n".join(out), "cartesian.yaml")


def test_translate_workspace_of_a_cartesian_hand_is_its_travel_box():
    boxes = [((-5, 5), (-3, 4), (-2, 6)), ((-4, 6), (-3, 5), (-3, 6)), ((-6, 5), (-2, 4), (-2, 7))]
    box = [(max(b[k][0] for b in boxes), min(b[k][1] for b in boxes)) for k in range(3)]  # (-4, 5), (-2, 4), (-2, 6)
    r = primitive_ranges(_cartesian(boxes), ["translate"])["translate"]
    assert r.met
    for g, (lo, hi) in zip(r.generators, box):
        assert (g.minus, g.plus) == pytest.approx((lo, hi), abs=tol_of(g)), g.generator
        assert {e.reason for e in g.ends.values()} == {"limit"}
    ws = r.workspace
    # every node of the box of the one-parameter ranges is reached: the measure is the box's
    assert ws.unit == "mm^3" and ws.grid["reached"] == ws.grid["cells_per_axis"] ** 3
    assert ws.value == pytest.approx(np.prod([g.extent for g in r.generators]))
    assert ws.value == pytest.approx(np.prod([hi - lo for lo, hi in box]), rel=1e-3)


def test_a_diamond_workspace_counts_only_the_nodes_reached():
    """One finger slides along (1, 1, 0) and (1, −1, 0) by ±4 mm: the object's translations
    in the palm plane fill the diamond |x| + |y| ≤ 4√2, half the box of the x and y ranges;
    the flood fill counts exactly the grid nodes inside it."""
    a = 4
    big = "limits: [-20, 20]"
    text = CARTESIAN % "\n".join([
        ("  - name: f1\n    joints: [{name: U1, type: P, axis: [1, 1, 0], limits: [-4, 4]}, "
        "{name: V1, type: P, axis: [1, -1, 0], limits: [-4, 4]}, {name: Z1, type: P, axis: z, limits: [-3, 5]}]\n"
        "    contact: {name: C1, type: point, point: [-20, 0, 50]}"),
        *(f"  - name: f{i}\n    joints: [{{name: X{i}, type: P, axis: x, {big}}}, {{name: Y{i}, type: P, axis: y, "
          f"{big}}}, {{name: Z{i}, type: P, axis: z, {big}}}]\n    contact: {{name: C{i}, type: point, point: {p}}}"
          for i, p in ((2, [20, 0, 50]), (3, [0, 20, 50])))])
    r = primitive_ranges(loads(text, "diamond.yaml"), ["translate"])["translate"]
    gx, gy, gz = r.generators
    assert (gx.minus, gx.plus) == pytest.approx((-a * math.sqrt(2), a * math.sqrt(2)), abs=tol_of(gx))
    assert (gz.minus, gz.plus) == pytest.approx((-3, 5), abs=tol_of(gz))
    from handsearch.engine._ranges.workspace import axis_nodes

    half = r.workspace.grid["cells_per_axis"] // 2
    (x, wx), (y, wy), (_, wz) = (axis_nodes(g.minus, g.plus, half) for g in r.generators)
    inside = np.abs(x)[:, None] + np.abs(y)[None, :] <= a * math.sqrt(2) + 1e-6
    assert r.workspace.grid["reached"] == int(inside.sum()) * len(wz)
    assert r.workspace.value == pytest.approx(float((wx[:, None] * wy[None, :])[inside].sum() * wz.sum()))
    box = gx.extent * gy.extent * gz.extent
    assert 0.4 < r.workspace.value / box < 0.75  # the diamond is half its box, to the grid's resolution


def test_redundant_hand_is_never_worse_than_the_minimum_norm_path():
    """The Allegro hand has 4 idle DOF: the reported range (joints held at a limit, a path
    biased away from the limits, the longest kept) is at least the minimum-norm path's."""
    from handsearch.engine import ranges as R
    from handsearch.engine._ranges.path import follow

    hand = load_hand(HANDS / "real" / "allegro.yaml")
    got = primitive_ranges(hand, ["lift", "slide_x", "roll"], workspace=False)
    ctx = R._context(hand)
    longer = 0
    for name, p in got.items():
        g = p.generators[0]
        _, scaled, rot = R._normalised(hand, basic_generators(hand)[g.generator])
        base = R._baseline(ctx, scaled)
        for key, sense in (("minus", -1.0), ("plus", 1.0)):
            st, _ = follow(ctx.chain, sense * scaled, math.pi if rot else 1.0,
                           R.ANGLE_TOL if rot else R.LENGTH_TOL, base)
            plain = math.degrees(st.t) if rot else st.t * ctx.chain.model.scale
            assert abs(getattr(g, key)) >= plain - tol_of(g), (name, key)
            longer += abs(getattr(g, key)) > plain + tol_of(g)
    assert longer >= 1  # holding a joint at its limit lets some motion go further


def test_sliding_and_soft_contacts_give_witnessed_ranges():
    """The 2F-2RR fingers with frictionless (sliding) and soft contacts: every end's witness
    passes the independent forward-kinematics check (witness_residual)."""
    from handsearch.engine.ranges import pose_at, witness_residual

    base = (HANDS / "2F-2RR.yaml").read_text()
    for kind in ("sliding", "soft"):
        text = base.replace("type: point, point: [-15, 0, 60]", f"type: {kind}, point: [-15, 0, 60], normal: x")
        text = text.replace("type: point, point: [15, 0, 60]", f"type: {kind}, point: [15, 0, 60], normal: -x")
        hand = loads(text, f"{kind}.yaml")
        rs = primitive_ranges(hand, ["lift", "slide_x", "pitch"], workspace=False)
        gens = basic_generators(hand)
        moved = 0
        for p in rs.values():
            g = p.generators[0]
            for key in ("minus", "plus"):
                assert witness_residual(hand, g.witness[key], pose_at(hand, g, key, gens[g.generator])) < 1e-6
            moved += g.extent > 0
        assert moved == {"sliding": 1, "soft": 3}[kind], kind
        if kind == "sliding":  # between two frictionless vertical planes no motor lifts the object
            assert rs["lift"].generators[0].ends["plus"].reason == "uncontrollable"


def test_u_joint_limits_per_rotation_bound_the_range():
    """``limits: [[lo1, hi1], [lo2, hi2]]`` on a U joint: the second rotation of U1 limited to
    ±5° stops the lift where it turns 5°, the end naming the coordinate ``U1.2``."""
    text = (HANDS / "3F-2UR1RR.yaml").read_text().replace(
        "{name: U1, type: U, axes: [z, y], point: [-30, 0, 0]}",
        "{name: U1, type: U, axes: [z, y], point: [-30, 0, 0], limits: [[-1, 1], [-0.0872664626, 0.0872664626]]}")
    hand = loads(text, "u-limits.yaml")
    assert hand.joints[0].coordinate_limits()[1] == pytest.approx((-0.0872664626, 0.0872664626))
    from handsearch.model.handfile import dump_hand

    assert loads(dump_hand(hand), "again.yaml").joints[0].limits == hand.joints[0].limits  # written back
    g = primitive_ranges(hand, ["lift"], workspace=False)["lift"].generators[0]
    end = g.ends["plus"]
    assert (end.reason, end.joint, end.bound) == ("limit", "U1.2", "upper")
    assert g.witness["plus"]["U1.2"] == pytest.approx(5.0, abs=0.25)
    assert 0 < g.plus < 3.2449  # short of the free lift's straight fingers
    with pytest.raises(Exception, match=r"limits: must be \[\[lower1, upper1\], \[lower2, upper2\]\]"):
        loads(text.replace("[[-1, 1], [-0.0872664626, 0.0872664626]]", "[-1, 1]"), "bad.yaml")
