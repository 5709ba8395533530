"""Layouts as hands: keys, joint names, the default actuation and the built hand spec.
"""

from __future__ import annotations

from dataclasses import replace

from handsearch.design.layouts._types import Catalog, Design
from handsearch.model.spec import (
    ACTUABLE_TYPES,
    Finger,
    HandSpec,
)

__all__ = ["build_hand", "default_actuated", "joint_names", "layout_key", "limited_finger"]


# --------------------------------------------------------------------------- naming
def layout_key(cat: Catalog, row) -> str:
    """Stable, readable key of a layout: ``base:design`` per finger, joined by ``|``."""
    return "|".join(f"{cat.designs[c].base}:{cat.designs[c].label}" for c in row)


def joint_names(cat: Catalog, row) -> list[list[str]]:
    """Per finger, its joint coordinate names (as in the built hand)."""
    return [list(cat.designs[c].finger(i + 1).coordinates) for i, c in enumerate(row)]


def default_actuated(cat: Catalog, row) -> tuple[str, ...]:
    """Actuated coordinates under the space's ``all`` or ``chosen`` policy."""
    pol = cat.space.actuation
    out: list[str] = []
    for i, c in enumerate(row):
        joints = cat.designs[c].joints(i + 1)
        if pol.policy == "chosen":
            k = len(joints)
            pos = sorted({p % k for p in pol.positions if -k <= p < k})
            out += [x for p in pos for x in joints[p].coordinates]
        else:
            out += [x for j in joints if j.type in ACTUABLE_TYPES for x in j.coordinates]
    return tuple(out)


def limited_finger(cat: Catalog, design: Design, finger: int) -> Finger:
    """Finger ``finger`` of a design, its joints carrying the space's limits for its
    topology (``finger.limits`` of the space file; none given: the design's own finger).

    >>> from handsearch.design.layouts import catalog
    >>> from handsearch.design.space import loads
    >>> sp = loads("{name: s, fingers: 1, finger: {topologies: [PR], axes: [z], limits: {P: [-5, 5]}}}")
    >>> cat = catalog(sp)
    >>> [j.limits for j in limited_finger(cat, cat.designs[0], 1).joints]
    [(Fraction(-5, 1), Fraction(5, 1)), None]
    """
    f = design.finger(finger)
    lim = cat.space.options_at(design.base).joint_limits(design.topology)
    if lim is None:
        return f
    return replace(f, joints=tuple(replace(j, limits=x) for j, x in zip(f.joints, lim)))


def build_hand(cat: Catalog, row, actuated: tuple[str, ...] | None = None, name: str | None = None) -> HandSpec:
    """The :class:`HandSpec` of a layout (fingers in base order: f1, f2, ...)."""
    row = [int(c) for c in row]
    fingers = tuple(limited_finger(cat, cat.designs[c], i + 1) for i, c in enumerate(row))
    sp = cat.space
    return HandSpec(
        name=name or f"{sp.name}:{layout_key(cat, row)}",
        fingers=fingers,
        actuated=default_actuated(cat, row) if actuated is None else tuple(actuated),
        reference=sp.reference,
        units=sp.units,
        source=sp.source,
    )
