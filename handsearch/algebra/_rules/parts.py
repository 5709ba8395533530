"""The exact engine's vocabulary: a subgroup's rotation and translation parts, axial subgroups.

A subgroup's algebra has a rotation part (:func:`_rot`) and a translation part
(:func:`_trans`); over a rotation direction ``u`` its twists ``(u; w)`` are ``_w(g, u) + V``
(see :mod:`handsearch.algebra.rules`), and :func:`_axial` names the subalgebra
``span{(u; w)} + V``.  Shared by the rule families of :mod:`handsearch.algebra._rules`.
"""

from __future__ import annotations

from fractions import Fraction

from handsearch.algebra.subgroups import T2, T3, C, G, H, I, Kind, R, Subgroup, T, X, Y
from handsearch.core import geom

_ZERO = (Fraction(0), Fraction(0), Fraction(0))
_E = tuple(tuple(Fraction(int(i == j)) for j in range(3)) for i in range(3))
_TRANS_ONLY = {Kind.I, Kind.T, Kind.T2, Kind.T3}
_AXIAL = {Kind.R, Kind.H, Kind.C, Kind.G, Kind.Y, Kind.X}
#: translation part of an axial type relative to its axis u: (contains u, contains ⊥u)
_AXIAL_V = {
    Kind.R: (False, False), Kind.H: (False, False), Kind.C: (True, False),
    Kind.G: (False, True), Kind.Y: (False, True), Kind.X: (True, True),
    Kind.S: (False, False), Kind.D: (True, True),
}


def _size(*vs) -> float:
    return max([1.0] + [abs(float(x)) for v in vs for x in v])


def _zero_vec(v, ref: float = 1.0) -> bool:
    return geom.is_zero_vec(v, ref)


def _split(d, u):
    """``d`` as (component along ``u``, component ⊥ ``u``)."""
    ax = geom.scale(geom.dot(d, u) / geom.norm2(u), u)
    return ax, geom.sub(d, ax)


def _anchor(g: Subgroup):
    return g.anchor if g.anchor is not None else g.point


def _rot(g: Subgroup):
    """Rotation part: ``None`` (no rotations), a direction, or ``"all"``."""
    if g.kind in _TRANS_ONLY:
        return None
    if g.kind in _AXIAL:
        return g.direction
    return "all"


def _trans(g: Subgroup):
    """Translation part as ``(shape, vector)`` with shape ``0 | line | plane | all``."""
    k = g.kind
    if k in (Kind.I, Kind.R, Kind.H, Kind.S):
        return ("0", None)
    if k in (Kind.T, Kind.C):
        return ("line", g.direction)
    if k in (Kind.T2, Kind.G, Kind.Y):
        return ("plane", g.direction)
    return ("all", None)


def _w(g: Subgroup, u):
    """A ``w`` with ``(u; w)`` in the algebra of ``g`` (whose rotation part contains u)."""
    k = g.kind
    if k is Kind.D:
        return _ZERO
    if k is Kind.S:
        return geom.cross(g.point, u)
    lam = geom.dot(u, g.direction) / geom.norm2(g.direction)
    if k in (Kind.R, Kind.C, Kind.H):
        w = geom.cross(_anchor(g), g.direction)
        if k is Kind.H:
            w = geom.add(w, geom.scale(g.pitch, g.direction))
        return geom.scale(lam, w)
    if k is Kind.Y:
        return geom.scale(lam * g.pitch, g.direction)
    return _ZERO  # G, X


def _pick_anchor(foot, u, candidates, ref: float):
    for g in candidates:
        p = _anchor(g)
        if g.kind in (Kind.R, Kind.H, Kind.C, Kind.S) and geom.on_line(p, foot, u, ref):
            return p, g.point_label
    return foot, None


def _dir_label(u, candidates):
    for g in candidates:
        if g.direction is not None and g.direction_label and geom.parallel(g.direction, u):
            return g.direction_label
    return None


def _axial(u, w, has_ax: bool, has_perp: bool, candidates) -> Subgroup:
    """The subalgebra ``span{(u; w)} + V`` with ``V`` given by (contains u, contains ⊥u)."""
    uu = geom.norm2(u)
    ref = _size(w, u, *[_anchor(g) for g in candidates if _anchor(g) is not None])
    pitch = geom.dot(w, u) / uu
    if geom.is_zero(pitch, ref):
        pitch = Fraction(0) if isinstance(pitch, Fraction) else 0.0
    dl = _dir_label(u, candidates)
    if has_perp:
        if has_ax:
            return X(u, dl)
        return G(u, dl) if pitch == 0 else Y(u, pitch, dl)
    foot = geom.scale(1 / uu, geom.cross(u, w))
    point, pl = _pick_anchor(foot, u, candidates, ref)
    if has_ax:
        return C(point, u, pl, dl)
    return R(point, u, pl, dl) if pitch == 0 else H(point, u, pitch, pl, dl)


def _trans_group(shape, vec, candidates) -> Subgroup:
    if shape == "0":
        return I()
    if shape == "all":
        return T3()
    dl = _dir_label(vec, candidates)
    return T(vec, dl) if shape == "line" else T2(vec, dl)


def _trans_meet(a, b):
    (sa, va), (sb, vb) = a, b
    if sa == "0" or sb == "all":
        return a
    if sb == "0" or sa == "all":
        return b
    if sa == "line" and sb == "line":
        return a if geom.parallel(va, vb) else ("0", None)
    if sa == "plane" and sb == "plane":
        return a if geom.parallel(va, vb) else ("line", geom.cross(va, vb))
    line, plane = (va, vb) if sa == "line" else (vb, va)
    return ("line", line) if geom.perpendicular(line, plane) else ("0", None)


def _trans_join(a, b):
    (sa, va), (sb, vb) = a, b
    if sa == "0" or sb == "all":
        return b
    if sb == "0" or sa == "all":
        return a
    if sa == "line" and sb == "line":
        return a if geom.parallel(va, vb) else ("plane", geom.cross(va, vb))
    if sa == "plane" and sb == "plane":
        return a if geom.parallel(va, vb) else ("all", None)
    line, plane = (va, vb) if sa == "line" else (vb, va)
    return ("plane", plane) if geom.perpendicular(line, plane) else ("all", None)


def _trans_vectors(shape, vec) -> list[tuple]:
    if shape == "0":
        return []
    if shape == "line":
        return [vec]
    if shape == "plane":
        return list(geom.normal_plane_basis(vec))
    return list(_E)


def _lower(label: str | None) -> str | None:
    return label.lower() if label else None
