"""Write a hand as a URDF or an MJCF (MuJoCo) robot description, at its reference pose.

:func:`to_urdf` and :func:`to_mjcf` are pure functions of a :class:`~handsearch.model.spec.HandSpec`;
:func:`handsearch.model.urdf.import_hand` reads either back to the same hand (same figures):

* **Frames.** The palm is the link (MJCF: body) ``palm``; every joint frame sits at the
  joint's point and is aligned with the palm, so joint axes are written in palm coordinates
  and the reference pose is ``q = 0``.  Lengths are metres (hand units ``mm``, ``cm`` or
  ``m``; any other unit is taken as mm).  A fingertip frame named after its contact
  (``C1``, ``C2`` ...) sits at the contact point: a link on a fixed joint (URDF), a site (MJCF).
* **Joints.** One URDF/MJCF joint per coordinate, named after it (``A1``; ``U1.1``,
  ``U1.2``; ``C1.1`` rotation, ``C1.2`` slide; ``S1.1`` ... ``S1.3`` about palm x, y, z),
  with intermediate links ``<coordinate>_link``.  R is ``revolute`` (``continuous`` when
  unlimited), P ``prismatic`` (unlimited: a stated range of ±:data:`UNLIMITED_SLIDE_M`),
  a U two revolutes, a C a revolute and a prismatic joint, an S three revolutes (MJCF: one
  ``ball`` joint).  A helical H has no URDF or MJCF joint: it is written as a revolute
  joint ``H1`` and a prismatic joint ``H1_slide`` that mimics it with the pitch as
  multiplier (MJCF: a joint equality), which reads back as a linkage coupling (the same
  mechanism, analysed numerically).  Limits are the hand's travel from the reference,
  which are absolute limits here.
* **Couplings.** Linkages are URDF ``mimic`` tags (MJCF joint equalities) on their first
  joint; tendons are MJCF fixed tendons and do not read back (a comment says so).
* **What URDF cannot say** -- contact types and normals, the actuated set, the object's
  reference point, and that the reference pose is ``q = 0`` -- is the ``<handsearch>``
  element (MJCF: ``<custom><text name="handsearch.*">``), which the import reads.
* **MJCF only:** the palm is fixed, the object a free body at the reference point, the
  contacts equality constraints (point and soft: ``connect``; rigid: ``weld``; sliding:
  none), actuated coordinates ``motor`` actuators, geoms visual only (no collisions,
  no gravity).  Pinocchio's MJCF parser reads only the first body under ``worldbody``
  (the palm's tree), which is all the import needs.

Examples
--------
>>> import os, tempfile
>>> from handsearch.model.handfile import loads
>>> from handsearch.model.urdf import import_hand
>>> hand = loads('''
... name: demo
... fingers:
...   - joints: [{name: A1, type: R, axis: y, point: [0, 0, 0], limits: [-1, 1]}]
...     contact: {name: C1, type: soft, point: [0, 0, 40], normal: x}
... ''')
>>> text = to_urdf(hand)
>>> print(next(line for line in text.splitlines() if 'name="A1"' in line).strip())
<joint name="A1" type="revolute">
>>> path = os.path.join(tempfile.mkdtemp(), "demo.urdf")
>>> _ = open(path, "w").write(text)
>>> back = import_hand(path, "palm", tip_frames(hand))
>>> back.joints[0].axes == ((0, 1, 0),), back.joints[0].limits == (-1, 1)
(True, True)
>>> back.fingers[0].contact.type.value, back.fingers[0].contact.normal == (1, 0, 0), back.actuated
('soft', True, ('A1',))
>>> "<connect" in to_mjcf(hand)
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from handsearch.model.pairs import Move
from handsearch.model.spec import Contact, ContactType, CouplingType, HandSpec, as_float, motion_axis

__all__ = ["PALM", "UNLIMITED_SLIDE_M", "analyze_command", "tip_frames", "to_mjcf", "to_urdf"]

PALM = "palm"  #: name of the palm link (URDF) and body (MJCF)
UNLIMITED_SLIDE_M = 10.0  #: range ±this (metres) written for an unlimited prismatic joint in a URDF
_TO_METRE = {"mm": 1000, "cm": 100, "m": 1}  #: hand units per metre
_INERTIAL = '<inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>'


def _num(x: float) -> str:
    x = float(x) + 0.0
    return str(int(x)) if x.is_integer() and abs(x) < 1e15 else repr(x)


def _vec(v) -> str:
    return " ".join(_num(x) for x in v)


def _g(x: float) -> str:
    """A drawing size or angle (6 significant digits: visuals are never read back)."""
    return f"{float(x) + 0.0:.6g}"


def _gvec(v) -> str:
    return " ".join(_g(x) for x in v)


def _comment(text: str) -> str:
    """An XML comment of ``text`` (``--`` may not appear in one)."""
    body = text.replace("--", "- -").rstrip("-")
    return f"<!-- {body} -->"


@dataclass
class _Dof:
    """One 1-DOF (or ball) joint of the file."""

    name: str
    kind: str  #: ``revolute``, ``prismatic`` or ``ball``
    axis: np.ndarray | None
    at: tuple  #: the joint frame's origin, palm frame, exact hand units
    link: str  #: child link (MJCF: body)
    limits: tuple[float, float] | None = None  #: radians or metres
    mimic: tuple[str, float] | None = None  #: ``(leader, multiplier)``: ``q = multiplier·q_leader``
    note: str = ""


@dataclass
class _Finger:
    dofs: list[_Dof]
    tip: str  #: the fingertip frame: the contact's name
    point: tuple  #: contact point, exact hand units
    contact: Contact
    fixed: str  #: the URDF fixed joint of the tip frame


@dataclass
class _Plan:
    hand: HandSpec
    per_m: int
    fingers: list[_Finger]
    actuated: list[str]  #: file joint names whose coordinates (or linkages) are actuated
    tendons: list = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


class _Names:
    """Unique names: Pinocchio makes one frame namespace of links and joints."""

    def __init__(self, taken) -> None:
        self.used = set(taken)

    def fresh(self, base: str) -> str:
        out, k = base, 2
        while out in self.used:
            out, k = f"{base}_{k}", k + 1
        self.used.add(out)
        return out


def tip_frames(hand: HandSpec) -> list[str]:
    """The fingertip frames of the exported files (the contacts' names), finger by finger."""
    return [f.contact.name for f in hand.fingers]


def analyze_command(hand: HandSpec, path: str = "FILE.urdf") -> str:
    """The command analysing an exported file: ``handsearch analyze PATH --palm palm --tip C1 ...``."""
    return f"handsearch analyze {path} --palm {PALM}" + "".join(f" --tip {t}" for t in tip_frames(hand))


def _exact(v) -> tuple:
    return tuple(Fraction(x) for x in v)


def _unit(v) -> np.ndarray:
    a = as_float(v)
    return a / np.linalg.norm(a)


def _plan(hand: HandSpec, ball: bool) -> _Plan:
    per_m = _TO_METRE.get(hand.units, 1000)
    notes = [] if hand.units in _TO_METRE else [f"hand units '{hand.units}' taken as millimetres"]
    coords = [c for j in hand.joints for c in j.coordinates]
    names = _Names({PALM, "object", "object_free", "world", "universe"} | {f.contact.name for f in hand.fingers}
                   | {j.name for j in hand.joints} | set(coords))
    by_coord: dict[str, _Dof] = {}
    fingers = []
    origin0 = (Fraction(0),) * 3
    for f in hand.fingers:
        dofs: list[_Dof] = []
        origin = origin0
        for j in f.joints:
            at = origin if j.point is None else _exact(j.point)
            if ball and j.kind.pinocchio == "spherical":
                d = _Dof(j.name, "ball", None, at, names.fresh(f"{j.name}_link"))
                dofs.append(d)
                by_coord.update({c: d for c in j.coordinates})
                origin = at
                continue
            for c, m, jl in zip(j.coordinates, j.kind.motions, j.coordinate_limits()):
                axis = _unit(motion_axis(m, j.axes))
                lim = None
                if jl is not None:
                    scale = per_m if m.move is Move.TRANSLATION else 1
                    lim = (float(Fraction(jl[0]) / scale), float(Fraction(jl[1]) / scale))
                kind = "prismatic" if m.move is Move.TRANSLATION else "revolute"
                d = _Dof(c, kind, axis, at, names.fresh(f"{c}_link"), lim)
                dofs.append(d)
                by_coord[c] = d
                if m.move is Move.SCREW:  # H: the rotation, then the slide that mimics it
                    p = float(Fraction(j.pitch) / per_m)
                    slim = None if lim is None else tuple(sorted((p * lim[0], p * lim[1])))
                    s = names.fresh(f"{c}_slide")
                    dofs.append(_Dof(s, "prismatic", axis, at, names.fresh(f"{s}_link"), slim, (c, p),
                                     f"helical joint {j.name} (pitch {_num(float(j.pitch))} {hand.units}/rad): "
                                     f"revolute {c} and prismatic {s} mimicking it"))
            origin = at
        fingers.append(_Finger(dofs, f.contact.name, _exact(f.contact.point), f.contact,
                               names.fresh(f"{f.contact.name}_fixed")))
    tendons = []
    for k in hand.couplings:
        ds = [by_coord[c] for c in k.joints]
        if k.type is CouplingType.TENDON:
            tendons.append((k, ds))
            notes.append(f"tendon coupling {k.name} ({', '.join(k.joints)}): MJCF fixed tendon only; "
                         "it does not read back (URDF has no tendon)")
            continue
        lead, r0 = ds[0], float(k.ratios[0])
        for d, r in zip(ds[1:], k.ratios[1:]):
            if "ball" in (d.kind, lead.kind):
                notes.append(f"coupling {k.name}: a coordinate of an S joint (MJCF ball) is not coupled")
                continue
            unit = {"prismatic": 1 / per_m}.get(d.kind, 1) / {"prismatic": 1 / per_m}.get(lead.kind, 1)
            d.mimic = (lead.name, float(r) / r0 * unit)
    coupled = {k.name: by_coord[k.joints[0]].name for k in hand.couplings if k.type is CouplingType.LINKAGE}
    actuated = []
    for a in hand.actuated:
        n = coupled.get(a) or (by_coord[a].name if a in by_coord else None)
        if n is None:
            notes.append(f"actuator {a} (a tendon) is not in the actuated set read back")
        elif n not in actuated:
            actuated.append(n)
    return _Plan(hand, per_m, fingers, actuated, tendons, notes)


def _m(p, q, per_m: int) -> np.ndarray:
    """``p − q`` (ints or fractions, hand units) in metres, correctly rounded (integer arithmetic)."""
    return np.array([(a.numerator * b.denominator - b.numerator * a.denominator)
                     / (a.denominator * b.denominator * per_m) for a, b in zip(p, q)])


def _sizes(plan: _Plan) -> tuple[float, float]:
    L = plan.hand.length_scale() / plan.per_m
    return 0.025 * L, 0.05 * L  # link radius, tip radius


def _meta(plan: _Plan, path: str) -> dict[str, str]:
    """What the import reads back: ``pose``, ``reference``, ``actuated``, ``contact.<frame>``
    (and ``analyze``, the command analysing the file)."""
    out = {"version": "1", "analyze": analyze_command(plan.hand, path), "pose": "reference",
           "reference": _vec(_m(_exact(plan.hand.reference), (0, 0, 0), plan.per_m)),
           "actuated": " ".join(plan.actuated) or "(none)"}  # MuJoCo refuses an empty text
    for f in plan.fingers:
        c = f.contact
        out[f"contact.{f.tip}"] = c.type.value + ("" if c.normal is None else " " + _vec(_unit(c.normal)))
    return out


def _segments(f: _Finger):
    """Each link of a finger and the point its visual segment ends at (the next frame)."""
    ends = [d.at for d in f.dofs[1:]] + [f.point]
    return list(zip(f.dofs, ends))


def _rpy_z_to(d: np.ndarray) -> tuple[float, float, float]:
    """URDF ``rpy`` turning the z axis onto the unit vector ``d`` (``Rz(yaw)·Ry(pitch)``)."""
    return 0.0, math.acos(max(-1.0, min(1.0, d[2]))), math.atan2(d[1], d[0])


# ------------------------------------------------------------------------------ URDF
def _urdf_visual(vec: np.ndarray, r: float, material: str) -> str:
    n = float(np.linalg.norm(vec))
    if n < 1e-12:
        return f'<visual><geometry><sphere radius="{_g(r)}"/></geometry><material name="{material}"/></visual>'
    rpy = _rpy_z_to(vec / n)
    return (f'<visual><origin xyz="{_gvec(vec / 2)}" rpy="{_gvec(rpy)}"/><geometry><cylinder radius="{_g(r)}" '
            f'length="{_g(n)}"/></geometry><material name="{material}"/></visual>')


def to_urdf(hand: HandSpec, header: str = "", path: str = "FILE.urdf") -> str:
    """The URDF text of ``hand`` at its reference pose (see the module docstring).

    Parameters
    ----------
    hand : HandSpec
    header : str, optional
        Lines written as a comment at the top.
    path : str, optional
        The file's name in the ``handsearch analyze`` command of the comment.
    """
    plan = _plan(hand, ball=False)
    per_m = plan.per_m
    r_link, r_tip = _sizes(plan)
    meta = _meta(plan, path)
    out = ['<?xml version="1.0"?>']
    out += [_comment(line) for line in header.splitlines() if line.strip()]
    out += [_comment(n) for n in plan.notes]
    out.append(f"<robot name={quoteattr(hand.name)}>")
    contacts = [f'    <contact frame="{k[8:]}" type="{v.split()[0]}"'
                + (f' normal="{" ".join(v.split()[1:])}"' if len(v.split()) > 1 else "") + "/>"
                for k, v in meta.items() if k.startswith("contact.")]
    attrs = " ".join(f"{k}={quoteattr(v)}" for k, v in meta.items() if not k.startswith("contact."))
    out += ["  " + _comment("read by handsearch's import (analyze: the command): contact types, actuated "
                            "joints, the object point O (metres), the pose (reference: q = 0)"),
            f"  <handsearch {attrs}>", *contacts, "  </handsearch>"]
    out += ['  <material name="palm"><color rgba="0.6 0.6 0.6 1"/></material>',
            '  <material name="link"><color rgba="0.3 0.45 0.7 1"/></material>',
            '  <material name="tip"><color rgba="0.85 0.3 0.2 1"/></material>']
    bases = [np.linalg.norm(_m(f.dofs[0].at if f.dofs else f.point, (0, 0, 0), per_m)[:2]) for f in plan.fingers]
    r_palm = max(bases + [2 * r_tip]) + 2 * r_link
    out.append(f'  <link name="{PALM}"><visual><origin xyz="0 0 {_g(-r_link)}"/><geometry>'
               f'<cylinder radius="{_g(r_palm)}" length="{_g(2 * r_link)}"/></geometry>'
               '<material name="palm"/></visual></link>')
    for f in plan.fingers:
        parent, origin = PALM, (0, 0, 0)
        for d, end in _segments(f):
            if d.note:
                out.append("  " + _comment(d.note))
            kind = d.kind
            if kind == "revolute" and d.limits is None:
                kind = "continuous"
            out.append(f'  <joint name="{d.name}" type="{kind}">')
            out.append(f'    <parent link="{parent}"/><child link="{d.link}"/>')
            out.append(f'    <origin xyz="{_vec(_m(d.at, origin, per_m))}" rpy="0 0 0"/><axis xyz="{_vec(d.axis)}"/>')
            lim = d.limits
            if lim is None and d.kind == "prismatic":
                lim = (-UNLIMITED_SLIDE_M, UNLIMITED_SLIDE_M)
                out.append("    " + _comment(f"unlimited: a stated range of ±{_num(UNLIMITED_SLIDE_M)} m"))
            if lim is not None:
                out.append(f'    <limit lower="{_num(lim[0])}" upper="{_num(lim[1])}" effort="1" velocity="1"/>')
            if d.mimic:
                out.append(f'    <mimic joint="{d.mimic[0]}" multiplier="{_num(d.mimic[1])}" offset="0"/>')
            out.append("  </joint>")
            out.append(f'  <link name="{d.link}">{_urdf_visual(_m(end, d.at, per_m), r_link, "link")}</link>')
            parent, origin = d.link, d.at
        out.append(f'  <joint name="{f.fixed}" type="fixed"><parent link="{parent}"/><child link="{f.tip}"/>'
                   f'<origin xyz="{_vec(_m(f.point, origin, per_m))}" rpy="0 0 0"/></joint>')
        out.append(f'  <link name="{f.tip}">{_urdf_visual(np.zeros(3), r_tip, "tip")}</link>')
    out.append("</robot>")
    return "\n".join(out) + "\n"


# ------------------------------------------------------------------------------ MJCF
def to_mjcf(hand: HandSpec, header: str = "", path: str = "FILE.xml") -> str:
    """The MJCF (MuJoCo) text of ``hand`` at its reference pose (see the module docstring).

    Parameters as :func:`to_urdf`.
    """
    plan = _plan(hand, ball=True)
    per_m = plan.per_m
    r_link, r_tip = _sizes(plan)
    out = [_comment(line) for line in header.splitlines() if line.strip()]
    out += [_comment(n) for n in plan.notes]
    out.append(f"<mujoco model={quoteattr(hand.name)}>")
    out.append('  <compiler angle="radian"/>')
    out.append('  <option gravity="0 0 0"/>')
    out.append('  <default><geom contype="0" conaffinity="0" rgba="0.3 0.45 0.7 1"/></default>')
    out.append("  " + _comment("read by handsearch's import (analyze: the command): contact types, "
                               "actuated joints, the object point O (metres), the pose (reference: q = 0)"))
    out.append("  <custom>")
    out += [f'    <text name="handsearch.{k}" data={quoteattr(v)}/>' for k, v in _meta(plan, path).items()]
    out.append("  </custom>")
    out.append("  <worldbody>")
    out.append(f'    <body name="{PALM}">')
    out.append(f'      <geom type="sphere" size="{_g(r_tip)}" rgba="0.6 0.6 0.6 1"/>')
    equality, tip_body = [], {}
    for f in plan.fingers:
        depth, origin = 0, (0, 0, 0)
        for d, end in _segments(f):
            ind = "      " + "  " * depth
            if d.note:
                out.append(ind + _comment(d.note))
            out.append(f'{ind}<body name="{d.link}" pos="{_vec(_m(d.at, origin, per_m))}">')
            out.append(f"{ind}  {_INERTIAL}")
            if d.kind == "ball":
                out.append(f'{ind}  <joint name="{d.name}" type="ball"/>')
            else:
                kind = "hinge" if d.kind == "revolute" else "slide"
                lim = (f' limited="true" range="{_num(d.limits[0])} {_num(d.limits[1])}"' if d.limits
                       else ' limited="false"')
                out.append(f'{ind}  <joint name="{d.name}" type="{kind}" axis="{_vec(d.axis)}"{lim}/>')
            seg = _m(end, d.at, per_m)
            if np.linalg.norm(seg) > 1e-12:
                out.append(f'{ind}  <geom type="capsule" fromto="0 0 0 {_vec(seg)}" size="{_g(r_link)}"/>')
            else:
                out.append(f'{ind}  <geom type="sphere" size="{_g(r_link)}"/>')
            if d.mimic:
                equality.append(f'    <joint joint1="{d.name}" joint2="{d.mimic[0]}" '
                                f'polycoef="0 {_num(d.mimic[1])} 0 0 0"/>')
            depth, origin = depth + 1, d.at
        ind = "      " + "  " * depth
        tip = f'name="{f.tip}" pos="{_vec(_m(f.point, origin, per_m))}"'
        if f.dofs:
            out.append(f'{ind}<site {tip} size="{_g(r_tip)}" rgba="0.85 0.3 0.2 1"/>')
        else:  # Pinocchio reads no site of a body without joints: a fixed body
            out.append(f'{ind}<body {tip}><geom type="sphere" size="{_g(r_tip)}" rgba="0.85 0.3 0.2 1"/></body>')
        tip_body[f.tip] = (f.dofs[-1].link if f.dofs else PALM, _m(f.point, origin, per_m))
        for k in range(depth, 0, -1):
            out.append("      " + "  " * (k - 1) + "</body>")
    out.append("    </body>")
    O = _exact(plan.hand.reference)
    pts = [_m(f.point, O, per_m) for f in plan.fingers]
    r_obj = float(np.mean([np.linalg.norm(p) for p in pts]))
    r_obj = r_obj if r_obj > r_tip else 2 * r_tip
    out.append(f'    <body name="object" pos="{_vec(_m(O, (0, 0, 0), per_m))}">')
    out.append('      <freejoint name="object_free"/>')
    out.append(f"      {_INERTIAL}")
    out.append(f'      <geom type="sphere" size="{_g(r_obj)}" rgba="0.9 0.75 0.2 0.35"/>')
    out.append("    </body>")
    out.append("  </worldbody>")
    for f in plan.fingers:
        body, anchor = tip_body[f.tip]
        t = f.contact.type
        if t is ContactType.RIGID:
            equality.append(f'    <weld name="{f.tip}" body1="{body}" body2="object"/>')
        elif t is ContactType.SLIDING:
            equality.append("    " + _comment(f"{f.tip}: sliding contact, no MJCF equality (the point slides "
                                              "in the tangent plane)"))
        else:
            if t is ContactType.SOFT:
                equality.append("    " + _comment(f"{f.tip}: soft contact; connect holds the point, the no-spin "
                                                  "condition about the normal is not an MJCF equality"))
            equality.append(f'    <connect name="{f.tip}" body1="{body}" body2="object" anchor="{_vec(anchor)}"/>')
    if equality:
        out += ["  <equality>", *equality, "  </equality>"]
    if plan.tendons:
        out.append("  <tendon>")
        for k, ds in plan.tendons:
            js = "".join(f'<joint joint="{d.name}" coef="{_num(float(r) * (per_m if d.kind == "prismatic" else 1))}"/>'
                         for d, r in zip(ds, k.ratios))
            out.append(f'    <fixed name="{escape(k.name)}">{js}</fixed>')
        out.append("  </tendon>")
    motors = [f'    <motor name="{n}" joint="{n}"/>' for n in plan.actuated]
    motors += [f'    <motor name="{k.name}" tendon="{k.name}"/>' for k, _ in plan.tendons if k.name in hand.actuated]
    if motors:
        out += ["  <actuator>", *motors, "  </actuator>"]
    out.append("</mujoco>")
    return "\n".join(out) + "\n"
