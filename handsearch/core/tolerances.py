"""Every numeric tolerance of handsearch, named once, with its unit and meaning.

Numeric work is in *scaled units*: lengths divided by the hand's length scale ``L`` (the
largest distance between its named points), so twists, residuals and the tolerances below
are dimensionless; a residual of ``1e-9`` means ``1e-9·L``.  Exact geometry (``Fraction``)
is compared exactly and never uses these.

Examples
--------
>>> RANK_TOL < FINITE_TOL < 1e-6
False
>>> JUDGE_WALK.step == SCREEN_WALK.step
True
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "FINITE_TOL",
    "GEOM_TOL",
    "JUDGE_WALK",
    "MOVED_TOL",
    "NAMED_POINT_TOL",
    "NEWTON_TOL",
    "PINOCCHIO_RANK_RTOL",
    "RANK_TOL",
    "REG_RATIO",
    "REG_STEP",
    "SCREEN_WALK",
    "ZERO_ROTATION",
    "Walk",
]

#: relative tolerance of float geometric predicates (parallel directions, a point on a line,
#: equal points, snapping recovered geometry to exact values): ``|x| <= GEOM_TOL · size``
#: with ``size`` the operands' magnitude (palm units for points, 1 for unit directions)
GEOM_TOL = 1e-9

#: numerical rank: singular values below ``RANK_TOL · max(1, σ_max)`` count as zero
#: (scaled units; used by the judge, the screen, the primitive tests and the reduction)
RANK_TOL = 1e-7

#: relative rank tolerance of the Pinocchio cross-check (``σ < RTOL · σ_max``, scaled units)
PINOCCHIO_RANK_RTOL = 1e-8

#: closure residual (scaled units) accepted as "on the closure manifold" by Newton's
#: projection; ``1e3 · NEWTON_TOL`` is accepted after its last iteration
NEWTON_TOL = 1e-11

#: limb residual (scaled units) below which a finite-membership sample counts as reached
FINITE_TOL = 1e-8

#: a unit twist whose rotation part is shorter than this is a pure translation
ZERO_ROTATION = 1e-12

#: a sampled configuration whose joint values all stay within this (radians or scaled
#: lengths) of the reference did not leave it (Newton failed every step)
MOVED_TOL = 1e-6

#: probe step (scaled units) of the regularity test of a configuration of the closure manifold
REG_STEP = 1e-4

#: a regularity probe of size ``t`` that ends more than ``REG_RATIO · t`` off its tangent
#: direction moved by O(t), not O(t²): the configuration is a singular point
REG_RATIO = 1e-2

#: a recovered line passes through a named point when within ``NAMED_POINT_TOL · L`` of it
NAMED_POINT_TOL = 1e-6


@dataclass(frozen=True, slots=True)
class Walk:
    """A seeded random walk on the closure manifold to a generic configuration.

    ``steps`` tangent steps of length ``step`` (scaled units), each projected back by
    Newton; a walk ending on a singular point walks on, at most ``extra`` further steps.
    """

    step: float
    steps: int
    extra: int


#: the judge's walk (:func:`handsearch.engine.numeric.sample_configs`): its figures are the
#: ones reported
JUDGE_WALK = Walk(step=0.12, steps=3, extra=12)

#: the batched screen's walk (:mod:`handsearch.design.screen`): the same step, fewer steps;
#: the screen only decides which layouts are worth judging
SCREEN_WALK = Walk(step=0.12, steps=2, extra=8)
