"""Reading a design-space file: the mapping of a YAML or TOML file to a :class:`Space`, every rule broken a one-line
:class:`~handsearch.errors.SpecError` naming the file and the key path.
"""

from __future__ import annotations

import hashlib
import math
from fractions import Fraction
from pathlib import Path
from typing import Any

from handsearch.core.tolerances import GEOM_TOL
from handsearch.design.space._schema import (
    MAX_BASES,
    MAX_FINGERS,
    MAX_GRID,
    MAX_JOINTS,
    RELATIONAL_AXES,
    SCORE_COLUMNS,
    Actuation,
    AxisOption,
    Constraints,
    FingerOptions,
    Range,
    RankKey,
    Space,
    range_columns,
)
from handsearch.design.space.library import DIMENSION, LIBRARY, PrimitiveSpec, validate_motion
from handsearch.errors import SpecError
from handsearch.model.reader import (
    check_keys,
    parse_axis,
    parse_contact_type,
    parse_number,
    parse_text,
    parse_vector,
    read_text,
    show,
)
from handsearch.model.spec import JointType, Num, Vec

__all__ = ["base_points", "load_space", "loads", "search_only_keys", "space_from_mapping"]


_TOP_KEYS = {
    "name", "description", "units", "fingers", "palm", "finger", "object", "actuation",
    "primitives", "constraints", "rank_by", "top", "seed", "sample", "objectives",
}


_FINGER_KEYS = {"topologies", "axes", "axes_by_joint", "length", "contact", "pitch", "base", "tilt", "limits"}


#: joint kinds a space may limit: rotations in degrees (R, H, and each rotation of U), P in space units
_LIMITED_KINDS = ("R", "P", "H", "U")


MAX_ROTATION_LIMIT = 360  #: largest rotation limit (degrees) a space may give


_DEFAULT_RANK = (
    "-primitives_met", "-controllable_dof", "uncontrollable_dof", "n_actuators",
    "n_joints", "-dexterity",
)


# ---------------------------------------------------------------------------- helpers
def _int(v: Any, src: str, key: str, low: int = 0, high: int | None = None) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < low:
        raise SpecError(src, key, f"must be an integer >= {low}, got {show(v)}")
    if high is not None and v > high:
        raise SpecError(src, key, f"must be an integer <= {high}, got {show(v)}")
    return v


def _positive(v: Any, src: str, key: str, allow_zero: bool = False) -> Num:
    x = parse_number(v, src, key)
    if x < 0 or (x == 0 and not allow_zero):
        raise SpecError(src, key, f"must be {'>= 0' if allow_zero else '> 0'}, got {show(v)}")
    return x


def _cos_sin(deg: Num) -> tuple[Num, Num]:
    """Exact for multiples of 90 degrees, float otherwise."""
    q = Fraction(deg) / 90 if isinstance(deg, Fraction) else None
    if q is not None and q.denominator == 1:
        return [(Fraction(1), Fraction(0)), (Fraction(0), Fraction(1)),
                (Fraction(-1), Fraction(0)), (Fraction(0), Fraction(-1))][int(q) % 4]
    r = math.radians(float(deg))
    return math.cos(r), math.sin(r)


def _counts(v: Any, src: str) -> tuple[int, ...]:
    rule = "must be a positive integer, a list of them or {min, max}"
    if isinstance(v, bool):
        raise SpecError(src, "fingers", f"{rule}, got {show(v)}")
    if isinstance(v, int):
        if v < 1:
            raise SpecError(src, "fingers", f"{rule}, got {v}")
        return (_int(v, src, "fingers", 1, MAX_FINGERS),)
    if isinstance(v, dict):
        check_keys(v, {"min", "max"}, src, "fingers", {"min", "max"})
        lo = _int(v["min"], src, "fingers.min", 1, MAX_FINGERS)
        hi = _int(v["max"], src, "fingers.max", 1, MAX_FINGERS)
        if hi < lo:
            raise SpecError(src, "fingers", f"min <= max must hold, got min {lo}, max {hi}")
        return tuple(range(lo, hi + 1))
    if isinstance(v, list) and v and all(isinstance(x, int) and not isinstance(x, bool) and x >= 1 for x in v):
        return tuple(sorted({_int(x, src, f"fingers[{i}]", 1, MAX_FINGERS) for i, x in enumerate(v)}))
    raise SpecError(src, "fingers", f"{rule}, got {show(v)}")


def base_points(angles: tuple[Num, ...], radius: Num, height: Num, offset: Num = 0) -> tuple[Vec, ...]:
    """Base points of a pattern: ``radius`` at ``angles + offset`` degrees, at ``height``."""
    out = []
    for ang in angles:
        c, s = _cos_sin(ang + offset if offset else ang)
        out.append((radius * c, radius * s, height))
    return tuple(out)


def _bases(v: Any, src: str, key: str) -> tuple[tuple[Vec, ...], tuple, tuple, Num]:
    """Base points, palm search ranges, pattern angles and height."""
    d = check_keys(v, {"pattern", "radius", "count", "angles", "offset", "points", "height"}, src, key)
    pranges: list[tuple[str, Range]] = []
    angles: list[Num] = []
    h: Num = Fraction(0)
    if "points" in d:
        if "pattern" in d:
            raise SpecError(src, key, "give either points or a pattern, not both")
        pts = d["points"]
        if not isinstance(pts, list) or not pts or len(pts) > MAX_BASES:
            raise SpecError(src, f"{key}.points", f"must be a non-empty list of 3-vectors, got {show(pts)}")
        out = tuple(parse_vector(p, src, f"{key}.points[{i}]") for i, p in enumerate(pts))
    else:
        if "pattern" not in d:
            raise SpecError(src, key, "needs points or a pattern (opposed, circle)")
        pat = d["pattern"]
        if isinstance(d.get("radius"), dict):
            vals, rr = _range(d["radius"], src, f"{key}.radius")
            if rr is None:
                raise SpecError(src, f"{key}.radius", "must be a number, {min, max} or {min, max, step}, not num")
            pranges.append(("radius", rr))
            r = vals[0]
        else:
            r = _positive(d.get("radius", 30), src, f"{key}.radius")
        h = parse_number(d.get("height", 0), src, f"{key}.height")
        if isinstance(d.get("offset"), dict) and not (pat == "circle" and "count" in d and "angles" not in d):
            raise SpecError(src, f"{key}.offset", "a range of offsets needs the circle pattern with count")
        if pat == "opposed":
            angles: list[Num] = [Fraction(0), Fraction(180)]
        elif pat == "circle":
            if "angles" in d:
                a = d["angles"]
                if not isinstance(a, list) or not a or len(a) > MAX_BASES:
                    raise SpecError(src, f"{key}.angles", f"must be a non-empty list of degrees, got {show(a)}")
                angles = [parse_number(x, src, f"{key}.angles[{i}]") for i, x in enumerate(a)]
            elif "count" in d:
                n = _int(d["count"], src, f"{key}.count", 1, MAX_BASES)
                if isinstance(d.get("offset"), dict):
                    _, ro = _range(d["offset"], src, f"{key}.offset", positive=False)
                    if ro is None:
                        raise SpecError(src, f"{key}.offset",
                                        "must be a number of degrees, {min, max} or {min, max, step}, not num")
                    pranges.append(("offset", ro))
                    off = Fraction(0)
                else:
                    off = parse_number(d.get("offset", 0), src, f"{key}.offset")
                angles = [off + Fraction(360, n) * i for i in range(n)]
            else:
                raise SpecError(src, key, "a circle pattern needs count or angles")
        else:
            raise SpecError(src, f"{key}.pattern", f"must be opposed or circle, got {show(pat)}")
        out = base_points(tuple(angles), r, h)
    for i, p in enumerate(out):
        for j in range(i):
            if all(abs(float(a) - float(b)) < GEOM_TOL for a, b in zip(p, out[j])):
                raise SpecError(src, key, f"base points must be distinct, got {p} twice (entries {j} and {i})")
    return out, tuple(pranges), tuple(angles), h


def _axis_option(v: Any, src: str, key: str) -> AxisOption:
    if isinstance(v, str) and v.strip() in RELATIONAL_AXES:
        w = v.strip()
        return AxisOption(RELATIONAL_AXES[w], w)
    if isinstance(v, str) and v.strip().lstrip("-") not in ("x", "y", "z"):
        raise SpecError(
            src, key, "must be one of x, y, z, -x, -y, -z, normal, radial, tangential, parallel or a 3-vector, "
            f"got {v.strip()!r}"
        )
    vec = parse_axis(v, src, key)
    if isinstance(v, str):
        return AxisOption(v.strip(), "fixed", vec)
    return AxisOption("[" + ",".join(str(c) for c in vec) + "]", "fixed", vec)


def _range(v: dict, src: str, key: str, positive: bool = True) -> tuple[tuple[Num, ...], Range | None]:
    """``{min, max}`` (continuous), ``{min, max, step}`` or ``{min, max, num}`` (a grid)."""
    check_keys(v, {"min", "max", "num", "step"}, src, key, {"min", "max"})
    num = _positive if positive else (lambda x, s, k: parse_number(x, s, k))
    lo = num(v["min"], src, f"{key}.min")
    hi = num(v["max"], src, f"{key}.max")
    if hi < lo:
        raise SpecError(src, key, f"min <= max must hold, got min {show(v['min'])}, max {show(v['max'])}")
    if "num" in v and "step" in v:
        raise SpecError(src, key, "give num or step, not both")
    if "num" in v:
        n = _int(v["num"], src, f"{key}.num", 1, MAX_GRID)
        if n == 1:
            return (lo,), None
        return tuple(lo + (hi - lo) * Fraction(i, n - 1) for i in range(n)), None
    if "step" in v:
        st = _positive(v["step"], src, f"{key}.step")
        r = Range(lo, hi, st)
        return r.values(), r
    return (lo,), Range(lo, hi)


def _lengths(v: Any, src: str, key: str) -> tuple[tuple[Num, ...], Range | None]:
    if isinstance(v, dict):
        return _range(v, src, key)
    vals = v if isinstance(v, list) else [v]
    if not vals:
        raise SpecError(src, key, "must be a number, a list of numbers or {min, max, num}, got []")
    out = tuple(_positive(x, src, f"{key}[{i}]" if isinstance(v, list) else key) for i, x in enumerate(vals))
    if len(set(out)) != len(out):
        raise SpecError(src, key, f"must not repeat a length, got {show(v)}")
    return out, None


def _finger(d: Any, src: str, key: str, allow_base: bool) -> FingerOptions:
    check_keys(d, _FINGER_KEYS if allow_base else _FINGER_KEYS - {"base"}, src, key, {"topologies"})
    if ("axes" in d) == ("axes_by_joint" in d):
        raise SpecError(src, f"{key}.axes",
                        "give exactly one of axes (words for every joint) and axes_by_joint (words per axis slot)")
    tops = d["topologies"]
    if isinstance(tops, str):
        tops = [tops]
    if not isinstance(tops, list) or not tops:
        raise SpecError(src, f"{key}.topologies", f"must be a non-empty list of joint-letter strings, got {show(tops)}")
    letters = {t.value for t in JointType}
    seen = []
    for i, t in enumerate(tops):
        k = f"{key}.topologies[{i}]"
        if not isinstance(t, str) or not t or any(c not in letters for c in t):
            raise SpecError(src, k,
                            f"must be a string of joint letters R, P, H, C, U, S such as RR or UR, got {show(t)}")
        if len(t) > MAX_JOINTS:
            raise SpecError(src, k, f"must have at most {MAX_JOINTS} joints, got {t}")
        if t in seen:
            raise SpecError(src, k, f"duplicate topology {t}")
        seen.append(t)
    def word_list(raw, k):
        if not isinstance(raw, list) or not raw:
            raise SpecError(src, k, f"must be a non-empty list of axis words or 3-vectors, got {show(raw)}")
        out = tuple(_axis_option(a, src, f"{k}[{i}]") for i, a in enumerate(raw))
        labels = [a.label for a in out]
        if len(set(labels)) != len(labels):
            raise SpecError(src, k, f"must not repeat an axis, got {show(raw)}")
        return out

    slot_axes = None
    if "axes" in d:
        axes = word_list(d["axes"], f"{key}.axes")
    else:
        sa = d["axes_by_joint"]
        if not isinstance(sa, list) or not sa:
            raise SpecError(src, f"{key}.axes_by_joint",
                            f"must be a list (one entry per axis slot) of lists of axis words, got {show(sa)}")
        slot_axes = tuple(word_list(x, f"{key}.axes_by_joint[{i}]") for i, x in enumerate(sa))
        axes = tuple(dict.fromkeys(a for x in slot_axes for a in x))
        for i, t in enumerate(seen):
            n = sum({"U": 2, "S": 0}.get(c, 1) for c in t)
            if n != len(slot_axes):
                raise SpecError(src, f"{key}.axes_by_joint",
                                f"must have one entry per axis slot of every topology ({t} has {n}), "
                                f"got {len(slot_axes)}")
    lengths, length_range = _lengths(d.get("length", 40), src, f"{key}.length")
    ranges: list[tuple[str, Range]] = [("length", length_range)] if length_range else []
    c = check_keys(d.get("contact", {}), {"type", "radius", "height"}, src, f"{key}.contact")
    for name in ("radius", "height"):
        if isinstance(c.get(name), dict):
            vals, r = _range(c[name], src, f"{key}.contact.{name}")
            if r is None and len(vals) > 1:
                raise SpecError(src, f"{key}.contact.{name}", "a grid (num) of contact positions is not supported; "
                                "give {min, max} or {min, max, step} and run handsearch search")
            c = {**c, name: c[name]["min"]}
            if r is not None:
                ranges.append((f"contact.{name}", r))
    if "tilt" in d:
        t = d["tilt"]
        if not isinstance(t, dict):
            raise SpecError(src, f"{key}.tilt",
                            f"must be a range of degrees {{min, max}} (or {{min, max, step}}), got {show(t)}")
        vals, r = _range(t, src, f"{key}.tilt", positive=False)
        if r is None:
            raise SpecError(src, f"{key}.tilt", "must be {min, max} or {min, max, step} (degrees), not num")
        ranges.append(("tilt", r))
    ct_raw = c.get("type", "point")
    ct_list = ct_raw if isinstance(ct_raw, list) else [ct_raw]
    cts = []
    for i, t in enumerate(ct_list):
        k = f"{key}.contact.type" + (f"[{i}]" if isinstance(ct_raw, list) else "")
        cts.append(parse_contact_type(t, src, k))
    if not cts or len(set(cts)) != len(cts):
        raise SpecError(src, f"{key}.contact.type",
                        f"must be a contact type or a list of distinct ones, got {show(ct_raw)}")
    radius = _positive(c.get("radius", 15), src, f"{key}.contact.radius", allow_zero=True)
    height = _positive(c.get("height", 60), src, f"{key}.contact.height")
    pitch = parse_number(d.get("pitch", 10), src, f"{key}.pitch")
    if pitch == 0:
        raise SpecError(src, f"{key}.pitch", "must be non-zero (a helical pair of pitch 0 is type R)")
    rd = dict(ranges)
    top_len = rd["length"].high if "length" in rd else max(lengths)
    low_height = rd["contact.height"].low if "contact.height" in rd else height
    if any(float(L) >= float(low_height) for L in lengths) or float(top_len) >= float(low_height):
        raise SpecError(
            src, f"{key}.length", f"every finger length must be below the contact height {height}, "
            f"got {[str(x) for x in lengths] if 'length' not in rd else 'max ' + str(top_len)}"
        )
    limits = _limits(d["limits"], src, f"{key}.limits", seen) if "limits" in d else ()
    return FingerOptions(tuple(seen), axes, lengths, tuple(cts), radius, height, pitch, slot_axes, tuple(ranges),
                         limits)


def _limit_pair(v: Any, kind: str, src: str, key: str) -> tuple[Num, Num] | tuple[tuple[Num, Num], ...]:
    """One joint's limits from the file (degrees for rotations) to hand-file units (radians)."""
    unit = "space units" if kind == "P" else "degrees"
    if kind == "U":
        if not isinstance(v, list) or len(v) != 2 or not all(isinstance(x, list) for x in v):
            raise SpecError(src, key, "must be [[lower, upper], [lower, upper]] (one pair per rotation of the U joint, "
                            f"degrees), got {show(v)}")
        return tuple(_limit_pair(x, "R", src, f"{key}[{i}]") for i, x in enumerate(v))
    rule = f"must be [lower, upper] in {unit} with lower <= 0 <= upper (travel from the reference pose)"
    if not isinstance(v, list) or len(v) != 2 or any(isinstance(x, (list, dict)) for x in v):
        raise SpecError(src, key, f"{rule}, got {show(v)}")
    lo, hi = (parse_number(x, src, f"{key}[{i}]") for i, x in enumerate(v))
    if not lo <= 0 <= hi:
        raise SpecError(src, key, f"{rule}, got {show(v)}")
    if lo != -hi:
        # a generated joint's axis sense is arbitrary (x and -x give one design; a palm mirror
        # turns a rotation's sense), so only a travel the same both ways means one thing
        raise SpecError(src, key, f"must be symmetric, [-a, a] (a generated joint's axis sense is arbitrary), "
                        f"got {show(v)}")
    if kind == "P":
        return lo, hi
    if max(-lo, hi) > MAX_ROTATION_LIMIT:
        raise SpecError(src, key, f"rotation limits must lie within +-{MAX_ROTATION_LIMIT} degrees, got {show(v)}")
    return math.radians(float(lo)), math.radians(float(hi))


def _kind_limits(v: Any, src: str, key: str) -> dict[str, tuple]:
    d = check_keys(v, set(_LIMITED_KINDS), src, key)
    return {k: _limit_pair(d[k], k, src, f"{key}.{k}") for k in _LIMITED_KINDS if k in d}


def _limits(v: Any, src: str, key: str, topologies: list[str]) -> tuple[tuple[str, tuple], ...]:
    """``limits``: defaults per joint kind (``R: [-90, 90]``, ``U: [[-60, 60], [-30, 30]]``),
    overridden per topology under ``topologies`` by kind (``{PRR: {P: [-5, 5]}}``) or joint by
    joint (``{RRP: [[-90, 90], null, [0, 20]]}``, ``null``: unlimited).  Per topology, per joint."""
    if not isinstance(v, dict):
        raise SpecError(src, key, "must map joint kinds (R, P, H, U) to [lower, upper], and optionally "
                        f"topologies to their own limits, got {show(v)}")
    d = check_keys(v, set(_LIMITED_KINDS) | {"topologies"}, src, key)
    base = _kind_limits({k: x for k, x in d.items() if k != "topologies"}, src, key)
    per = d.get("topologies", {})
    if not isinstance(per, dict):
        raise SpecError(src, f"{key}.topologies", f"must map topologies to limits, got {show(per)}")
    for t in per:
        if t not in topologies:
            raise SpecError(src, f"{key}.topologies.{t}",
                            f"must be one of the finger's topologies ({', '.join(topologies)}), got {show(t)}")
    out = []
    for t in topologies:
        k = f"{key}.topologies.{t}"
        o = per.get(t)
        if isinstance(o, list):
            if len(o) != len(t):
                raise SpecError(src, k, f"must give one entry per joint of {t} ({len(t)}), got {len(o)}")
            joints = []
            for j, (c, x) in enumerate(zip(t, o)):
                if x is None:
                    joints.append(None)
                elif c not in _LIMITED_KINDS:
                    raise SpecError(src, f"{k}[{j}]", f"a {c} joint takes no limits (give null), got {show(x)}")
                else:
                    joints.append(_limit_pair(x, c, src, f"{k}[{j}]"))
        else:
            kinds = {**base, **(_kind_limits(o, src, k) if o is not None else {})}
            joints = [kinds.get(c) for c in t]
        if any(x is not None for x in joints):
            out.append((t, tuple(joints)))
    return tuple(out)


def _actuation(v: Any, src: str) -> Actuation:
    if isinstance(v, str):
        v = {"policy": v}
    d = check_keys(v, {"policy", "positions", "max"}, src, "actuation", {"policy"})
    pol = d["policy"]
    if pol == "all":
        return Actuation("all")
    if pol == "chosen":
        p = d.get("positions")
        if not isinstance(p, list) or not p or any(isinstance(x, bool) or not isinstance(x, int) for x in p):
            raise SpecError(src, "actuation.positions",
                            f"must be a non-empty list of joint positions (0 = palm side, -1 = last), got {show(p)}")
        if len(set(p)) != len(p):
            raise SpecError(src, "actuation.positions", f"must not repeat a position, got {show(p)}")
        return Actuation("chosen", tuple(p))
    if pol == "budget":
        if "max" not in d:
            raise SpecError(src, "actuation.max", "is required for the budget policy")
        return Actuation("budget", (), _int(d["max"], src, "actuation.max", 0))
    raise SpecError(src, "actuation.policy", f"must be one of all, chosen, budget, got {show(pol)}")


def _requirement(d: dict, name: str, library: bool, src: str, k: str) -> dict:
    """``min_range`` (one-parameter library primitives) or ``min_workspace`` (the others)."""
    out = {}
    for req in ("min_range", "min_workspace"):
        if req not in d:
            continue
        if not library:
            raise SpecError(src, f"{k}.{req}", f"needs a library primitive ({', '.join(LIBRARY)}), "
                            f"got the space's own {name!r}")
        one = DIMENSION[name] == 1
        if (req == "min_range") != one:
            raise SpecError(src, f"{k}.{req}", f"{name} is {'a one-parameter' if one else 'a multi-dimensional'} "
                            f"primitive: give {'min_range' if one else 'min_workspace'}, not {req}")
        out[req] = float(_positive(d[req], src, f"{k}.{req}"))
    return out


def _primitives(v: Any, src: str) -> tuple[PrimitiveSpec, ...]:
    if v is None:
        return ()
    if not isinstance(v, list):
        raise SpecError(src, "primitives", f"must be a list of primitive names or {{name, motion}}, got {show(v)}")
    out: list[PrimitiveSpec] = []
    for i, p in enumerate(v):
        k = f"primitives[{i}]"
        if isinstance(p, str):
            if p not in LIBRARY:
                raise SpecError(src, k,
                                f"unknown primitive {p!r} (known: {', '.join(LIBRARY)}; or give {{name, motion}})")
            out.append(PrimitiveSpec(p, LIBRARY[p].motion))
        elif isinstance(p, dict) and len(p) == 1 and "name" not in p:
            # {lift: {min_range: 10}}: a library primitive with a requirement
            (name, opts), = p.items()
            if name not in LIBRARY:
                raise SpecError(src, f"{k}.{name}", f"unknown primitive {name!r} (known: {', '.join(LIBRARY)}; "
                                "or give {name, motion})")
            d = check_keys(opts, {"min_range", "min_workspace"}, src, f"{k}.{name}")
            out.append(PrimitiveSpec(name, LIBRARY[name].motion, **_requirement(d, name, True, src, f"{k}.{name}")))
        else:
            d = check_keys(p, {"name", "motion", "min_range", "min_workspace"}, src, k, {"name", "motion"})
            name, motion = d["name"], d["motion"]
            if not isinstance(name, str) or not name.isidentifier():
                raise SpecError(src, f"{k}.name", f"must be an identifier, got {show(name)}")
            if not isinstance(motion, str) or not motion.strip():
                raise SpecError(src, f"{k}.motion",
                                f"must be a subgroup expression such as 'R(O, z)*T(z)', got {show(motion)}")
            err = validate_motion(motion)
            if err:
                raise SpecError(src, f"{k}.motion", err)
            lib = name in LIBRARY and LIBRARY[name].motion == motion.strip()
            out.append(PrimitiveSpec(name, motion.strip(), **_requirement(d, name, lib, src, k)))
        if [q.name for q in out].count(out[-1].name) > 1:
            raise SpecError(src, k, f"duplicate primitive name {out[-1].name!r}")
    return tuple(out)


def _constraints(v: Any, src: str, prim_names: set[str], rcols: tuple[str, ...] = ()) -> Constraints:
    if v is None:
        return Constraints()
    ints = {
        "max_actuators", "max_joints", "min_object_dof", "min_controllable_dof",
        "max_uncontrollable_dof", "max_idle_dof", "min_primitives_met",
    }
    bounds = {f"{side}_{c}": (c, -1 if side == "min" else 1) for c in rcols for side in ("min", "max")}
    d = check_keys(v, ints | set(bounds) | {"required_primitives", "allow_reference_singular"}, src, "constraints")
    kw: dict[str, Any] = {k: _int(d[k], src, f"constraints.{k}") for k in ints if k in d}
    ranges = []
    for k in sorted(k for k in d if k in bounds):
        ranges.append((k, *bounds[k], float(parse_number(d[k], src, f"constraints.{k}"))))
    if ranges:
        kw["ranges"] = tuple(ranges)
    if "required_primitives" in d:
        r = d["required_primitives"]
        if not isinstance(r, list) or any(x not in prim_names for x in r):
            raise SpecError(src, "constraints.required_primitives",
                            f"must list names from primitives ({', '.join(sorted(prim_names)) or 'none given'}), "
                            f"got {show(r)}")
        kw["required_primitives"] = tuple(r)
    if "allow_reference_singular" in d:
        if not isinstance(d["allow_reference_singular"], bool):
            raise SpecError(src, "constraints.allow_reference_singular",
                            f"must be true or false, got {show(d['allow_reference_singular'])}")
        kw["allow_reference_singular"] = d["allow_reference_singular"]
    return Constraints(**kw)


def _rank_by(v: Any, src: str, rcols: tuple[str, ...] = ()) -> tuple[RankKey, ...]:
    vals = list(_DEFAULT_RANK) if v is None else v
    if not isinstance(vals, list) or not vals:
        raise SpecError(src, "rank_by",
                        f"must be a non-empty list of columns ('-col' for largest first), got {show(v)}")
    out = []
    for i, c in enumerate(vals):
        if not isinstance(c, str) or c.lstrip("-") not in SCORE_COLUMNS + rcols:
            raise SpecError(src, f"rank_by[{i}]",
                            f"must be a column of {', '.join(SCORE_COLUMNS + rcols)} (prefix '-' for largest first), "
                            f"got {show(c)}")
        out.append(RankKey(c.lstrip("-"), c.startswith("-")))
    return tuple(out)


def _objectives(v: Any, src: str, rcols: tuple[str, ...] = ()) -> tuple[RankKey, ...]:
    if v is None or v == "rank_by":
        return ()
    vals = v if isinstance(v, list) else [v]
    if not vals:
        raise SpecError(src, "objectives",
                        "must be rank_by or a non-empty list of columns ('-col' to maximise), got []")
    out = []
    for i, c in enumerate(vals):
        if not isinstance(c, str) or c.lstrip("-") not in SCORE_COLUMNS + rcols:
            raise SpecError(src, f"objectives[{i}]" if isinstance(v, list) else "objectives",
                            f"unknown objective: must be rank_by or a column of {', '.join(SCORE_COLUMNS + rcols)} "
                            f"(prefix '-' to maximise), got {show(c)}")
        out.append(RankKey(c.lstrip("-"), c.startswith("-")))
    if len({k.column for k in out}) != len(out):
        raise SpecError(src, "objectives", f"must not repeat a column, got {show(v)}")
    return tuple(out)


# ---------------------------------------------------------------------------- loader
def space_from_mapping(data: dict[str, Any], source: str, default_name: str = "space", digest: str = "") -> Space:
    """Validate a parsed design-space mapping and build the :class:`Space`."""
    src = source
    check_keys(data, _TOP_KEYS, src, "", {"fingers"})
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name.strip() or any(c in name for c in "/\\ "):
        raise SpecError(src, "name", f"must be a non-empty name without spaces or slashes, got {show(name)}")
    units = data.get("units", "mm")
    if not isinstance(units, str):
        raise SpecError(src, "units", f"must be a string such as mm, got {show(units)}")
    fingers = data["fingers"]
    if isinstance(fingers, list) and fingers and all(isinstance(f, dict) for f in fingers):
        if "finger" in data or "palm" in data:
            raise SpecError(src, "fingers", "a list of per-finger options fixes each base; drop palm and finger")
        opts, bases = [], []
        for i, fd in enumerate(fingers):
            k = f"fingers[{i}]"
            if not isinstance(fd, dict) or "base" not in fd:
                raise SpecError(src, f"{k}.base", "is required in a list of per-finger options")
            bases.append(parse_vector(fd["base"], src, f"{k}.base"))
            opts.append(_finger(fd, src, k, allow_base=True))
        for i, p in enumerate(bases):
            for j in range(i):
                if all(abs(float(a) - float(b)) < GEOM_TOL for a, b in zip(p, bases[j])):
                    raise SpecError(src, f"fingers[{i}].base",
                                    f"must differ from fingers[{j}].base, got {show([str(c) for c in p])}")
        counts, fixed = (len(bases),), True
        bases_t, opts_t = tuple(bases), tuple(opts)
        palm_ranges, base_angles, base_height = (), (), Fraction(0)
    else:
        counts = _counts(fingers, src)
        if "finger" not in data:
            raise SpecError(src, "finger", "is required (the options every finger draws from)")
        palm = check_keys(data.get("palm", {"bases": {"pattern": "circle", "radius": 30, "count": max(counts)}}),
                          {"bases"}, src, "palm", {"bases"})
        bases_t, palm_ranges, base_angles, base_height = _bases(palm["bases"], src, "palm.bases")
        if max(counts) > len(bases_t):
            raise SpecError(src, "fingers",
                            f"at most {len(bases_t)} fingers fit the {len(bases_t)} bases of palm.bases, "
                            f"got {max(counts)}")
        opts_t = (_finger(data["finger"], src, "finger", allow_base=False),)
        fixed = False
    obj = check_keys(data.get("object", {}), {"reference"}, src, "object")
    reference = parse_vector(obj.get("reference", [0, 0, 60]), src, "object.reference")
    actuation = _actuation(data.get("actuation", "all"), src)
    prims = _primitives(data.get("primitives"), src)
    rcols = range_columns(prims)
    cons = _constraints(data.get("constraints"), src, {p.name for p in prims}, rcols)
    rank = _rank_by(data.get("rank_by"), src, rcols)
    objectives = _objectives(data.get("objectives"), src, rcols)
    top = _int(data.get("top", 20), src, "top", 0)
    seed = _int(data.get("seed", 0), src, "seed", 0)
    sample = data.get("sample")
    if sample is not None:
        sample = _int(sample, src, "sample", 1)
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise SpecError(src, "description", f"must be a string, got {show(desc)}")
    return Space(
        name=name.strip(), source=src, units=units, finger_counts=counts, bases=bases_t,
        finger_options=opts_t, fixed_slots=fixed, reference=reference, actuation=actuation,
        primitives=prims, constraints=cons, rank_by=rank, top=top, seed=seed, sample=sample,
        description=desc.strip(), digest=digest, objectives=objectives, palm_ranges=palm_ranges,
        base_angles=base_angles, base_height=base_height,
    )


def search_only_keys(space: Space) -> list[str]:
    """Key paths of the parameters only ``search`` can draw (continuous ranges, tilts,
    contact and base ranges); empty for a space ``enumerate`` can list."""
    out = [f"palm.bases.{n}" for n, _ in space.palm_ranges]
    for i, fo in enumerate(space.finger_options):
        k = f"fingers[{i}]" if space.fixed_slots else "finger"
        for n, r in fo.ranges:
            if n != "length" or not r.discrete:
                out.append(f"{k}.{n}")
    return out


def _require_discrete(space: Space) -> Space:
    keys = search_only_keys(space)
    if keys:
        raise SpecError(space.source, keys[0], "is a search parameter (a continuous range, a tilt, a contact "
                        f"or base range): run `handsearch search {space.source}`, or give a list or "
                        "{min, max, num} to enumerate it")
    return space


def load_space(path: str | Path, search: bool = False) -> Space:
    """Load and validate a design-space file (``.yaml``, ``.yml`` or ``.toml``).

    Without ``search``, a space with search-only parameters (see :func:`search_only_keys`)
    is refused with a one-line error that says to run ``handsearch search``.
    """
    p = Path(path)
    text = read_text(p, str(path))
    data = parse_text(text, str(path), toml=p.suffix.lower() == ".toml")
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()
    sp = space_from_mapping(data, str(path), default_name=p.stem, digest=digest)
    return sp if search else _require_discrete(sp)


def loads(text: str, source: str = "<string>", toml: bool = False, search: bool = False) -> Space:
    """Load a design space from text (YAML unless ``toml``); ``search`` as :func:`load_space`."""
    digest = hashlib.sha256(text.encode()).hexdigest()
    sp = space_from_mapping(parse_text(text, source, toml=toml), source, "space", digest)
    return sp if search else _require_discrete(sp)
