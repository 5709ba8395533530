"""The catalog of a space: every finger design at every base, the segments of the candidate stream, the palm symmetries
(built once per space and process).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from handsearch.design.layouts._keys import _Vectors
from handsearch.design.layouts._symmetry import _symmetries
from handsearch.design.layouts._types import Catalog, Design
from handsearch.design.layouts.geometry import are_parallel, contact, joint_points, radial, resolve
from handsearch.design.space import FingerOptions, Space
from handsearch.model.spec import (
    Vec,
)

__all__ = ["catalog"]


def _designs_at(base_idx: int, base: Vec, fo: FingerOptions, O: Vec, vt: _Vectors) -> list[tuple[Design, tuple]]:
    """The designs at one base, sorted, each with its geometry in ``vt`` (:meth:`_Vectors.rows`).

    Each axis word is resolved once per base (``parallel`` copies the previous slot), and
    two option combinations are one design when their vectors' rounded keys agree: the
    test of comparing :func:`_geometry_key` tuples, on ids instead of tuples of floats.
    """
    out: dict[tuple, tuple[Design, tuple]] = {}
    r = radial(base)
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
                    words[id(w)] = (-1 if w.kind == "parallel" else vt.add_dir(resolve(w, base, None)), w.label)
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
                bad = memo[pair] = are_parallel(vt.dirs[pair[0]], vt.dirs[pair[1]])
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
            points = joint_points(base, k, length, r)
            cp, normal = contact(ct, fo.contact_radius, fo.contact_height, r, O)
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
