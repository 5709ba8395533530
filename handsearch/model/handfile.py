"""The hand-file schema: read hand files (YAML or TOML) into :class:`~handsearch.model.spec.HandSpec`.

The schema is documented in ``search_spaces/README.md``.  Every rule broken raises a
:class:`~handsearch.errors.SpecError` naming the file, the key path and the rule.
Numbers are read exactly by :mod:`handsearch.model.reader`; :func:`dump_hand` writes a
hand back so that it reads to the same values.

Examples
--------
>>> text = '''
... name: demo
... fingers:
...   - name: f1
...     joints: [{name: A1, type: R, axis: y, point: [0, 0, 0]}]
...     contact: {name: C1, point: [0, 0, "1/3"]}
... '''
>>> hand = loads(text, "demo.yaml")
>>> hand.fingers[0].contact.point
(Fraction(0, 1), Fraction(0, 1), Fraction(1, 3))
>>> hand.actuated
('A1',)
>>> loads("fingers: []", "bad.yaml")
Traceback (most recent call last):
...
handsearch.errors.SpecError: bad.yaml: fingers: must be a non-empty list of fingers, got []
"""

from __future__ import annotations

import re
from decimal import Decimal
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from handsearch.core.tolerances import GEOM_TOL
from handsearch.errors import SpecError
from handsearch.model.pairs import JOINTS
from handsearch.model.reader import (
    AXES,
    DecimalText,
    check_keys,
    parse_axis,
    parse_contact_type,
    parse_number,
    parse_text,
    parse_vector,
    read_mapping,
    show,
    suggest,
)
from handsearch.model.spec import (
    Contact,
    ContactType,
    Coupling,
    CouplingType,
    Finger,
    HandSpec,
    Joint,
    JointType,
    Num,
    Vec,
    as_float,
)

__all__ = ["NAME_RE", "dump_hand", "hand_from_mapping", "hand_to_dict", "load_hand", "loads"]

NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
RESERVED = {"x", "y", "z", "O", "I", "D"}


# --------------------------------------------------------------------------- reading






















def _name(v: Any, source: str, key: str) -> str:
    if not isinstance(v, str) or isinstance(v, DecimalText) or not NAME_RE.match(v):
        raise SpecError(
            source, key, f"must be a name of letters, digits and '_' not starting with a digit, got {show(v)}"
        )
    if v in RESERVED:
        raise SpecError(source, key, f"'{v}' is reserved (x, y, z, O, I, D name axes, the object point and groups)")
    return v


def _parallel(a: Vec, b: Vec) -> bool:
    fa, fb = as_float(a), as_float(b)
    c = np.linalg.norm(np.cross(fa, fb))
    return c <= GEOM_TOL * np.linalg.norm(fa) * np.linalg.norm(fb)


JOINT_KEYS = {t: (set(JOINTS[t.value].required), set(JOINTS[t.value].optional)) for t in JointType}


def _joint(d: Any, source: str, key: str) -> Joint:
    if not isinstance(d, dict):
        raise SpecError(source, key, f"must be a mapping with name, type, ..., got {show(d)}")
    if "type" not in d:
        raise SpecError(source, f"{key}.type", "is required (one of R, P, H, C, U, S)")
    try:
        jt = JointType(str(d["type"]).strip())
    except ValueError:
        raise SpecError(
            source,
            f"{key}.type",
            f"must be one of R, P, H, C, U, S{suggest(d['type'], [t.value for t in JointType])}, got {show(d['type'])}",
        ) from None
    req, opt = JOINT_KEYS[jt]
    opt = opt | {"source_name"} | ({"limits"} if jt.dof == 1 or jt is JointType.U else set())
    check_keys(d, req | opt | {"name", "type"}, source, key, req | {"name"})
    name = _name(d["name"], source, f"{key}.name")
    axes: tuple[Vec, ...] = ()
    if "axis" in d:
        axes = (parse_axis(d["axis"], source, f"{key}.axis"),)
    if jt is JointType.U:
        a = d["axes"]
        if not isinstance(a, list) or len(a) != 2:
            raise SpecError(source, f"{key}.axes", f"must be a list of 2 axes, got {show(a)}")
        axes = tuple(parse_axis(x, source, f"{key}.axes[{i}]") for i, x in enumerate(a))
        if _parallel(*axes):
            raise SpecError(
                source, f"{key}.axes", f"the two axes of a U joint must not be parallel, got {show(a)}"
            )
    point = parse_vector(d["point"], source, f"{key}.point") if "point" in d else None
    pitch: Num = 0
    if jt is JointType.H:
        pitch = parse_number(d["pitch"], source, f"{key}.pitch")
        if pitch == 0:
            raise SpecError(source, f"{key}.pitch", "must be non-zero (a helical pair of pitch 0 is type R)")
    limits = None
    if "limits" in d:
        limits = _u_limits(d["limits"], source, f"{key}.limits") if jt is JointType.U else \
            _limits(d["limits"], source, f"{key}.limits")
    return Joint(name=name, type=jt, axes=axes, point=point, pitch=pitch, limits=limits,
                 source_name=_source_name(d, source, key))


def _source_name(d: dict, source: str, key: str) -> str | None:
    v = d.get("source_name")
    if v is not None and (not isinstance(v, str) or isinstance(v, DecimalText) or not v):
        raise SpecError(source, f"{key}.source_name", f"must be a non-empty string, got {show(v)}")
    return v


def _limits(v: Any, source: str, key: str) -> tuple[Num, Num]:
    """``[lower, upper]``: travel from the reference pose, ``lower <= 0 <= upper``."""
    rule = "must be [lower, upper] with lower <= 0 <= upper (travel from the reference pose)"
    if not isinstance(v, list) or len(v) != 2:
        raise SpecError(source, key, f"{rule}, got {show(v)}")
    lo, hi = (parse_number(x, source, f"{key}[{i}]") for i, x in enumerate(v))
    if not lo <= 0 <= hi:
        raise SpecError(source, key, f"{rule}, got {show(v)}")
    return lo, hi


def _u_limits(v: Any, source: str, key: str) -> tuple[tuple[Num, Num], tuple[Num, Num]]:
    """``[[lower1, upper1], [lower2, upper2]]``: one travel per rotation of a U joint."""
    if not isinstance(v, list) or len(v) != 2 or not all(isinstance(x, list) for x in v):
        raise SpecError(source, key, "must be [[lower1, upper1], [lower2, upper2]] (one travel from the reference "
                        f"pose per rotation of the U joint, lower <= 0 <= upper), got {show(v)}")
    return tuple(_limits(x, source, f"{key}[{i}]") for i, x in enumerate(v))  # type: ignore[return-value]


def weld_point(joints: tuple[Joint, ...] | list[Joint]) -> Vec:
    """Where a ``rigid`` contact without a ``point`` sits: the point of the last joint that
    has one (a weld has no contact point; this one is only named, drawn and used for the
    length scale), else the palm origin (an empty finger welds the object to the palm).

    Examples
    --------
    >>> weld_point([]) == (0, 0, 0)
    True
    """
    for j in reversed(joints):
        if j.point is not None:
            return j.point
    return (Fraction(0), Fraction(0), Fraction(0))


def _contact(d: Any, source: str, key: str, joints=()) -> Contact:
    check_keys(d, {"name", "type", "point", "normal", "source_name"}, source, key, {"name"})
    name = _name(d["name"], source, f"{key}.name")
    ct = parse_contact_type(d.get("type", "point"), source, f"{key}.type")
    if "point" in d:
        point = parse_vector(d["point"], source, f"{key}.point")
    elif ct is ContactType.RIGID:
        point = weld_point(joints)
    else:
        raise SpecError(source, f"{key}.point", f"is required for a {ct.value} contact (only a rigid one may omit it)")
    normal = None
    if ct in (ContactType.SLIDING, ContactType.SOFT):
        if "normal" not in d:
            raise SpecError(source, f"{key}.normal", f"is required for a {ct.value} contact")
        normal = parse_axis(d["normal"], source, f"{key}.normal")
    elif "normal" in d:
        normal = parse_axis(d["normal"], source, f"{key}.normal")
    return Contact(name=name, type=ct, point=point, normal=normal, source_name=_source_name(d, source, key))


def _couplings(raw: Any, source: str, fingers: tuple[Finger, ...]) -> tuple[Coupling, ...]:
    """``couplings``: ``{name, joints: [...], ratios: [...], type: linkage|tendon}`` each."""
    if not isinstance(raw, list):
        raise SpecError(source, "couplings", f"must be a list of couplings, got {show(raw)}")
    joints = {j.name: j for f in fingers for j in f.joints}
    coords = {c: j for j in joints.values() for c in j.coordinates}
    used = {f.name for f in fingers} | set(joints) | {f.contact.name for f in fingers}

    def claim(n: str, key: str) -> None:
        if n in used:
            raise SpecError(source, key, f"duplicate name '{n}' (already a finger, joint, contact or coupling)")
        used.add(n)

    taken: dict[str, str] = {}
    out = []
    for i, d in enumerate(raw):
        key = f"couplings[{i}]"
        check_keys(d, {"name", "joints", "ratios", "type"}, source, key, {"name", "joints"})
        name = _name(d["name"], source, f"{key}.name")
        claim(name, f"{key}.name")
        js = d["joints"]
        if not isinstance(js, list) or len(js) < 2:
            raise SpecError(source, f"{key}.joints", f"must be a list of at least 2 joint names, got {show(js)}")
        names = []
        for k, j in enumerate(js):
            jk = f"{key}.joints[{k}]"
            if not isinstance(j, str) or (j not in coords and j not in joints):
                raise SpecError(source, jk, f"unknown joint '{j}' (known: {', '.join(sorted(joints))})")
            jt = coords[j] if j in coords else joints[j]
            if jt.type.dof != 1 and j not in coords:
                raise SpecError(source, jk, f"must name one coordinate of the {jt.type.value} joint '{j}' "
                                f"({', '.join(jt.coordinates)}), got '{j}'")
            if j in taken:
                raise SpecError(source, jk, f"joint '{j}' is already coupled (at {taken[j]})")
            taken[j] = jk
            names.append(j)
        rr = d.get("ratios", [1] * len(names))
        if not isinstance(rr, list) or len(rr) != len(names):
            raise SpecError(source, f"{key}.ratios",
                            f"must be a list of {len(names)} numbers (one per joint), got {show(rr)}")
        ratios = tuple(parse_number(r, source, f"{key}.ratios[{k}]") for k, r in enumerate(rr))
        for k, r in enumerate(ratios):
            if r == 0:
                raise SpecError(source, f"{key}.ratios[{k}]",
                                "must be non-zero (drop the joint from the coupling instead)")
        try:
            ct = CouplingType(str(d.get("type", "linkage")).strip())
        except ValueError:
            raise SpecError(source, f"{key}.type", f"must be linkage or tendon, got {show(d['type'])}") from None
        out.append(Coupling(name, tuple(names), ratios, ct))
    return tuple(out)


def _fingers(raw: Any, source: str) -> tuple[Finger, ...]:
    """``fingers``: each finger's joints and contact, every name used once in the hand."""
    if not isinstance(raw, list) or not raw:
        raise SpecError(source, "fingers", f"must be a non-empty list of fingers, got {show(raw)}")
    seen: dict[str, str] = {}

    def claim(n: str, key: str) -> None:
        if n in seen:
            raise SpecError(source, key, f"duplicate name '{n}' (already used at {seen[n]})")
        seen[n] = key

    fingers = []
    for i, fd in enumerate(raw):
        key = f"fingers[{i}]"
        check_keys(fd, {"name", "joints", "contact"}, source, key, {"contact"})
        fname = _name(fd.get("name", f"f{i + 1}"), source, f"{key}.name")
        claim(fname, f"{key}.name")
        jr = fd.get("joints", [])
        if not isinstance(jr, list):
            raise SpecError(source, f"{key}.joints", f"must be a list of joints, got {show(jr)}")
        joints = []
        for k, jd in enumerate(jr):
            j = _joint(jd, source, f"{key}.joints[{k}]")
            claim(j.name, f"{key}.joints[{k}].name")
            if j.type is not JointType.P and j.point is None:
                raise SpecError(source, f"{key}.joints[{k}].point", "is required")
            joints.append(j)
        c = _contact(fd["contact"], source, f"{key}.contact", joints)
        claim(c.name, f"{key}.contact.name")
        fingers.append(Finger(name=fname, joints=tuple(joints), contact=c))
    return tuple(fingers)


def _actuated(
    data: dict[str, Any], fingers: tuple[Finger, ...], couplings: tuple[Coupling, ...], source: str
) -> tuple[str, ...]:
    """``actuated``: joint names (every coordinate), coordinates or coupling names; default
    every 1-DOF joint, a coupling in place of its joints (:attr:`HandSpec.actuable`)."""
    if "actuated" not in data:
        return HandSpec("", fingers, (), (0, 0, 0), couplings=couplings).actuable
    joints_by_name = {j.name: j for f in fingers for j in f.joints}
    coord_names = {c for f in fingers for c in f.coordinates}
    coupled = {c: k.name for k in couplings for c in k.joints}
    ar = data["actuated"]
    if not isinstance(ar, list):
        raise SpecError(source, "actuated", f"must be a list of joint names, got {show(ar)}")
    actuated: list[str] = []
    for i, a in enumerate(ar):
        k = f"actuated[{i}]"
        if not isinstance(a, str):
            raise SpecError(source, k, f"must be a joint name, got {show(a)}")
        if a in joints_by_name:
            new = list(joints_by_name[a].coordinates)
        elif a in coord_names or any(a == c.name for c in couplings):
            new = [a]
        else:
            known = sorted(joints_by_name) + sorted(coord_names - set(joints_by_name))
            raise SpecError(source, k, f"unknown joint '{a}'{suggest(a, known)} (known: {', '.join(known) or 'none'})")
        for c in new:
            if c in coupled:
                raise SpecError(source, k,
                                f"joint '{c}' is driven by coupling '{coupled[c]}': list '{coupled[c]}' instead")
            if c in actuated:
                raise SpecError(source, k, f"joint coordinate '{c}' is listed twice, got {show(ar)}")
            actuated.append(c)
    return tuple(actuated)


def _reference(data: dict[str, Any], fingers: tuple[Finger, ...], source: str) -> Vec:
    """``object.reference``: the object point O (default: the centroid of the contacts)."""
    obj = data.get("object", {})
    if not isinstance(obj, dict):
        raise SpecError(source, "object", f"must be a mapping such as {{reference: [0, 0, 60]}}, got {show(obj)}")
    check_keys(obj, {"reference"}, source, "object")
    if "reference" in obj:
        return parse_vector(obj["reference"], source, "object.reference")
    pts = [f.contact.point for f in fingers]
    return tuple(sum((p[i] for p in pts), Fraction(0)) / len(pts) for i in range(3))  # type: ignore[return-value]


def hand_from_mapping(data: dict[str, Any], source: str, default_name: str = "hand") -> HandSpec:
    """Validate a parsed hand mapping and build the spec."""
    check_keys(data, {"name", "units", "object", "fingers", "actuated", "description", "couplings"},
               source, "", {"fingers"})
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name.strip():
        raise SpecError(source, "name", f"must be a non-empty string, got {show(name)}")
    units = data.get("units", "mm")
    if not isinstance(units, str):
        raise SpecError(source, "units", f"must be a string such as mm, got {show(units)}")
    fingers = _fingers(data["fingers"], source)
    couplings = _couplings(data["couplings"], source, fingers) if "couplings" in data else ()
    return HandSpec(
        name=name.strip(),
        fingers=fingers,
        actuated=_actuated(data, fingers, couplings, source),
        reference=_reference(data, fingers, source),
        units=units,
        source=source,
        couplings=couplings,
    )


def load_hand(path: str | Path) -> HandSpec:
    """Load and validate a hand file (``.yaml``, ``.yml`` or ``.toml``)."""
    data = read_mapping(path)
    return hand_from_mapping(data, str(path), default_name=Path(path).stem)


def loads(text: str, source: str = "<string>", toml: bool = False) -> HandSpec:
    """Load a hand from text (YAML unless ``toml``)."""
    return hand_from_mapping(parse_text(text, source, toml=toml), source, default_name="hand")


# --------------------------------------------------------------------------- writing


def _exact_out(x: Num):
    """Write a number so it reads back to the same value (fractions as strings)."""
    if isinstance(x, Fraction):
        if x.denominator == 1:
            return int(x)
        d = Decimal(x.numerator) / Decimal(x.denominator)
        if Fraction(d) == x:
            return float(d) if Fraction(float(d)) == x else str(x)
        return str(x)
    return float(x)


def _vec_out(v: Vec) -> list:
    return [_exact_out(c) for c in v]


def _axis_out(v: Vec):
    for k, a in AXES.items():
        if tuple(Fraction(c) for c in a) == tuple(v):
            return k
    return _vec_out(v)


def hand_to_dict(hand: HandSpec) -> dict[str, Any]:
    """The hand as a plain mapping in the file schema (round-trips through :func:`loads`)."""
    fingers = []
    for f in hand.fingers:
        joints = []
        for j in f.joints:
            d: dict[str, Any] = {"name": j.name, "type": j.type.value}
            if j.type is JointType.U:
                d["axes"] = [_axis_out(a) for a in j.axes]
            elif j.axes:
                d["axis"] = _axis_out(j.axes[0])
            if j.point is not None:
                d["point"] = _vec_out(j.point)
            if j.type is JointType.H:
                d["pitch"] = _exact_out(j.pitch)
            if j.limits is not None:
                d["limits"] = ([[_exact_out(x) for x in p] for p in j.limits] if j.type is JointType.U
                               else [_exact_out(x) for x in j.limits])
            if j.source_name is not None:
                d["source_name"] = j.source_name
            joints.append(d)
        c: dict[str, Any] = {"name": f.contact.name, "type": f.contact.type.value, "point": _vec_out(f.contact.point)}
        if f.contact.normal is not None:
            c["normal"] = _axis_out(f.contact.normal)
        if f.contact.source_name is not None:
            c["source_name"] = f.contact.source_name
        fingers.append({"name": f.name, "joints": joints, "contact": c})
    out = {
        "name": hand.name,
        "units": hand.units,
        "object": {"reference": _vec_out(hand.reference)},
        "fingers": fingers,
        "actuated": list(hand.actuated),
    }
    if hand.couplings:
        out["couplings"] = [
            {"name": k.name, "joints": list(k.joints), "ratios": [_exact_out(r) for r in k.ratios],
             "type": k.type.value}
            for k in hand.couplings
        ]
    return out


class _FlowListDumper(yaml.SafeDumper):
    pass


def _repr_list(dumper, data):
    flow = all(not isinstance(x, (list, dict)) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_FlowListDumper.add_representer(list, _repr_list)


def dump_hand(hand: HandSpec, header: str = "") -> str:
    """YAML text of a hand file; ``header`` lines are written as comments."""
    body = yaml.dump(hand_to_dict(hand), Dumper=_FlowListDumper, sort_keys=False, allow_unicode=True)
    head = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
    return head + body
