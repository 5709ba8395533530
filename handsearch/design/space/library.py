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
from handsearch.errors import HandsearchError
from handsearch.model.spec import Contact, ContactType, Finger, HandSpec

__all__ = ["LIBRARY", "Primitive", "PrimitiveSpec", "probe_hand", "validate_motion"]


@dataclass(frozen=True, slots=True)
class Primitive:
    """A library primitive: its expression (``O`` = object reference point) and meaning."""

    name: str
    motion: str
    doc: str


LIBRARY: dict[str, Primitive] = {
    p.name: p
    for p in (
        Primitive("lift", "T(z)", "translate along the palm normal"),
        Primitive("slide_x", "T(x)", "translate along the palm's x axis"),
        Primitive("slide_y", "T(y)", "translate along the palm's y axis"),
        Primitive("writing", "G(z)", "planar gliding parallel to the palm"),
        Primitive("twist", "R(O,z)", "turn about the palm normal through O (screwdriver)"),
        Primitive("roll", "R(O,x)", "turn about the x axis through O"),
        Primitive("pitch", "R(O,y)", "turn about the y axis through O"),
        Primitive("reorient", "S(O)", "any rotation about O"),
        Primitive("key_insertion", "C(O,z)", "push along and turn about the normal through O"),
        Primitive("translate", "T3", "any translation"),
        Primitive("schoenflies", "X(z)", "translations and turns about vertical axes"),
        Primitive("full", "D", "any displacement"),
    )
}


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
