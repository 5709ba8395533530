"""The library of target manipulation primitives, as data (no hand, no engine).

A primitive is a named product of Hervé subgroups relative to the palm, with ``O`` the
object reference point; :mod:`handsearch.design.space.primitives` turns one into subgroups for
a hand and judges whether a hand meets it.  Space files name library primitives or add
their own :class:`PrimitiveSpec`.

Examples
--------
>>> LIBRARY["twist"].motion
'R(O,z)'
>>> PrimitiveSpec("lift", LIBRARY["lift"].motion)
PrimitiveSpec(name='lift', motion='T(z)')
"""

from __future__ import annotations

from dataclasses import dataclass

from handsearch.algebra.expr import parse
from handsearch.algebra.library import LIBRARY, Primitive
from handsearch.errors import HandsearchError
from handsearch.model.spec import Contact, ContactType, Finger, HandSpec

__all__ = ["DIMENSION", "LIBRARY", "Primitive", "PrimitiveSpec", "probe_hand", "range_unit", "validate_motion"]


#: each library primitive's dimension (its number of generators); one-parameter primitives
#: have a range (``range_<name>``), the others a workspace (``workspace_<name>``)
DIMENSION = {"lift": 1, "slide_x": 1, "slide_y": 1, "writing": 3, "twist": 1, "roll": 1, "pitch": 1,
             "reorient": 3, "key_insertion": 2, "translate": 3, "schoenflies": 4, "full": 6}


def range_unit(name: str, units: str = "mm") -> str:
    """The unit of a one-parameter library primitive's range: ``deg`` for a rotation, the
    space's length unit for a translation.

    >>> range_unit("twist"), range_unit("lift", "mm")
    ('deg', 'mm')
    """
    return "deg" if LIBRARY[name].motion.startswith("R(") else units


@dataclass(frozen=True, slots=True)
class PrimitiveSpec:
    """A target manipulation primitive: a name and a subgroup expression (point ``O``), and
    the least range (one-parameter primitives: degrees or space units, from ``t₋`` to
    ``t₊``) or workspace (the others) a hand must reach to meet it (``None``: no such
    requirement).

    >>> PrimitiveSpec("lift", "T(z)", min_range=10)
    PrimitiveSpec(name='lift', motion='T(z)', min_range=10)
    """

    name: str
    motion: str
    min_range: float | None = None
    min_workspace: float | None = None

    def __repr__(self) -> str:
        extra = "".join(f", {k}={getattr(self, k)!r}" for k in ("min_range", "min_workspace")
                        if getattr(self, k) is not None)
        return f"PrimitiveSpec(name={self.name!r}, motion={self.motion!r}{extra})"


def probe_hand(reference=(0, 0, 0)) -> HandSpec:
    """A hand with one welded finger at ``reference``: resolves primitive expressions (``O``)."""
    c = Contact("_probe", ContactType.RIGID, tuple(reference))
    return HandSpec("probe", (Finger("_f", (), c),), (), tuple(reference))


def validate_motion(text: str) -> str | None:
    """``None`` if ``text`` parses as a primitive (points: ``O`` or coordinates), else the rule."""
    try:
        p = parse(text, probe_hand())
    except HandsearchError as exc:
        return f"must be a subgroup expression naming only O and coordinates, got {text!r} ({exc})"
    if "_probe" in str(p):
        return f"must name only the point O and coordinates, got {text!r}"
    return None
