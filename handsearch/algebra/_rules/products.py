"""Joins ``⟨A, B, …⟩`` and products ``{A}·{B}`` (``·{C}``) when they are subgroups."""

from __future__ import annotations

import numpy as np

from handsearch.algebra._rules.identify import _rank
from handsearch.algebra._rules.inclusion import includes
from handsearch.algebra._rules.intersection import intersect
from handsearch.algebra._rules.parts import (
    _AXIAL,
    _AXIAL_V,
    _anchor,
    _axial,
    _rot,
    _size,
    _split,
    _trans,
    _trans_group,
    _trans_join,
    _trans_vectors,
    _w,
    _zero_vec,
)
from handsearch.algebra.subgroups import D, I, Kind, S, Subgroup
from handsearch.core import geom, screws
from handsearch.core.tolerances import GEOM_TOL, ZERO_ROTATION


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
