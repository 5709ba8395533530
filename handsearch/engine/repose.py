"""Re-posing: the hand with its reference pose moved to a configuration of the closed chain.

Used to derive compositions at a generic configuration when the reference pose is singular.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from handsearch.core import geom, screws
from handsearch.engine.numeric import Config, Model, build
from handsearch.model.pairs import Move
from handsearch.model.spec import Contact, Finger, HandSpec

__all__ = ["repose"]


def repose(hand: HandSpec, cfg: Config, model: Model | None = None) -> HandSpec:
    """The hand with its reference pose moved to configuration ``cfg`` of :func:`build`
    (``model``: ``build(hand)``, when the caller has it already).

    Every joint's point and axes, every contact point and normal and the object point O
    are carried along by the fingers' motion, names unchanged (geometry becomes float).
    Used to derive compositions at a generic configuration when the reference is singular.

    Examples
    --------
    >>> from handsearch.model.handfile import load_hand
    >>> hand = load_hand("search_spaces/hands/2F-2RR.yaml")
    >>> from handsearch.engine.numeric import build, figures, sample_configs
    >>> model = build(hand)
    >>> cfg = sample_configs(model, 1, seed=1)[0]
    >>> moved = repose(hand, cfg)
    >>> figures(moved).object_dof, moved.fingers[0].contact.name
    (4, 'C1')
    """
    model = build(hand) if model is None else model
    L = model.scale

    def palm(g):  # scaled displacement -> palm units
        out = np.array(g, dtype=float)
        out[:3, 3] *= L
        return out

    def fvec(v):
        return tuple(float(x) for x in v)

    fingers = []
    for i, f in enumerate(hand.fingers):
        theta = cfg.theta[model.offsets[i] : model.offsets[i + 1]]
        moves = [screws.exp6(xi * t) for xi, t in zip(model.limbs[i], theta)]
        k = 0
        g = np.eye(4)
        joints = []
        for j in f.joints:
            gp = palm(g)
            pt = None if j.point is None else fvec(screws.act(gp, [float(x) for x in j.point]))
            # each axis turns with the joint's coordinates before its motion if it is carried
            # (a U joint's second axis), else with the finger before the joint
            axes: dict[int, tuple] = {}
            g_local = g
            for m, e in zip(j.kind.motions, moves[k : k + j.type.dof]):
                if m.axis.startswith("axis") and int(m.axis[-1]) not in axes:
                    R = palm(g_local if m.carried else g)[:3, :3]
                    axes[int(m.axis[-1])] = fvec(R @ [float(x) for x in j.axes[int(m.axis[-1])]])
                g_local = g_local @ e
            joints.append(dataclasses.replace(j, axes=tuple(axes[n] for n in sorted(axes)), point=pt,
                                              pitch=float(j.pitch)))
            for e in moves[k : k + j.type.dof]:
                g = g @ e
            k += j.type.dof
        fingers.append(Finger(f.name, tuple(joints), _moved_contact(f.contact, g, moves[k:], palm, fvec)))
    gobj = palm(cfg.g)
    ref = fvec(screws.act(gobj, [float(x) for x in hand.reference]))
    return dataclasses.replace(hand, fingers=tuple(fingers), reference=ref, name=hand.name)


def _moved_contact(c: Contact, g: np.ndarray, moves: list, palm, fvec) -> Contact:
    """The contact carried by the finger (``g``) and by its own motions (``moves``).

    The contact point moves with the pair's leading translations (a sliding contact has slid
    in its tangent plane); the normal turns with the finger, or, for a pair with a carried
    tangent axis (soft), is the cross product of its two tangent axes as moved.
    """
    gp = palm(g)
    gs = g
    for m, e in zip(c.kind.motions, moves):
        if m.move is not Move.TRANSLATION:
            break
        gs = gs @ e
    point = screws.act(palm(gs), [float(x) for x in c.point])
    normal = None if c.normal is None else fvec(gp[:3, :3] @ [float(x) for x in c.normal])
    if any(m.carried for m in c.kind.motions):
        tangents = dict(zip(("t1", "t2"), geom.normal_plane_basis_float(c.normal)))
        g_local, moved = g, {}
        for m, e in zip(c.kind.motions, moves):
            R = palm(g_local if m.carried else g)[:3, :3]
            moved[m.axis] = R @ tangents[m.axis]
            g_local = g_local @ e
        normal = fvec(np.cross(moved["t1"], moved["t2"]))
    return Contact(c.name, c.type, fvec(point), normal)
