"""The subgroup algebra: inclusion, intersection, join and products of Hervé's subgroups.

Everything here works on :class:`~handsearch.algebra.subgroups.Subgroup` values with exact
geometry (``Fraction``) where the inputs are exact, and is derived from the Lie
algebras rather than copied from a table, so every degenerate case (parallel or
coincident axes, a point on an axis, equal points, equal pitches) comes out right:

* :func:`includes` -- ``{A} ⊆ {B}`` (Hervé's inclusion table);
* :func:`intersect` -- ``{A} ∩ {B}``, always a subgroup (§1.4), with the rule used;
* :func:`join` -- the smallest subgroup ``⟨A, B, …⟩`` containing the arguments;
* :func:`product`, :func:`product3` -- ``{A}·{B}`` (``·{C}``) when that set *is* a
  subgroup, else ``None`` (§1.3);
* :func:`generated`, :func:`identify` -- the numeric side: the Lie-algebra closure of
  float twists, and the subgroup (in the paper's notation) whose algebra a span is.

How the exact engine works.  Every subgroup's algebra has a *rotation part* (the
projection on ω: ``0``, a line ``span(u)`` or all of R³) and a *translation part*
``V`` (its pure translations).  Over a common rotation direction ``u`` the twists of
the form ``(u; w)`` in the algebra are an affine set ``w + V``; two such sets meet iff
``w_b − w_a ∈ V_a + V_b``, and a subalgebra with rotation part ``span(u)`` is one of
``R H C G Y X`` according to whether ``V`` contains ``u`` and/or the plane ``⊥ u``
(the only subspaces invariant under rotation about ``u``).

Examples
--------
>>> from handsearch.algebra.subgroups import G, R, S, T
>>> intersect_with_rule(S((0, 0, 0), "C1"), S((0, 2, 0), "C2"))
(Subgroup({R(C1, c1c2)}), '{S(C1)} ∩ {S(C2)} = {R(C1, c1c2)} (two distinct centres)')
>>> intersect(G((1, 0, 0)), G((0, 1, 0)))
Subgroup({T(z)})
>>> product(R((0, 0, 0), (0, 0, 1)), T((0, 0, 1)))
Subgroup({C((0, 0, 0), z)})
>>> product(R((0, 0, 0), (0, 0, 1)), R((1, 0, 0), (0, 0, 1))) is None
True
>>> product3(R((0, 0, 0), (0, 0, 1)), R((1, 0, 0), (0, 0, 1)), R((0, 1, 0), (0, 0, 1)))
Subgroup({G(z)})
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from handsearch.algebra.subgroups import T2, T3, C, D, G, H, I, Kind, R, S, Subgroup, T, X, Y
from handsearch.core import geom, screws
from handsearch.core.tolerances import GEOM_TOL, RANK_TOL, ZERO_ROTATION

__all__ = [
    "generated",
    "identify",
    "includes",
    "intersect",
    "intersect_with_rule",
    "join",
    "product",
    "product3",
    "product3_with_rule",
    "product_with_rule",
]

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


# ---------------------------------------------------------------- small exact helpers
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


def _exact_basis(g: Subgroup) -> list[tuple]:
    """Exact twists ``(ω, v)`` (pairs of 3-tuples) spanning the algebra of ``g``."""
    k, u = g.kind, g.direction
    if k is Kind.I:
        return []
    if k is Kind.D:
        return [(e, _ZERO) for e in _E] + [(_ZERO, e) for e in _E]
    if k is Kind.S:
        return [(e, geom.cross(g.point, e)) for e in _E]
    if k is Kind.T3:
        return [(_ZERO, e) for e in _E]
    if k is Kind.T:
        return [(_ZERO, u)]
    if k in (Kind.R, Kind.H, Kind.C):
        out = [(u, _w(g, u))]
        return out + [(_ZERO, u)] if k is Kind.C else out
    if k is Kind.T2:
        return [(_ZERO, t) for t in geom.normal_plane_basis(u)]
    if k in (Kind.G, Kind.Y):
        return [(u, _w(g, u))] + [(_ZERO, t) for t in geom.normal_plane_basis(u)]
    if k is Kind.X:
        return [(u, _ZERO)] + [(_ZERO, e) for e in _E]
    raise AssertionError(k)


def _in_trans(v, shape, vec, ref: float) -> bool:
    if shape == "0":
        return _zero_vec(v, ref)
    if shape == "line":
        return _zero_vec(geom.cross(v, vec), ref * _size(vec))
    if shape == "plane":
        return geom.is_zero(geom.dot(v, vec), ref * _size(vec))
    return True


def _member(g: Subgroup, om, v) -> bool:
    """The exact twist ``(om; v)`` lies in the Lie algebra of ``g``."""
    ref = _size(om, v, _anchor(g) or _ZERO, g.direction or _ZERO)
    rot = _rot(g)
    if _zero_vec(om, ref) or rot is None:
        return _zero_vec(om, ref) and _in_trans(v, *_trans(g), ref)
    if rot == "all":
        return g.kind is Kind.D or _zero_vec(geom.sub(v, geom.cross(g.point, om)), ref)
    u = rot
    if not geom.parallel(om, u):
        return False
    lam = geom.dot(om, u) / geom.norm2(u)
    r = geom.sub(v, geom.scale(lam, _w(g, u)))
    ax, perp = _split(r, u)
    has_ax, has_perp = _AXIAL_V[g.kind]
    return (has_ax or _zero_vec(ax, ref)) and (has_perp or _zero_vec(perp, ref))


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


# ---------------------------------------------------------------- inclusion
def includes(a: Subgroup, b: Subgroup) -> bool:
    """Whether ``{a} ⊆ {b}`` (Hervé's inclusion table): every twist of ``a``'s algebra is in ``b``'s.

    Examples
    --------
    >>> from handsearch.algebra.subgroups import C, G, H, R, S, T, X, Y
    >>> includes(R((0, 0, 0), (0, 0, 1)), S((0, 0, 5)))      # centre on the axis
    True
    >>> includes(R((1, 0, 0), (0, 0, 1)), S((0, 0, 5)))
    False
    >>> includes(H((1, 0, 0), (0, 0, 1), 2), C((1, 0, 7), (0, 0, -1)))
    True
    >>> includes(T((1, 1, 0)), Y((0, 0, 1), 2)), includes(G((0, 0, 1)), X((0, 0, 2)))
    (True, True)
    """
    if a.dim > b.dim:
        return False
    return all(_member(b, om, v) for om, v in _exact_basis(a))


# ---------------------------------------------------------------- intersection
def intersect(a: Subgroup, b: Subgroup) -> Subgroup:
    """The subgroup ``{a} ∩ {b}`` (Hervé's intersection table); ``{I}`` when they share nothing.

    Examples
    --------
    >>> from handsearch.algebra.subgroups import C, G, S, X, Y
    >>> intersect(G((0, 1, 0), "y"), S((0, 0, 60), "C3"))
    Subgroup({R(C3, y)})
    >>> intersect(C((0, 0, 0), (0, 0, 1)), C((1, 0, 0), (0, 0, 1)))   # parallel lines
    Subgroup({T(z)})
    >>> intersect(Y((0, 0, 1), 1), Y((0, 0, 1), 2))
    Subgroup({T2(z)})
    """
    return intersect_with_rule(a, b)[0]


def intersect_with_rule(a: Subgroup, b: Subgroup) -> tuple[Subgroup, str]:
    """``{a} ∩ {b}`` and the rule used, as a sentence in the paper's notation.

    Examples
    --------
    >>> from handsearch.algebra.subgroups import G, R
    >>> intersect_with_rule(R((0, 0, 0), (0, 0, 1)), G((1, 0, 0)))[1]
    '{R((0, 0, 0), z)} ∩ {G(x)} = {I} (rotation axes not parallel; no common translation)'
    """
    res, why = _intersect(a, b)
    return res, f"{a} ∩ {b} = {res} ({why})"


def _intersect(a: Subgroup, b: Subgroup) -> tuple[Subgroup, str]:
    if a == b:
        return a, "equal subgroups"
    if a.kind is Kind.I or b.kind is Kind.I:
        return I(), "the identity meets everything in itself"
    if includes(a, b):
        return a, f"{a} ⊆ {b}"
    if includes(b, a):
        return b, f"{b} ⊆ {a}"
    cands = (a, b)
    if a.kind is Kind.S and b.kind is Kind.S:
        dl = _lower(a.point_label) + _lower(b.point_label) if a.point_label and b.point_label else None
        return R(a.anchor, geom.sub(b.anchor, a.anchor), a.point_label, dl), "two distinct centres"
    ra, rb = _rot(a), _rot(b)
    u = None
    if ra is None or rb is None:
        why = f"{a if ra is None else b} has no rotations"
    elif ra == "all":
        u = rb
    elif rb == "all" or geom.parallel(ra, rb):
        u = ra
    else:
        why = "rotation axes not parallel"
    if u is not None:
        wa, wb = _w(a, u), _w(b, u)
        (axa, pa), (axb, pb) = _AXIAL_V[a.kind], _AXIAL_V[b.kind]
        ref = _size(wa, wb, u)
        d_ax, d_perp = _split(geom.sub(wb, wa), u)
        ax_ok = axa or axb or _zero_vec(d_ax, ref)
        perp_ok = pa or pb or _zero_vec(d_perp, ref)
        if ax_ok and perp_ok:
            w = wa
            if axa:
                w = geom.add(w, d_ax)
            if pa:
                w = geom.add(w, d_perp)
            res = _axial(u, w, axa and axb, pa and pb, cands)
            return res, _meet_reason(a, b, res)
        if a.kind is Kind.S or b.kind is Kind.S:
            why = "centre off the axis"
        elif not perp_ok:
            why = "parallel axes on distinct lines"
        else:
            why = "parallel axes with unequal pitches"
    res = _trans_group(*_trans_meet(_trans(a), _trans(b)), cands)
    tail = "no common translation" if res.kind is Kind.I else "common translations only"
    return res, f"{why}; {tail}"


def _meet_reason(a: Subgroup, b: Subgroup, res: Subgroup) -> str:
    k = res.kind
    if k is Kind.R and Kind.S in (a.kind, b.kind):
        return "centre on the axis" if Kind.G not in (a.kind, b.kind) else "rotation about the centre"
    if k is Kind.R:
        return "rotations about the common axis"
    if k is Kind.H:
        return "same screw axis and pitch"
    if k is Kind.C:
        return "same line"
    return "parallel axes"


# ---------------------------------------------------------------- join
def join(*groups: Subgroup) -> Subgroup:
    """The smallest subgroup ``⟨A, B, …⟩`` containing all arguments (``{I}`` for none).

    Its algebra is the Lie-algebra closure of the arguments' algebras.

    Examples
    --------
    >>> from handsearch.algebra.subgroups import R, T
    >>> join(R((0, 0, 0), (0, 0, 1)), R((1, 0, 0), (0, 0, 1)))
    Subgroup({G(z)})
    >>> join(R((0, 0, 0), (0, 0, 1), "N"), R((0, 0, 0), (1, 0, 0)))
    Subgroup({S(N)})
    >>> join(R((0, 0, 0), (0, 0, 1)), R((0, 1, 0), (1, 0, 0)))     # skew axes
    Subgroup({D})
    >>> join(T((1, 0, 0)), T((0, 1, 0)))
    Subgroup({T2(z)})
    """
    out = I()
    for g in groups:
        out = _join2(out, g)
    return out


def _join2(a: Subgroup, b: Subgroup) -> Subgroup:
    if includes(b, a):
        return a
    if includes(a, b):
        return b
    cands = (a, b)
    ra, rb = _rot(a), _rot(b)
    if ra is None and rb is None:
        return _trans_group(*_trans_join(_trans(a), _trans(b)), cands)
    if ra != "all" and rb != "all" and (ra is None or rb is None or geom.parallel(ra, rb)):
        u = ra if ra is not None else rb
        has_ax = has_perp = False
        ws, vecs = [], []
        for g in cands:
            if g.kind in _AXIAL:
                ax, perp = _AXIAL_V[g.kind]
                has_ax, has_perp = has_ax or ax, has_perp or perp
                ws.append(_w(g, u))
            else:
                vecs += _trans_vectors(*_trans(g))
        if len(ws) == 2:
            vecs.append(geom.sub(ws[1], ws[0]))
        ref = _size(u, *ws, *vecs)
        for t in vecs:
            d_ax, d_perp = _split(t, u)
            has_ax = has_ax or not _zero_vec(d_ax, ref)
            has_perp = has_perp or not _zero_vec(d_perp, ref)
        return _axial(u, ws[0], has_ax, has_perp, cands)
    # full rotation part: S(P) if both fix a common point P, else D
    if a.kind is Kind.R and b.kind is Kind.R:
        p, q, u, v = _anchor(a), _anchor(b), a.direction, b.direction
        n = geom.cross(u, v)
        ref = _size(p, q, u, v)
        if geom.is_zero(geom.dot(geom.sub(q, p), n), ref * _size(n)):
            t = geom.dot(geom.cross(geom.sub(q, p), v), n) / geom.norm2(n)
            pt = geom.add(p, geom.scale(t, u))
            label = None
            for g in cands:
                if geom.same_point(_anchor(g), pt, ref):
                    pt, label = _anchor(g), g.point_label
                    break
            return S(pt, label)
    return D()


# ---------------------------------------------------------------- products
def product(a: Subgroup, b: Subgroup) -> Subgroup | None:
    """``{a}·{b}`` if that set is a subgroup (then it is ``⟨a, b⟩``), else ``None``.

    The product of two subgroups is a subgroup iff
    ``dim a + dim b − dim(a ∩ b) = dim ⟨a, b⟩`` (a fact of Lie subgroups).

    Examples
    --------
    >>> from handsearch.algebra.subgroups import G, R, S, T, T2, T3, X
    >>> product(R((0, 0, 0), (0, 0, 1)), T2((0, 0, 1)))
    Subgroup({G(z)})
    >>> product(G((0, 0, 1)), T((0, 1, 1)))
    Subgroup({X(z)})
    >>> product(T3(), S((1, 2, 3)))
    Subgroup({D})
    >>> product(S((0, 0, 0), "N"), R((0, 0, 0), (1, 1, 0)))       # absorption
    Subgroup({S(N)})
    >>> product(X((1, 0, 0)), X((0, 1, 0))) is None                 # 5-D, not a group
    True
    """
    return product_with_rule(a, b)[0]


def product_with_rule(a: Subgroup, b: Subgroup) -> tuple[Subgroup | None, str]:
    """``product(a, b)`` and the rule used, as a sentence.

    Examples
    --------
    >>> from handsearch.algebra.subgroups import R, T
    >>> product_with_rule(R((0, 0, 0), (0, 0, 1)), T((1, 0, 0)))[1]
    '{R((0, 0, 0), z)}·{T(x)} is not a subgroup (dim 1 + 1 − dim {I} = 2 < dim {G(z)} = 3)'
    """
    if includes(a, b):
        return b, f"{a}·{b} = {b} (absorption: {a} ⊆ {b})"
    if includes(b, a):
        return a, f"{a}·{b} = {a} (absorption: {b} ⊆ {a})"
    k = join(a, b)
    i = intersect(a, b)
    n = a.dim + b.dim - i.dim
    count = f"dim {a.dim} + {b.dim} − dim {i} = {n}"
    if n == k.dim:
        return k, f"{a}·{b} = {k} ({count} = dim {k})"
    return None, f"{a}·{b} is not a subgroup ({count} < dim {k} = {k.dim})"


def product3(a: Subgroup, b: Subgroup, c: Subgroup) -> Subgroup | None:
    """``{a}·{b}·{c}`` if that set is a subgroup of its dimension, else ``None``.

    If ``{a}·{b}`` or ``{b}·{c}`` is a subgroup the question reduces to :func:`product`.
    Otherwise the result is ``⟨a, b, c⟩`` when the product set has that dimension at a
    generic configuration (checked with the rank of the product map at a few fixed
    pseudo-random configurations).  This covers three parallel revolutes (``{G(u)}``),
    three concurrent rotations (``{S(N)}``), three parallel helicals of equal pitch
    (``{Y(u, p)}``), PRP, SPS (``{D}``), ...

    Degenerate cases, as the numeric check gives them:

    * two *adjacent* coaxial factors collapse (``R_N R_N R_M = R_N R_M``, 2-D: ``None``),
      but the first and third coaxial (``R_N R_M R_N``, like proper Euler angles
      ``R_z R_x R_z``) still give ``{G(u)}`` (``{S(N)}``);
    * with collinear centres (or coplanar concurrent directions) the product set is
      ``{G(u)}`` (``{S(N)}``) of full dimension, but the reference pose is singular and
      the identity lies on the boundary of the reachable set (a workspace limit).

    Examples
    --------
    >>> from handsearch.algebra.subgroups import H, R, T
    >>> z = (0, 0, 1)
    >>> product3(R((0, 0, 0), z), R((1, 0, 0), z), R((0, 0, 0), z))   # 1st, 3rd coaxial
    Subgroup({G(z)})
    >>> product3(R((0, 0, 0), z), R((0, 0, 0), z), R((1, 0, 0), z)) is None
    True
    >>> product3(R((0, 0, 0), z, "N"), R((0, 0, 0), (1, 0, 0)), R((0, 0, 0), (0, 1, 0)))
    Subgroup({S(N)})
    >>> product3(H((0, 0, 0), z, 1), H((1, 0, 0), z, 1), H((0, 1, 0), z, 1))
    Subgroup({Y(z, 1)})
    >>> product3(H((0, 0, 0), z, 1), H((1, 0, 0), z, 2), H((0, 1, 0), z, 1)) is None
    True
    """
    return product3_with_rule(a, b, c)[0]


def product3_with_rule(a: Subgroup, b: Subgroup, c: Subgroup) -> tuple[Subgroup | None, str]:
    """``product3(a, b, c)`` and the rule used, as a sentence."""
    ab, rule_ab = product_with_rule(a, b)
    if ab is not None:
        res, rule = product_with_rule(ab, c)
        return res, f"{rule_ab}; {rule}"
    bc, rule_bc = product_with_rule(b, c)
    if bc is not None:
        res, rule = product_with_rule(a, bc)
        return res, f"{rule_bc}; {rule}"
    k = join(a, b, c)
    n = _generic_rank((a, b, c))
    text = f"{a}·{b}·{c}"
    if n == k.dim:
        return k, f"{text} = {k} ({_three_name(a, b, c)}generic dimension {n} = dim {k})"
    return None, f"{text} is not a subgroup (generic dimension {n} < dim {k} = {k.dim})"


def _three_name(*gs: Subgroup) -> str:
    kinds = {g.kind for g in gs}
    if kinds <= {Kind.R, Kind.H} and all(geom.parallel(g.direction, gs[0].direction) for g in gs):
        return "three parallel revolutes; " if kinds == {Kind.R} else "three parallel helicals; "
    if kinds == {Kind.R}:
        return "three concurrent rotations; "
    return ""


def _generic_rank(factors, samples: int = 3, seed: int = 20240607) -> int:
    """Rank of the product map of subgroups at generic (pseudo-random) configurations."""
    rng = np.random.default_rng(seed)
    bases = [f.basis() for f in factors]
    length = max([1.0] + [float(np.abs(b[:, 3:]).max()) for b in bases if b.size])
    scale = np.diag([1.0, 1.0, 1.0] + [1.0 / length] * 3)
    best = 0
    for _ in range(samples):
        g = np.eye(4)
        cols = []
        for b in bases:
            if not b.size:
                continue
            cols.append(b @ screws.adjoint(g).T)
            c = rng.uniform(-1.0, 1.0, len(b))
            c *= np.where(np.abs(b[:, :3]).max(axis=1) < ZERO_ROTATION, length, 1.0)
            g = g @ screws.exp6(c @ b)
        if cols:
            best = max(best, _rank(np.vstack(cols) @ scale, GEOM_TOL))
    return best


# ---------------------------------------------------------------- numerics
def _rank(m: np.ndarray, tol: float) -> int:
    if m.size == 0:
        return 0
    s = np.linalg.svd(m, compute_uv=False)
    return int(np.sum(s > tol * max(1.0, s[0])))


def _span(m: np.ndarray, tol: float) -> np.ndarray:
    """Orthonormal rows spanning the row space of ``m``."""
    m = np.asarray(m, dtype=float).reshape(-1, 6)
    if m.size == 0:
        return np.zeros((0, 6))
    _, s, vt = np.linalg.svd(m, full_matrices=False)
    return vt[: int(np.sum(s > tol * max(1.0, s[0])))]


def generated(twists: np.ndarray, tol: float = GEOM_TOL) -> np.ndarray:
    """Orthonormal basis (rows) of the Lie algebra generated by float twists ``(ω, v)``.

    The span of ``twists`` is closed under the bracket :func:`~handsearch.core.screws.bracket`.

    Examples
    --------
    >>> import numpy as np
    >>> from handsearch.algebra.subgroups import R
    >>> z = (0, 0, 1)
    >>> two = np.vstack([R((0, 0, 0), z).basis(), R((1, 0, 0), z).basis()])
    >>> generated(two).shape          # two parallel revolutes generate {G(z)}
    (3, 6)
    """
    b = _span(twists, tol)
    while True:
        new = [screws.bracket(x, y) for i, x in enumerate(b) for y in b[i + 1 :]]
        nb = _span(np.vstack([b] + [np.array(new).reshape(-1, 6)]), tol)
        if len(nb) == len(b):
            return b
        b = nb


def _snap(x: float, tol: float = GEOM_TOL):
    f = Fraction(float(x)).limit_denominator(1000)
    return f if abs(float(f) - x) <= tol * max(1.0, abs(x)) else float(x)


def _snap_vec(v, tol: float = GEOM_TOL) -> tuple:
    return tuple(_snap(x, tol) for x in v)


def _snap_dir(u) -> tuple:
    u = np.asarray(u, dtype=float)
    u = u / u[int(np.argmax(np.abs(u) > GEOM_TOL * np.abs(u).max()))]
    return _snap_vec(u)


def _named_dir_label(u, points) -> str | None:
    names = list(points)
    for i, p in enumerate(names):
        for q in names[i + 1 :]:
            d = geom.to_float(geom.sub(geom.vec(points[q]), geom.vec(points[p])))
            if np.linalg.norm(d) > 0 and np.linalg.norm(np.cross(d / np.linalg.norm(d), u)) < GEOM_TOL:
                return p.lower() + q.lower()
    return None


def identify(
    twists: np.ndarray, points: dict[str, tuple] | None = None, tol: float = RANK_TOL
) -> Subgroup | None:
    """The subgroup whose Lie algebra is the span of ``twists`` (rows ``(ω, v)``), or None.

    Geometry is recovered in the canonical form: directions and pitches within 1e-9 of a
    simple rational become exact ``Fraction`` values; a line's point (or a centre) is a
    named point of ``points`` lying on it (and named after it) when there is one.  A
    direction that is not a coordinate axis but is parallel to the line through two named
    points ``C1``, ``C2`` is labelled ``c1c2``.

    Examples
    --------
    >>> import numpy as np
    >>> from handsearch.algebra.subgroups import G, R, S
    >>> two_centres = np.vstack([S((0, 0, 0)).basis(), S((0, 2, 0)).basis()])
    >>> identify(two_centres) is None, identify(generated(two_centres))   # 5-D span
    (True, Subgroup({D}))
    >>> pts = {"C1": (0, 0, 0), "C2": (0, 2, 1)}
    >>> identify(R((0, 4, 2), (0, 2, 1)).basis(), pts)
    Subgroup({R(C1, c1c2)})
    >>> identify(np.array([[0, 0, 1.0, 0, 0, 0], [0, 1.0, 0, 0, 0, 0]])) is None
    True
    """
    points = points or {}
    b = _span(twists, tol)
    k = len(b)
    if k == 0:
        return I()
    if k == 6:
        return D()
    om = b[:, :3]
    r_w = _rank(om, tol)
    if r_w == 0:
        if k == 3:
            cand = T3()
        elif k == 1:
            cand = T(_snap_dir(b[0, 3:]))
        else:
            cand = T2(_snap_dir(np.cross(b[0, 3:], b[1, 3:])))
    elif r_w == 1:
        u = np.linalg.svd(om)[2][0]
        c = np.linalg.lstsq(om.T, u, rcond=None)[0]
        w = (c @ b)[3:]
        cand = _identify_axial(u, w, k, points, tol)
    elif r_w == 3 and k == 3:
        a = np.vstack([-screws.hat3(x) for x in om])
        n = np.linalg.lstsq(a, b[:, 3:].reshape(-1), rcond=None)[0]
        scale = max(1.0, float(np.abs(n).max()))
        for name, p in points.items():
            if np.linalg.norm(geom.to_float(geom.vec(p)) - n) <= tol * scale:
                cand = S(geom.vec(p), name)
                break
        else:
            cand = S(_snap_vec(n, GEOM_TOL * scale))
    else:
        return None
    if cand.dim != k or _rank(np.vstack([b, cand.basis()]), tol) != k:
        return None
    return cand


def _identify_axial(u, w, k, points, tol) -> Subgroup:
    """Candidate R/H/C/G/Y/X from the rotation direction ``u`` (unit) and ``(u; w)``."""
    direc = _snap_dir(u)
    uf = geom.to_float(direc)
    w = w * float(uf @ u)  # the w for ω = uf, the canonical direction
    uu = float(uf @ uf)
    pitch = float(w @ uf) / uu
    foot = np.cross(uf, w) / uu
    scale = max(1.0, float(np.abs(foot).max()))
    p_exact = 0 if abs(pitch) <= tol * scale else _snap(pitch, GEOM_TOL * scale)
    dl = None if _is_axis(u) else _named_dir_label(u, points)
    if k >= 3:  # G, Y, X: no line
        if k == 4:
            return X(direc, dl)
        return G(direc, dl) if p_exact == 0 else Y(direc, p_exact, dl)
    pt, pl = _snap_vec(foot, GEOM_TOL * scale), None
    for name, p in points.items():
        q = geom.to_float(geom.vec(p))
        if np.linalg.norm(np.cross(q - foot, u)) <= tol * max(scale, float(np.abs(q).max())):
            pt, pl = geom.vec(p), name
            break
    if k == 2:
        return C(pt, direc, pl, dl)
    return R(pt, direc, pl, dl) if p_exact == 0 else H(pt, direc, p_exact, pl, dl)


def _is_axis(u) -> bool:
    return bool(np.isclose(np.abs(u).max(), 1.0, atol=GEOM_TOL))
