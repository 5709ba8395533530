"""The finger geometry rule: how a finger's options -- axis words, length, contact -- become
joint axes, joint points, a contact point and its normal, at a base of the palm.

One rule for the catalog (:mod:`handsearch.design.layouts`) and for the designs a search
draws (:mod:`handsearch.design.search.params`): the two must give the same geometry, or a
drawn layout would not be one of the catalog's.  Exact numbers stay exact (``Fraction``)
where the space gives them so.

Palm frame: normal ``z``, palm centre at the origin.

* joint ``j`` of ``k`` sits on the vertical through the finger's base ``b``, at height
  ``length · j / (k − 1)`` (a single joint sits at the base); the middle joints of chains of
  three or more stand out by ``length / 4`` radially, so that no three joint points are
  collinear (a straight chain is singular at the reference);
* the contact sits at ``radius · r̂ + height · ẑ``, ``r̂`` the base's horizontal direction
  from the palm centre (``x`` for a base at the centre); a soft or sliding contact's normal
  points at the object's reference point ``O``;
* axis words: a fixed vector, ``normal`` (``z``), ``radial`` (``r̂``), ``tangential``
  (``ẑ × r̂``), ``parallel`` (the previous slot's axis).

Examples
--------
>>> r = radial((30, 0, 0))
>>> r, tangential(r)
((Fraction(1, 1), Fraction(0, 1), Fraction(0, 1)), (Fraction(0, 1), Fraction(1, 1), Fraction(0, 1)))
>>> [tuple(float(c) for c in p) for p in joint_points((30, 0, 0), 3, 40, r)]
[(30.0, 0.0, 0.0), (40.0, 0.0, 20.0), (30.0, 0.0, 40.0)]
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from handsearch.core.tolerances import GEOM_TOL
from handsearch.model.spec import ContactType, Vec, as_float

__all__ = ["are_parallel", "contact", "joint_points", "radial", "resolve", "tangential", "tilted"]


def radial(base: Vec) -> Vec:
    """``r̂``: the base's horizontal direction from the palm centre (exact on the axes)."""
    x, y = base[0], base[1]
    if float(x) == 0 and float(y) == 0:
        return (Fraction(1), Fraction(0), Fraction(0))
    if float(y) == 0:
        return (Fraction(1 if x > 0 else -1), Fraction(0), Fraction(0))
    if float(x) == 0:
        return (Fraction(0), Fraction(1 if y > 0 else -1), Fraction(0))
    r = math.hypot(float(x), float(y))
    return (float(x) / r, float(y) / r, 0.0)


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def tangential(r: Vec) -> Vec:
    """``ẑ × r̂``."""
    return _cross((0, 0, 1), r)


def are_parallel(a, b) -> bool:
    """Two directions are parallel (either sense), to :data:`~handsearch.core.tolerances.GEOM_TOL`."""
    fa, fb = as_float(a), as_float(b)
    return float(np.linalg.norm(np.cross(fa, fb))) <= GEOM_TOL * float(np.linalg.norm(fa) * np.linalg.norm(fb))


def resolve(word, base: Vec, prev: Vec | None):
    """The direction of an axis word at a base (``prev``: the previous slot's axis, for
    ``parallel``; ``None``: invalid here)."""
    k = word.kind
    if k == "fixed":
        return word.vector
    if k == "normal":
        return (Fraction(0), Fraction(0), Fraction(1))
    r = radial(base)
    if k == "radial":
        return r
    if k == "tangential":
        return tangential(r)
    return prev  # parallel: None on a first joint


def tilted(v, theta_deg: float, r: Vec):
    """``v`` turned by ``theta`` degrees about ``v × ẑ`` (about ``ẑ × r̂`` when ``v ∥ ẑ``):
    a continuous search's tilt of an axis word (none: ``v`` itself, exact)."""
    if not theta_deg:
        return v
    a = as_float(v)
    a = a / np.linalg.norm(a)
    h = np.cross(a, [0.0, 0.0, 1.0])
    if np.linalg.norm(h) < 1e-9:
        h = np.cross([0.0, 0.0, 1.0], [float(c) for c in r])
    h = h / np.linalg.norm(h)
    t = math.radians(theta_deg)
    out = a * math.cos(t) + np.cross(h, a) * math.sin(t) + h * np.dot(h, a) * (1 - math.cos(t))
    return tuple(float(c) for c in out)


def joint_points(base: Vec, k: int, length, r: Vec) -> tuple[Vec, ...]:
    """The joint points of a chain of ``k`` joints at a base (see the module docstring)."""
    points = []
    for j in range(k):
        h = Fraction(0) if k == 1 else length * Fraction(j, k - 1)
        off = length / 4 if 0 < j < k - 1 else 0
        points.append((base[0] + off * r[0], base[1] + off * r[1], base[2] + h + off * r[2]))
    return tuple(points)


def contact(ct: ContactType, radius, height, r: Vec, O: Vec) -> tuple[Vec, Vec | None]:
    """The contact point and, for a soft or sliding contact, its normal (towards ``O``; ``r̂``
    when the contact is at ``O``)."""
    cp = tuple(radius * r[i] + (height if i == 2 else 0) for i in range(3))
    normal = None
    if ct in (ContactType.SOFT, ContactType.SLIDING):
        n = tuple(O[i] - cp[i] for i in range(3))
        normal = n if any(float(c) != 0 for c in n) else r
    return cp, normal
