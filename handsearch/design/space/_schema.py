"""The values of a design space: its options (ranges, axis words, finger options, actuation, constraints, ranking keys)
and the space itself.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from handsearch.design.space.library import DIMENSION, LIBRARY, PrimitiveSpec
from handsearch.model.spec import ContactType, Num, Vec

__all__ = ["MAX_BASES", "MAX_FINGERS", "MAX_GRID", "MAX_JOINTS", "RELATIONAL_AXES", "SCORE_COLUMNS", "Actuation",
           "AxisOption", "Constraints", "FingerOptions", "Range", "RankKey", "Space", "range_columns"]


#: columns a space may rank by or constrain (see results/README.md)
SCORE_COLUMNS = (
    "object_dof",
    "controllable_dof",
    "uncontrollable_dof",
    "idle_dof",
    "cgk_mobility",
    "n_fingers",
    "n_joints",
    "n_actuators",
    "primitives_met",
    "reference_singular",
    "dexterity",
)


def range_columns(primitives: tuple[PrimitiveSpec, ...]) -> tuple[str, ...]:
    """The range columns a space's primitives may have (``rank_by``, ``objectives``,
    ``constraints``): ``range_<p>``, ``range_<p>_minus``, ``range_<p>_plus`` for each
    one-parameter library primitive, ``workspace_<p>`` for each other library primitive.

    >>> range_columns((PrimitiveSpec("twist", "R(O,z)"), PrimitiveSpec("writing", "G(z)")))
    ('range_twist', 'range_twist_minus', 'range_twist_plus', 'workspace_writing')
    """
    out: list[str] = []
    for p in primitives:
        if p.name not in LIBRARY or LIBRARY[p.name].motion != p.motion:
            continue
        if DIMENSION[p.name] == 1:
            out += [f"range_{p.name}", f"range_{p.name}_minus", f"range_{p.name}_plus"]
        else:
            out.append(f"workspace_{p.name}")
    return tuple(out)


RELATIONAL_AXES = {"normal": "n", "radial": "r", "tangential": "t", "parallel": "p"}


MAX_JOINTS = 6  #: longest chain a finger may have


MAX_FINGERS = 12  #: most fingers a layout may have


MAX_BASES = 360  #: most base points a palm pattern may generate


MAX_GRID = 1000  #: most values a ``{min, max, num}`` range may generate


# ---------------------------------------------------------------------------- values
@dataclass(frozen=True, slots=True)
class Range:
    """A numeric search parameter ``{min, max}``: continuous, or on a grid of ``step``.

    ``enumerate`` needs discrete values (``num`` or ``step``); ``search`` draws a
    continuous range as a float and a stepped one as an ordered integer or float.
    """

    low: Num
    high: Num
    step: Num | None = None

    @property
    def discrete(self) -> bool:
        return self.step is not None

    def values(self) -> tuple[Num, ...]:
        """The grid ``low, low + step, ... <= high`` (a continuous range: ``(low,)``)."""
        if self.step is None:
            return (self.low,)
        n = int((Fraction(self.high) - Fraction(self.low)) / Fraction(self.step) + Fraction(1, 10**9))
        return tuple(self.low + self.step * i for i in range(n + 1))


@dataclass(frozen=True, slots=True)
class AxisOption:
    """One allowed axis word: a fixed palm direction or a relation (``n r t p``)."""

    label: str  #: short label used in layout keys (``x``, ``-y``, ``n``, ``r``, ``t``, ``p``, ``[1,1,0]``)
    kind: str  #: ``fixed`` or one of ``normal radial tangential parallel``
    vector: Vec | None = None


@dataclass(frozen=True, slots=True)
class FingerOptions:
    """What one finger may be: chains, axis words, lengths, contact."""

    topologies: tuple[str, ...]
    axes: tuple[AxisOption, ...]
    lengths: tuple[Num, ...]
    contact_types: tuple[ContactType, ...]
    contact_radius: Num
    contact_height: Num
    pitch: Num = Fraction(10)
    slot_axes: tuple[tuple[AxisOption, ...], ...] | None = None  #: per axis slot (``axes_by_joint``)
    #: search parameters: ``length``, ``contact.height``, ``contact.radius``, ``tilt`` (degrees)
    ranges: tuple[tuple[str, Range], ...] = ()
    #: joint limits per topology: ``(topology, per joint)``, each joint ``None`` (unlimited),
    #: ``(lower, upper)`` (R, H: radians; P: space units) or, for U, one such pair per rotation
    limits: tuple[tuple[str, tuple], ...] = ()

    def joint_limits(self, topology: str) -> tuple | None:
        """Per joint of ``topology``, its limits in hand-file units (``None``: no joint limited).

        >>> fo = FingerOptions(("PR",), (), (40,), (), 15, 60, limits=(("PR", ((-5, 5), None)),))
        >>> fo.joint_limits("PR"), fo.joint_limits("RR")
        (((-5, 5), None), None)
        """
        return dict(self.limits).get(topology)

    def range(self, name: str) -> Range | None:
        """The :class:`Range` of a search parameter, or None when it is fixed or a list."""
        return dict(self.ranges).get(name)

    def slot_options(self, topology: str) -> list[tuple[AxisOption, ...]]:
        """Allowed axis words of each axis slot of a chain (U: two slots, S: none)."""
        n = sum({"U": 2, "S": 0}.get(t, 1) for t in topology)
        if self.slot_axes is not None:
            return list(self.slot_axes[:n])
        return [self.axes] * n

    def raw_count(self) -> int:
        """Option combinations of one finger (before invalid ones are dropped)."""
        per_top = 0
        for t in self.topologies:
            c = 1
            for opts in self.slot_options(t):
                c *= len(opts)
            per_top += c
        return per_top * len(self.lengths) * len(self.contact_types)


@dataclass(frozen=True, slots=True)
class Actuation:
    """Actuation policy: ``all`` joints, ``chosen`` positions, or a ``budget``."""

    policy: str = "all"
    positions: tuple[int, ...] = ()  #: for ``chosen``: joint positions (0 = palm side, -1 = last)
    max: int | None = None  #: for ``budget``: at most this many actuated coordinates


@dataclass(frozen=True, slots=True)
class Constraints:
    """Bounds a layout must satisfy to be *feasible* (``None``: no bound).

    :meth:`bounds` is the one table of them: the ranking's feasibility and the search's
    optuna constraints both read it.

    >>> [(b.name, b.column) for b in Constraints(max_actuators=6, required_primitives=("lift",)).bounds()]
    [('max_actuators', 'n_actuators'), ('required_primitives', 'required_missing')]
    """

    max_actuators: int | None = None
    max_joints: int | None = None
    min_object_dof: int | None = None
    min_controllable_dof: int | None = None
    max_uncontrollable_dof: int | None = None
    max_idle_dof: int | None = None
    min_primitives_met: int | None = None
    required_primitives: tuple[str, ...] = ()
    allow_reference_singular: bool = True
    #: bounds on range columns: ``(constraint, column, +1 upper / -1 lower, bound)``, such as
    #: ``("min_range_twist", "range_twist", -1, 30.0)``
    ranges: tuple[tuple[str, str, int, float], ...] = ()

    #: the numeric bounds: (constraint, column, +1 for an upper bound / -1 for a lower one)
    NUMERIC = (("max_actuators", "n_actuators", 1), ("max_joints", "n_joints", 1),
               ("min_object_dof", "object_dof", -1), ("min_controllable_dof", "controllable_dof", -1),
               ("max_uncontrollable_dof", "uncontrollable_dof", 1), ("max_idle_dof", "idle_dof", 1),
               ("min_primitives_met", "primitives_met", -1))

    def bounds(self) -> tuple[Bound, ...]:
        """Every bound this space sets, in the order violations are listed."""
        out = [Bound(name, col, sign, getattr(self, name)) for name, col, sign in self.NUMERIC
               if getattr(self, name) is not None]
        if self.required_primitives:
            out.append(Bound("required_primitives", "required_missing", 1, 0, "count"))
        if not self.allow_reference_singular:
            out.append(Bound("allow_reference_singular", "reference_singular", 1, 0, "flag"))
        out += [Bound(name, col, sign, bound) for name, col, sign, bound in self.ranges]
        return tuple(out)


@dataclass(frozen=True, slots=True)
class Bound:
    """One constraint: ``sign · (measure(column) − bound) <= 0`` holds for a feasible row.

    ``kind`` says how the column is measured: ``number`` (its value), ``count`` (the names
    a ``;``-joined text lists) or ``flag`` (1 when true)."""

    name: str
    column: str
    sign: int
    bound: float
    kind: str = "number"

    def measure(self, value) -> float:
        if self.kind == "count":
            return float(len([x for x in str(value).split(";") if x]))
        if self.kind == "flag":
            return float(bool(value))
        return value

    def excess(self, row) -> float:
        """How far a row (a mapping of columns) is past the bound (``<= 0``: within it)."""
        return float(self.sign * (self.measure(row[self.column]) - self.bound))


@dataclass(frozen=True, slots=True)
class RankKey:
    """One ranking criterion: a column, best-first direction."""

    column: str
    descending: bool

    def __str__(self) -> str:
        return ("-" if self.descending else "") + self.column


@dataclass(frozen=True, slots=True)
class Space:
    """A validated design space (immutable).

    ``finger_options`` has one entry for a *shared* space (every finger draws from it
    and may sit at any base) or one per base for a *fixed-slot* space (finger ``i`` sits
    at ``bases[i]``; ``fixed_slots`` is True).
    """

    name: str
    source: str
    units: str
    finger_counts: tuple[int, ...]
    bases: tuple[Vec, ...]
    finger_options: tuple[FingerOptions, ...]
    fixed_slots: bool
    reference: Vec
    actuation: Actuation
    primitives: tuple[PrimitiveSpec, ...]
    constraints: Constraints
    rank_by: tuple[RankKey, ...]
    top: int = 20
    seed: int = 0
    sample: int | None = None
    description: str = ""
    digest: str = ""  #: sha256 of the file's text (checkpoints refuse another space)
    #: ``search`` objectives (``-col`` maximised); empty: one score from ``rank_by``
    objectives: tuple[RankKey, ...] = ()
    #: search parameters of the base pattern: ``radius`` and ``offset`` (degrees)
    palm_ranges: tuple[tuple[str, Range], ...] = ()
    base_angles: tuple[Num, ...] = ()  #: degrees of a pattern's bases (before ``offset``)
    base_height: Num = Fraction(0)

    def options_at(self, base: int) -> FingerOptions:
        return self.finger_options[base if self.fixed_slots else 0]

    def range_needs(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """What ranges this space asks for: the one-parameter primitives whose ranges and the
        multi-dimensional ones whose workspaces every row needs -- those with ``min_range`` or
        ``min_workspace``, and those with a range column in ``rank_by``, ``objectives`` or
        ``constraints`` (each costs a continuation per row, so no other is computed);
        ``((), ())`` when none: the tables then have no range columns.

        >>> from handsearch.design.space import loads
        >>> sp = loads("{name: s, fingers: 1, finger: {topologies: [R], axes: [z]}, "
        ...            "primitives: [twist, {lift: {min_range: 2}}, slide_x, writing], rank_by: [-range_twist]}")
        >>> sp.range_needs()
        (('twist', 'lift'), ())
        """
        cols = set(range_columns(self.primitives))
        used = {k.column for k in (*self.rank_by, *self.objectives)} | {c for _, c, _, _ in self.constraints.ranges}
        one = tuple(p.name for p in self.primitives if f"range_{p.name}" in cols and (
            p.min_range is not None or {f"range_{p.name}", f"range_{p.name}_minus", f"range_{p.name}_plus"} & used))
        multi = tuple(p.name for p in self.primitives if f"workspace_{p.name}" in cols
                      and (p.min_workspace is not None or f"workspace_{p.name}" in used))
        return one, multi

    def sensed_primitives(self) -> tuple[str, ...]:
        """The primitives whose range *ends* (``range_<p>_minus``, ``range_<p>_plus``) this space
        ranks, optimises or constrains: a palm symmetry that turns such a primitive's sense
        (a mirror turns ``twist``; a half turn, ``slide_x``) would swap the ends, so it
        does not dedupe layouts here (:mod:`handsearch.design.layouts`)."""
        used = {k.column for k in (*self.rank_by, *self.objectives)} | {c for _, c, _, _ in self.constraints.ranges}
        return tuple(p.name for p in self.primitives if {f"range_{p.name}_minus", f"range_{p.name}_plus"} & used)

    def range_columns(self) -> tuple[str, ...]:
        """The range columns of this space's tables (:meth:`range_needs`; empty: none)."""
        one, multi = self.range_needs()
        return tuple(c for n in one for c in (f"range_{n}", f"range_{n}_minus", f"range_{n}_plus")) + \
            tuple(f"workspace_{n}" for n in multi)
