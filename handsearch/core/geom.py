"""Exact-where-possible 3-vector helpers over ``Fraction | float``.

Exact inputs (``Fraction``/``int``) give exact answers; any ``float`` makes the
comparison tolerant (``GEOM_TOL`` relative to the operands' size).

Examples
--------
>>> from fractions import Fraction as F
>>> parallel((F(1), F(2), F(0)), (F(-2), F(-4), F(0)))
True
>>> canonical_direction((F(0), F(-2), F(4)))
(Fraction(0, 1), Fraction(1, 1), Fraction(-2, 1))
>>> foot_on_line((F(3), F(5), F(7)), (F(0), F(0), F(1)))
(Fraction(3, 1), Fraction(5, 1), Fraction(0, 1))
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from handsearch.core.tolerances import GEOM_TOL

__all__ = [
    "add",
    "canonical_direction",
    "cross",
    "dot",
    "fmt_num",
    "foot_on_line",
    "is_zero",
    "is_zero_vec",
    "norm2",
    "normal_plane_basis",
    "normal_plane_basis_float",
    "on_line",
    "parallel",
    "perpendicular",
    "same_point",
    "scale",
    "sub",
    "to_float",
    "vec",
]

Num = Fraction | float


def vec(v) -> tuple:
    """Normalise a sequence to a 3-tuple of ``Fraction`` (ints, Fractions) or ``float``."""
    out = []
    for x in v:
        if isinstance(x, (Fraction, int)) and not isinstance(x, bool):
            out.append(Fraction(x))
        else:
            out.append(float(x))
    return tuple(out)


def add(a, b):
    return tuple(x + y for x, y in zip(a, b))


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def scale(s, a):
    return tuple(s * x for x in a)


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def norm2(a):
    return dot(a, a)


def is_zero(x, ref: float = 1.0) -> bool:
    """Exactly zero for exact numbers; ``|x| <= GEOM_TOL * ref`` for floats."""
    if isinstance(x, Fraction):
        return x == 0
    return abs(float(x)) <= GEOM_TOL * max(ref, 1e-300)


def is_zero_vec(a, ref: float = 1.0) -> bool:
    return all(is_zero(x, ref) for x in a)


def _size(*vs) -> float:
    return max([max(abs(float(x)) for x in v) for v in vs] + [1e-300])


def parallel(a, b) -> bool:
    """Directions ``a`` and ``b`` are parallel (either sense)."""
    return is_zero_vec(cross(a, b), _size(a) * _size(b))


def perpendicular(a, b) -> bool:
    return is_zero(dot(a, b), _size(a) * _size(b))


def canonical_direction(a) -> tuple:
    """The direction scaled so that its first non-zero component is 1 (sense-free)."""
    s = _size(a)
    for x in a:
        if not is_zero(x, s):
            return tuple(c / x for c in a)
    raise ValueError(f"direction must be non-zero, got {a}")


def foot_on_line(p, u) -> tuple:
    """The point of the line through ``p`` along ``u`` nearest the origin (canonical point)."""
    t = dot(p, u) / norm2(u)
    return sub(p, scale(t, u))


def on_line(q, p, u, ref: float = 1.0) -> bool:
    """Point ``q`` lies on the line through ``p`` along ``u``."""
    return is_zero_vec(cross(sub(q, p), u), ref * _size(u))


def same_point(p, q, ref: float = 1.0) -> bool:
    return is_zero_vec(sub(p, q), ref)


#: significant digits of a float in a printed motion: enough that ``check --motion`` of the
#: printed text gives the same verdict (a direction off by 1e-9 moves a sample by far less
#: than ``FINITE_TOL``); six digits would not (off by 1e-6, a finite claim reads as ``no``)
FLOAT_DIGITS = 9
#: exact fractions print as ``p/q`` up to this denominator; beyond it a fraction is a float
#: written out in decimals (a generated hand file), printed as a float
MAX_DENOMINATOR = 10**6


def fmt_num(x) -> str:
    """``3``, ``1/3``, ``0.25`` or a short float (``FLOAT_DIGITS`` significant digits).

    A fraction with a large denominator (``0.5877852522924732`` read exactly from a file,
    or a ratio of two such numbers) prints as the float it is, never as
    ``5877852522924732/8090169943749473``.

    >>> from fractions import Fraction as F
    >>> fmt_num(F(3)), fmt_num(F(1, 3)), fmt_num(F("0.25")), fmt_num(-0.0)
    ('3', '1/3', '0.25', '0')
    >>> fmt_num(F("-0.5877852522924732") / F("0.8090169943749473")), fmt_num(2 ** 0.5)
    ('-0.726542528', '1.41421356')
    """
    if isinstance(x, Fraction):
        if x.denominator == 1:
            return str(x.numerator)
        f = float(x)
        if Fraction(repr(f)) == x and len(repr(f)) <= 8:
            return repr(f)
        if x.denominator <= MAX_DENOMINATOR:
            return f"{x.numerator}/{x.denominator}"
        x = f
    return f"{float(x) + 0.0:.{FLOAT_DIGITS}g}"  # + 0.0: no "-0"


def to_float(a) -> np.ndarray:
    return np.array([float(x) for x in a], dtype=float)


def normal_plane_basis(n) -> tuple[tuple, tuple]:
    """Two vectors spanning the plane normal to ``n``: ``t1 = n × e_k``, ``t2 = n × t1``.

    ``e_k`` is the unit axis along ``n``'s smallest component (the first, on ties).  Exact
    for exact ``n``; not normalised.  :func:`normal_plane_basis_float` gives the same
    directions as unit float vectors, so exact (symbolic) and float (numeric) soft and
    sliding contact axes agree.

    >>> from fractions import Fraction as F
    >>> normal_plane_basis((F(0), F(0), F(2)))
    ((Fraction(0, 1), Fraction(2, 1), Fraction(0, 1)), (Fraction(-4, 1), Fraction(0, 1), Fraction(0, 1)))
    """
    k = min(range(3), key=lambda i: abs(float(n[i])))
    e = tuple(Fraction(int(i == k)) for i in range(3))
    t1 = cross(n, e)
    return t1, cross(n, t1)


def normal_plane_basis_float(n) -> tuple[np.ndarray, np.ndarray]:
    """Unit float vectors along :func:`normal_plane_basis`'s ``t1, t2`` (right-handed with ``n``).

    >>> [v.tolist() for v in normal_plane_basis_float((0, 0, 2))]
    [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]
    """
    n = to_float(n)
    n = n / np.linalg.norm(n)
    a = np.eye(3)[int(np.argmin(np.abs(n)))]
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)
