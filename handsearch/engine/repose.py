"""Re-posing: the hand with its reference pose moved to a configuration of the closed chain.

Used to derive compositions at a generic configuration when the reference pose is singular.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from handsearch.core import geom, screws
from handsearch.engine.numeric import Config, build
from handsearch.model.spec import Contact, ContactType, Finger, HandSpec

__all__ = ["repose"]


def repose(hand: HandSpec, cfg: Config) -> HandSpec:
    """The hand with its reference pose moved to configuration ``cfg`` of :func:`build`.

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
    model = build(hand)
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
        tw = model.limbs[i]
        k = 0
        g = np.eye(4)
        joints = []
        for j in f.joints:
            n = j.type.dof
            gp = palm(g)
            R = gp[:3, :3]
            pt = None if j.point is None else fvec(screws.act(gp, [float(x) for x in j.point]))
            if j.type.value == "U":
                g_mid = palm(g @ screws.exp6(tw[k] * theta[k]))
                axes = (fvec(R @ [float(x) for x in j.axes[0]]), fvec(g_mid[:3, :3] @ [float(x) for x in j.axes[1]]))
            else:
                axes = tuple(fvec(R @ [float(x) for x in a]) for a in j.axes)
            joints.append(dataclasses.replace(j, axes=axes, point=pt, pitch=float(j.pitch)))
            for _ in range(n):
                g = g @ screws.exp6(tw[k] * theta[k])
                k += 1
        gp = palm(g)
        c = f.contact
        cpoint = [float(x) for x in c.point]
        normal = None if c.normal is None else fvec(gp[:3, :3] @ [float(x) for x in c.normal])
        if c.type is ContactType.SLIDING:  # the contact point has slid in the tangent plane
            gs = g @ screws.exp6(tw[k] * theta[k]) @ screws.exp6(tw[k + 1] * theta[k + 1])
            cpoint = screws.act(palm(gs), cpoint)
        else:
            cpoint = screws.act(gp, cpoint)
        if c.type is ContactType.SOFT:  # the second tangent axis turned with the first rotation
            t1, t2 = geom.normal_plane_basis_float(c.normal)
            g1 = palm(g @ screws.exp6(tw[k] * theta[k]))
            normal = fvec(np.cross(gp[:3, :3] @ t1, g1[:3, :3] @ t2))
        contact = Contact(c.name, c.type, fvec(cpoint), normal)
        fingers.append(Finger(f.name, tuple(joints), contact))
    gobj = palm(cfg.g)
    ref = fvec(screws.act(gobj, [float(x) for x in hand.reference]))
    return dataclasses.replace(hand, fingers=tuple(fingers), reference=ref, name=hand.name)
