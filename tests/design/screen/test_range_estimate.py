"""The screen's range estimate against the judge's engine (engine/ranges.py) on the layouts of
a small space with joint limits, and its wiring: the columns of screened rows, a primitive
short of its min_range taken away, a search's screen leaving ranges to its trials."""

import numpy as np
import pytest

from handsearch.design import layouts
from handsearch.design.screen import screen
from handsearch.design.screen._range_estimate import estimate
from handsearch.design.space import loads
from handsearch.engine.ranges import range_of

SPACE = """
name: qranges
units: mm
fingers: 2
palm: {bases: {pattern: opposed, radius: 30}}
finger:
  topologies: [RR, UR, RRR]
  axes: [tangential, normal, parallel]
  length: 40
  contact: {type: point, radius: 15, height: 60}
  limits: {R: [-60, 60], U: [[-45, 45], [-45, 45]]}
object: {reference: [0, 0, 60]}
actuation: all
primitives: [twist, lift, {slide_x: {min_range: 4}}]
rank_by: [-primitives_met, -range_twist, -range_lift, n_actuators, -dexterity]
"""

TWISTS = {"twist": np.array([0, 0, 1.0, 0, 0, 0]), "lift": np.array([0, 0, 0, 0, 0, 1.0]),
          "slide_x": np.array([0, 0, 0, 1.0, 0, 0])}


@pytest.fixture(scope="module")
def space():
    sp = loads(SPACE)
    return sp, layouts.catalog(sp)


def _rows(cat, n=40, seed=0):
    rng = np.random.default_rng(seed)
    return rng.integers(0, len(cat.designs), size=(n, 2))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["twist", "lift"])
def test_the_estimate_is_the_engines_range(space, name):
    """Where the rows can start along the primitive, the estimate's ends are the engine's to
    a small share (both follow the minimal-norm path in these non-redundant hands up to the
    engine's null-space motion away from limits, which can only lengthen its range)."""
    sp, cat = space
    pool = _rows(cat, 600, seed=2)
    k = [p.name for p in sp.primitives].index(name)
    first = screen(cat, pool, seed=0, ranges=False).primitives[:, k]
    L = np.concatenate([pool[first][:20], pool[~first][:8]])  # rows that may move, and others
    est = estimate(cat, L, (name,))
    O = np.array([0, 0, 60.0])
    xi = TWISTS[name].copy()
    xi[3:] -= np.cross(xi[:3], O)
    tol = 0.25 if name == "twist" else 0.05  # degrees / mm: the ends' tolerances, twice, plus rounding
    compared = agree = moving = 0
    for b in range(len(L)):
        hand = layouts.build_hand(cat, L[b])
        r = range_of(hand, xi)
        e_lo, e_hi = est[f"range_{name}_minus"][b], est[f"range_{name}_plus"][b]
        compared += 1
        # never beyond the engine's (a certified path) by more than the tolerance; equal where it ends alike
        assert e_lo >= r.minus - tol and e_hi <= r.plus + tol, (b, (e_lo, e_hi), (r.minus, r.plus), r.ends)
        agree += abs(e_lo - r.minus) <= tol and abs(e_hi - r.plus) <= tol
        moving += r.plus - r.minus > tol
    assert moving >= 3  # the sample has rows that move: the comparison is not of zeros only
    assert compared == len(L) and agree >= 0.9 * compared, (agree, compared)


def test_screened_rows_carry_the_estimate_and_the_requirement(space):
    sp, cat = space
    L = _rows(cat, 60, seed=1)
    res = screen(cat, L, seed=0)
    assert set(res.ranges) == {f"range_{n}{s}" for n in ("twist", "lift", "slide_x") for s in ("", "_minus", "_plus")}
    k = [p.name for p in sp.primitives].index("slide_x")
    short = res.ranges["range_slide_x"] < 4
    assert not res.primitives[short, k].any()  # min_range 4: a shorter slide is not met
    free = screen(cat, L, seed=0, ranges=False)
    assert free.ranges is None
    assert (free.primitives[:, k] >= res.primitives[:, k]).all()
    # first-order misses are 0 without a march; the rest is >= 0 with minus <= 0 <= plus
    for n in ("twist", "lift"):
        kk = [p.name for p in sp.primitives].index(n)
        assert (res.ranges[f"range_{n}"][~free.primitives[:, kk]] == 0).all()
        assert (res.ranges[f"range_{n}_minus"] <= 0).all() and (res.ranges[f"range_{n}_plus"] >= 0).all()
