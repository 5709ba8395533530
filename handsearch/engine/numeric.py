"""The numeric engine (the judge): figures on the closure manifold, finite membership.

Each limb (finger joints followed by its contact pair) is a product of exponentials
``F_i(θ_i) = Π exp(ξ_j θ_j)`` of unit twists taken at the reference pose.  A
configuration is ``(θ, g)`` with ``F_i(θ_i) = g`` for every limb, ``g`` the object's
displacement from its reference pose (palm frame).  The closure manifold ``𝒞`` is the
set of such configurations; the object's motion set is its image ``{g}``.

Figures are taken at *generic* configurations: random steps along the tangent of 𝒞
from the reference, projected back onto 𝒞 by Newton's method (minimal-norm steps).
The reference pose is evaluated too, and reported as singular when its figures differ.

All work is in scaled units: lengths are divided by the hand's length scale ``L``
(largest distance between named points), so twists, residuals and tolerances are
dimensionless; a residual of ``1e-9`` means ``1e-9·L``.

Examples
--------
>>> from handsearch.model.handfile import load_hand
>>> fig = figures(load_hand("search_spaces/hands/2F-2RR.yaml"))
>>> fig.object_dof, fig.uncontrollable_dof, fig.idle_dof, fig.reference_singular
(4, 1, 0, False)
"""

from __future__ import annotations

from handsearch.engine._numeric.closure import advance, closure_matrix, project, reference_config
from handsearch.engine._numeric.figures import (
    Figures,
    NumericFigures,
    figures,
    figures_at,
    held_twists,
    regular,
    sample_configs,
    tangent,
    to_palm_twists,
    walk,
)
from handsearch.engine._numeric.membership import (
    contains,
    member_residual,
    solve_coupled,
    solve_limb,
    solve_limbs,
    to_scaled_displacement,
)
from handsearch.engine._numeric.model import Config, Model, build, fk, limb_jacobian

__all__ = [
    "Config",
    "Figures",
    "Model",
    "NumericFigures",
    "advance",
    "build",
    "closure_matrix",
    "contains",
    "figures",
    "figures_at",
    "fk",
    "held_twists",
    "limb_jacobian",
    "member_residual",
    "project",
    "reference_config",
    "regular",
    "sample_configs",
    "solve_coupled",
    "solve_limb",
    "solve_limbs",
    "tangent",
    "to_palm_twists",
    "to_scaled_displacement",
    "walk",
]
