"""The subgroup algebra: inclusion, intersection, join and products of Hervé's subgroups.

Everything here works on :class:`~handsearch.algebra.subgroups.Subgroup` values with exact
geometry (``Fraction``) where the inputs are exact, and is derived from the Lie
algebras rather than copied from a table, so every degenerate case (parallel or
coincident axes, a point on an axis, equal points, equal pitches) comes out right:

* :func:`includes` -- ``{A} ⊆ {B}`` (Hervé's inclusion table);
* :func:`intersect` -- ``{A} ∩ {B}``, always a subgroup (§1.4), with the rule used;
* :func:`join` -- the smallest subgroup ``⟨A, B, …⟩`` containing the arguments;
* :func:`product`, :func:`product3` -- ``{A}·{B}`` (``·{C}``) when that set *is* a
  subgroup, else ``None`` (§1.3);
* :func:`generated`, :func:`identify` -- the numeric side: the Lie-algebra closure of
  float twists, and the subgroup (in the paper's notation) whose algebra a span is.

How the exact engine works.  Every subgroup's algebra has a *rotation part* (the
projection on ω: ``0``, a line ``span(u)`` or all of R³) and a *translation part*
``V`` (its pure translations).  Over a common rotation direction ``u`` the twists of
the form ``(u; w)`` in the algebra are an affine set ``w + V``; two such sets meet iff
``w_b − w_a ∈ V_a + V_b``, and a subalgebra with rotation part ``span(u)`` is one of
``R H C G Y X`` according to whether ``V`` contains ``u`` and/or the plane ``⊥ u``
(the only subspaces invariant under rotation about ``u``).

Examples
--------
>>> from handsearch.algebra.subgroups import G, R, S, T
>>> intersect_with_rule(S((0, 0, 0), "C1"), S((0, 2, 0), "C2"))
(Subgroup({R(C1, c1c2)}), '{S(C1)} ∩ {S(C2)} = {R(C1, c1c2)} (two distinct centres)')
>>> intersect(G((1, 0, 0)), G((0, 1, 0)))
Subgroup({T(z)})
>>> product(R((0, 0, 0), (0, 0, 1)), T((0, 0, 1)))
Subgroup({C((0, 0, 0), z)})
>>> product(R((0, 0, 0), (0, 0, 1)), R((1, 0, 0), (0, 0, 1))) is None
True
>>> product3(R((0, 0, 0), (0, 0, 1)), R((1, 0, 0), (0, 0, 1)), R((0, 1, 0), (0, 0, 1)))
Subgroup({G(z)})
"""

from __future__ import annotations

from handsearch.algebra._rules.identify import generated, identify
from handsearch.algebra._rules.inclusion import includes
from handsearch.algebra._rules.intersection import intersect, intersect_with_rule
from handsearch.algebra._rules.products import (
    join,
    product,
    product3,
    product3_with_rule,
    product_with_rule,
)

__all__ = [
    "generated",
    "identify",
    "includes",
    "intersect",
    "intersect_with_rule",
    "join",
    "product",
    "product3",
    "product3_with_rule",
    "product_with_rule",
]
