"""Serial reduction: a finger chain's product simplified by absorption, closure, insertion."""

from __future__ import annotations

import numpy as np

from handsearch.algebra import rules as algebra
from handsearch.algebra import subgroups as sg
from handsearch.algebra.subgroups import Kind, Subgroup
from handsearch.analysis._reduce.factors import _rank_at_identity, _text
from handsearch.core import geom


def _rewrite_once(fs: list[Subgroup], scale: float = 1.0) -> tuple[list[Subgroup], str] | None:
    # drop identities
    for i, f in enumerate(fs):
        if f.kind is Kind.I:
            return fs[:i] + fs[i + 1 :], "{I} is the identity"
    # absorption
    for i in range(len(fs) - 1):
        a, b = fs[i], fs[i + 1]
        if algebra.includes(a, b):
            return fs[:i] + fs[i + 1 :], f"{a} ⊆ {b}, so {a}·{b} = {b}"
        if algebra.includes(b, a):
            return fs[: i + 1] + fs[i + 2 :], f"{b} ⊆ {a}, so {a}·{b} = {a}"
    # triple closure (before pairs, so three parallel revolutes give G)
    # a closure counts only where the block's tangent at the reference spans the whole
    # group: then the product is a neighbourhood of the identity in it (not only generically)
    for i in range(len(fs) - 2):
        res, rule = algebra.product3_with_rule(fs[i], fs[i + 1], fs[i + 2])
        if res is not None and _rank_at_identity(fs[i : i + 3], scale) == res.dim:
            return fs[:i] + [res] + fs[i + 3 :], rule
    for i in range(len(fs) - 1):
        res, rule = algebra.product_with_rule(fs[i], fs[i + 1])
        if res is not None and _rank_at_identity(fs[i : i + 2], scale) == res.dim:
            return fs[:i] + [res] + fs[i + 2 :], rule
    return None


def _insertions(fs: list[Subgroup], scale: float = 1.0):
    """Candidate insertions ``{Z} = {W}·{Z}`` (W ⊂ Z) before a multi-DOF factor Z."""
    for k in range(1, len(fs)):
        z = fs[k]
        if z.dim < 2:
            continue
        prev = fs[k - 1]
        if prev.direction is None:
            continue
        u = prev.direction
        cands = []
        if z.kind is Kind.S:
            cands.append(sg.R(z.point, u, point_label=z.point_label, axis_label=prev.direction_label))
        elif z.kind in (Kind.G, Kind.X, Kind.C) and z.direction is not None and geom.parallel(z.direction, u):
            p = z.anchor if z.anchor is not None else (0, 0, 0)
            cands.append(sg.R(p, u, point_label=z.point_label, axis_label=prev.direction_label))
        if z.kind in (Kind.T2, Kind.T3, Kind.G, Kind.X, Kind.D) and prev.kind is Kind.T:
            cands.append(sg.T(u, axis_label=prev.direction_label))
        for w in cands:
            if not algebra.includes(w, z):
                continue
            # does inserting w let the factors before it close?
            for start in (k - 2, k - 1):
                if start < 0:
                    continue
                block = fs[start:k] + [w]
                res = algebra.product3(*block) if len(block) == 3 else algebra.product(*block)
                # only a closure that merges the preceding factors into a larger group counts
                if (
                    res is not None
                    and res.dim > max(f.dim for f in fs[start:k])
                    and not algebra.includes(w, fs[k - 1])
                    and _rank_at_identity(block, scale) == res.dim
                ):
                    yield k, w, z, start, res


def serial_reduce(factors: list[Subgroup], scale: float) -> tuple[list[Subgroup], list[tuple[str, str]]]:
    """Simplify a chain's product; returns the factors and the chain of (form, rule)."""
    fs = list(factors)
    chain = [(_text(fs), "product of the pairs' subgroups, palm to object")]
    for _ in range(50):
        step = _rewrite_once(fs, scale)
        if step is not None:
            fs, rule = step
            chain.append((_text(fs), rule))
            continue
        ins = next(iter(_insertions(fs, scale)), None)
        if ins is None:
            break
        k, w, z, start, res = ins
        inserted = fs[:k] + [w] + fs[k:]
        chain.append((_text(inserted), f"{w} ⊂ {z}, so {z} = {w}·{z}"))
        block = fs[start:k] + [w]
        rule = (algebra.product3_with_rule(*block) if len(block) == 3 else algebra.product_with_rule(*block))[1]
        fs = fs[:start] + [res] + fs[k:]
        chain.append((_text(fs), rule))
    # a chain whose tangent at the reference spans a subgroup's algebra is that subgroup
    if len(fs) > 1:
        tw = np.vstack([f.basis() for f in fs])
        gen = algebra.generated(tw)
        r0 = _rank_at_identity(fs, scale)
        if gen.shape[0] == r0:
            h = sg.D() if r0 == 6 else algebra.identify(gen)
            if h is not None:
                fs = [h]
                chain.append(
                    (
                        _text(fs),
                        (
                            f"the chain's tangent at the reference has dimension {r0} and spans the Lie "
                            f"algebra of {h}, which contains every factor: the chain is {h} near the reference"
                        ),
                    )
                )
    return fs, chain
