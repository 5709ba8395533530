"""The one table of kinematic pair types: joints and fingertip contacts.

Every joint type (R, P, H, C, U, S) and contact type (point, rigid, sliding, soft) is a
:class:`PairKind`: its elementary motions, one per coordinate and palm side first, and
the Hervé subgroups of the whole pair.  Everything type-specific is derived from here:

* the unit twists of a pair (:meth:`handsearch.model.spec.Joint.twists`, ``Contact.twists``);
* the hand-file keys a joint needs (:mod:`handsearch.model.handfile`);
* the Hervé factors of a finger (:func:`handsearch.analysis.reduce.finger_factors`): the
  pair's ``group`` when every coordinate is free, its free elementary motions otherwise;
* the moved geometry of a re-posed hand (:mod:`handsearch.engine.repose`): ``carried``
  axes turn with the pair's earlier coordinates, a contact point moves with its pair's
  translations;
* the Pinocchio chain of the cross-check (:mod:`handsearch.engine.pinocchio_bridge`).

An elementary motion's ``axis`` names where its direction comes from: ``axis0`` /
``axis1`` (the joint's own axes), ``x`` / ``y`` / ``z`` (palm axes) or ``t1`` / ``t2``
(the tangent basis of a contact normal, :func:`handsearch.core.geom.normal_plane_basis`).

Examples
--------
>>> JOINTS["U"].dof, [str(m) for m in JOINTS["U"].motions]
(2, ['R(axis0)', 'R(axis1, carried)'])
>>> CONTACTS["sliding"].group, CONTACTS["soft"].dof
(('T2', 'S'), 2)
>>> sorted(k for k, p in JOINTS.items() if p.actuable)
['H', 'P', 'R', 'U']
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

__all__ = ["CONTACTS", "JOINTS", "Motion", "Move", "PairKind"]


class Move(enum.Enum):
    """The three one-parameter subgroups a coordinate can move along."""

    ROTATION = "R"
    TRANSLATION = "T"
    SCREW = "H"


@dataclass(frozen=True, slots=True)
class Motion:
    """One elementary motion (one coordinate) of a pair."""

    move: Move
    axis: str  #: ``axis0``, ``axis1``, ``x``, ``y``, ``z``, ``t1`` or ``t2``
    carried: bool = False  #: the axis turns with the pair's earlier coordinates

    def __str__(self) -> str:
        return f"{self.move.value}({self.axis}{', carried' if self.carried else ''})"


@dataclass(frozen=True, slots=True)
class PairKind:
    """A joint or contact type: its motions, Hervé subgroups and file keys."""

    name: str
    motions: tuple[Motion, ...]
    #: Hervé subgroups of the whole pair (free), palm side first; ``()``: the product of
    #: its elementary motions (R, P, H, U, a soft contact)
    group: tuple[str, ...] = ()
    required: frozenset[str] = frozenset()  #: hand-file keys besides name and type
    optional: frozenset[str] = frozenset()
    actuable: bool = False  #: its coordinates are actuated by default (R, P, H, U)
    pinocchio: str = "motions"  #: ``motions`` (one Pinocchio joint each) or ``spherical``
    doc: str = ""

    @property
    def dof(self) -> int:
        return len(self.motions)


def _m(move: str, axis: str, carried: bool = False) -> Motion:
    return Motion(Move(move), axis, carried)


_ROT_XYZ = (_m("R", "x"), _m("R", "y"), _m("R", "z"))

#: joint types, by their letter in hand files and chains
JOINTS: dict[str, PairKind] = {
    "R": PairKind("R", (_m("R", "axis0"),), required=frozenset({"axis", "point"}), actuable=True,
                  doc="revolute: rotation about an axis through a point"),
    "P": PairKind("P", (_m("T", "axis0"),), required=frozenset({"axis"}), optional=frozenset({"point"}),
                  actuable=True, doc="prismatic: translation along an axis"),
    "H": PairKind("H", (_m("H", "axis0"),), required=frozenset({"axis", "point", "pitch"}), actuable=True,
                  doc="helical: screw motion of a pitch (length per radian) about an axis"),
    "C": PairKind("C", (_m("R", "axis0"), _m("T", "axis0")), group=("C",),
                  required=frozenset({"axis", "point"}),
                  doc="cylindrical: rotation about and translation along one axis"),
    "U": PairKind("U", (_m("R", "axis0"), _m("R", "axis1", carried=True)),
                  required=frozenset({"axes", "point"}), actuable=True,
                  doc="universal: two rotations about axes meeting at a point, palm-side axis first"),
    "S": PairKind("S", _ROT_XYZ, group=("S",), required=frozenset({"point"}), pinocchio="spherical",
                  doc="spherical: any rotation about a point"),
}

#: contact types (the pair between a fingertip and the object), by their hand-file name
CONTACTS: dict[str, PairKind] = {
    "point": PairKind("point", _ROT_XYZ, group=("S",),
                      doc="point contact with friction: a spherical pair at the contact point"),
    "rigid": PairKind("rigid", (), doc="welded: no relative motion"),
    "sliding": PairKind("sliding", (_m("T", "t1"), _m("T", "t2")) + _ROT_XYZ, group=("T2", "S"),
                        doc="frictionless point: the contact slides in the tangent plane, the object turns about it"),
    "soft": PairKind("soft", (_m("R", "t1"), _m("R", "t2", carried=True)),
                     doc="soft finger: two rotations about tangent axes, no spin about the normal"),
}
