"""Enumeration: counts checked by hand, streaming, canonical keys, symmetries."""


import itertools

import numpy as np
import pytest

from handsearch.design import layouts
from handsearch.design.layouts import _catalog, _symmetry, geometry
from handsearch.design.space import load_space, loads
from handsearch.engine import numeric
from tests.design.layouts import oracles

TINY = """
name: tiny
fingers: 2
palm: {bases: {pattern: opposed, radius: 30}}
finger: {topologies: [RR], axes: [y, z], length: 40, contact: {radius: 15, height: 60}}
"""


def test_counts_by_hand():
    # one finger: RR with 2 axis words per joint: 4 combinations, all distinct designs.
    # raw = 2 bases ordered (2 ways) x 4 x 4 = 32; candidates: fingers unlabelled, one per
    # base: 4 x 4 = 16; unique: rot180 swaps the bases (y, z are symmetric), mirror0 and
    # mirror90 act as identity / swap: orbits {(a, b), (b, a)}: 4 + C(4, 2) = 10.
    c = layouts.counts(layouts.catalog(loads(TINY)))
    assert (c.raw, c.candidates, c.unique) == (32, 16, 10)


def test_counts_parallel_and_invalid():
    # axes [y, parallel]: first joint must be y (parallel is invalid there), second y or
    # parallel(=y): raw 4 combinations per finger, 1 distinct design.
    sp = loads(TINY.replace("axes: [y, z]", "axes: [y, parallel]"))
    cat = layouts.catalog(sp)
    c = layouts.counts(cat)
    assert (c.raw, c.candidates, c.unique) == (2 * 4 * 4, 1, 1)
    # a U with parallel axes is invalid: UR over [y, z]: U axes (y,z),(z,y) valid -> 2 x 2
    sp = loads(TINY.replace("topologies: [RR]", "topologies: [UR]"))
    cat = layouts.catalog(sp)
    assert cat.base_start[1] == 4


def test_circle_counts_by_hand():
    # 4 bases, 2 fingers, 1 design (RR tangential): C(4,2) = 6 candidates; the square's 8
    # symmetries leave 2 orbits (adjacent, opposed)
    sp = loads(TINY.replace("pattern: opposed, radius: 30", "pattern: circle, radius: 30, count: 4")
               .replace("axes: [y, z]", "axes: [tangential]"))
    cat = layouts.catalog(sp)
    assert len(cat.symmetries) == 8
    c = layouts.counts(cat)
    assert (c.raw, c.candidates, c.unique) == (12, 6, 2)


def test_streaming_equals_brute_force():
    sp = load_space("search_spaces/quickstart.yaml")
    cat = layouts.catalog(sp)
    streamed = {tuple(r) for r in layouts.iter_layouts(cat, size=7)}
    # brute force: every candidate, mapped to the min of its orbit
    allrows = np.concatenate([layouts.chunk_layouts(cat, ch) for ch in layouts.chunks(cat, 1000)])
    reps = {tuple(r) for r in layouts.canonical_form(cat, allrows)}
    assert streamed == reps
    assert len(streamed) == layouts.counts(cat).unique


def test_chunks_cover_stream_once():
    cat = layouts.catalog(load_space("search_spaces/quickstart.yaml"))
    for size in (1, 5, 64, 1000):
        rows = np.concatenate([layouts.chunk_layouts(cat, ch) for ch in layouts.chunks(cat, size)])
        assert len(rows) == sum(cat.segment_sizes)
        assert len({tuple(r) for r in rows}) == len(rows)


def test_symmetric_images_are_congruent():
    cat = layouts.catalog(load_space("search_spaces/two_finger.yaml"))
    rows = layouts.chunk_layouts(cat, layouts.chunks(cat, 500)[7])
    for g in cat.symmetries[1:]:
        img = g.choice_map[rows[:50]]
        ok = (img >= 0).all(1)
        for a, b in zip(rows[:50][ok][:5], np.sort(img[ok], 1)[:5]):
            ha, hb = layouts.build_hand(cat, a), layouts.build_hand(cat, b)
            fa, fb = numeric.figures(ha), numeric.figures(hb)
            assert fa.generic.key() == fb.generic.key()


def test_build_hand_names_and_actuation():
    cat = layouts.catalog(load_space("search_spaces/paper_3F-2UR1RR.yaml"))
    (row,) = list(layouts.iter_layouts(cat))
    hand = layouts.build_hand(cat, row)
    assert [j.name for j in hand.joints] == ["A1", "B1", "A2", "B2", "A3", "B3"]
    assert hand.actuated == ("A1.1", "A1.2", "B1", "A2.1", "A2.2", "B2", "A3", "B3")


@pytest.mark.slow
def test_sampling_is_seeded():
    cat = layouts.catalog(load_space("search_spaces/three_finger.yaml"))
    a = layouts.sample_layouts(cat, 50, seed=3, index=1)
    b = layouts.sample_layouts(cat, 50, seed=3, index=1)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    for rows in a.values():
        assert np.array_equal(layouts.canonical_form(cat, rows), rows)


def test_lazy_chunks_equal_the_materialised_ones():
    """``chunks`` computes chunks on demand; they are the chunks of the old list, cut for
    cut, across finger counts and chunk sizes, and a 10¹³-candidate space costs nothing."""
    sp = loads("""
name: mixed
fingers: [2, 3]
palm: {bases: {pattern: circle, radius: 30, count: 5}}
finger: {topologies: [RR, RRR], axes: [y, z, radial], length: 40, contact: {radius: 15, height: 60}}
""", "mixed.yaml")
    cat = layouts.catalog(sp)
    for size in (1, 5, 97, 4096, 10**6):
        ref = oracles.chunks_list(cat, size)
        lazy = layouts.chunks(cat, size)
        assert len(lazy) == len(ref) and tuple(lazy) == ref
        assert lazy[-1] == ref[-1] and lazy[1:4] == ref[1:4]
    big = layouts.catalog(loads("""
name: big
fingers: 6
palm: {bases: {pattern: circle, radius: 30, count: 12}}
finger: {topologies: [RR, RRR], axes: [x, y, z], length: 40, contact: {radius: 15, height: 60}}
""", "big.yaml"))
    lazy = layouts.chunks(big, 4096)
    assert sum(big.segment_sizes) > 10**12 and len(lazy) > 10**8
    assert lazy[len(lazy) // 2].size == 4096 and lazy[-1] == layouts.Chunk(len(lazy) - 1, lazy[-1].parts)


MIXED_GEOMETRY = """
name: mixed_geometry
fingers: 2
palm: {bases: {pattern: circle, radius: 30, count: 4}}
finger: {topologies: [RR, UR, HR, RRR, S], axes: [x, y, radial, tangential, parallel, [1, 1, 0]],
         length: [40, 45.5], contact: {type: [point, soft], radius: 15, height: 60}, pitch: 7}
object: {reference: [0, 0, 60]}
primitives: [twist]
"""


def _reference_designs(sp, b):
    """The designs at base ``b`` by brute force: every option combination resolved word by
    word, the first of each :func:`oracles.geometry_key` kept, sorted as the catalog."""
    fo, base = sp.options_at(b), sp.bases[b]
    r = geometry.radial(base)
    out = {}
    for top in fo.topologies:
        slots = [{"U": 2, "S": 0}.get(t, 1) for t in top]
        for combo in itertools.product(*fo.slot_options(top)):
            axes, prev, it = [], None, iter(combo)
            for t, n in zip(top, slots):
                ax = []
                for _ in range(n):
                    prev = geometry.resolve(next(it), base, prev)
                    ax.append(prev)
                if None in ax or (t == "U" and geometry.are_parallel(*ax)):
                    break
                axes.append(tuple(ax))
            else:
                for length in fo.lengths:
                    for ct in fo.contact_types:
                        pts = geometry.joint_points(base, len(top), length, r)
                        cp, n = geometry.contact(ct, fo.contact_radius, fo.contact_height, r, sp.reference)
                        lab = f"{top}({','.join(w.label for w in combo)})/{length}/{ct.value}"
                        d = layouts.Design(b, lab, top, tuple(axes), pts, ct, cp, n, fo.pitch)
                        out.setdefault(oracles.geometry_key(d, np.eye(3)), d)
    return sorted(out.values(), key=lambda d: (fo.topologies.index(d.topology), d.label))


@pytest.mark.parametrize("text", [MIXED_GEOMETRY, TINY])
def test_catalog_equals_brute_force_keys(text):
    """The catalog's designs and symmetry maps (built on numbered vectors) are those of
    comparing :func:`oracles.geometry_key` tuples design by design: helical pitches,
    U joints, soft contacts and mirrors (which flip a helix) included."""
    sp = loads(text)
    cat = _catalog._build_catalog(sp)
    designs = [d for b in range(len(sp.bases)) for d in _reference_designs(sp, b)]
    assert repr(cat.designs) == repr(tuple(designs))
    assert len(cat.symmetries) > 2
    bases = np.array([[float(c) for c in p] for p in sp.bases])
    ident = {(d.base, oracles.geometry_key(d, np.eye(3))): i for i, d in enumerate(designs)}
    for g in cat.symmetries:
        perm = _symmetry._maps_set(g.matrix, bases)
        want = [ident.get((int(perm[d.base]), oracles.geometry_key(d, g.matrix)), -1) for d in designs]
        assert g.choice_map.tolist() == want, g.name
