"""The values a range computation returns: :class:`End`, :class:`Range`, :class:`Workspace`
and :class:`PrimitiveRange` (re-exported by :mod:`handsearch.engine.ranges`)."""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["End", "PrimitiveRange", "Range", "Workspace"]


@dataclass(frozen=True, slots=True)
class End:
    """How one end of a range ends: ``limit`` (``joint``, ``bound``), ``reach``, ``singular``,
    ``uncontrollable`` or ``cap``."""

    reason: str
    joint: str | None = None
    bound: str | None = None  #: ``lower`` or ``upper`` for a limit

    def __str__(self) -> str:
        return f"{self.joint} {self.bound} limit" if self.reason == "limit" else self.reason


@dataclass(frozen=True, slots=True)
class Range:
    """The range of one generator, both senses (``minus <= 0 <= plus``, in ``unit``)."""

    generator: str  #: e.g. ``T(z)`` or ``R(O, z)``
    unit: str  #: ``deg`` or the hand's length unit
    minus: float
    plus: float
    ends: dict = field(compare=False)  #: ``{'minus': End, 'plus': End}``
    witness: dict = field(compare=False)  #: ``{'minus': {joint: value}, 'plus': {...}}``

    @property
    def extent(self) -> float:
        return self.plus - self.minus


@dataclass(frozen=True, slots=True)
class Workspace:
    """The measure of the reachable set of a multi-dimensional primitive on a grid."""

    value: float
    unit: str  #: ``mm^2``, ``mm^3``, ``mm^2*deg``, ``deg^3`` ...
    grid: dict = field(compare=False)  #: coordinates, step and cells per coordinate, bounds, cells reached


@dataclass(frozen=True, slots=True)
class PrimitiveRange:
    """The ranges of one primitive: one :class:`Range` per generator, and its workspace."""

    name: str
    generators: tuple[Range, ...]
    workspace: Workspace | None  #: None for one-parameter primitives
    met: bool  #: every generator moves (else its range is 0 with the reason)
