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

__all__ = ["LIBRARY", "Primitive", "PrimitiveSpec", "probe_hand", "validate_motion"]


@dataclass(frozen=True, slots=True)
class PrimitiveSpec:
    """A target manipulation primitive: a name and a subgroup expression (point ``O``)."""

    name: str
    motion: str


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
