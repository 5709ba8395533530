"""Degenerate geometry: what about a hand's layout or pose makes its figures special.

:func:`geometry_notes` reads the hand at its reference pose -- coincident or collinear
contacts, dependent joints of one finger (coincident axis lines, parallel translations,
more parallel axes than a plane allows), a contact on one of its finger's joint axes --
and :func:`rank_notes` flags rank decisions of the numeric engine taken within a hair of
the tolerance.  :func:`handsearch.analysis.analyze.analyze` prints both in ``notes``, so a
special figure never passes for a generic one without a word.

Float predicates use :data:`~handsearch.core.tolerances.GEOM_TOL` relative to the hand's
length scale ``L``; ranks use :data:`~handsearch.core.tolerances.RANK_TOL` in scaled units,
as the engine does.

Examples
--------
>>> from handsearch.model.handfile import loads
>>> hand = loads('''
... fingers:
...   - joints: [{name: A1, type: R, axis: z, point: [0, 0, 0]},
...              {name: B1, type: R, axis: z, point: [0, 0, 10]}]
...     contact: {name: C1, point: [5, 0, 20]}
...   - contact: {name: C2, point: [5, 0, 20]}
... ''', "demo.yaml")
>>> for n in geometry_notes(hand):
...     print(n)
contacts C1 and C2 coincide (one point of the object is held twice)
finger f1: joints A1 and B1 are dependent at the reference pose (they share one axis line)
"""

from __future__ import annotations

import itertools

import numpy as np

from handsearch.core import linalg
from handsearch.core.tolerances import GEOM_TOL, RANK_TOL
from handsearch.engine import numeric
from handsearch.model.spec import ContactType, HandSpec, Joint, JointType, as_float

__all__ = ["HAIR", "geometry_notes", "rank_notes"]

#: a singular value within this factor of the rank threshold is "within a hair" of it
HAIR = 100.0
_LINE_TYPES = (JointType.R, JointType.H, JointType.C)


def _on_line(p: np.ndarray, a: np.ndarray, d: np.ndarray, L: float) -> bool:
    d = d / np.linalg.norm(d)
    off = (p - a) - np.dot(p - a, d) * d
    return float(np.linalg.norm(off)) <= GEOM_TOL * L


def _why_dependent(a: Joint, b: Joint, L: float) -> str:
    if a.type in _LINE_TYPES and b.type in _LINE_TYPES:
        da, db = as_float(a.axes[0]), as_float(b.axes[0])
        parallel = np.linalg.norm(np.cross(da, db)) <= GEOM_TOL * np.linalg.norm(da) * np.linalg.norm(db)
        if parallel and _on_line(as_float(b.point), as_float(a.point), da, L):
            return "they share one axis line"
    if a.type is JointType.P and b.type is JointType.P:
        return "their translations are parallel"
    return "their twists are linearly dependent"


def _finger_notes(hand: HandSpec, L: float) -> list[str]:
    notes = []
    for f in hand.fingers:
        joints = f.joints
        pairs = []
        for a, b in itertools.combinations(joints, 2):
            tw = np.vstack([a.twists(), b.twists()])
            if linalg.scaled_rank(tw, L) < len(tw):
                pairs.append((a, b))
                notes.append(
                    f"finger {f.name}: joints {a.name} and {b.name} are dependent at the reference pose "
                    f"({_why_dependent(a, b, L)})"
                )
        tw = f.joint_twists()
        r = linalg.scaled_rank(tw, L)
        if not pairs and len(tw) and r < len(tw):
            notes.append(
                f"finger {f.name}: its {len(tw)} joint coordinates span only {r} twists at the reference "
                "pose (dependent axes, e.g. more parallel axes than a plane allows)"
            )
        c = as_float(f.contact.point)
        for j in joints if f.contact.type is not ContactType.RIGID else ():  # a weld has no point
            if j.type in _LINE_TYPES and _on_line(c, as_float(j.point), as_float(j.axes[0]), L):
                notes.append(
                    f"contact {f.contact.name} lies on the axis of joint {j.name}: that rotation does not "
                    "move the contact point (it turns the object about the axis, or idles)"
                )
    return notes


def _contact_notes(hand: HandSpec, L: float) -> list[str]:
    notes = []
    named = [(f.contact.name, as_float(f.contact.point)) for f in hand.fingers]
    for (na, pa), (nb, pb) in itertools.combinations(named, 2):
        if np.linalg.norm(pa - pb) <= GEOM_TOL * L:
            notes.append(f"contacts {na} and {nb} coincide (one point of the object is held twice)")
    distinct = [(n, p) for i, (n, p) in enumerate(named)
                if all(np.linalg.norm(p - q) > GEOM_TOL * L for _, q in named[:i])]
    if len(distinct) >= 3:
        for (na, pa), (nb, pb), (nc, pc) in itertools.combinations(distinct, 3):
            if _on_line(pc, pa, pb - pa, L):
                notes.append(
                    f"contacts {na}, {nb} and {nc} are collinear: point contacts on one line leave the "
                    "object free to turn about it"
                )
    return notes


def geometry_notes(hand: HandSpec) -> list[str]:
    """Degenerate features of the hand's layout at its reference pose, one sentence each."""
    L = hand.length_scale()
    return _contact_notes(hand, L) + _finger_notes(hand, L)


def _near_threshold(A: np.ndarray) -> float | None:
    """The singular value of ``A`` closest to the rank threshold, if within :data:`HAIR`."""
    if A.size == 0:
        return None
    s = np.linalg.svd(A, compute_uv=False)
    tol = RANK_TOL * max(1.0, float(s[0]))
    near = [float(x) for x in s if tol / HAIR <= x <= tol * HAIR]
    return min(near, key=lambda x: abs(np.log(x / tol))) if near else None


def _decisions(model: numeric.Model, cfg, locked_idx: np.ndarray):
    """The matrices whose numerical rank gives the figures at ``cfg``, as in ``figures_at``:
    the closure matrix (configuration DOF), the object part of its kernel (object DOF), and
    the same two with the locked coordinates held (uncontrollable DOF)."""
    A, _ = numeric.closure_matrix(model, cfg)
    K = linalg.kernel(A)
    lock = np.zeros((len(locked_idx), A.shape[1]))
    lock[np.arange(len(locked_idx)), locked_idx] = 1.0
    AL = np.vstack([A, lock])
    KL = linalg.kernel(AL)
    yield "closure", A
    yield "object-twist", K[model.n :].T
    yield "locked closure", AL
    yield "uncontrollable-twist", KL[model.n :].T


def rank_notes(model: numeric.Model, configs, locked_idx: np.ndarray) -> list[str]:
    """Rank decisions within a hair of the tolerance, at the reference and sampled configs.

    Every rank the figures rest on (see :func:`_decisions`) is decided by :data:`RANK_TOL`;
    a singular value within a factor :data:`HAIR` of that threshold means a slightly
    different geometry (or tolerance) could give other figures.
    """
    notes = []
    where = [("the reference pose", numeric.reference_config(model))]
    where += [(f"sampled configuration {i + 1}", c) for i, c in enumerate(configs)]
    for label, cfg in where:
        for what, M in _decisions(model, cfg, locked_idx):
            s = _near_threshold(M)
            if s is not None:
                tol = RANK_TOL * max(1.0, float(np.linalg.svd(M, compute_uv=False)[0]))
                notes.append(
                    f"rank decision within a hair of the tolerance at {label}: a singular value "
                    f"{s:.1e} of the {what} matrix against the threshold {tol:.0e} (scaled units); "
                    "the figures may change with a slightly different geometry"
                )
                break
    return notes
