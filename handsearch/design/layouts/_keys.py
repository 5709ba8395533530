"""Rounded geometry keys of designs, numbered once per vector (what tells two designs, or a design and its image under a
palm map, apart).
"""

from __future__ import annotations

import math

import numpy as np

from handsearch.core.tolerances import GEOM_TOL
from handsearch.design.layouts._types import Design

_ROUND = 9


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
        head = np.array([(d.base, tops.setdefault(d.topology, len(tops)),
                          contacts.setdefault(d.contact_type, len(contacts)),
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
