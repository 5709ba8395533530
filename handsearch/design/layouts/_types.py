"""The values of a layout catalog: finger designs, palm symmetries, counts, chunks, the catalog.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from handsearch.design.space import Space
from handsearch.model.spec import (
    Contact,
    ContactType,
    Finger,
    Joint,
    JointType,
    Vec,
)

__all__ = ["JOINT_LETTERS", "Catalog", "Chunk", "Counts", "Design", "Symmetry"]


#: joint name letters, palm side first (C is left for contacts): A1, B1, E1, F1, J1, K1
JOINT_LETTERS = "ABEFJK"


# ------------------------------------------------------------------------------ values
@dataclass(frozen=True, slots=True)
class Design:
    """A resolved finger design at one base."""

    base: int
    label: str  #: ``RR(t,p)/40/point``
    topology: str
    axes: tuple[tuple[Vec, ...], ...]  #: per joint: its axes (U: two, S: none)
    points: tuple[Vec, ...]  #: per joint: its point
    contact_type: ContactType
    contact_point: Vec
    contact_normal: Vec | None
    pitch: Fraction | float

    def joints(self, finger: int) -> tuple[Joint, ...]:
        out = []
        for j, (t, ax, p) in enumerate(zip(self.topology, self.axes, self.points)):
            jt = JointType(t)
            out.append(Joint(f"{JOINT_LETTERS[j]}{finger}", jt, ax, p, self.pitch if jt is JointType.H else 0))
        return tuple(out)

    def finger(self, finger: int) -> Finger:
        c = Contact(f"C{finger}", self.contact_type, self.contact_point, self.contact_normal)
        return Finger(f"f{finger}", self.joints(finger), c)


@dataclass(frozen=True, slots=True, eq=False)
class Symmetry:
    """A palm symmetry: its 3x3 matrix and its action on choices (-1: image not in space)."""

    name: str
    matrix: np.ndarray = field(repr=False)
    choice_map: np.ndarray = field(repr=False)


@dataclass(frozen=True, slots=True)
class Counts:
    raw: int
    candidates: int
    unique: int | None = None


@dataclass(frozen=True, slots=True)
class Chunk:
    """A slice of the candidate stream: segments ``(segment, start, stop)``."""

    index: int
    parts: tuple[tuple[int, int, int], ...]

    @property
    def size(self) -> int:
        return sum(b - a for _, a, b in self.parts)


@dataclass(frozen=True, slots=True, eq=False, weakref_slot=True)
class Catalog:
    """Every choice of a space, its palm symmetries and the enumeration segments."""

    space: Space
    designs: tuple[Design, ...]
    base_start: np.ndarray  #: first choice number of each base (len = n_bases + 1)
    symmetries: tuple[Symmetry, ...]
    segments: tuple[tuple[int, ...], ...]  #: base combinations, by finger count
    segment_sizes: tuple[int, ...]
    raw: int
