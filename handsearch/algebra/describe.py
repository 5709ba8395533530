"""Words and notation for numerically found twist spaces.

A 1-dimensional space is named as the paper would (``{R(C1, c1c2)}``: "rotation about
the line through C1 and C2"), using the hand's named points that lie on the axis.
A space that is the Lie algebra of one of Hervé's subgroups is named by that subgroup
(:func:`handsearch.algebra.rules.identify`); any other space is described by its dimension,
its translations and a basis of rotations.

Examples
--------
>>> import numpy as np
>>> from fractions import Fraction as F
>>> pts = {"C1": (F(-15), F(0), F(60)), "C2": (F(15), F(0), F(60))}
>>> xi = np.array([[1.0, 0, 0, 0, 60.0, 0]])   # rotation about x through (0, 0, 60)
>>> d = describe(xi, pts)
>>> d.notation, d.prose
('{R(C1, c1c2)}', 'rotation about the line through C1 and C2')
>>> describe(np.zeros((0, 6)), pts).notation
'{I}'
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from handsearch.algebra import subgroups as sg
from handsearch.algebra.rules import identify
from handsearch.core import geom
from handsearch.core.tolerances import GEOM_TOL, NAMED_POINT_TOL, ZERO_ROTATION

__all__ = ["Description", "describe", "describe_twist", "prose", "snap_direction"]


@dataclass(frozen=True, slots=True)
class Description:
    dim: int
    notation: str  #: subgroup notation when the space is a subgroup's algebra, else prose
    prose: str
    subgroup: sg.Subgroup | None = None


def snap_direction(d: np.ndarray, tol: float = GEOM_TOL):
    """Exact coordinate direction when ``d`` is within ``tol`` of one, else the unit float."""
    d = np.asarray(d, float) / np.linalg.norm(d)
    for k in range(3):
        if abs(abs(d[k]) - 1.0) < tol:
            out = [Fraction(0)] * 3
            out[k] = Fraction(1)
            return tuple(out)
    return tuple(float(x) for x in d)


def _named_on_line(points: dict, p: np.ndarray, u: np.ndarray, tol: float) -> list[str]:
    out = []
    for name, q in points.items():
        qv = geom.to_float(q)
        if np.linalg.norm(np.cross(qv - p, u)) < tol:
            out.append(name)
    return out


def _scale(points: dict) -> float:
    if not points:
        return 1.0
    pts = np.array([geom.to_float(q) for q in points.values()])
    return max(1.0, float(np.abs(pts).max()))


def describe_twist(xi, points: dict) -> Description:
    """Name one twist (palm units) as a rotation, translation or screw of the hand."""
    xi = np.asarray(xi, float)
    w, v = xi[:3], xi[3:]
    L = _scale(points)
    if np.linalg.norm(w) < GEOM_TOL * max(1.0, np.linalg.norm(v) / L):
        u = snap_direction(v)
        lab = sg.axis_label(u)
        s = sg.T(u, axis_label=lab)
        return Description(1, str(s), f"translation along {lab}", s)
    nw = np.linalg.norm(w)
    u = w / nw
    pitch = float(w @ v) / nw**2
    p = np.cross(w, v) / nw**2
    p = np.where(np.abs(p) < GEOM_TOL * L, 0.0, p)
    u = np.where(np.abs(u) < ZERO_ROTATION, 0.0, u) + 0.0  # no negative zeros
    named = _named_on_line(points, p, u, NAMED_POINT_TOL * L)
    order = [n for n in points if n in named and n != "O"] + (["O"] if "O" in named else [])
    exact_u = snap_direction(u)
    if order:
        anchor = geom.vec(points[order[0]])
        plabel = order[0]
    else:
        anchor = tuple(float(x) for x in p)
        plabel = None
    pair = next(
        ((a, b) for i, a in enumerate(order) for b in order[i + 1 :]
         if not geom.same_point(geom.vec(points[a]), geom.vec(points[b]), L)),
        None,
    )
    if pair is not None:
        a, b = pair
        dlabel = a.lower() + b.lower()
        where = f"the line through {a} and {b}"
        exact_u = geom.sub(geom.vec(points[b]), geom.vec(points[a]))
    elif order:
        dlabel = sg.axis_label(exact_u)
        where = f"the {dlabel} axis through {order[0]}" if dlabel in "xyz" else f"the axis {dlabel} through {order[0]}"
    else:
        dlabel = sg.axis_label(exact_u)
        where = f"the line through {sg.point_text(anchor)} along {dlabel}"
    if abs(pitch) < GEOM_TOL * L:
        s = sg.R(anchor, exact_u, point_label=plabel, axis_label=dlabel)
        return Description(1, str(s), f"rotation about {where}", s)
    s = sg.H(anchor, exact_u, pitch, point_label=plabel, axis_label=dlabel)
    return Description(1, str(s), f"screw motion of pitch {pitch:.6g} about {where}", s)


def _identify(twists: np.ndarray, points: dict):
    try:
        return identify(twists, points)
    except Exception:  # noqa: BLE001 - identification is best effort; prose follows
        return None


def describe(twists, points: dict) -> Description:
    """Describe the span of ``twists`` (rows, palm units)."""
    tw = np.asarray(twists, float).reshape(-1, 6)
    k = tw.shape[0]
    if k == 0:
        return Description(0, "{I}", "no motion (rigid)", sg.I())
    if k == 1:
        return describe_twist(tw[0], points)
    s = _identify(tw, points)
    if s is not None:
        return Description(k, str(s), prose(s), s)
    # translations inside the span, then the rest
    _, sv, Vt = np.linalg.svd(tw[:, :3].T, full_matrices=True)
    null = Vt[int(np.sum(sv > GEOM_TOL)):]  # coefficient combos with zero rotation
    parts = []
    trans = null @ tw if len(null) else np.zeros((0, 6))
    if len(trans):
        parts.append(f"{len(trans)} translation(s)")
    rot_dim = k - len(trans)
    if rot_dim:
        parts.append(f"{rot_dim} rotation(s)")
    return Description(k, f"{k}-dimensional motion (not a subgroup)", f"{k}-dimensional motion: " + " and ".join(parts))


_PROSE = {
    sg.Kind.T2: "planar translations normal to {d}",
    sg.Kind.T3: "all translations",
    sg.Kind.G: "planar motion in planes normal to {d}",
    sg.Kind.S: "spherical rotation about {p}",
    sg.Kind.C: "cylindrical motion about the axis {d} through {p}",
    sg.Kind.X: "Schoenflies motion: translations and rotations about axes parallel to {d}",
    sg.Kind.Y: "translating screw motion along {d}",
    sg.Kind.D: "every displacement",
    sg.Kind.I: "no motion (rigid)",
    sg.Kind.R: "rotation about the axis {d} through {p}",
    sg.Kind.T: "translation along {d}",
    sg.Kind.H: "screw motion about the axis {d} through {p}",
}


def prose(s: sg.Subgroup) -> str:
    d = s._dir_text() if s.direction is not None else ""
    p = s._pt_text() if s.point is not None else ""
    return _PROSE[s.kind].format(d=d, p=p)
