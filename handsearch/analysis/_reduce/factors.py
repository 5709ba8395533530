"""A finger's pairs as subgroups, and what the rules ask of a list of factors.

Its text, its rank at the reference (in the numeric engine's scaled units) and its
acting ends (the left- and right-acting subgroups).
"""

from __future__ import annotations

import numpy as np

from handsearch.algebra import subgroups as sg
from handsearch.algebra.subgroups import Product, Subgroup
from handsearch.core import geom, linalg
from handsearch.model.pairs import Motion, Move
from handsearch.model.spec import Finger


def _text(factors) -> str:
    return str(Product(tuple(factors))) if factors else "{I}"


def _label_axis(v) -> str:
    return sg.axis_label(v)


_PALM_AXES = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}


def _motion_subgroup(m: Motion, axes, point, pitch, normal, name: str) -> Subgroup:
    """The one-parameter subgroup of an elementary motion of a pair (exact geometry)."""
    if m.axis in _PALM_AXES:
        a = _PALM_AXES[m.axis]
    elif m.axis in ("t1", "t2"):
        a = geom.normal_plane_basis(geom.vec(normal))[m.axis == "t2"]
    else:
        a = axes[int(m.axis[-1])]
    if m.move is Move.TRANSLATION:
        return sg.T(a, axis_label=_label_axis(a))
    if m.move is Move.SCREW:
        return sg.H(point, a, pitch, point_label=name, axis_label=_label_axis(a))
    return sg.R(point, a, point_label=name, axis_label=_label_axis(a))


def _group_subgroup(word: str, axes, point, normal, name: str) -> Subgroup:
    """A pair's whole subgroup, by its word in the pair table (``C``, ``S``, ``T2``)."""
    if word == "C":
        return sg.C(point, axes[0], point_label=name, axis_label=_label_axis(axes[0]))
    if word == "S":
        return sg.S(point, point_label=name)
    if word == "T2":
        return sg.T2(normal, axis_label=_label_axis(normal))
    raise ValueError(f"no subgroup for the pair-table word {word!r}")


def _pair_factors(kind, free, axes, point, pitch, normal, name) -> list[Subgroup]:
    if kind.group and all(free):
        return [_group_subgroup(w, axes, point, normal, name) for w in kind.group]
    return [_motion_subgroup(m, axes, point, pitch, normal, name) for m, ok in zip(kind.motions, free) if ok]


def finger_factors(finger: Finger, locked=()) -> list[Subgroup]:
    """The subgroups of a finger's pairs, palm to object; ``locked`` coordinates → ``{I}``.

    From the pair table (:mod:`handsearch.model.pairs`): a pair's subgroup when it is free
    (``{C}``, ``{S}``, a sliding contact's ``{T2(n)}·{S(C)}``), else its free elementary
    motions (a U joint's two rotations, a soft contact's two tangent rotations at C).
    """
    locked = set(locked)
    out: list[Subgroup] = []
    for j in finger.joints:
        free = [c not in locked for c in j.coordinates]
        p = geom.vec(j.point) if j.point is not None else None
        out += _pair_factors(j.kind, free, j.axes, p, j.pitch, None, j.name)
    c = finger.contact
    out += _pair_factors(c.kind, [True] * c.type.dof, (), geom.vec(c.point), 0, c.normal, c.name)
    return out


def _rank_at_identity(factors, scale: float) -> int:
    """Dimension of the span of the factors' twists at the reference (scaled units)."""
    if not factors:
        return 0
    return linalg.row_basis(np.vstack([_scaled_basis(f, scale) for f in factors])).shape[0]


def _left_right(factors) -> tuple[Subgroup, Subgroup]:
    if not factors:
        return sg.I(), sg.I()
    return factors[0], factors[-1]


def _scaled_basis(f: Subgroup, scale: float) -> np.ndarray:
    """The subgroup's twists in the numeric engine's scaled units."""
    return np.array([linalg.scaled_twist(x, scale) for x in f.basis()]).reshape(-1, 6)
