"""Streaming enumeration of the layouts of a design space, with symmetry dedupe.

Vocabulary
----------
*finger design*
    One finger at one base: chain, resolved joint axes and points, finger length,
    contact.  Option combinations that resolve to the same geometry (``parallel`` after
    ``y`` versus ``y`` twice, say) are one design; the first combination names it.
*choice*
    A (base, design) pair.  Choices are numbered base-major, so sorting a layout's
    choice numbers sorts its fingers by base.
*layout*
    A set of choices on distinct bases, one per finger, stored as the sorted tuple of
    choice numbers.  Storing it sorted is the **finger-permutation** dedupe: fingers
    are not labelled, so ``(f1 at b0, f2 at b1)`` and its relabelling are one hand.

Palm symmetries
---------------
The group used is the set of isometries of the palm that fix the palm normal ``z``
through the palm centre -- rotations about ``z`` and mirror reflections in vertical
planes through it -- that (1) map the set of base points onto itself, (2) fix the object
reference point ``O`` and (3) map every target primitive to itself.  Only such maps
keep every score column (DOF figures, primitives met, dexterity) unchanged, so two
layouts are merged exactly when one is the image of the other under the group and both
are in the space.  A layout is emitted iff it is the lexicographically smallest member
of its orbit inside the space: this needs no memory, so enumeration streams.

Counts
------
``raw``
    ordered option combinations: fingers labelled, every option word counted, invalid
    combinations (``parallel`` on a first joint, a ``U`` with parallel axes) included;
``candidates``
    layouts after dropping invalid combinations, merging equal designs and finger
    permutations;
``unique``
    candidates after the palm symmetries (what is screened).

Examples
--------
>>> from handsearch.design.space import loads
>>> sp = loads('''
... name: tiny
... fingers: 2
... palm: {bases: {pattern: opposed, radius: 30}}
... finger: {topologies: [RR], axes: [y, z], length: 40, contact: {radius: 15, height: 60}}
... ''')
>>> cat = catalog(sp)
>>> c = counts(cat)
>>> (c.raw, c.candidates, c.unique)
(32, 16, 10)
>>> [layout_key(cat, row) for row in iter_layouts(cat)][:2]
['0:RR(y,y)/40/point|1:RR(y,y)/40/point', '0:RR(y,y)/40/point|1:RR(y,z)/40/point']
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from handsearch.core import linalg
from handsearch.core.tolerances import GEOM_TOL, RANK_TOL
from handsearch.design import primitives as prim
from handsearch.design.library import probe_hand
from handsearch.design.space import FingerOptions, Space
from handsearch.model.spec import (
    ACTUABLE_TYPES,
    Contact,
    ContactType,
    Finger,
    HandSpec,
    Joint,
    JointType,
    Vec,
    as_float,
)

__all__ = [
    "JOINT_LETTERS",
    "Catalog",
    "Chunk",
    "Chunks",
    "Counts",
    "Design",
    "Symmetry",
    "build_hand",
    "canonical_form",
    "canonical_mask",
    "catalog",
    "chunk_layouts",
    "chunks",
    "counts",
    "iter_layouts",
    "joint_names",
    "layout_key",
    "sample_layouts",
]

#: joint name letters, palm side first (C is left for contacts): A1, B1, E1, F1, J1, K1
JOINT_LETTERS = "ABEFJK"
_ROUND = 9


# ------------------------------------------------------------------------------ values
@dataclass(frozen=True, slots=True)
class Design:
    """A resolved finger design at one base."""

    base: int
    label: str  #: ``RR(t,p)/40/point``
    topology: str
    axes: tuple[tuple[Vec, ...], ...]  #: per joint: its axes (U: two, S: none)
    points: tuple[Vec, ...]  #: per joint: its point
    contact_type: ContactType
    contact_point: Vec
    contact_normal: Vec | None
    pitch: Fraction | float

    def joints(self, finger: int) -> tuple[Joint, ...]:
        out = []
        for j, (t, ax, p) in enumerate(zip(self.topology, self.axes, self.points)):
            jt = JointType(t)
            out.append(Joint(f"{JOINT_LETTERS[j]}{finger}", jt, ax, p, self.pitch if jt is JointType.H else 0))
        return tuple(out)

    def finger(self, finger: int) -> Finger:
        c = Contact(f"C{finger}", self.contact_type, self.contact_point, self.contact_normal)
        return Finger(f"f{finger}", self.joints(finger), c)


@dataclass(frozen=True, slots=True, eq=False)
class Symmetry:
    """A palm symmetry: its 3x3 matrix and its action on choices (-1: image not in space)."""

    name: str
    matrix: np.ndarray = field(repr=False)
    choice_map: np.ndarray = field(repr=False)


@dataclass(frozen=True, slots=True)
class Counts:
    raw: int
    candidates: int
    unique: int | None = None


@dataclass(frozen=True, slots=True)
class Chunk:
    """A slice of the candidate stream: segments ``(segment, start, stop)``."""

    index: int
    parts: tuple[tuple[int, int, int], ...]

    @property
    def size(self) -> int:
        return sum(b - a for _, a, b in self.parts)


@dataclass(frozen=True, slots=True, eq=False)
class Catalog:
    """Every choice of a space, its palm symmetries and the enumeration segments."""

    space: Space
    designs: tuple[Design, ...]
    base_start: np.ndarray  #: first choice number of each base (len = n_bases + 1)
    symmetries: tuple[Symmetry, ...]
    segments: tuple[tuple[int, ...], ...]  #: base combinations, by finger count
    segment_sizes: tuple[int, ...]
    raw: int


# ------------------------------------------------------------------------ resolution
def _radial(base: Vec) -> Vec:
    x, y = base[0], base[1]
    if float(x) == 0 and float(y) == 0:
        return (Fraction(1), Fraction(0), Fraction(0))
    if float(y) == 0:
        return (Fraction(1 if x > 0 else -1), Fraction(0), Fraction(0))
    if float(x) == 0:
        return (Fraction(0), Fraction(1 if y > 0 else -1), Fraction(0))
    r = math.hypot(float(x), float(y))
    return (float(x) / r, float(y) / r, 0.0)


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _parallel(a, b) -> bool:
    fa, fb = as_float(a), as_float(b)
    return float(np.linalg.norm(np.cross(fa, fb))) <= GEOM_TOL * float(np.linalg.norm(fa) * np.linalg.norm(fb))


def _resolve(word, base: Vec, prev: Vec | None):
    """The direction of an axis option at a base (None: invalid here)."""
    k = word.kind
    if k == "fixed":
        return word.vector
    if k == "normal":
        return (Fraction(0), Fraction(0), Fraction(1))
    r = _radial(base)
    if k == "radial":
        return r
    if k == "tangential":
        return _cross((0, 0, 1), r)
    return prev  # parallel: None on a first joint


def _designs_at(base_idx: int, base: Vec, fo: FingerOptions, O: Vec, vt: _Vectors) -> list[tuple[Design, tuple]]:
    """The designs at one base, sorted, each with its geometry in ``vt`` (:meth:`_Vectors.rows`).

    Each axis word is resolved once per base (``parallel`` copies the previous slot), and
    two option combinations are one design when their vectors' rounded keys agree: the
    test of comparing :func:`_geometry_key` tuples, on ids instead of tuples of floats.
    """
    out: dict[tuple, tuple[Design, tuple]] = {}
    r = _radial(base)
    variants: dict[int, list[tuple]] = {}  # chain length -> _variants
    words: dict[int, tuple[int, str]] = {}  # id(word) -> (its direction's id, -1 if parallel; label)
    held = []  # the words, alive while ``words`` holds their ids
    parallel: dict[tuple[int, int], bool] = {}
    for top in fo.topologies:
        slots = [{"U": 2, "S": 0}.get(t, 1) for t in top]
        opts = []
        for choices in fo.slot_options(top):
            for w in choices:
                if id(w) not in words:
                    held.append(w)
                    words[id(w)] = (-1 if w.kind == "parallel" else vt.add_dir(_resolve(w, base, None)), w.label)
            opts.append([words[id(w)] for w in choices])
        for combo in itertools.product(*opts):
            ids, prev = [], -1
            for v, _ in combo:
                v = prev if v < 0 else v
                if v < 0:  # parallel on a first slot
                    break
                ids.append(v)
                prev = v
            else:
                if _u_ok(top, slots, ids, vt, parallel):
                    k = len(top)
                    if k not in variants:
                        variants[k] = _variants(base, fo, k, r, O, vt)
                    _add_designs(out, base_idx, fo, top, slots, tuple(ids), ",".join(lab for _, lab in combo),
                                 variants[k], vt)
    return sorted(out.values(), key=lambda d: _sort_key(d[0], fo))


def _sort_key(d: Design, fo: FingerOptions):
    return (fo.topologies.index(d.topology), d.label)


def _u_ok(top: str, slots: list[int], ids: list[int], vt: _Vectors, memo: dict) -> bool:
    """No U joint of the chain has parallel axes (``memo``: per pair of direction ids)."""
    pos = 0
    for t, n in zip(top, slots):
        if t == "U":
            pair = (ids[pos], ids[pos + 1])
            bad = memo.get(pair)
            if bad is None:
                bad = memo[pair] = _parallel(vt.dirs[pair[0]], vt.dirs[pair[1]])
            if bad:
                return False
        pos += n
    return True


def _variants(base, fo: FingerOptions, k: int, r, O, vt: _Vectors) -> list[tuple]:
    """Per finger length and contact of a chain of ``k`` joints (in option order): its label
    suffix, points, contact point and normal, their ids in ``vt``, and one id of their
    rounded geometry (what tells two designs of one axis combination apart)."""
    out = []
    for length in fo.lengths:
        for ct in fo.contact_types:
            points, cp, normal = _points(base, fo, k, length, ct, r, O)
            pids = tuple(vt.add_pt(p) for p in points)
            cpid = vt.add_pt(cp)
            cnid = -1 if normal is None else vt.add_dir(normal)
            geo = vt.intern(("variant", ct.value, tuple(vt.pt_ids[p] for p in pids), vt.pt_ids[cpid],
                             -1 if cnid < 0 else vt.dir_ids[cnid]))
            out.append((f"/{length}/{ct.value}", ct, points, cp, normal, pids, cpid, cnid, geo))
    return out


def _add_designs(out: dict, base_idx: int, fo: FingerOptions, top: str, slots, ids: tuple, labels: str,
                 variants: list[tuple], vt: _Vectors) -> None:
    """Add the designs of one resolved axis combination (each length and contact) not in ``out``."""
    axes, pos = [], 0
    for n in slots:
        axes.append(tuple(vt.dirs[v] for v in ids[pos : pos + n]))
        pos += n
    axes_t = tuple(axes)
    dk = tuple(vt.dir_ids[v] for v in ids)
    head = f"{top}({labels})"
    for suffix, ct, points, cp, normal, pids, cpid, cnid, geo in variants:
        # the pitch is the base's for every design here: topology and ids decide
        key = (top, dk, geo)
        if key not in out:
            out[key] = (Design(base_idx, head + suffix, top, axes_t, points, ct, cp, normal, fo.pitch),
                        (ids, pids, cpid, cnid))


def _points(base, fo, k, length, ct, r, O):
    """Joint points, contact point and normal of a chain of ``k`` joints at a base."""
    points = []
    for j in range(k):
        h = Fraction(0) if k == 1 else length * Fraction(j, k - 1)
        # middle joints of chains of 3+ stand out by length/4 (radially), so that no three
        # joint points are collinear: a straight chain is singular at the reference
        off = length / 4 if 0 < j < k - 1 else 0
        points.append((base[0] + off * r[0], base[1] + off * r[1], base[2] + h + off * r[2]))
    cp = tuple(fo.contact_radius * r[i] + (fo.contact_height if i == 2 else 0) for i in range(3))
    normal = None
    if ct in (ContactType.SOFT, ContactType.SLIDING):
        n = tuple(O[i] - cp[i] for i in range(3))
        normal = n if any(float(c) != 0 for c in n) else r
    return tuple(points), cp, normal


def _rd(x: float) -> float:
    v = round(x, _ROUND)
    return 0.0 if v == 0 else v


def _mv(M, v) -> tuple[float, float, float]:
    x, y, z = float(v[0]), float(v[1]), float(v[2])
    return (M[0][0] * x + M[0][1] * y + M[0][2] * z,
            M[1][0] * x + M[1][1] * y + M[1][2] * z,
            M[2][0] * x + M[2][1] * y + M[2][2] * z)


def _dir_key(v) -> tuple:
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    v = (v[0] / n, v[1] / n, v[2] / n)
    for c in v:
        if abs(c) > GEOM_TOL:
            if c < 0:
                v = (-v[0], -v[1], -v[2])
            break
    return (_rd(v[0]), _rd(v[1]), _rd(v[2]))


def _pt_key(v) -> tuple:
    return tuple(_rd(c) for c in v)


def _det(M) -> float:
    return (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1])
            - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0])
            + M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]))


def _geometry_key(d: Design, M) -> tuple:
    """Rounded geometry of a design mapped by the orthogonal matrix ``M`` (sense-free axes).

    Two designs are one when their keys under the identity agree, and a palm map sends
    design ``a`` to ``b`` when ``a``'s key under it is ``b``'s under the identity; the
    catalog build computes the same test on numbered vectors (:class:`_Vectors`).

    Examples
    --------
    >>> from handsearch.design.space import loads
    >>> cat = catalog(loads('''
    ... name: tiny
    ... fingers: 2
    ... palm: {bases: {pattern: opposed, radius: 30}}
    ... finger: {topologies: [RR], axes: [y, z], length: 40, contact: {radius: 15, height: 60}}
    ... '''))
    >>> _geometry_key(cat.designs[0], np.eye(3))[0][0]
    ('R', ((0.0, 1.0, 0.0),), (30.0, 0.0, 0.0), 0.0)
    """
    M = M.tolist() if isinstance(M, np.ndarray) else M
    det = _det(M)
    joints = []
    for t, ax, p in zip(d.topology, d.axes, d.points):
        pitch = _rd(float(d.pitch) * det) if t == "H" else 0.0
        joints.append((t, tuple(_dir_key(_mv(M, x)) for x in ax), _pt_key(_mv(M, p)), pitch))
    cn = _dir_key(_mv(M, d.contact_normal)) if d.contact_normal is not None else None
    return (tuple(joints), d.contact_type.value, _pt_key(_mv(M, d.contact_point)), cn)


class _Vectors:
    """The axis directions and points of a catalog build, numbered as they are resolved.

    Designs share a handful of vectors (each axis word resolved once per base, points
    once per chain length and contact), so a design's geometry is a row of vector ids, and
    its rounded key under a palm map (:func:`_geometry_key`) a row of ids of rounded
    tuples (:meth:`rows`): rounding happens once per vector and map, and comparing rows
    is comparing keys.
    """

    __slots__ = ("dir_ids", "dirs", "ids", "pt_ids", "pts")

    def __init__(self) -> None:
        self.dirs: list = []
        self.pts: list = []
        self.ids: dict[tuple, int] = {}  #: rounded tuple -> its id (one numbering for every map)
        self.dir_ids: list[int] = []  #: per direction, the id of its key under the identity
        self.pt_ids: list[int] = []

    def intern(self, key: tuple) -> int:
        return self.ids.setdefault(key, len(self.ids))

    def add_dir(self, v) -> int:
        self.dirs.append(v)
        self.dir_ids.append(self.intern(_dir_key(_mv(_EYE, v))))
        return len(self.dirs) - 1

    def add_pt(self, v) -> int:
        self.pts.append(v)
        self.pt_ids.append(self.intern(_pt_key(_mv(_EYE, v))))
        return len(self.pts) - 1

    def table(self, designs: list[Design], geo: list[tuple]) -> dict[str, np.ndarray]:
        """The designs' geometry as arrays of vector ids (-1 pads), for :meth:`rows`."""
        n = len(designs)
        ns = max((len(g[0]) for g in geo), default=0)
        nj = max((len(g[1]) for g in geo), default=0)
        A = np.full((n, ns), -1, np.int64)
        P = np.full((n, nj), -1, np.int64)
        pitches: dict = {}
        tops: dict[str, int] = {}  # numbers of this table's own (its rows meet only each other)
        contacts: dict = {}
        for i, (ids, pids, _, _) in enumerate(geo):
            A[i, : len(ids)] = ids
            P[i, : len(pids)] = pids
        head = np.array([(d.base, tops.setdefault(d.topology, len(tops)), contacts.setdefault(d.contact_type, len(contacts)),
                          pitches.setdefault(d.pitch, len(pitches)) if "H" in d.topology else -1, g[2], g[3])
                         for d, g in zip(designs, geo)], dtype=np.int64).reshape(n, 6)
        return {"head": head, "axes": A, "points": P, "pitches": list(pitches)}

    def rows(self, t: dict[str, np.ndarray], M, bases) -> np.ndarray:
        """Per design of a :meth:`table`, its :func:`_geometry_key` under ``M`` as a row of
        ids, its base replaced by ``bases[base]``.

        Equal rows are equal keys at equal bases: the topology fixes which slot each id
        fills, a pitch counts only on chains with an H joint (as its joints' pitch does in
        the key), and -1 pads.
        """
        M = M.tolist() if isinstance(M, np.ndarray) else M
        det = _det(M)
        dk = np.array([self.intern(_dir_key(_mv(M, v))) for v in self.dirs] + [-1], dtype=np.int64)
        pk = np.array([self.intern(_pt_key(_mv(M, v))) for v in self.pts] + [-1], dtype=np.int64)
        hk = np.array([self.intern(("pitch", _rd(float(p) * det))) for p in t["pitches"]] + [-1], dtype=np.int64)
        h = t["head"]
        head = np.stack([np.asarray(bases, np.int64)[h[:, 0]], h[:, 1], h[:, 2], hk[h[:, 3]], pk[h[:, 4]],
                         dk[h[:, 5]]], axis=1)  # -1 (no H joint, no normal) reads the padding entry
        return np.hstack([head, dk[t["axes"]], pk[t["points"]]])


def _match(ident: np.ndarray, img: np.ndarray) -> np.ndarray:
    """Per row of ``img``, the index of the equal row of ``ident`` (its rows distinct), else -1."""
    n = len(ident)
    if n == 0:
        return np.zeros(0, np.int64)
    both = _pack(np.vstack([ident, img]))
    order = np.lexsort(both.T[::-1])  # rows sorted; equal rows adjacent
    s = both[order]
    group = np.cumsum(np.r_[True, (s[1:] != s[:-1]).any(axis=1)]) - 1
    inv = np.empty(len(both), np.int64)
    inv[order] = group
    where = np.full(int(group[-1]) + 1, -1, np.int64)
    where[inv[:n]] = np.arange(n)
    return where[inv[n:]]


def _pack(rows: np.ndarray) -> np.ndarray:
    """Rows of small non-negative-or--1 ids, several to an int64 column (equal rows stay
    equal, distinct ones distinct): fewer keys for the sort."""
    x = rows + 1
    bits = max(int(x.max(initial=0)).bit_length(), 1)
    per = 62 // bits
    if per < 2:
        return rows
    cols = []
    for j in range(0, x.shape[1], per):
        part = x[:, j : j + per]
        c = np.zeros(len(x), np.int64)
        for i in range(part.shape[1]):
            c = (c << bits) | part[:, i]
        cols.append(c)
    return np.stack(cols, axis=1)


_EYE = np.eye(3).tolist()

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
    """Every primitive's algebra is mapped onto itself by ``M`` (twists: ω → det·Mω, v → Mv)."""
    if not space.primitives:
        return True
    probe = probe_hand(space.reference)
    det = float(np.linalg.det(M))
    for p in space.primitives:
        try:
            a = prim.algebra(prim.product(p, probe))
        except Exception:  # noqa: BLE001 - unparsable here: be safe, keep only the identity
            return False
        b = np.hstack([det * a[:, :3] @ M.T, a[:, 3:] @ M.T])
        if linalg.overlap_dim(a, b, L) != linalg.scaled_rank(a, L):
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


# --------------------------------------------------------------------------- catalog
_CATALOGS: dict = {}  #: (space, source) -> Catalog: built once per process (workers fork it)


def catalog(space: Space) -> Catalog:
    """Resolve every finger design at every base, the palm symmetries and the segments.

    Built once per space and process (catalogs are immutable); a process pool forked
    after the first build inherits it.
    """
    key = (space, space.source)
    got = _CATALOGS.get(key)
    if got is None:
        if len(_CATALOGS) >= 4:
            _CATALOGS.pop(next(iter(_CATALOGS)))
        got = _CATALOGS[key] = _build_catalog(space)
    return got


def _build_catalog(space: Space) -> Catalog:
    found: list[tuple[Design, tuple]] = []
    starts = [0]
    vt = _Vectors()
    for b, base in enumerate(space.bases):
        found += _designs_at(b, base, space.options_at(b), space.reference, vt)
        starts.append(len(found))
    designs = [d for d, _ in found]
    base_start = np.array(starts, dtype=np.int64)
    segs, sizes = [], []
    nb = len(space.bases)
    raw = 0
    for n in space.finger_counts:
        combos = [tuple(range(nb))] if space.fixed_slots else list(itertools.combinations(range(nb), n))
        for combo in combos:
            size = math.prod(int(base_start[b + 1] - base_start[b]) for b in combo)
            if size:
                segs.append(combo)
                sizes.append(size)
        if space.fixed_slots:
            raw += math.prod(fo.raw_count() for fo in space.finger_options)
        else:
            raw += math.perm(nb, n) * space.finger_options[0].raw_count() ** n
    syms = _symmetries(space, designs, [g for _, g in found], vt)
    return Catalog(space, tuple(designs), base_start, syms, tuple(segs), tuple(sizes), raw)


class Chunks(Sequence):
    """The chunks of a candidate stream, computed on demand (see :func:`chunks`).

    Holds only per-group offsets, so even a space of 10¹³ candidates costs a few bytes;
    ``len``, indexing (negative too), slicing and iteration behave as on the tuple of
    every chunk.
    """

    __slots__ = ("_cat", "_groups", "_n", "_size", "_starts")

    def __init__(self, cat: Catalog, size: int):
        if size < 1:
            raise ValueError(f"chunk size must be >= 1, got {size}")
        self._cat, self._size = cat, size
        # maximal runs of segments with one finger count: (first segment, cumulative sizes)
        groups: list[tuple[int, list[int]]] = []
        prev = None
        for s, (combo, total) in enumerate(zip(cat.segments, cat.segment_sizes)):
            if prev is None or len(combo) != prev:
                groups.append((s, [0]))
            prev = len(combo)
            groups[-1][1].append(groups[-1][1][-1] + int(total))
        self._groups = groups
        starts = [0]
        for _, cum in groups:
            starts.append(starts[-1] + -(-cum[-1] // size))
        self._starts = starts
        self._n = starts[-1]

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, i):
        if isinstance(i, slice):
            return tuple(self[j] for j in range(*i.indices(self._n)))
        i = int(i)
        if i < 0:
            i += self._n
        if not 0 <= i < self._n:
            raise IndexError(f"chunk index out of range: {i} of {self._n}")
        g = bisect.bisect_right(self._starts, i) - 1
        first, cum = self._groups[g]
        lo = (i - self._starts[g]) * self._size
        hi = min(lo + self._size, cum[-1])
        parts = []
        k = bisect.bisect_right(cum, lo) - 1
        while k < len(cum) - 1 and cum[k] < hi:
            a, b = max(lo, cum[k]), min(hi, cum[k + 1])
            if b > a:
                parts.append((first + k, a - cum[k], b - cum[k]))
            k += 1
        return Chunk(i, tuple(parts))

    def __iter__(self) -> Iterator[Chunk]:
        for i in range(self._n):
            yield self[i]


def chunks(cat: Catalog, size: int = 4096) -> Chunks:
    """Split the candidate stream into chunks of at most ``size`` (never mixing finger counts).

    A lazy sequence (:class:`Chunks`): nothing is materialised, so the space's size
    costs no memory.
    """
    return Chunks(cat, size)


def _chunks_list(cat: Catalog, size: int = 4096) -> tuple[Chunk, ...]:
    """Every chunk, materialised (the reference :class:`Chunks` is tested against)."""
    out: list[Chunk] = []
    parts: list[tuple[int, int, int]] = []
    fill = 0
    n_prev = None
    for s, (combo, total) in enumerate(zip(cat.segments, cat.segment_sizes)):
        if n_prev is not None and len(combo) != n_prev and parts:
            out.append(Chunk(len(out), tuple(parts)))
            parts, fill = [], 0
        n_prev = len(combo)
        a = 0
        while a < total:
            b = min(total, a + size - fill)
            parts.append((s, a, b))
            fill += b - a
            a = b
            if fill == size:
                out.append(Chunk(len(out), tuple(parts)))
                parts, fill = [], 0
    if parts:
        out.append(Chunk(len(out), tuple(parts)))
    return tuple(out)


def _segment_rows(cat: Catalog, s: int, a: int, b: int) -> np.ndarray:
    combo = cat.segments[s]
    radices = [int(cat.base_start[c + 1] - cat.base_start[c]) for c in combo]
    idx = np.arange(a, b, dtype=np.int64)
    digits = np.unravel_index(idx, radices)
    return np.stack([cat.base_start[c] + d for c, d in zip(combo, digits)], axis=1).astype(np.int64)


def chunk_layouts(cat: Catalog, chunk: Chunk) -> np.ndarray:
    """All candidate layouts ``(B, n)`` of a chunk (choice numbers, sorted per row)."""
    rows = [_segment_rows(cat, s, a, b) for s, a, b in chunk.parts]
    return np.concatenate(rows) if rows else np.zeros((0, 0), np.int64)


def _lex_less(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise ``a < b`` lexicographically."""
    diff = a != b
    first = np.argmax(diff, axis=1)
    any_ = diff.any(axis=1)
    r = np.arange(len(a))
    return any_ & (a[r, first] < b[r, first])


def canonical_mask(cat: Catalog, L: np.ndarray) -> np.ndarray:
    """True for layouts that are the smallest member of their orbit inside the space."""
    keep = np.ones(len(L), bool)
    for g in cat.symmetries[1:]:
        img = g.choice_map[L]
        ok = (img >= 0).all(axis=1)
        img = np.sort(img, axis=1)
        keep &= ~(ok & _lex_less(img, L))
    return keep


def canonical_form(cat: Catalog, L: np.ndarray) -> np.ndarray:
    """The orbit representative (smallest member inside the space) of each layout."""
    best = np.sort(L, axis=1)
    for g in cat.symmetries[1:]:
        img = g.choice_map[L]
        ok = (img >= 0).all(axis=1)
        img = np.sort(img, axis=1)
        better = ok & _lex_less(img, best)
        best = np.where(better[:, None], img, best)
    return best


def counts(cat: Catalog, unique: bool = True) -> Counts:
    """Layout counts before and after dedupe (``unique`` streams the whole space)."""
    cand = sum(cat.segment_sizes)
    if not unique:
        return Counts(cat.raw, cand)
    u = 0
    for ch in chunks(cat, 65536):
        u += int(canonical_mask(cat, chunk_layouts(cat, ch)).sum())
    return Counts(cat.raw, cand, u)


def iter_layouts(cat: Catalog, size: int = 4096) -> Iterator[np.ndarray]:
    """Stream the unique layouts one by one (each a 1-D array of choice numbers)."""
    for ch in chunks(cat, size):
        L = chunk_layouts(cat, ch)
        yield from L[canonical_mask(cat, L)]


def sample_layouts(cat: Catalog, n: int, seed: int, index: int = 0) -> dict[int, np.ndarray]:
    """``n`` layouts drawn uniformly from the candidates, seeded by ``(seed, index)``, mapped
    to their orbit representatives; keyed by finger count (duplicates possible)."""
    rng = np.random.default_rng([seed, index])
    sizes = np.array(cat.segment_sizes, dtype=float)
    segs = rng.choice(len(sizes), size=n, p=sizes / sizes.sum())
    groups: dict[int, list[np.ndarray]] = {}
    for s in np.unique(segs):
        m = int((segs == s).sum())
        pos = rng.integers(0, cat.segment_sizes[s], size=m)
        rows = _rows_at(cat, int(s), pos)
        groups.setdefault(rows.shape[1], []).append(rows)
    return {k: canonical_form(cat, np.concatenate(v)) for k, v in sorted(groups.items())}


def _rows_at(cat: Catalog, s: int, pos: np.ndarray) -> np.ndarray:
    combo = cat.segments[s]
    radices = [int(cat.base_start[c + 1] - cat.base_start[c]) for c in combo]
    digits = np.unravel_index(pos, radices)
    return np.stack([cat.base_start[c] + d for c, d in zip(combo, digits)], axis=1).astype(np.int64)


# --------------------------------------------------------------------------- naming
def layout_key(cat: Catalog, row) -> str:
    """Stable, readable key of a layout: ``base:design`` per finger, joined by ``|``."""
    return "|".join(f"{cat.designs[c].base}:{cat.designs[c].label}" for c in row)


def joint_names(cat: Catalog, row) -> list[list[str]]:
    """Per finger, its joint coordinate names (as in the built hand)."""
    return [list(cat.designs[c].finger(i + 1).coordinates) for i, c in enumerate(row)]


def default_actuated(cat: Catalog, row) -> tuple[str, ...]:
    """Actuated coordinates under the space's ``all`` or ``chosen`` policy."""
    pol = cat.space.actuation
    out: list[str] = []
    for i, c in enumerate(row):
        joints = cat.designs[c].joints(i + 1)
        if pol.policy == "chosen":
            k = len(joints)
            pos = sorted({p % k for p in pol.positions if -k <= p < k})
            out += [x for p in pos for x in joints[p].coordinates]
        else:
            out += [x for j in joints if j.type in ACTUABLE_TYPES for x in j.coordinates]
    return tuple(out)


def build_hand(cat: Catalog, row, actuated: tuple[str, ...] | None = None, name: str | None = None) -> HandSpec:
    """The :class:`HandSpec` of a layout (fingers in base order: f1, f2, ...)."""
    row = [int(c) for c in row]
    fingers = tuple(cat.designs[c].finger(i + 1) for i, c in enumerate(row))
    sp = cat.space
    return HandSpec(
        name=name or f"{sp.name}:{layout_key(cat, row)}",
        fingers=fingers,
        actuated=default_actuated(cat, row) if actuated is None else tuple(actuated),
        reference=sp.reference,
        units=sp.units,
        source=sp.source,
    )
