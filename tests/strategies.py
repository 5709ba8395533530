"""Hypothesis strategies for random hands (reusable by every test module).

``hands()`` draws a :class:`~handsearch.model.spec.HandSpec` directly (no file): 1–4
fingers, each of 0–4 joints drawn from ``joint_types`` (default R, P, U; add ``H``,
``C`` or ``S`` if wanted), axes that are coordinate axes (±x, ±y, ±z, kept exact) or
random unit vectors (floats), integer or half-integer points in a ±50 box, contacts of
``contact_types`` (default point) and a random subset of the actuable coordinates as
``actuated``.  Names follow the file schema: fingers ``f1..``, joints ``J<f>_<k>``,
contacts ``C<f>``.

Import from a test module as::

    try:
        from tests.strategies import hands
    except ImportError:  # tests/ is not a package: pytest puts tests/ on sys.path
        from strategies import hands

Examples
--------
>>> from hypothesis import given, settings
>>> @settings(max_examples=5, deadline=None)
... @given(hands(max_fingers=2))
... def check(hand):
...     assert 1 <= len(hand.fingers) <= 2
...     assert set(hand.actuated) <= set(hand.actuable)
>>> check()
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

from handsearch.model.spec import (
    ACTUABLE_TYPES,
    Contact,
    ContactType,
    Finger,
    HandSpec,
    Joint,
    JointType,
    as_float,
)

__all__ = [
    "BOX",
    "axes",
    "coordinate_axes",
    "fingers",
    "hands",
    "joints",
    "points",
    "span_equal",
    "unit_vectors",
]

BOX = 50  #: points lie in [-BOX, BOX]^3

_COORD = [tuple(Fraction(int(c)) for c in s * e) for e in np.eye(3, dtype=int) for s in (1, -1)]


def coordinate_axes() -> st.SearchStrategy:
    """±x, ±y, ±z as exact vectors."""
    return st.sampled_from(_COORD)


@st.composite
def unit_vectors(draw) -> tuple[float, float, float]:
    """A random unit vector (floats), away from the zero vector before normalising."""
    v = np.array([draw(st.floats(-1, 1, allow_nan=False, allow_infinity=False)) for _ in range(3)])
    n = float(np.linalg.norm(v))
    assume(n > 0.25)
    return tuple(float(x) for x in v / n)


def axes() -> st.SearchStrategy:
    """A coordinate axis or a random unit vector."""
    return st.one_of(coordinate_axes(), unit_vectors())


def points(box: int = BOX) -> st.SearchStrategy:
    """Integer or half-integer points (exact) in ``[-box, box]^3``."""
    coord = st.integers(-2 * box, 2 * box).map(lambda k: Fraction(k, 2))
    integer = st.integers(-box, box).map(Fraction)
    c = st.one_of(integer, integer, coord)  # mostly integers
    return st.tuples(c, c, c)


def _non_parallel(a, b) -> bool:
    fa, fb = as_float(a), as_float(b)
    return np.linalg.norm(np.cross(fa, fb)) > 0.1 * np.linalg.norm(fa) * np.linalg.norm(fb)


@st.composite
def joints(draw, name: str, joint_types: str = "RPU", axis=None, box: int = BOX) -> Joint:
    """One joint of a type drawn from ``joint_types``; axes from ``axis`` (default :func:`axes`)."""
    axis = axes() if axis is None else axis
    t = JointType(draw(st.sampled_from(list(joint_types))))
    if t is JointType.S:
        return Joint(name, t, (), draw(points(box)))
    if t is JointType.U:
        a = draw(axis)
        b = draw(axis)
        assume(_non_parallel(a, b))
        return Joint(name, t, (a, b), draw(points(box)))
    a = draw(axis)
    if t is JointType.P:
        return Joint(name, t, (a,), draw(st.none() | points()))
    pitch = 0
    if t is JointType.H:
        pitch = Fraction(draw(st.sampled_from([-20, -5, -1, 1, 3, 10])))
    return Joint(name, t, (a,), draw(points(box)), pitch)


@st.composite
def fingers(
    draw,
    index: int,
    max_joints: int = 4,
    joint_types: str = "RPU",
    contact_types=("point",),
    axis=None,
    box: int = BOX,
) -> Finger:
    """Finger ``f<index>`` with 0..``max_joints`` joints and one contact."""
    k = draw(st.integers(0, max_joints))
    js = tuple(draw(joints(f"J{index}_{i + 1}", joint_types, axis, box)) for i in range(k))
    ct = ContactType(draw(st.sampled_from(list(contact_types))))
    normal = draw(axes()) if ct in (ContactType.SLIDING, ContactType.SOFT) else None
    return Finger(f"f{index}", js, Contact(f"C{index}", ct, draw(points(box)), normal))


@st.composite
def hands(
    draw,
    min_fingers: int = 1,
    max_fingers: int = 4,
    max_joints: int = 4,
    joint_types: str = "RPU",
    contact_types=("point",),
    axis=None,
    box: int = BOX,
) -> HandSpec:
    """A random hand (see the module docstring).

    ``axis`` replaces the axis strategy (e.g. :func:`coordinate_axes` for hands full
    of parallel and perpendicular axes), ``box`` the half-size of the point box (a
    small box makes coincident and aligned points likely: singular references).
    """
    n = draw(st.integers(min_fingers, max_fingers))
    fs = tuple(
        draw(fingers(i + 1, max_joints, joint_types, contact_types, axis, box)) for i in range(n)
    )
    actuable = [c for f in fs for j in f.joints if j.type in ACTUABLE_TYPES for c in j.coordinates]
    mask = draw(st.lists(st.booleans(), min_size=len(actuable), max_size=len(actuable)))
    actuated = tuple(c for c, m in zip(actuable, mask) if m)
    pts = [f.contact.point for f in fs]
    reference = tuple(sum((p[i] for p in pts), Fraction(0)) / len(pts) for i in range(3))
    return HandSpec(
        name="random", fingers=fs, actuated=actuated, reference=reference, source="<hypothesis>"
    )


def span_equal(A, B, L: float, tol: float = 1e-6) -> bool:
    """Row spaces of two twist bases (palm units) are equal (compared in scaled units)."""

    def proj(M):
        M = np.array(M, dtype=float).reshape(-1, 6)
        M[:, 3:] /= L
        if M.shape[0] == 0:
            return np.zeros((6, 6))
        Q, _ = np.linalg.qr(M.T)
        r = np.linalg.matrix_rank(M.T, 1e-9)
        Q = Q[:, :r]
        return Q @ Q.T

    return bool(np.abs(proj(A) - proj(B)).max() < tol)
