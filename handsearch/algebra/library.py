"""The library of named manipulation primitives, as data: a name, a subgroup expression
(``O`` the object reference point) and what the object does.

It sits in the algebra layer so that the engine (:mod:`handsearch.engine.ranges`) and the
design stages share one table; :mod:`handsearch.design.space.library` re-exports it.

Examples
--------
>>> LIBRARY["twist"].motion
'R(O,z)'
>>> len(LIBRARY)
12
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["LIBRARY", "Primitive"]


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
