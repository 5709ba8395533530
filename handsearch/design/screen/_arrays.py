"""The batch's arrays: per choice of a catalog, its padded twists and masks (built once per catalog); a batch's scaled
twists and length scales; the screen's result.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field

import numpy as np

from handsearch.core import kernels
from handsearch.core.tolerances import (
    GEOM_TOL,
    ZERO_ROTATION,
)
from handsearch.design.layouts import Catalog, default_actuated
from handsearch.design.space import primitives as prim
from handsearch.design.space.library import probe_hand
from handsearch.model.spec import ACTUABLE_TYPES, Contact, Joint, JointType

__all__ = ["ChoiceArrays", "ScreenResult", "choice_arrays", "scaled_twists"]


# ----------------------------------------------------------------------------- arrays
@dataclass(frozen=True, slots=True, eq=False)
class ChoiceArrays:
    """Per choice, padded arrays the batch gathers from (see :func:`choice_arrays`)."""

    kc: int
    tw: np.ndarray  #: (nc, KC, 6) twists, palm units
    rot: np.ndarray  #: (nc, KC) column has a rotation part (its v is divided by L)
    valid: np.ndarray  #: (nc, KC) real coordinate
    actuable: np.ndarray  #: (nc, KC) R, P, H and U coordinates
    actuated: np.ndarray  #: (nc, KC) actuated under the space's all/chosen policy
    pts: np.ndarray  #: (nc, PP, 3) named points (padded by repetition)
    n_joints: np.ndarray  #: (nc,)
    names: tuple[tuple[str, ...], ...] = field(repr=False)  #: coordinate names, finger index 1
    prim_basis: tuple[np.ndarray, ...] = field(repr=False)  #: primitives' algebras (palm units)


_ARRAYS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def choice_arrays(cat: Catalog) -> ChoiceArrays:
    """Padded twist arrays of every choice of a catalog, built once per catalog and kept
    while it lives (a search builds a small catalog per task: none outlives its task)."""
    got = _ARRAYS.get(cat)
    if got is None:
        got = _ARRAYS[cat] = _choice_arrays(cat)
    return got


def _choice_arrays(cat: Catalog) -> ChoiceArrays:
    """:func:`choice_arrays`, built.

    Designs share joints, contacts and chains, so twists are computed once per joint
    geometry and contact, and names and actuation once per chain (the same floats as
    :meth:`handsearch.model.spec.Finger.limb_twists`, which the tests check).
    """
    designs = cat.designs
    per_top = {}  # topology -> (coordinate names, actuable mask, actuated mask, n joints)
    joint_tw: dict[tuple, np.ndarray] = {}
    contact_tw: dict[tuple, np.ndarray] = {}
    for c, d in enumerate(designs):
        if d.topology not in per_top:
            f = d.finger(1)
            coords = f.coordinates
            able = {x for j in f.joints if j.type in ACTUABLE_TYPES for x in j.coordinates}
            act = set(default_actuated(cat, [c]))
            per_top[d.topology] = (coords, [x in able for x in coords], [x in act for x in coords],
                                   len(f.joints))
    kpad = max(len(v[0]) for v in per_top.values())
    cpad = max(t.dof for t in {d.contact_type for d in designs})
    kc = max(kpad + cpad, 1)
    pp = max(v[3] + 1 for v in per_top.values())
    nc = len(designs)
    tw = np.zeros((nc, kc, 6))
    valid = np.zeros((nc, kc), bool)
    actuable = np.zeros((nc, kc), bool)
    actuated = np.zeros((nc, kc), bool)
    pts = np.zeros((nc, pp, 3))
    nj = np.zeros(nc, np.int64)
    names = []
    for c, d in enumerate(designs):
        coords, able, act, njoints = per_top[d.topology]
        rows = []
        for t, ax, pt in zip(d.topology, d.axes, d.points):
            key = (t, ax, pt, d.pitch if t == "H" else 0)
            got = joint_tw.get(key)
            if got is None:
                got = joint_tw[key] = Joint("A1", JointType(t), ax, pt, key[3]).twists()
            rows.append(got)
        ckey = (d.contact_type, d.contact_point, d.contact_normal)
        ct = contact_tw.get(ckey)
        if ct is None:
            ct = contact_tw[ckey] = Contact("C1", *ckey).twists()
        jt = np.concatenate(rows) if rows else np.zeros((0, 6))
        tw[c, : len(jt)] = jt
        tw[c, kpad : kpad + len(ct)] = ct
        valid[c, : len(jt)] = True
        valid[c, kpad : kpad + len(ct)] = True
        actuable[c, : len(coords)] = able
        actuated[c, : len(coords)] = act
        p = list(d.points) + [d.contact_point]
        pts[c, : len(p)] = [[float(x) for x in q] for q in p]
        pts[c, len(p) :] = pts[c, 0]
        nj[c] = njoints
        names.append(coords)
    rot = np.linalg.norm(tw[..., :3], axis=-1) > ZERO_ROTATION
    basis = prim.primitive_bases(cat.space.primitives, cat.space.reference)
    if any(b is None for b in basis):  # as it raised before: the expression does not parse
        basis = tuple(prim.algebra(prim.product(p, probe_hand(cat.space.reference))) for p in cat.space.primitives)
    return ChoiceArrays(kc, tw, rot, valid, actuable, actuated, pts, nj, tuple(names), basis)


# ------------------------------------------------------------------------ the screen
@dataclass(frozen=True, slots=True, eq=False)
class ScreenResult:
    """Screen figures of a batch (arrays over layouts; see the module docstring)."""

    object_dof: np.ndarray
    uncontrollable_dof: np.ndarray
    idle_dof: np.ndarray
    config_dof: np.ndarray
    ref_object_dof: np.ndarray
    ref_uncontrollable_dof: np.ndarray
    ref_idle_dof: np.ndarray
    reference_singular: np.ndarray
    converged: np.ndarray
    dexterity: np.ndarray
    n_joints: np.ndarray
    n_coordinates: np.ndarray
    actuated: np.ndarray  #: (B, m·KC) actuated columns
    primitives: np.ndarray  #: (B, n_primitives) first-order "meets"
    #: (B,) a rank the generic figures or the budget pick rest on lies within ``GUARD`` of
    #: its tolerance (a walk that ended next to a singular locus): rounding could decide it
    ill_conditioned: np.ndarray | None = None
    #: the generic configuration: (B, m·KC) coordinate values (lengths in units of
    #: ``scale``), (B, 4, 4) object displacement (scaled), (B,) length scales
    theta: np.ndarray | None = None
    g: np.ndarray | None = None
    scale: np.ndarray | None = None
    #: the range estimate of the one-parameter primitives the space asks ranges of
    #: (:mod:`~handsearch.design.screen._range_estimate`): column name -> (B,); empty when none
    ranges: dict | None = None

    @property
    def controllable_dof(self) -> np.ndarray:
        return self.object_dof - self.uncontrollable_dof

    def actuated_names(self, cat: Catalog, L: np.ndarray, b: int) -> tuple[str, ...]:
        ca = choice_arrays(cat)
        mask = self.actuated[b].reshape(len(L[b]), ca.kc)
        out = []
        for i, c in enumerate(L[b]):
            names = ca.names[c]
            for j, on in enumerate(mask[i][: len(names)]):
                if on:
                    nm = names[j]
                    out.append(_rename(nm, i + 1))
        return tuple(out)


def _rename(name: str, finger: int) -> str:
    """Coordinate names of choice arrays are built for finger 1 (``A1.2``): renumber."""
    base, _, sub = name.partition(".")
    return f"{base[:-1]}{finger}" + (f".{sub}" if sub else "")


def scaled_twists(cat: Catalog, ca: ChoiceArrays, L: np.ndarray):
    """The layouts' padded limb twists in scaled units, their length scales and the valid mask.

    Rotations' linear parts are divided by each layout's length scale (translations stay
    unit), as :func:`handsearch.engine.numeric.build` does for one hand.
    """
    O = np.array([float(x) for x in cat.space.reference])
    scale = _scale(ca, L, O)
    tw = ca.tw[L].copy()
    rot = ca.rot[L]
    tw[..., 3:] = np.where(rot[..., None], tw[..., 3:] / scale[:, None, None, None], tw[..., 3:])
    return tw, scale, ca.valid[L]


def _scale(ca: ChoiceArrays, L: np.ndarray, O: np.ndarray) -> np.ndarray:
    B = L.shape[0]
    P = ca.pts[L].reshape(B, -1, 3)
    P = np.concatenate([P, np.broadcast_to(O, (B, 1, 3))], 1)
    d = kernels.max_distance(P)
    return np.where(d > GEOM_TOL, d, 1.0)
