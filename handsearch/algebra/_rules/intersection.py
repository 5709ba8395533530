"""Intersection ``{A} ∩ {B}`` (always a subgroup), with the rule used."""

from __future__ import annotations

from handsearch.algebra._rules.inclusion import includes
from handsearch.algebra._rules.parts import (
    _AXIAL_V,
    _axial,
    _lower,
    _rot,
    _size,
    _split,
    _trans,
    _trans_group,
    _trans_meet,
    _w,
    _zero_vec,
)
from handsearch.algebra.subgroups import I, Kind, R, Subgroup
from handsearch.core import geom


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
