"""The batched finite primitive test refutes only what the judge rejects (search/finite.py)."""

import numpy as np

from handsearch.design import layouts
from handsearch.design.screen import finite, screen
from handsearch.design.space import load_space
from handsearch.design.space import primitives as prim
from handsearch.engine import check


def _layouts(cat, n, pick, seed=1):
    rows = []
    for r in layouts.iter_layouts(cat):
        rows.append(r)
        if len(rows) >= n:
            break
    L = np.array(rows)
    return L[np.random.default_rng(seed).choice(len(L), min(pick, len(L)), replace=False)]


def test_refuted_only_where_the_judge_says_not_finite():
    sp = load_space("search_spaces/two_finger.yaml")
    cat = layouts.catalog(sp)
    L = _layouts(cat, 30000, 30)
    first_order = screen(cat, L).primitives
    refuted = finite.finite_refuted(cat, L, seed=sp.seed, mask=first_order)
    assert not (refuted & ~first_order).any()  # only the pairs asked about
    agree = {"refuted": 0, "kept": 0}
    for b in range(len(L)):
        hand = layouts.build_hand(cat, list(L[b]))
        for k, spec in enumerate(sp.primitives):
            if not first_order[b, k]:
                continue
            contained = check.contained_in_motion(hand, prim.product(spec, hand), seed=sp.seed)
            if refuted[b, k]:
                assert contained != "finite", (layouts.layout_key(cat, L[b]), spec.name)
                agree["refuted"] += 1
            elif contained == "finite":
                agree["kept"] += 1
    # it does clear first-order false positives, and keeps the finite ones
    assert agree["refuted"] >= 10 and agree["kept"] >= 5


def test_rows_do_not_depend_on_the_batch():
    sp = load_space("search_spaces/quickstart.yaml")
    cat = layouts.catalog(sp)
    L = _layouts(cat, 100, 36)
    whole = finite.finite_refuted(cat, L)
    parts = np.concatenate([finite.finite_refuted(cat, L[:7]), finite.finite_refuted(cat, L[7:])])
    assert (whole == parts).all() and whole.any()
