"""The batched fast screen (stage 3 of design/: space → layouts → **screen** → ranking →
judge → export → exhaustive | search): figures of many layouts in a few numpy calls.

``_arrays`` (padded choice arrays, scaled twists, the result), ``_walk`` (generic
configurations), ``_ranks`` (DOF figures, dexterity), ``_budget`` (budget actuation),
``_primitives`` (first-order primitives), ``_core`` (:func:`screen`);
:mod:`~handsearch.design.screen.finite` (the batched finite test of the primitives).

Every layout of a batch is padded to the same shape -- ``m`` limbs of ``KC`` columns
(joint coordinates, then contact coordinates, zero twists as padding) -- and stacked:

* ``J`` ``(B, m, KC, 6)``: each limb's spatial Jacobian (rows are twists, scaled units:
  lengths divided by the layout's length scale ``L``, as :func:`handsearch.engine.numeric.build`);
* ``A`` ``(B, 6m, m·KC + 6)``: the closure matrix ``[blockdiag(Jᵢᵀ) | −I …]``.

Zero columns change no rank, so with ``ρ`` the rank (singular values above
``RANK_TOL · max(1, σ₁)``, as the numeric engine) and ``n`` the real coordinates:

* object DOF ``= 6 + Σᵢ ρ(Jᵢ) − ρ(A)`` (the dimension of ``∩ᵢ span Jᵢ``),
* configuration DOF ``= n + 6 − ρ(A)``, idle DOF ``= n − Σᵢ ρ(Jᵢ)``,
* uncontrollable DOF: the same object-DOF formula with the actuated columns zeroed.

**Budget actuation** (``actuation: {policy: budget, max: k}``) picks, per layout, the
first subset in (size, lexicographic) order of at most ``k`` actuable coordinates with
the fewest uncontrollable DOF -- the pick of locking every subset -- from one
factorization of the closure's tangent space (:func:`_budget`).  Rows whose pick, or
whose generic figures, rest on a rank within ``GUARD`` of its tolerance are flagged
``ill_conditioned``: the screen's figure there is not sure (the judge decides the top).

**Generic configurations** are reached in the batch as the numeric engine does one
sample: a seeded random step of length ``step`` along the kernel of ``A`` (padding
removed), projected back onto the closure manifold by batched Newton iterations
(batched ``exp``/``log`` of twists, products of exponentials, minimal-norm steps), ``walk`` times.
Figures there are the screen's answer; the reference's are kept beside them and
``reference_singular`` says where they differ.  Rows whose Newton projection did not
converge keep the reference figures and are flagged ``converged = False``.

**Dexterity** is the inverse condition number ``σ_min⁺ / σ_max`` of the closure
(hand–object) Jacobian ``A`` at the reference pose, scaled units: 1 is isotropic, values
near 0 mean the reference is close to a singularity.

Examples
--------
>>> from handsearch.design.space import loads
>>> from handsearch.design import layouts
>>> sp = loads('''
... name: s
... fingers: 2
... palm: {bases: {pattern: opposed, radius: 30}}
... finger: {topologies: [RR], axes: [tangential], length: 40, contact: {radius: 15, height: 60}}
... ''')
>>> cat = layouts.catalog(sp)
>>> L = layouts.chunk_layouts(cat, layouts.chunks(cat)[0])
>>> r = screen(cat, L)
>>> r.object_dof.tolist(), r.uncontrollable_dof.tolist(), r.reference_singular.tolist()
([4], [1], [False])
"""

from __future__ import annotations

from handsearch.design.screen._arrays import (
    ChoiceArrays,
    ScreenResult,
    choice_arrays,
    scaled_twists,
)
from handsearch.design.screen._core import SCREEN_VERSION, screen
from handsearch.design.screen.finite import finite_refuted

__all__ = [
    "SCREEN_VERSION",
    "ChoiceArrays",
    "ScreenResult",
    "choice_arrays",
    "finite_refuted",
    "scaled_twists",
    "screen",
]
