"""Palm symmetries: the isometries that map the bases, the reference point and every target primitive onto themselves,
and the orbit representatives of layouts.
"""

from __future__ import annotations

import math

import numpy as np

from handsearch.core import linalg
from handsearch.core.tolerances import GEOM_TOL, RANK_TOL
from handsearch.design.layouts._keys import _EYE, _match, _Vectors
from handsearch.design.layouts._types import Catalog, Design, Symmetry
from handsearch.design.space import Space
from handsearch.design.space import primitives as prim
from handsearch.model.spec import (
    as_float,
)

__all__ = ["canonical_form", "canonical_mask"]


# ------------------------------------------------------------------------- symmetries
def _rot(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _mirror(phi: float) -> np.ndarray:
    """Reflection in the vertical plane at angle ``phi`` (contains z and (cos φ, sin φ, 0))."""
    c, s = math.cos(2 * phi), math.sin(2 * phi)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, 1.0]])


def _candidate_maps(bases: np.ndarray) -> list[tuple[str, np.ndarray]]:
    ang = np.degrees(np.arctan2(bases[:, 1], bases[:, 0]))
    rad = np.hypot(bases[:, 0], bases[:, 1])
    off = np.flatnonzero(rad > GEOM_TOL)
    out = [("identity", np.eye(3))]
    if len(off) == 0:
        steps = [90.0, 180.0, 270.0]
        mirrors = [0.0, 45.0, 90.0, 135.0]
    else:
        a0 = ang[off[0]]
        steps = sorted({round((a - a0) % 360.0, 9) for a in ang[off]} - {0.0, 360.0})
        mirrors = sorted({round(((a0 + a) / 2) % 180.0, 9) for a in ang[off]})
    out += [(f"rot{s:g}", _rot(math.radians(s))) for s in steps]
    out += [(f"mirror{m:g}", _mirror(math.radians(m))) for m in mirrors]
    return out


def _maps_set(M: np.ndarray, pts: np.ndarray) -> np.ndarray | None:
    img = pts @ M.T
    perm = np.full(len(pts), -1)
    for i, q in enumerate(img):
        d = np.linalg.norm(pts - q, axis=1)
        j = int(np.argmin(d))
        if d[j] > RANK_TOL * max(1.0, float(np.abs(pts).max())):
            return None
        perm[i] = j
    return perm if len(set(perm.tolist())) == len(pts) else None


def _fixes_primitives(M: np.ndarray, space: Space, L: float) -> bool:
    """Every primitive's algebra is mapped onto itself by ``M`` (twists: ω → det·Mω, v → Mv),
    and each primitive whose range ends the space uses (``Space.sensed_primitives``) keeps
    its sense (its generator maps to itself, not to its opposite)."""
    if not space.primitives:
        return True
    det = float(np.linalg.det(M))
    sensed = set(space.sensed_primitives())
    for p, a in zip(space.primitives, prim.primitive_bases(space.primitives, space.reference)):
        if a is None:  # unparsable here: be safe, keep only the identity
            return False
        b = np.hstack([det * a[:, :3] @ M.T, a[:, 3:] @ M.T])
        if linalg.overlap_dim(a, b, L) != linalg.scaled_rank(a, L):
            return False
        if p.name in sensed and not np.allclose(a, b, atol=1e-9 * L):  # it would swap the range's ends
            return False
    return True


def _symmetries(space: Space, designs: list[Design], geo: list[tuple], vt: _Vectors) -> tuple[Symmetry, ...]:
    B = np.array([as_float(b) for b in space.bases])
    O = as_float(space.reference)
    L = max(1.0, float(np.abs(np.vstack([B, O[None]])).max()))
    table = vt.table(designs, geo)
    ident = vt.rows(table, _EYE, np.arange(len(B)))
    out = []
    for name, M in _candidate_maps(B):
        perm = _maps_set(M, B)
        if perm is None or np.linalg.norm(M @ O - O) > GEOM_TOL * L:
            continue
        if not _fixes_primitives(M, space, L):
            continue
        out.append(Symmetry(name, M, _match(ident, vt.rows(table, M, perm))))
    return tuple(out)


def _lex_less(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise ``a < b`` lexicographically."""
    diff = a != b
    first = np.argmax(diff, axis=1)
    any_ = diff.any(axis=1)
    r = np.arange(len(a))
    return any_ & (a[r, first] < b[r, first])


def _images(cat: Catalog, L: np.ndarray):
    """Per palm symmetry but the identity: the image of each layout inside the space (rows
    sorted), and the rows whose image is in the space."""
    for g in cat.symmetries[1:]:
        img = g.choice_map[L]
        yield np.sort(img, axis=1), (img >= 0).all(axis=1)


def canonical_mask(cat: Catalog, L: np.ndarray) -> np.ndarray:
    """True for layouts that are the smallest member of their orbit inside the space."""
    keep = np.ones(len(L), bool)
    for img, ok in _images(cat, L):
        keep &= ~(ok & _lex_less(img, L))
    return keep


def canonical_form(cat: Catalog, L: np.ndarray) -> np.ndarray:
    """The orbit representative (smallest member inside the space) of each layout."""
    best = np.sort(L, axis=1)
    for img, ok in _images(cat, L):
        best = np.where((ok & _lex_less(img, best))[:, None], img, best)
    return best

