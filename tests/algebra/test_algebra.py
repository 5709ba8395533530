"""The subgroup algebra checked against numerics (Lie algebras of the bases), not tables.

Geometry is exact (small integers) and drawn so that degenerate cases -- parallel and
coincident axes, centres on axes, equal points, equal pitches -- are frequent.
"""

from __future__ import annotations

from fractions import Fraction as F

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from handsearch.algebra.rules import (
    generated,
    identify,
    includes,
    intersect,
    intersect_with_rule,
    join,
    product,
    product3,
    product3_with_rule,
    product_with_rule,
)
from handsearch.algebra.subgroups import T2, T3, C, D, G, H, I, Kind, R, S, Subgroup, T, X, Y
from handsearch.core import geom, screws

TOL = 1e-9
SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# ------------------------------------------------------------------ numeric helpers


def rank(m: np.ndarray, tol: float = TOL) -> int:
    m = np.asarray(m, dtype=float).reshape(-1, 6)
    if m.size == 0:
        return 0
    s = np.linalg.svd(m, compute_uv=False)
    return int(np.sum(s > tol * max(1.0, s[0])))


def same_span(a: np.ndarray, b: np.ndarray) -> bool:
    ra, rb = rank(a), rank(b)
    return ra == rb == rank(np.vstack([a.reshape(-1, 6), b.reshape(-1, 6)]))


def in_span(x: np.ndarray, b: np.ndarray, tol: float = 1e-8) -> bool:
    x = np.atleast_2d(x)
    if b.size == 0:
        return bool(np.all(np.abs(x) < tol))
    q = np.linalg.qr(b.T)[0][:, : rank(b)]
    res = x - (x @ q) @ q.T
    return bool(np.all(np.linalg.norm(res, axis=1) <= tol * np.maximum(1.0, np.linalg.norm(x, axis=1))))


def numeric_meet(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Basis of the intersection of two row spaces."""
    if a.size == 0 or b.size == 0:
        return np.zeros((0, 6))
    m = np.hstack([a.T, -b.T])  # 6 x (ka + kb)
    _, s, vt = np.linalg.svd(m)
    null = vt[int(np.sum(s > TOL * max(1.0, s[0]))) :]
    return null[:, : len(a)] @ a


def generic_rank(factors, rng, samples: int = 4) -> int:
    """Rank of the product map at random configurations (independent of the library)."""
    best = 0
    for _ in range(samples):
        g = np.eye(4)
        cols = []
        for f in factors:
            bas = f.basis()
            if not bas.size:
                continue
            cols.append(bas @ screws.adjoint(g).T)
            g = g @ screws.exp6(rng.uniform(-1.5, 1.5, len(bas)) @ bas)
        if cols:
            best = max(best, rank(np.vstack(cols), 1e-8))
    return best


# ------------------------------------------------------------------ strategies
AXES = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (-1, 0, 0), (1, 1, 0)]
small = st.integers(-2, 2)
random_dir = st.tuples(small, small, small).filter(lambda v: v != (0, 0, 0))
directions = st.one_of(st.sampled_from(AXES), random_dir)
points = st.tuples(*[st.integers(-1, 1)] * 3)
pitches = st.sampled_from([F(1), F(2), F(-1), F(1, 2)])
KINDS = list(Kind)


def build(kind: Kind, p, u, h) -> Subgroup:
    return {
        Kind.I: lambda: I(),
        Kind.R: lambda: R(p, u),
        Kind.T: lambda: T(u),
        Kind.H: lambda: H(p, u, h),
        Kind.C: lambda: C(p, u),
        Kind.T2: lambda: T2(u),
        Kind.T3: lambda: T3(),
        Kind.G: lambda: G(u),
        Kind.Y: lambda: Y(u, h),
        Kind.S: lambda: S(p),
        Kind.X: lambda: X(u),
        Kind.D: lambda: D(),
    }[kind]()


subgroups = st.builds(build, st.sampled_from(KINDS), points, directions, pitches)


@st.composite
def geometry_pool(draw, n: int = 3):
    """Related geometry: shared directions, points on each other's axes, equal pitches."""
    dirs = [draw(directions)]
    pts = [draw(points)]
    for _ in range(n - 1):
        dirs.append(draw(st.one_of(st.sampled_from(dirs), directions)))
        base = draw(st.sampled_from(pts))
        along = draw(st.sampled_from(dirs))
        k = draw(st.integers(-2, 2))
        pts.append(draw(st.one_of(st.just(tuple(b + k * a for b, a in zip(base, along))), points)))
    hs = [draw(pitches)]
    hs.append(draw(st.one_of(st.just(hs[0]), pitches)))
    return dirs, pts, hs


@st.composite
def related(draw, n: int = 2, kinds=KINDS):
    dirs, pts, hs = draw(geometry_pool(max(n, 2)))
    return tuple(
        build(draw(st.sampled_from(kinds)), draw(st.sampled_from(pts)),
              draw(st.sampled_from(dirs)), draw(st.sampled_from(hs)))
        for _ in range(n)
    )


pairs = st.one_of(related(2), st.tuples(subgroups, subgroups))
ONE_D = [Kind.R, Kind.T, Kind.H]


@st.composite
def parallel_family(draw):
    """Three revolutes / helicals / translations about parallel or concurrent axes."""
    u = draw(directions)
    pts = draw(st.lists(points, min_size=2, max_size=3))
    h = draw(pitches)
    concurrent = draw(st.booleans())
    out = []
    for _ in range(3):
        kind = draw(st.sampled_from([Kind.R, Kind.R, Kind.H, Kind.T]))
        p = draw(st.sampled_from(pts))
        d = draw(st.sampled_from(AXES + [u])) if concurrent or kind is Kind.T else u
        if concurrent:
            p = pts[0]
        out.append(build(kind, p, d, h))
    return tuple(out)


triples = st.one_of(
    related(3, ONE_D + [Kind.R, Kind.R, Kind.H, Kind.S, Kind.C, Kind.T2]), parallel_family()
)


# ------------------------------------------------------------------ intersection
@SETTINGS
@given(pairs)
def test_intersection_matches_numeric_meet(ab):
    a, b = ab
    k = intersect(a, b)
    meet = numeric_meet(a.basis(), b.basis())
    assert rank(meet) == k.dim, (a, b, k)
    assert same_span(meet, k.basis()) or k.dim == 0, (a, b, k)


@SETTINGS
@given(pairs)
def test_intersection_laws(ab):
    a, b = ab
    k = intersect(a, b)
    assert isinstance(k, Subgroup)
    assert k == intersect(b, a)
    assert intersect(a, a) == a
    assert k.dim <= min(a.dim, b.dim)
    assert includes(k, a) and includes(k, b)
    assert includes(a, b) == (k == a)
    assert intersect(k, a) == k


@SETTINGS
@given(pairs)
def test_includes_matches_row_spaces(ab):
    a, b = ab
    num = rank(np.vstack([a.basis(), b.basis()])) == rank(b.basis())
    assert includes(a, b) == num, (a, b)
    assert includes(a, a) and includes(I(), a) and includes(a, D())


@pytest.mark.parametrize("ka", KINDS)
@pytest.mark.parametrize("kb", KINDS)
def test_every_pair_of_types_has_a_case(ka, kb):
    # exhaustive over 12 x 12 types on a geometry with every kind of coincidence
    geoms = [((0, 0, 0), (0, 0, 1), F(1)), ((0, 0, 5), (0, 0, -2), F(1)),
             ((1, 0, 0), (0, 0, 1), F(2)), ((0, 1, 0), (1, 0, 0), F(1)), ((1, 1, 1), (1, 1, 0), F(1))]
    for ga in geoms:
        for gb in geoms:
            a, b = build(ka, *ga), build(kb, *gb)
            k = intersect(a, b)
            meet = numeric_meet(a.basis(), b.basis())
            assert rank(meet) == k.dim and (k.dim == 0 or same_span(meet, k.basis())), (a, b, k)
            num = rank(np.vstack([a.basis(), b.basis()])) == rank(b.basis())
            assert includes(a, b) == num, (a, b)
            check_product(a, b)


def test_intersection_known_values():
    c1, c2 = S((0, 0, 0), "C1"), S((0, 2, 1), "C2")
    k, rule = intersect_with_rule(c1, c2)
    assert k == R((0, 0, 0), (0, 2, 1)) and str(k) == "{R(C1, c1c2)}"
    assert k.point_label == "C1" and k.direction_label == "c1c2"
    assert rule == "{S(C1)} ∩ {S(C2)} = {R(C1, c1c2)} (two distinct centres)"
    assert intersect(S((0, 0, 0)), S((0, 2, 1))).direction_label is None
    assert intersect(G((0, 1, 0)), S((1, 2, 3), "N")) == R((1, 2, 3), (0, 1, 0))
    assert str(intersect(G((0, 1, 0), "y"), S((1, 2, 3), "N"))) == "{R(N, y)}"
    assert intersect(G((1, 0, 0)), G((0, 1, 0))) == T((0, 0, 1))  # Sarrus
    assert intersect(Y((1, 0, 0), 1), Y((0, 1, 0), 2)) == T((0, 0, 1))
    assert intersect(Y((0, 0, 1), 1), Y((0, 0, 1), 2)) == T2((0, 0, 1))
    assert intersect(C((0, 0, 0), (0, 0, 1)), C((1, 0, 0), (0, 0, 1))) == T((0, 0, 1))
    assert intersect(C((0, 0, 0), (0, 0, 1)), Y((0, 0, 1), 2)) == H((0, 0, 0), (0, 0, 1), 2)
    assert intersect(C((0, 0, 0), (1, 0, 0)), G((0, 0, 1))) == T((1, 0, 0))
    assert intersect(X((0, 0, 1)), S((1, 1, 1))) == R((1, 1, 1), (0, 0, 1))
    assert intersect(X((0, 0, 1)), X((1, 0, 0))) == T3()
    assert intersect(H((0, 0, 0), (0, 0, 1), 1), H((0, 0, 3), (0, 0, 1), 2)) == I()


# ------------------------------------------------------------------ products
def check_product(a: Subgroup, b: Subgroup, rng=None) -> None:
    rng = rng or np.random.default_rng(0)
    k = product(a, b)
    assert k == product(b, a)
    ba, bb = a.basis(), b.basis()
    gen = generated(np.vstack([ba, bb]))
    dim_set = a.dim + b.dim - rank(numeric_meet(ba, bb))
    if k is None:
        assert len(gen) != dim_set, (a, b)
        return
    assert same_span(gen, k.basis()) and dim_set == k.dim, (a, b, k)
    if includes(a, b):
        assert k == b
    for _ in range(3):  # finite check: a·b stays in the result
        x = np.eye(4)
        for bas in (ba, bb):
            if bas.size:
                x = x @ screws.exp6(rng.uniform(-0.3, 0.3, len(bas)) @ bas)
        assert in_span(screws.log6(x), k.basis(), 1e-7), (a, b, k)


@SETTINGS
@given(pairs, st.integers(0, 2**31))
def test_product_matches_numerics(ab, seed):
    check_product(*ab, np.random.default_rng(seed))


@SETTINGS
@given(pairs)
def test_join_is_the_smallest_containing_subgroup(ab):
    a, b = ab
    k = join(a, b)
    assert same_span(generated(np.vstack([a.basis(), b.basis()])), k.basis()) or k.dim == 0
    assert includes(a, k) and includes(b, k) and join(b, a) == k


def test_product_known_values():
    z, x, y = (0, 0, 1), (1, 0, 0), (0, 1, 0)
    assert product(R((0, 0, 0), z), T(z)) == C((0, 0, 0), z)
    assert product(T(x), T(y)) == T2(z)
    assert product(T(x), T((2, 0, 0))) == T(x)
    assert product(R((1, 0, 0), z), T2(z)) == G(z)
    assert product(H((1, 0, 0), z, 2), T2(z)) == Y(z, 2)
    assert product(G(z), T((0, 1, 1))) == X(z)
    assert product(G(z), T(x)) == G(z)
    assert product(H((0, 0, 0), z, 1), H((0, 0, 0), z, 2)) == C((0, 0, 0), z)
    assert product(H((0, 0, 0), z, 1), H((0, 0, 4), z, 1)) == H((0, 0, 0), z, 1)
    assert product(Y(z, 1), Y(z, 2)) == X(z)
    assert product(T3(), H((1, 2, 3), x, 1)) == X(x)
    assert product(T3(), S((1, 2, 3))) == D()
    assert product(X(z), S((0, 0, 0))) == D()
    assert product(S((0, 0, 0)), R((0, 0, 0), (1, 1, 1))) == S((0, 0, 0))
    for non_group in [(R((0, 0, 0), z), R((0, 0, 0), x)), (R((0, 0, 0), z), R((1, 0, 0), z)),
                      (R((0, 0, 0), z), T(x)), (X(x), X(y)), (G(x), G(y)),
                      (S((0, 0, 0)), S((1, 0, 0))), (S((0, 0, 0)), T(x)),
                      (S((0, 0, 0)), T2(z)), (S((0, 0, 0)), R((1, 0, 0), z))]:
        k, rule = product_with_rule(*non_group)
        assert k is None and "not a subgroup" in rule
    k, rule = product_with_rule(S((0, 0, 0), "N"), R((0, 0, 0), z))
    assert k == S((0, 0, 0)) and "absorption" in rule


# ------------------------------------------------------------------ three factors
def check_product3(a, b, c, rng) -> None:
    k = product3(a, b, c)
    gen = generated(np.vstack([a.basis(), b.basis(), c.basis()]))
    n = generic_rank((a, b, c), rng)
    if k is None:
        assert n < len(gen), (a, b, c, n)
    else:
        assert n == k.dim and same_span(gen, k.basis()), (a, b, c, k, n)


@settings(max_examples=200, deadline=None)
@given(triples, st.integers(0, 2**31))
def test_product3_matches_numerics(abc, seed):
    check_product3(*abc, np.random.default_rng(seed))


def test_product3_known_values():
    z, x, y = (0, 0, 1), (1, 0, 0), (0, 1, 0)
    o, a, b = (0, 0, 0), (1, 0, 0), (0, 1, 0)
    rng = np.random.default_rng(1)
    cases = [
        ((R(o, z), R(a, z), R(b, z)), G(z)),                       # planar RRR
        ((R(o, z), R(a, z), R((2, 0, 0), z)), G(z)),              # collinear centres
        ((R(o, z), R(a, z), R(o, z)), G(z)),                       # 1st and 3rd coaxial
        ((R(o, z), R(o, z), R(a, z)), None),                       # adjacent coaxial: 2-D
        ((R(o, z), R(a, z), R(a, z)), None),
        ((R(o, z), R(o, (0, 0, -3)), R(o, z)), R(o, z)),           # all coaxial
        ((R(o, z), R(o, x), R(o, y)), S(o)),                       # concurrent
        ((R(o, x), R(o, y), R(o, x)), S(o)),                       # Euler XYX
        ((R(o, x), R(o, y), R(o, (1, 1, 0))), S(o)),               # coplanar directions
        ((R(o, x), R(o, x), R(o, y)), None),                       # U joint
        ((H(o, z, 1), H(a, z, 1), H(b, z, 1)), Y(z, 1)),
        ((H(o, z, 1), H(a, z, 2), H(b, z, 1)), None),              # unequal pitches: X is 4-D
        ((T(x), R(o, z), T(x)), G(z)),                             # PRP
        ((R(o, z), T(x), R(a, z)), G(z)),                          # RPR
        ((R(o, z), T(y), T(x)), G(z)),                             # RPP
        ((R(o, z), T(z), R(a, z)), None),                          # C·R off-axis: 3-D in X
        ((S(o), T(x), S(o)), D()),                                 # SPS
        ((R(o, z), R(a, z), T((1, 1, 1))), None),                  # RRP, P not ⊥: 3-D in X
    ]
    for factors, want in cases:
        got, rule = product3_with_rule(*factors)
        assert got == want, (factors, got, rule)
        check_product3(*factors, rng)
    assert str(product3(R(o, z, "A1"), R(a, z), R(b, z))) == "{G(z)}"
    assert str(product3(R(o, z, "N"), R(o, x), R(o, y))) == "{S(N)}"


def test_singular_reference_of_collinear_centres():
    # the product set is G(z) (generic dimension 3) but the reference pose is singular
    z = (0, 0, 1)
    fs = (R((0, 0, 0), z), R((1, 0, 0), z), R((2, 0, 0), z))
    assert rank(np.vstack([f.basis() for f in fs])) == 2
    assert generic_rank(fs, np.random.default_rng(0)) == 3


# ------------------------------------------------------------------ identify / generated
@SETTINGS
@given(subgroups, st.integers(0, 2**31))
def test_identify_round_trip(g, seed):
    rng = np.random.default_rng(seed)
    assert identify(g.basis()) == g
    b = g.basis()
    if b.size:
        mixed = rng.normal(size=(len(b) + 1, len(b))) @ b  # another spanning set
        assert identify(mixed) == g


@SETTINGS
@given(pairs)
def test_identify_of_generated_is_join(ab):
    a, b = ab
    assert identify(generated(np.vstack([a.basis(), b.basis()]))) == join(a, b)


@SETTINGS
@given(pairs)
def test_identify_of_a_product_span(ab):
    a, b = ab
    span = np.vstack([a.basis(), b.basis()])
    got = identify(span)
    k = product(a, b)
    if k is not None:
        assert got == k
    elif rank(span) not in (0, 6):
        assert got is None


def test_identify_exact_geometry_and_labels():
    u = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    g = identify(np.concatenate([u, np.cross([0.0, 0.0, 2.0], u)])[None])
    assert g == R((0, 0, 2), (1, 1, 0))
    assert all(isinstance(c, F) for c in g.direction + g.point)
    pts = {"C1": (1, 0, 0), "C2": (1, 0, 3)}
    r = identify(R((1, 0, -7), (0, 0, 1)).basis(), pts)
    assert str(r) == "{R(C1, z)}" and r.anchor == (1, 0, 0)
    assert str(identify(S((1, 0, 3)).basis(), pts)) == "{S(C2)}"
    assert str(identify(C((1, 0, 3), (0, 0, 1)).basis(), pts)) == "{C(C1, z)}"
    h = identify(H((0, 0, 0), (0, 0, 1), F(1, 2)).basis())
    assert h.pitch == F(1, 2) and isinstance(h.pitch, F)
    odd = identify(R((0, 0, 0), (1, np.sqrt(2), 0)).basis())
    assert odd.kind is Kind.R and isinstance(odd.direction[1], float)


def test_identify_rejects_non_subalgebras():
    z = (0, 0, 1)
    skew = np.vstack([R((0, 0, 0), z).basis(), R((0, 1, 0), (1, 0, 0)).basis()])
    assert identify(skew) is None
    assert identify(np.vstack([R((0, 0, 0), z).basis(), R((1, 0, 0), z).basis()])) is None
    assert identify(np.vstack([R((0, 0, 0), z).basis(), T((1, 0, 0)).basis()])) is None
    assert identify(np.vstack([S((0, 0, 0)).basis(), S((1, 0, 0)).basis()])) is None
    assert identify(np.vstack([G((1, 0, 0)).basis(), G((0, 1, 0)).basis()])) is None


def test_generated_closures():
    z = (0, 0, 1)
    assert len(generated(np.vstack([R((0, 0, 0), z).basis(), R((1, 0, 0), z).basis()]))) == 3
    assert len(generated(np.vstack([R((0, 0, 0), z).basis(), R((0, 1, 0), (1, 0, 0)).basis()]))) == 6
    assert len(generated(np.zeros((0, 6)))) == 0
    assert len(generated(T3().basis())) == 3


# ------------------------------------------------------------------ canonical forms
@SETTINGS
@given(subgroups)
def test_canonical_forms_are_stable(g):
    again = build(g.kind, g.point if g.point is not None else (0, 0, 0),
                  g.direction if g.direction is not None else (1, 0, 0), g.pitch or 1)
    assert again == g


@SETTINGS
@given(points, directions, st.integers(-3, 3))
def test_line_subgroups_are_sense_free(p, u, k):
    q = geom.add(geom.vec(p), geom.scale(k, geom.vec(u)))
    minus = geom.scale(-1, geom.vec(u))
    assert R(p, u) == R(q, minus) and C(p, u) == C(q, minus)
    assert H(p, u, 2) == H(q, minus, 2)
    assert intersect(R(p, u), R(q, minus)) == R(p, u)
    assert includes(R(p, u), S(q))
    assume(k != 0)
    assert intersect(S(p), S(q)) == R(p, u)


def test_float_geometry_is_tolerant():
    a, b = S((0.1, 0.2, 0.3)), S((0.1, 0.2 + 1 / 3, 0.3))
    assert intersect(a, b) == R((0.1, 0.5, 0.3), (0, 1, 0))
    assert includes(R((0.1, 0.2, 0.3), (0.0, 1.0, 1e-14)), a)
    assert product(R((0.1, 0.2, 0.3), (0, 0, 1.0)), T((0, 0, 3.0))) == C((0.1, 0.2, 7.0), (0, 0, 1))
