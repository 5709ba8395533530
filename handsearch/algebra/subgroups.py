"""Hervé's displacement subgroups as frozen values, and ordered products of them.

The twelve types of Hervé (1978, 1999), with the paper's notation as ``str``::

    {I} {R(N, u)} {T(u)} {H(N, u, p)} {C(N, u)} {T2(n)} {T3} {G(n)} {Y(n, p)} {S(N)} {X(n)} {D}

Geometry is kept exact when given exactly (``Fraction``) and is stored in a
*canonical form*: directions are sense-free (first non-zero component 1), a line's
point is its foot from the origin, so ``{R(N, u)} == {R(M, -u)}`` whenever ``M`` is on
the axis, and ``{G(u)} == {G(-u)}``.  Labels (``C1``, ``c1c2``, ``y``) only affect printing.

:class:`S2` is the two-rotation submanifold ``{R(N, a)}·{R(N, b)}`` (not a subgroup), and
:class:`Product` an ordered product of factors (palm side first).

Examples
--------
>>> from fractions import Fraction as F
>>> r1 = R((F(0), F(0), F(60)), (F(0), F(1), F(0)), point_label="C1")
>>> r2 = R((F(0), F(7), F(60)), (F(0), F(-2), F(0)))
>>> r1 == r2, str(r1)
(True, '{R(C1, y)}')
>>> G((0, 0, -1)) == G((0, 0, 3)), G((0, 0, 1)).dim
(True, 3)
>>> p = Product((G((0, 1, 0)), r1))
>>> str(p), p.dim_bound
('{G(y)}·{R(C1, y)}', 4)
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from handsearch.core import geom, screws
from handsearch.core.tolerances import GEOM_TOL

__all__ = [
    "S2",
    "T2",
    "T3",
    "C",
    "D",
    "G",
    "H",
    "I",
    "Kind",
    "Product",
    "R",
    "S",
    "Subgroup",
    "T",
    "X",
    "Y",
    "axis_label",
    "point_text",
]


class Kind(enum.Enum):
    """The twelve types of continuous displacement subgroups."""

    I = "I"
    R = "R"  #: rotation about a line
    T = "T"  #: translation along a direction
    H = "H"  #: helical motion (line, pitch)
    C = "C"  #: cylindrical motion (line)
    T2 = "T2"  #: planar translations normal to n
    T3 = "T3"  #: all translations
    G = "G"  #: planar gliding normal to n
    Y = "Y"  #: translating screw (direction n, pitch)
    S = "S"  #: spherical rotations about a point
    X = "X"  #: Schoenflies motions (axis direction n)
    D = "D"  #: all displacements

    @property
    def dim(self) -> int:
        return _DIM[self]


_DIM = {
    Kind.I: 0, Kind.R: 1, Kind.T: 1, Kind.H: 1, Kind.C: 2, Kind.T2: 2,
    Kind.T3: 3, Kind.G: 3, Kind.Y: 3, Kind.S: 3, Kind.X: 4, Kind.D: 6,
}
_HAS_POINT = {Kind.R, Kind.H, Kind.C, Kind.S}
_HAS_LINE = {Kind.R, Kind.H, Kind.C}
_HAS_DIR = {Kind.R, Kind.T, Kind.H, Kind.C, Kind.T2, Kind.G, Kind.Y, Kind.X}
_HAS_PITCH = {Kind.H, Kind.Y}

_AXIS_NAMES = {(1, 0, 0): "x", (0, 1, 0): "y", (0, 0, 1): "z"}


def axis_label(d) -> str:
    """``x``, ``y``, ``z`` for coordinate directions (either sense), else the vector.

    Float components below ``GEOM_TOL`` of the largest print as ``0`` (round-off, not
    geometry: ``1e-56`` would not even parse back).

    >>> axis_label((0.7071067811865475, 0.7071067811865475, 1.4e-56))
    '(1, 1, 0)'
    """
    c = geom.canonical_direction(d)
    for k, name in _AXIS_NAMES.items():
        if geom.parallel(c, k):
            return name
    big = max(abs(float(x)) for x in c)
    c = tuple(0 if isinstance(x, float) and abs(x) < GEOM_TOL * big else x for x in c)
    return "(" + ", ".join(geom.fmt_num(x) for x in c) + ")"


def point_text(p) -> str:
    """A point as printed in motions: its exact or short decimal coordinates."""
    return "(" + ", ".join(geom.fmt_num(x) for x in p) + ")"


@dataclass(frozen=True, slots=True, eq=False)
class Subgroup:
    """One displacement subgroup with canonical geometric parameters.

    Build with the constructors :func:`R`, :func:`T`, :func:`G`, ... rather than directly.
    ``anchor`` is the point as given (printing, numeric basis); ``point`` the canonical one.
    """

    kind: Kind
    point: tuple | None = None
    direction: tuple | None = None
    pitch: Fraction | float | None = None
    anchor: tuple | None = field(default=None, compare=False)
    point_label: str | None = field(default=None, compare=False)
    direction_label: str | None = field(default=None, compare=False)

    # -- identity --------------------------------------------------------------------
    @property
    def dim(self) -> int:
        return self.kind.dim

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Subgroup) or other.kind is not self.kind:
            return False
        k = self.kind
        if k in _HAS_DIR and not geom.parallel(self.direction, other.direction):
            return False
        if k in _HAS_PITCH and not geom.is_zero(self.pitch - other.pitch, 1.0):
            return False
        if k is Kind.S and not geom.same_point(self.point, other.point, _ref(self.point)):
            return False
        return not (k in _HAS_LINE
                    and not geom.on_line(other.point, self.point, self.direction, _ref(self.point, other.point)))

    def __hash__(self) -> int:
        return hash(self.kind)

    # -- printing --------------------------------------------------------------------
    def _dir_text(self) -> str:
        return self.direction_label or axis_label(self.direction)

    def _pt_text(self) -> str:
        return self.point_label or point_text(self.anchor if self.anchor is not None else self.point)

    def args_text(self) -> list[str]:
        k = self.kind
        args: list[str] = []
        if k in _HAS_POINT:
            args.append(self._pt_text())
        if k in _HAS_DIR:
            args.append(self._dir_text())
        if k in _HAS_PITCH:
            args.append(geom.fmt_num(self.pitch))
        return args

    def __str__(self) -> str:
        args = self.args_text()
        return "{" + self.kind.value + (f"({', '.join(args)})" if args else "") + "}"

    def __repr__(self) -> str:
        return f"Subgroup({self!s})"

    # -- numerics --------------------------------------------------------------------
    def basis(self) -> np.ndarray:
        """Float twists ``(dim, 6)`` spanning the subgroup's Lie algebra (ω, v)."""
        k = self.kind
        p = geom.to_float(self.anchor if self.anchor is not None else (self.point or (0, 0, 0)))
        d = geom.to_float(self.direction) if self.direction is not None else None
        if k is Kind.I:
            return np.zeros((0, 6))
        if k is Kind.D:
            return np.eye(6)
        if k is Kind.R:
            return screws.rotation_twist(d, p)[None]
        if k is Kind.T:
            return screws.translation_twist(d)[None]
        if k is Kind.H:
            return screws.screw_twist(d, p, float(self.pitch))[None]
        if k is Kind.C:
            return np.stack([screws.rotation_twist(d, p), screws.translation_twist(d)])
        if k is Kind.S:
            return np.stack([screws.rotation_twist(e, p) for e in np.eye(3)])
        if k is Kind.T3:
            return np.hstack([np.zeros((3, 3)), np.eye(3)])
        t1, t2 = geom.normal_plane_basis_float(d)
        trans = [screws.translation_twist(t1), screws.translation_twist(t2)]
        if k is Kind.T2:
            return np.stack(trans)
        if k is Kind.G:
            return np.stack([screws.rotation_twist(d, np.zeros(3))] + trans)
        if k is Kind.Y:
            return np.stack([screws.screw_twist(d, np.zeros(3), float(self.pitch))] + trans)
        if k is Kind.X:
            return np.vstack([screws.rotation_twist(d, np.zeros(3))[None], np.hstack([np.zeros((3, 3)), np.eye(3)])])
        raise AssertionError(k)

    def generators(self) -> list[np.ndarray]:
        """The factor as one block: its elements are ``exp(Σ c_i ξ_i)``."""
        return [self.basis()]


def _ref(*pts) -> float:
    return max([1.0] + [abs(float(x)) for p in pts for x in p])


# ------------------------------------------------------------------------ constructors
def I() -> Subgroup:
    """The identity ``{I}``."""
    return Subgroup(Kind.I)


def D() -> Subgroup:
    """All displacements ``{D}``."""
    return Subgroup(Kind.D)


def T3() -> Subgroup:
    """All translations ``{T3}``."""
    return Subgroup(Kind.T3)


def _unit_direction(axis) -> tuple:
    """The canonical direction (first non-zero component positive); a float one of unit length.

    Exact directions keep their small integers (exact tests ignore size).  A float one is
    scaled to length 1: the tolerances are relative to the operands' size, and a direction
    whose first non-zero component is tiny (``(0, 1e-8, -1)``) would otherwise become
    ``(0, 1, -1e8)`` and make every tolerance 1e8 times too loose.
    """
    u = geom.canonical_direction(geom.vec(axis))
    if any(isinstance(x, float) for x in u):
        n = float(np.sqrt(sum(float(x) ** 2 for x in u)))
        u = tuple(float(x) / n for x in u)
    return u


def _line(kind, point, axis, pitch=None, point_label=None, axis_label=None) -> Subgroup:
    p = geom.vec(point)
    u = _unit_direction(axis)
    return Subgroup(kind, geom.foot_on_line(p, u), u, pitch, p, point_label, axis_label)


def R(point, axis, point_label=None, axis_label=None) -> Subgroup:
    """Rotations about the line through ``point`` along ``axis``."""
    return _line(Kind.R, point, axis, None, point_label, axis_label)


def H(point, axis, pitch, point_label=None, axis_label=None) -> Subgroup:
    """Screw motions of ``pitch`` (length per radian) about a line; pitch 0 gives ``R``."""
    pitch = geom.vec((pitch, 0, 0))[0]
    if geom.is_zero(pitch):
        return R(point, axis, point_label, axis_label)
    return _line(Kind.H, point, axis, pitch, point_label, axis_label)


def C(point, axis, point_label=None, axis_label=None) -> Subgroup:
    """Cylindrical motions about a line."""
    return _line(Kind.C, point, axis, None, point_label, axis_label)


def _dir(kind, axis, pitch=None, axis_label=None) -> Subgroup:
    return Subgroup(kind, None, _unit_direction(axis), pitch, None, None, axis_label)


def T(axis, axis_label=None) -> Subgroup:
    """Translations along ``axis``."""
    return _dir(Kind.T, axis, None, axis_label)


def T2(normal, axis_label=None) -> Subgroup:
    """Translations in planes normal to ``normal``."""
    return _dir(Kind.T2, normal, None, axis_label)


def G(normal, axis_label=None) -> Subgroup:
    """Planar gliding motions (plane normal ``normal``)."""
    return _dir(Kind.G, normal, None, axis_label)


def Y(normal, pitch, axis_label=None) -> Subgroup:
    """Translating screws: planar translations normal to ``n`` and screws of ``pitch`` along it."""
    pitch = geom.vec((pitch, 0, 0))[0]
    if geom.is_zero(pitch):
        return G(normal, axis_label)
    return _dir(Kind.Y, normal, pitch, axis_label)


def X(normal, axis_label=None) -> Subgroup:
    """Schoenflies motions: all translations and rotations about axes parallel to ``normal``."""
    return _dir(Kind.X, normal, None, axis_label)


def S(point, point_label=None) -> Subgroup:
    """Spherical rotations about ``point``."""
    p = geom.vec(point)
    return Subgroup(Kind.S, p, None, None, p, point_label, None)


# ------------------------------------------------------------------------ non-groups
@dataclass(frozen=True, slots=True)
class S2:
    """``{S2(N)} = {R(N, a)}·{R(N, b)}``: two rotations about independent axes meeting at N.

    A 2-dimensional submanifold of ``{S(N)}``, not a subgroup.
    """

    first: Subgroup
    second: Subgroup

    def __post_init__(self) -> None:
        a, b = self.first, self.second
        if a.kind is not Kind.R or b.kind is not Kind.R:
            raise ValueError("S2 needs two rotations")
        if geom.parallel(a.direction, b.direction):
            raise ValueError("S2 needs two rotations about independent axes")
        if not geom.on_line(b.anchor, a.point, a.direction, _ref(a.anchor, b.anchor)):
            raise ValueError("the two axes of S2 must meet at its point")

    @property
    def dim(self) -> int:
        return 2

    @property
    def point(self):
        return self.first.anchor

    def __str__(self) -> str:
        return "{S2(" + self.first._pt_text() + ")}"

    def long_str(self) -> str:
        return f"{{S2({self.first._pt_text()}, {self.first._dir_text()}, {self.second._dir_text()})}}"

    def generators(self) -> list[np.ndarray]:
        return [self.first.basis(), self.second.basis()]


Factor = Subgroup | S2


@dataclass(frozen=True, slots=True)
class Product:
    """An ordered product ``{A}·{B}·…`` of subgroups and S2 factors, palm side first.

    Its elements are ``a·b·…`` with ``a ∈ {A}``, ``b ∈ {B}``; acting on object points
    as ``a(b(p))``.  ``Product(())`` is ``{I}``.
    """

    factors: tuple[Factor, ...]

    @property
    def dim_bound(self) -> int:
        """Sum of the factors' dimensions (an upper bound of the product's dimension)."""
        return sum(f.dim for f in self.factors)

    def generators(self) -> list[np.ndarray]:
        """Blocks of twists: element = Π_block exp(Σ c_i ξ_i) in order."""
        return [b for f in self.factors for b in f.generators()]

    def __str__(self) -> str:
        if not self.factors:
            return "{I}"
        return "·".join(str(f) for f in self.factors)

    def ascii(self) -> str:
        """ASCII form, as accepted by ``handsearch check``: ``G(y)*R(C1,c1c2)``."""
        parts = []
        for f in self.factors:
            s = f.long_str() if isinstance(f, S2) else str(f)
            parts.append(s.strip("{}").replace(" ", ""))
        return "*".join(parts) if parts else "I"
