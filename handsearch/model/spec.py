"""Immutable description of a hand: palm, serial fingers, fingertip contacts.

A :class:`HandSpec` is the *model* (in Pinocchio's model/data split): it never
changes, and every analysis returns new result objects.  Geometry is kept exact
where the file gave it exactly (``fractions.Fraction``) and as ``float``
otherwise; all points and axes are in the palm frame at the reference pose.

Examples
--------
>>> from fractions import Fraction as F
>>> j = Joint("A1", JointType.R, axes=((F(0), F(1), F(0)),), point=(F(-30), F(0), F(0)))
>>> j.coordinates
('A1',)
>>> u = Joint("U1", JointType.U, axes=((0, 0, 1), (1, 0, 0)), point=(0, 0, 0))
>>> u.coordinates
('U1.1', 'U1.2')
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from handsearch.core import geom, screws
from handsearch.core.tolerances import GEOM_TOL
from handsearch.model.pairs import CONTACTS, JOINTS, Motion, Move, PairKind

__all__ = [
    "ACTUABLE_TYPES",
    "Contact",
    "ContactType",
    "Coupling",
    "CouplingType",
    "Finger",
    "HandSpec",
    "Joint",
    "JointType",
    "Num",
    "Vec",
    "motion_axis",
    "pair_twists",
]

Num = Fraction | float
Vec = tuple[Num, Num, Num]


class JointType(enum.Enum):
    """Lower kinematic pairs a finger can be made of."""

    R = "R"  #: revolute: axis, point
    P = "P"  #: prismatic: axis
    H = "H"  #: helical: axis, point, pitch (length per radian)
    C = "C"  #: cylindrical: axis, point (rotation and translation along it)
    U = "U"  #: universal: two axes meeting at a point (palm-side axis first)
    S = "S"  #: spherical: point

    @property
    def dof(self) -> int:
        return JOINTS[self.value].dof


#: joint types whose coordinates are actuated by default and may be listed by ``actuators``
ACTUABLE_TYPES = frozenset(t for t in JointType if JOINTS[t.value].actuable)


class ContactType(enum.Enum):
    """Kinematic model of a fingertip contact: the motion of the object relative to the tip."""

    POINT = "point"  #: point contact with friction: spherical pair, 3 rotations
    RIGID = "rigid"  #: welded: no relative motion
    SLIDING = "sliding"  #: frictionless point: 2 tangent translations, then 3 rotations
    SOFT = "soft"  #: soft finger: 2 rotations about tangent axes, no spin about the normal

    @property
    def dof(self) -> int:
        return CONTACTS[self.value].dof


def as_float(v) -> np.ndarray:
    """Float array of an exact or float vector."""
    return np.array([float(x) for x in v], dtype=float)


_PALM_AXES = {"x": np.eye(3)[0], "y": np.eye(3)[1], "z": np.eye(3)[2]}


def motion_axis(m: Motion, axes: tuple, normal=None) -> np.ndarray:
    """Float direction of an elementary motion of a pair (see :mod:`handsearch.model.pairs`)."""
    if m.axis in _PALM_AXES:
        return _PALM_AXES[m.axis]
    if m.axis in ("t1", "t2"):
        return geom.normal_plane_basis_float(normal)[m.axis == "t2"]
    return as_float(axes[int(m.axis[-1])])


def pair_twists(kind: PairKind, axes: tuple, point, pitch, normal=None) -> np.ndarray:
    """Unit twists ``(dof, 6)`` of a pair's elementary motions at the reference pose."""
    if not kind.motions:
        return np.zeros((0, 6))
    p = None if point is None else as_float(point)
    out = []
    for m in kind.motions:
        a = motion_axis(m, axes, normal)
        if m.move is Move.ROTATION:
            out.append(screws.rotation_twist(a, p))
        elif m.move is Move.TRANSLATION:
            out.append(screws.translation_twist(a))
        else:
            out.append(screws.screw_twist(a, p, float(pitch)))
    return np.stack(out)


@dataclass(frozen=True, slots=True)
class Joint:
    """One lower pair of a finger, in the palm frame at the reference pose.

    ``axes`` holds one axis for R, P, H, C, two for U (palm side first) and none for S.
    ``point`` is on the axis (R, H, C), at the meeting point (U) or the centre (S);
    it is optional for P.
    """

    name: str
    type: JointType
    axes: tuple[Vec, ...] = ()
    point: Vec | None = None
    pitch: Num = 0
    #: ``(lower, upper)`` travel from the reference pose (radians or lengths), or None; a
    #: U joint: one pair per rotation, ``((lower1, upper1), (lower2, upper2))``
    limits: tuple[Num, Num] | tuple[tuple[Num, Num], tuple[Num, Num]] | None = None
    #: the joint's name in the file it was imported from (a URDF name may be no hand-file name)
    source_name: str | None = None

    @property
    def coordinates(self) -> tuple[str, ...]:
        """Names of the joint's 1-DOF coordinates: ``A1`` or ``U1.1, U1.2`` (C: rotation, slide)."""
        n = self.type.dof
        return (self.name,) if n == 1 else tuple(f"{self.name}.{i + 1}" for i in range(n))

    @property
    def kind(self) -> PairKind:
        """The joint's row of the pair table (:mod:`handsearch.model.pairs`)."""
        return JOINTS[self.type.value]

    def coordinate_limits(self) -> tuple[tuple[Num, Num] | None, ...]:
        """``(lower, upper)`` of each coordinate (radians or lengths from the reference), or None.

        >>> Joint("U1", JointType.U, ((0, 0, 1), (1, 0, 0)), (0, 0, 0), limits=((-1, 1), (0, 2))).coordinate_limits()
        ((-1, 1), (0, 2))
        >>> Joint("A1", JointType.R, ((0, 1, 0),), (0, 0, 0)).coordinate_limits()
        (None,)
        """
        if self.limits is None:
            return (None,) * self.type.dof
        if self.type.dof == 1:
            return (tuple(self.limits),)
        return tuple(tuple(p) for p in self.limits)

    def twists(self) -> np.ndarray:
        """Unit twists ``(k, 6)`` of the joint's coordinates at the reference pose."""
        return pair_twists(self.kind, self.axes, self.point, self.pitch)


@dataclass(frozen=True, slots=True)
class Contact:
    """Fingertip contact: the pair between the last finger link and the object."""

    name: str
    type: ContactType
    point: Vec
    normal: Vec | None = None
    #: the fingertip frame it was imported from (URDF/MJCF), if any
    source_name: str | None = None

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(f"{self.name}.{i + 1}" for i in range(self.type.dof))

    @property
    def kind(self) -> PairKind:
        """The contact's row of the pair table (:mod:`handsearch.model.pairs`)."""
        return CONTACTS[self.type.value]

    def twists(self) -> np.ndarray:
        """Unit twists ``(k, 6)`` of the object's motion relative to the fingertip.

        A sliding contact translates first: the contact point slides in the fingertip's
        tangent plane, then the object turns about it -- the set ``{T2(n)}·{S(C)}``.
        """
        return pair_twists(self.kind, (), self.point, 0, self.normal)


@dataclass(frozen=True, slots=True)
class Finger:
    """A serial chain from the palm to a fingertip contact."""

    name: str
    joints: tuple[Joint, ...]
    contact: Contact

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(c for j in self.joints for c in j.coordinates)

    def joint_twists(self) -> np.ndarray:
        if not self.joints:
            return np.zeros((0, 6))
        return np.concatenate([j.twists() for j in self.joints])

    def limb_twists(self) -> np.ndarray:
        """Joint twists followed by contact twists: the whole limb, palm to object."""
        return np.concatenate([self.joint_twists(), self.contact.twists()])


class CouplingType(enum.Enum):
    """How one actuator drives a group of joints (see :class:`Coupling`)."""

    LINKAGE = "linkage"  #: a mechanism (gears, linkage, URDF mimic): ``q_j = r_j·s`` always
    TENDON = "tendon"  #: actuation only: the joints stay free; a locked actuator holds ``Σ r_j·q_j``


@dataclass(frozen=True, slots=True)
class Coupling:
    """One actuator ``name`` driving several joint coordinates with ratios.

    ``linkage``: the joints move together, ``q_j = ratios[j]·s`` (``s`` the actuator's
    coordinate; lengths for P, radians otherwise).  This is a mechanical constraint of the
    closed chain, so it also reduces the object's motion set; locking the actuator locks
    every joint of the group, and while it is free the group moves along the one combined
    twist ``Σ r_j·ξ_j``.  ``tendon``: the joints are mechanically free (an underactuated,
    spring-loaded finger); the actuator sets the tendon excursion ``s = Σ r_j·q_j``
    (``ratios`` are the moment arms), so locking it removes one coordinate of motion.

    Examples
    --------
    >>> c = Coupling("M1", ("A1", "B1"), (1, 2))
    >>> c.constraint_rows()
    ({'A1': 2.0, 'B1': -1.0},)
    >>> c.lock_rows()
    ({'A1': 1.0}, {'B1': 1.0})
    >>> Coupling("T1", ("A1", "B1"), (1, 2), CouplingType.TENDON).lock_rows()
    ({'A1': 1.0, 'B1': 2.0},)
    """

    name: str
    joints: tuple[str, ...]  #: joint coordinates (``A1``, ``U1.2`` ...)
    ratios: tuple[Num, ...]
    type: CouplingType = CouplingType.LINKAGE

    def constraint_rows(self) -> tuple[dict[str, float], ...]:
        """Linear constraints ``Σ c·q = 0`` the coupling adds to the mechanism (linkage only)."""
        if self.type is not CouplingType.LINKAGE:
            return ()
        j0, r0 = self.joints[0], float(self.ratios[0])
        return tuple({j0: float(r), j: -r0} for j, r in zip(self.joints[1:], self.ratios[1:]))

    def lock_rows(self) -> tuple[dict[str, float], ...]:
        """Linear functionals held at zero when the actuator is locked."""
        if self.type is CouplingType.LINKAGE:
            return tuple({j: 1.0} for j in self.joints)
        return ({j: float(r) for j, r in zip(self.joints, self.ratios)},)


@dataclass(frozen=True, slots=True)
class HandSpec:
    """A hand: fingers (serial limbs) closing on one object, and its actuated coordinates.

    ``actuated`` lists actuators: joint *coordinates* (``A1``, ``U1.1`` ...), already
    resolved from the file's names, and the names of ``couplings`` (one actuator each;
    their joints are not listed separately).  ``reference`` is the object point O used by
    motion primitives.
    """

    name: str
    fingers: tuple[Finger, ...]
    actuated: tuple[str, ...]
    reference: Vec
    units: str = "mm"
    source: str = field(default="<memory>", compare=False)
    couplings: tuple[Coupling, ...] = ()

    # -- names ---------------------------------------------------------------------------
    @property
    def joints(self) -> tuple[Joint, ...]:
        return tuple(j for f in self.fingers for j in f.joints)

    @property
    def coordinates(self) -> tuple[str, ...]:
        """Every joint coordinate of the hand, finger by finger (contacts excluded)."""
        return tuple(c for f in self.fingers for c in f.coordinates)

    @property
    def actuable(self) -> tuple[str, ...]:
        """The actuators: 1-DOF joints (R, P, H, each rotation of a U) and couplings.

        A coupling stands in for its joints, at the place of its first joint.
        """
        coupled = {c: k for k in self.couplings for c in k.joints}
        out: list[str] = []
        for j in self.joints:
            for c in j.coordinates:
                if c in coupled:
                    if coupled[c].name not in out:
                        out.append(coupled[c].name)
                elif j.type in ACTUABLE_TYPES:
                    out.append(c)
        return tuple(out)

    def coupling(self, name: str) -> Coupling | None:
        """The coupling called ``name``, if any."""
        return next((k for k in self.couplings if k.name == name), None)

    def lock_rows(self, actuators) -> tuple[dict[str, float], ...]:
        """Linear functionals of the joint coordinates held at zero when ``actuators`` lock.

        A coordinate name locks itself; a coupling name locks its group
        (:meth:`Coupling.lock_rows`).
        """
        rows: list[dict[str, float]] = []
        for a in actuators:
            k = self.coupling(a)
            rows.extend(k.lock_rows() if k is not None else ({a: 1.0},))
        return tuple(rows)

    def constraint_rows(self) -> tuple[dict[str, float], ...]:
        """Linear constraints ``Σ c·q = 0`` of the linkage couplings on the joint coordinates."""
        return tuple(r for k in self.couplings for r in k.constraint_rows())

    def points(self) -> dict[str, Vec]:
        """Named points usable in motion expressions: joints, contacts and ``O``."""
        out: dict[str, Vec] = {}
        for f in self.fingers:
            for j in f.joints:
                if j.point is not None:
                    out[j.name] = j.point
            out[f.contact.name] = f.contact.point
        out.setdefault("O", self.reference)
        return out

    def length_scale(self) -> float:
        """Characteristic length: the largest distance between named points (≥ GEOM_TOL)."""
        pts = np.array([as_float(p) for p in self.points().values()])
        if len(pts) < 2:
            return 1.0
        d = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=-1).max()
        return float(d) if d > GEOM_TOL else 1.0

    def subhand(self, finger_names) -> HandSpec:
        """The hand restricted to some fingers (used to check intermediate reductions)."""
        keep = tuple(f for f in self.fingers if f.name in set(finger_names))
        coords = {c for f in keep for c in f.coordinates}
        couplings, names = [], set(coords)
        for k in self.couplings:
            pairs = [(j, r) for j, r in zip(k.joints, k.ratios) if j in coords]
            if len(pairs) >= 2:
                couplings.append(Coupling(k.name, *map(tuple, zip(*pairs)), k.type))
                names.add(k.name)
            elif pairs and k.name in self.actuated:  # one joint left: an ordinary actuator
                names.add(pairs[0][0])
        coupled = {j for k in couplings for j in k.joints}
        actuated = [a for a in self.actuated if a in names and a not in coupled]
        actuated += [j for k in self.couplings if k.name in self.actuated and k.name not in names
                     for j in k.joints if j in names and j not in actuated]
        return HandSpec(
            name=f"{self.name}[{','.join(f.name for f in keep)}]",
            fingers=keep,
            actuated=tuple(actuated),
            reference=self.reference,
            units=self.units,
            source=self.source,
            couplings=tuple(couplings),
        )

    def cgk_mobility(self) -> int:
        """Chebychev–Grübler–Kutzbach count ``6(n − 1 − j) + Σf`` of the closed chain.

        Bodies: palm, one link per finger joint, the object.  Joints: every finger
        joint and every contact (a rigid contact welds the last link to the object,
        which removes one body and one joint).  A linkage coupling of ``k`` joints
        removes ``k − 1`` freedoms (its constraint rows).
        """
        n = 2  # palm and object
        j = 0
        f = 0
        for fg in self.fingers:
            n += len(fg.joints)
            j += len(fg.joints)
            f += sum(jt.type.dof for jt in fg.joints)
            j += 1
            f += fg.contact.type.dof
        return 6 * (n - 1 - j) + f - len(self.constraint_rows())
