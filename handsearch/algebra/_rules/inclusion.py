"""Inclusion ``{A} ⊆ {B}``: every exact twist of ``A``'s algebra is in ``B``'s."""

from __future__ import annotations

from handsearch.algebra._rules.parts import (
    _AXIAL_V,
    _E,
    _ZERO,
    _anchor,
    _rot,
    _size,
    _split,
    _trans,
    _w,
    _zero_vec,
)
from handsearch.algebra.subgroups import Kind, Subgroup
from handsearch.core import geom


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
