"""An independent cross-check of the numeric engine, built on Pinocchio.

The hand–object closed chain is written as one Pinocchio model: every finger is a
kinematic chain hanging from the universe (the palm), the object is a free-flyer, and
each fingertip contact is a *constraint* between a frame on the finger's last link and
a frame on the object, both at the contact point:

==========  ===============================================================
joint       Pinocchio joint model(s)
==========  ===============================================================
R           ``JointModelRevoluteUnaligned(axis)``
P           ``JointModelPrismaticUnaligned(axis)``
H           ``JointModelHelicalUnaligned(axis, pitch)`` (pitch: length/radian)
C           revolute then prismatic about/along the same axis (``C1.1``, ``C1.2``)
U           two revolutes at the same point, palm side first (``U1.1``, ``U1.2``)
S           ``JointModelSpherical``
object      ``JointModelFreeFlyer`` placed at the hand's reference point ``O``
==========  ===============================================================

==========  ===============================================================
contact     constraint
==========  ===============================================================
point       ``PointAnchorConstraintModel`` (3 rows: the points coincide)
rigid       ``FrameAnchorConstraintModel`` (6 rows: the frames coincide)
sliding,    not modelled here (:class:`~handsearch.errors.HandsearchError`)
soft
==========  ===============================================================

Every Pinocchio frame is aligned with the palm at the reference configuration
(neutral joints, object at the identity), so joint axes are given in palm
coordinates.  Lengths are divided by the hand's length scale ``L``
(:meth:`~handsearch.model.spec.HandSpec.length_scale`) so that the constraint Jacobian is
dimensionless and one *relative* rank tolerance fits every hand.

The figures come from the null space of the constraint Jacobian ``J_c`` (rows: the
constraints, columns: every velocity coordinate of the model, object included):
``config_dof = dim ker J_c``; ``object_dof`` is the rank of the object's spatial
twists over that kernel; ``uncontrollable_dof`` is the same with the actuated
coordinates ``hand.actuated`` locked (extra rows ``v_i = 0``).

Pinocchio orders twists ``(v, ω)``; handsearch orders them ``(ω, v)``.  The
conversion is done here and only here (:func:`to_handsearch_twist`): every twist this
module returns is a handsearch spatial twist ``(ω, v)`` in the palm frame, palm units.

Pinocchio 4.1 API notes (what worked): ``PointAnchorConstraintModel(model, joint1,
placement1, joint2, placement2)`` and ``FrameAnchorConstraintModel(...)`` wrapped in
``ConstraintModel`` and stacked in ``StdVec_ConstraintModel``; ``calc(model, data,
cdata)`` must be called on each constraint (after ``forwardKinematics``) before
``getConstraintsJacobian(model, data, cmodels, cdatas)`` -- without it the anchor
placements are stale (the identity) and the Jacobian is silently wrong.  The rows
are ``J(object anchor) − J(fingertip anchor)``.  A second, hand-built Jacobian from
``getFrameJacobian(..., LOCAL_WORLD_ALIGNED)`` of the fingertip and object contact
frames is available (``method="frames"``) and must agree.

Examples
--------
>>> from handsearch.model.handfile import load_hand
>>> fig = pinocchio_figures(load_hand("search_spaces/hands/2F-2RR.yaml"))
>>> fig["config_dof"], fig["object_dof"], fig["uncontrollable_dof"], fig["idle_dof"]
(4, 4, 1, 0)
>>> pinocchio_figures(load_hand("search_spaces/hands/3F-3RR.yaml"), method="frames")["object_dof"]
3
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from handsearch.core.tolerances import PINOCCHIO_RANK_RTOL
from handsearch.errors import HandsearchError
from handsearch.model.pairs import Move
from handsearch.model.spec import ContactType, HandSpec, as_float, motion_axis

__all__ = [
    "RANK_RTOL",
    "PinocchioHand",
    "build_pinocchio",
    "configuration",
    "constraint_jacobian",
    "constraint_residual",
    "coupling_rows",
    "object_jacobian",
    "pinocchio_figures",
    "to_handsearch_twist",
]

RANK_RTOL = PINOCCHIO_RANK_RTOL

_SUPPORTED_CONTACTS = (ContactType.POINT, ContactType.RIGID)


@dataclass(frozen=True, eq=False)
class PinocchioHand:
    """A hand as a Pinocchio model with contact constraints (scaled units).

    Attributes
    ----------
    hand : HandSpec
        The hand it was built from.
    scale : float
        Length scale ``L``; Pinocchio lengths are palm lengths divided by ``L``.
    model : pinocchio.Model
        Fingers from the universe, then the free-flyer object (joint ``"object"``).
    object_joint : int
        Joint index of the object's free-flyer.
    coordinates : dict
        Velocity index of each handsearch joint coordinate (``A1``, ``U1.2`` ...);
        an S joint is listed under its name with its first of three indices.
    contacts : tuple
        Per finger ``(contact_type, tip_joint, tip_placement, object_placement)``;
        ``tip_joint`` is 0 (the palm) for a finger without joints.
    tip_frames, object_frames : tuple of int
        Frame ids of the fingertip and object contact frames, finger by finger.
    """

    hand: HandSpec
    scale: float
    model: pin.Model
    object_joint: int
    coordinates: dict
    contacts: tuple
    tip_frames: tuple
    object_frames: tuple

    def q0(self) -> np.ndarray:
        """The reference configuration: neutral joints, object at the identity."""
        return pin.neutral(self.model)


def _unit(v) -> np.ndarray:
    a = as_float(v)
    return a / np.linalg.norm(a)


def _se3(t) -> pin.SE3:
    return pin.SE3(np.eye(3), np.asarray(t, dtype=float))


def _joint_chain(j, L: float) -> list[tuple[str, object]]:
    """Pinocchio joints of one hand joint, from the pair table: one per elementary motion
    (named by the joint's coordinates), or one spherical joint."""
    if j.kind.pinocchio == "spherical":
        return [(j.name, pin.JointModelSpherical())]
    chain = []
    for name, m in zip(j.coordinates, j.kind.motions):
        a = _unit(motion_axis(m, j.axes))
        if m.move is Move.ROTATION:
            jm = pin.JointModelRevoluteUnaligned(a)
        elif m.move is Move.TRANSLATION:
            jm = pin.JointModelPrismaticUnaligned(a)
        else:
            jm = pin.JointModelHelicalUnaligned(a, float(j.pitch) / L)
        chain.append((name, jm))
    return chain


def build_pinocchio(hand: HandSpec) -> PinocchioHand:
    """Pinocchio model of ``hand`` at its reference pose (lengths scaled by ``L``).

    Raises
    ------
    HandsearchError
        If a contact is ``sliding`` or ``soft`` (not modelled by the bridge).
    """
    L = hand.length_scale()
    model = pin.Model()
    model.name = hand.name
    coords: dict[str, int] = {}
    tips = []
    for f in hand.fingers:
        if f.contact.type not in _SUPPORTED_CONTACTS:
            raise HandsearchError(
                f"{hand.source}: contact {f.contact.name} is '{f.contact.type.value}'; the "
                "Pinocchio bridge models only point and rigid contacts"
            )
        parent, origin = 0, np.zeros(3)
        for j in f.joints:
            p = origin if j.point is None else as_float(j.point) / L
            chain = _joint_chain(j, L)
            for k, (name, jm) in enumerate(chain):
                placement = _se3(p - origin) if k == 0 else pin.SE3.Identity()
                parent = model.addJoint(parent, jm, placement, name)
                coords[name] = model.joints[parent].idx_v
            origin = p
        c = as_float(f.contact.point) / L
        tips.append((f.contact.type, parent, _se3(c - origin), c, f.contact.name))
    ref = as_float(hand.reference) / L
    obj = model.addJoint(0, pin.JointModelFreeFlyer(), _se3(ref), "object")
    contacts, tip_frames, obj_frames = [], [], []
    for ctype, tip_joint, tip_pl, c, cname in tips:
        obj_pl = _se3(c - ref)  # every frame is palm-aligned at the reference pose
        tip_frames.append(
            model.addFrame(pin.Frame(f"tip:{cname}", tip_joint, tip_pl, pin.FrameType.OP_FRAME))
        )
        obj_frames.append(
            model.addFrame(pin.Frame(f"object:{cname}", obj, obj_pl, pin.FrameType.OP_FRAME))
        )
        contacts.append((ctype, tip_joint, tip_pl, obj_pl))
    return PinocchioHand(
        hand, L, model, obj, coords, tuple(contacts), tuple(tip_frames), tuple(obj_frames)
    )


def _constraints(ph: PinocchioHand):
    cms = pin.StdVec_ConstraintModel()
    for ctype, tip_joint, tip_pl, obj_pl in ph.contacts:
        cls = (
            pin.PointAnchorConstraintModel
            if ctype is ContactType.POINT
            else pin.FrameAnchorConstraintModel
        )
        cms.append(pin.ConstraintModel(cls(ph.model, tip_joint, tip_pl, ph.object_joint, obj_pl)))
    return cms


def constraint_jacobian(ph: PinocchioHand, q=None, method: str = "constraints") -> np.ndarray:
    """Constraint Jacobian ``(rows, nv)`` at ``q`` (default: the reference), scaled units.

    Parameters
    ----------
    ph : PinocchioHand
    q : array_like, optional
        Configuration (default :meth:`PinocchioHand.q0`).
    method : {"constraints", "frames"}
        ``"constraints"``: Pinocchio's ``getConstraintsJacobian`` over point and frame
        anchor constraints; ``"frames"``: ``J(object frame) − J(tip frame)`` from
        ``getFrameJacobian(..., LOCAL_WORLD_ALIGNED)`` (3 linear rows for a point
        contact, 6 rows for a rigid one).
    """
    model = ph.model
    data = model.createData()
    q = ph.q0() if q is None else np.asarray(q, dtype=float)
    pin.forwardKinematics(model, data, q)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    if method == "constraints":
        cms = _constraints(ph)
        cds = pin.StdVec_ConstraintData()
        for cm in cms:
            cds.append(cm.createData())
        for cm, cd in zip(cms, cds):
            cm.calc(model, data, cd)  # required: updates the anchors' placements
        J = np.asarray(pin.getConstraintsJacobian(model, data, cms, cds), dtype=float)
        return J.reshape(-1, model.nv)
    if method == "frames":
        rows = []
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for (ctype, *_), ft, fo in zip(ph.contacts, ph.tip_frames, ph.object_frames):
            Jt = np.asarray(pin.getFrameJacobian(model, data, ft, lwa)).reshape(6, model.nv)
            Jo = np.asarray(pin.getFrameJacobian(model, data, fo, lwa)).reshape(6, model.nv)
            D = Jo - Jt
            rows.append(D[:3] if ctype is ContactType.POINT else D)
        return np.vstack(rows) if rows else np.zeros((0, model.nv))
    raise ValueError(f"method must be 'constraints' or 'frames', got {method!r}")


def object_jacobian(ph: PinocchioHand, q=None) -> np.ndarray:
    """Map ``(6, nv)`` from velocities to the object's spatial twist ``(ω, v)`` (scaled)."""
    model = ph.model
    data = model.createData()
    q = ph.q0() if q is None else np.asarray(q, dtype=float)
    pin.computeJointJacobians(model, data, q)
    Jw = np.asarray(pin.getJointJacobian(model, data, ph.object_joint, pin.ReferenceFrame.WORLD))
    return to_handsearch_twist(Jw.reshape(6, model.nv))


def to_handsearch_twist(t: np.ndarray) -> np.ndarray:
    """Reorder Pinocchio ``(v, ω)`` twists (first axis of length 6) to ``(ω, v)``.

    >>> to_handsearch_twist(np.array([1.0, 2, 3, 4, 5, 6]))
    array([4., 5., 6., 1., 2., 3.])
    """
    t = np.asarray(t, dtype=float)
    return np.concatenate([t[3:6], t[0:3]], axis=0)


def configuration(ph: PinocchioHand, joint_values=None, g=None) -> np.ndarray:
    """Pinocchio configuration ``q`` from handsearch joint values and an object displacement.

    Parameters
    ----------
    ph : PinocchioHand
    joint_values : mapping, optional
        Coordinate name → value (missing ones are 0): angles in radians for R, H, U and
        the rotation of C; palm lengths for P and the slide of C; for an S joint, its
        name → three angles ``(a, b, c)`` meaning ``Rx(a)·Ry(b)·Rz(c)`` (the product of
        exponentials of rotations about the palm axes, as in the numeric engine), or
        its coordinates ``S.1, S.2, S.3`` one by one.
    g : array_like (4, 4), optional
        The object's displacement from its reference pose, palm frame and units
        (default: the identity).

    Examples
    --------
    >>> from handsearch.model.handfile import load_hand
    >>> ph = build_pinocchio(load_hand("search_spaces/hands/2F-2RR.yaml"))
    >>> constraint_residual(ph, configuration(ph, {"A1": 0.1})) > 1.0
    True
    """
    model = ph.model
    q = ph.q0()
    values = dict(joint_values or {})
    for j in ph.hand.joints:  # an S joint's coordinates S.1, S.2, S.3 → one triple
        if j.kind.pinocchio == "spherical" and any(c in values for c in j.coordinates):
            values[j.name] = tuple(values.pop(c, 0.0) for c in j.coordinates)
    for name, val in values.items():
        jid = model.getJointId(name)
        if jid >= model.njoints:
            raise HandsearchError(f"{ph.hand.source}: unknown joint coordinate '{name}'")
        jm = model.joints[jid]
        if jm.nq == 4:  # spherical: a quaternion
            a, b, c = (float(x) for x in val)
            R = (
                pin.rpy.rpyToMatrix(a, 0, 0)
                @ pin.rpy.rpyToMatrix(0, b, 0)
                @ pin.rpy.rpyToMatrix(0, 0, c)
            )
            q[jm.idx_q : jm.idx_q + 4] = pin.Quaternion(R).coeffs()
        elif "Prismatic" in jm.shortname():
            q[jm.idx_q] = float(val) / ph.scale
        else:
            q[jm.idx_q] = float(val)
    if g is not None:
        G = np.array(g, dtype=float)
        G[:3, 3] /= ph.scale
        M = model.jointPlacements[ph.object_joint]
        X = M.inverse() * pin.SE3(G[:3, :3], G[:3, 3]) * M
        jm = model.joints[ph.object_joint]
        q[jm.idx_q : jm.idx_q + 7] = pin.SE3ToXYZQUAT(X)
    return q


def constraint_residual(ph: PinocchioHand, q=None) -> float:
    """Largest violation of the contact constraints at ``q`` (palm units and radians)."""
    model = ph.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, ph.q0() if q is None else np.asarray(q, float))
    worst = 0.0
    for (ctype, *_), ft, fo in zip(ph.contacts, ph.tip_frames, ph.object_frames):
        Mt, Mo = data.oMf[ft], data.oMf[fo]
        worst = max(worst, float(np.abs(Mo.translation - Mt.translation).max()) * ph.scale)
        if ctype is ContactType.RIGID:
            worst = max(worst, float(np.abs(pin.log3(Mt.rotation.T @ Mo.rotation)).max()))
    return worst


def _kernel(A: np.ndarray, rtol: float) -> np.ndarray:
    n = A.shape[1]
    if A.shape[0] == 0:
        return np.eye(n)
    _, s, Vt = np.linalg.svd(A, full_matrices=True)
    rank = int(np.sum(s > rtol * max(s[0], 1e-300))) if s.size else 0
    return Vt[rank:].T


def _row_basis(M: np.ndarray, rtol: float) -> np.ndarray:
    if M.size == 0:
        return np.zeros((0, 6))
    _, s, Vt = np.linalg.svd(M, full_matrices=False)
    rank = int(np.sum(s > rtol * max(1.0, s[0])))
    return Vt[:rank]


def coupling_rows(ph: PinocchioHand, rows) -> np.ndarray:
    """Velocity rows ``(k, nv)`` of linear functionals of joint coordinates (scaled units).

    ``rows`` are mappings coordinate → coefficient in palm units, as
    :meth:`~handsearch.model.spec.HandSpec.constraint_rows` and
    :meth:`~handsearch.model.spec.HandSpec.lock_rows` give them; a slide's velocity is in
    lengths / ``L`` here, so its coefficient is multiplied by ``L``.
    """
    slides = {c for j in ph.hand.joints for c, m in zip(j.coordinates, j.kind.motions)
              if m.move is Move.TRANSLATION}
    out = np.zeros((len(rows), ph.model.nv))
    for i, row in enumerate(rows):
        for name, v in row.items():
            if name not in ph.coordinates:
                raise HandsearchError(f"{ph.hand.source}: unknown joint coordinate '{name}'")
            out[i, ph.coordinates[name]] = v * (ph.scale if name in slides else 1.0)
    return out


def pinocchio_figures(
    hand: HandSpec,
    rtol: float = RANK_RTOL,
    method: str = "constraints",
    locked=None,
    q=None,
) -> dict:
    """Figures of ``hand`` at its reference configuration (or at ``q``), from Pinocchio.

    Parameters
    ----------
    hand : HandSpec
        Point and rigid contacts only.
    rtol : float
        Relative SVD rank tolerance (scaled units).
    method : {"constraints", "frames"}
        How the constraint Jacobian is formed (see :func:`constraint_jacobian`).
    locked : iterable of str, optional
        Actuators held for ``uncontrollable_dof`` (default ``hand.actuated``): joint
        coordinates or coupling names.  Linkage couplings are constraint rows throughout.
    q : array_like, optional
        A configuration on the closure manifold (see :func:`configuration`); the
        default is the reference configuration.  It is not checked: see
        :func:`constraint_residual`.

    Returns
    -------
    dict
        ``config_dof`` (dimension of the velocity null space of the constraints),
        ``object_dof``, ``idle_dof`` (``config_dof − object_dof``),
        ``uncontrollable_dof`` (object DOF with ``locked`` held), ``object_twists``
        and ``uncontrollable_twists`` (orthonormal-row bases in scaled units turned
        back to palm units, handsearch ``(ω, v)`` spatial twists), ``singular_values``
        of the constraint Jacobian, and ``locked``.

    Examples
    --------
    >>> from handsearch.model.handfile import load_hand
    >>> fig = pinocchio_figures(load_hand("search_spaces/hands/3F-2UR1RR.yaml"))
    >>> fig["object_dof"], fig["uncontrollable_dof"]
    (5, 0)
    >>> pinocchio_figures(load_hand("search_spaces/hands/3F-2UR1RR.yaml"), locked=["U1.1"])["uncontrollable_dof"]
    4
    """
    ph = build_pinocchio(hand)
    C = np.vstack([constraint_jacobian(ph, q, method=method), coupling_rows(ph, hand.constraint_rows())])
    Jo = object_jacobian(ph, q)
    K = _kernel(C, rtol)
    obj = _row_basis((Jo @ K).T, rtol)
    locked = tuple(hand.actuated if locked is None else locked)
    S = coupling_rows(ph, hand.lock_rows(locked))
    KL = _kernel(np.vstack([C, S]), rtol)
    unc = _row_basis((Jo @ KL).T, rtol)
    sv = np.linalg.svd(C, compute_uv=False) if C.size else np.zeros(0)

    def palm(tw):
        out = np.array(tw, dtype=float).reshape(-1, 6)
        out[:, 3:] *= ph.scale
        return out

    return {
        "config_dof": K.shape[1],
        "object_dof": obj.shape[0],
        "idle_dof": K.shape[1] - obj.shape[0],
        "uncontrollable_dof": unc.shape[0],
        "object_twists": palm(obj),
        "uncontrollable_twists": palm(unc),
        "singular_values": sv,
        "locked": locked,
    }
