"""Test a claimed composition of the object's motion against the finite manifold.

The question answered: near the reference, is the object's motion set ``M`` *equal* to
the claimed product ``P`` (an ordered product of subgroups, palm side first)?

* ``P ⊆ M`` is tested by sampling elements ``p = Π exp(t·c_i ξ_i)`` of the claim at
  shrinking scales ``t`` and solving every limb's inverse kinematics for ``p``;
* ``M ⊆ P`` by sampling object displacements on the closure manifold at the same scales
  and solving the claim's parameters for them.

A residual that stays at solver precision at every scale means the containment holds
for finite displacements; one that shrinks like ``t²`` (or faster) means only the
tangent spaces agree; one that shrinks like ``t`` means not even they do.  The verdict
is ``finite`` (both containments finite), ``first-order`` (both at least first order)
or ``no``; ``inconclusive`` when the hand is so close to a singular pose at the reference
(limb Jacobian ``σ_min/σ_max`` below 1/60) that the sample sizes cannot shrink enough.

Examples
--------
>>> from handsearch.model.handfile import load_hand
>>> from handsearch.algebra.expr import parse
>>> hand = load_hand("search_spaces/hands/2F-2RR.yaml")
>>> check(hand, parse("{G(y)}·{R(C1, c1c2)}", hand)).verdict
'finite'
>>> r = check(hand, parse("{G(y)}", hand))
>>> r.verdict, r.contained
('no', 'finite')
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from handsearch.algebra.subgroups import S2, Product
from handsearch.core import linalg
from handsearch.core.tolerances import FINITE_TOL, GEOM_TOL, RANK_TOL
from handsearch.engine import numeric
from handsearch.errors import NumericError
from handsearch.model.spec import HandSpec

__all__ = ["FINITE_TOL", "SCALES", "CheckResult", "Verdicts", "check", "check_model", "product_dim", "product_twists"]

SCALES = (0.04, 0.02, 0.01, 0.005)  #: sample sizes (scaled units: radians and lengths / L)
ORDER_SLOPE = 1.6  #: log-log slope at or above which a residual counts as O(t²)
MIN_FACTOR = 0.05  #: smallest shrink factor of the sample sizes (see :func:`adapted_scales`)


@dataclass(frozen=True, slots=True)
class CheckResult:
    """Outcome of :func:`check` (residuals in scaled units, one value per scale)."""

    motion: str
    verdict: str
    contained: str
    includes: str
    claimed_dim: int
    object_dof: int
    scales: tuple[float, ...]
    residual_claim_in_motion: tuple[float, ...]
    residual_motion_in_claim: tuple[float, ...]
    locked: tuple[str, ...] = field(default=())
    conditioning: float = 1.0  #: smallest σ_min/σ_max of the limbs' Jacobians at the reference

    def to_dict(self) -> dict:
        return {
            "motion": self.motion,
            "verdict": self.verdict,
            "contained": self.contained,
            "includes": self.includes,
            "claimed_dim": self.claimed_dim,
            "object_dof": self.object_dof,
            "locked": list(self.locked),
            "conditioning": float(f"{self.conditioning:.3e}"),
            "residuals": {
                "scales": list(self.scales),
                "claim_in_motion": [float(f"{r:.3e}") for r in self.residual_claim_in_motion],
                "motion_in_claim": [float(f"{r:.3e}") for r in self.residual_motion_in_claim],
                "units": "scaled (lengths divided by the hand's length scale)",
            },
        }


def product_twists(model: numeric.Model, product: Product) -> np.ndarray:
    """The claim as a serial 'virtual limb': its generator twists in order, scaled."""
    rows = [linalg.scaled_twist(x, model.scale) for block in product.generators() for x in block]
    return np.array(rows).reshape(-1, 6)


def product_dim(twists: np.ndarray, rng: np.random.Generator) -> int:
    """Generic dimension of the product set (rank at random small parameters)."""
    if len(twists) == 0:
        return 0
    best = 0
    for _ in range(3):
        J, _ = numeric.limb_jacobian(twists, 0.3 * rng.standard_normal(len(twists)))
        best = max(best, linalg.row_basis(J.T).shape[0])
    return best


def conditioning(model: numeric.Model) -> float:
    """Smallest ``σ_min / σ_max`` (nonzero singular values) of the limbs' Jacobians at the reference."""
    worst = 1.0
    ref = numeric.reference_config(model)
    for i, tw in enumerate(model.limbs):
        if len(tw) == 0:
            continue
        J, _ = numeric.limb_jacobian(tw, ref.theta[model.offsets[i] : model.offsets[i + 1]])
        sv = np.linalg.svd(J, compute_uv=False)
        nz = sv[sv > RANK_TOL * max(1.0, sv[0])]
        if len(nz):
            worst = min(worst, float(nz[-1] / nz[0]))
    return worst


def adapted_scales(model: numeric.Model) -> tuple[float, ...]:
    """:data:`SCALES` shrunk for badly conditioned hands.

    Near a singular pose the region where a limb reaches every nearby displacement is
    small (about ``σ_min / σ_max`` of the hand's size), so samples of fixed size would leave
    it; the sizes are multiplied by ``clip(3 σ_min/σ_max, MIN_FACTOR, 1)`` over the limbs'
    Jacobians.  Below ``MIN_FACTOR`` the solver's precision could no longer separate ``t²``
    from zero: such hands get the verdict ``inconclusive`` instead of ``no``.
    """
    f = float(np.clip(3.0 * conditioning(model), MIN_FACTOR, 1.0))
    return tuple(t * f for t in SCALES)


def _tol(t: float) -> float:
    """Residual accepted as zero at sample size ``t``: :data:`FINITE_TOL`, tightened as ``t²``
    below the smallest default size so that shrunken samples still separate ``t²`` from 0."""
    return FINITE_TOL * min(1.0, (t / SCALES[-1]) ** 2)


def _order(res: list[float], scales) -> str:
    """``finite``, ``first-order`` or ``no`` from residuals at decreasing scales."""
    if all(r < _tol(t) for r, t in zip(res, scales)):
        return "finite"
    a, b = res[-2], res[-1]
    if b < _tol(scales[-1]):
        return "first-order"
    slope = np.log(max(a, 1e-300) / b) / np.log(scales[-2] / scales[-1])
    return "first-order" if slope >= ORDER_SLOPE else "no"


def check_model(model: numeric.Model, product: Product, seed: int = 0, directions: int = 6) -> CheckResult:
    """:func:`check` on a prepared numeric model (locked coordinates already removed)."""
    rng = np.random.default_rng(seed)
    scales = adapted_scales(model)
    ptw = product_twists(model, product)
    ref = numeric.reference_config(model)
    A, _ = numeric.closure_matrix(model, ref)
    K = linalg.kernel(A)
    obj_dof = numeric.figures_at(model, ref, locked=()).object_dof
    # claim in motion
    cdirs = [rng.standard_normal(len(ptw)) for _ in range(directions)] if len(ptw) else []
    cdirs = [c / np.linalg.norm(c) for c in cdirs]
    # motion in claim: tangent directions that move the object
    mdirs = []
    for _ in range(directions):
        if K.shape[1] == 0:
            break
        d = K @ rng.standard_normal(K.shape[1])
        nobj = np.linalg.norm(d[model.n :])
        if nobj > GEOM_TOL:
            mdirs.append(d / nobj)
    r_in, r_out = [], []
    # every (scale, direction) target solved in one batch
    if cdirs:
        G = np.stack([numeric.fk(ptw, t * c) for t in scales for c in cdirs])
        res_in = numeric.member_residual(model, G).reshape(len(scales), len(cdirs)).max(1)
    targets, which = [], []
    for si, t in enumerate(scales):
        r_in.append(float(res_in[si]) if cdirs else 0.0)
        for d in mdirs:
            try:
                cfg = numeric.project(model, numeric.advance(model, ref, t * d))
            except NumericError:  # a direction that leaves the manifold is skipped
                continue
            targets.append(cfg.g)
            which.append(si)
    r_out = [0.0] * len(scales)
    if targets:
        _, res = numeric.solve_limbs(np.broadcast_to(ptw, (len(targets),) + ptw.shape), np.stack(targets))
        for si, x in zip(which, res):
            r_out[si] = max(r_out[si], float(x))
    contained = _order(r_in, scales)
    includes = _order(r_out, scales)
    rank = {"finite": 2, "first-order": 1, "no": 0}
    verdict = min(contained, includes, key=rank.__getitem__)
    cond = conditioning(model)
    if verdict != "finite" and 3.0 * cond < MIN_FACTOR:
        # too close to a singular pose for the sizes the solver can resolve
        verdict = "inconclusive"
    return CheckResult(
        motion=str(product),
        verdict=verdict,
        contained=contained,
        includes=includes,
        claimed_dim=product_dim(ptw, rng),
        object_dof=obj_dof,
        scales=scales,
        residual_claim_in_motion=tuple(r_in),
        residual_motion_in_claim=tuple(r_out),
        conditioning=cond,
    )


def check(hand: HandSpec, product: Product, seed: int = 0, locked=(), directions: int = 6) -> CheckResult:
    """Is the object's motion set near the reference equal to ``product``?

    ``locked`` joint coordinates are held at their reference values first, so
    ``check(hand, P, locked=hand.actuated)`` tests a claim about the uncontrollable motion.
    """
    model = numeric.build(hand, locked=locked)
    res = check_model(model, product, seed=seed, directions=directions)
    return CheckResult(**{**{f: getattr(res, f) for f in res.__slots__}, "locked": tuple(locked)})


class Verdicts:
    """:func:`check`'s verdicts, each claim checked once (one analysis asks some twice).

    A verdict depends on the hand's geometry, coordinates and actuation, the claim's
    subgroups' exact geometry, the seed and the locked coordinates, not on the hand's name
    or the subgroups' labels: those are the key (exact ``repr`` of the values, so ``1`` and
    ``1.0``, or ``0.0`` and ``-0.0``, stay apart).

    Examples
    --------
    >>> from handsearch.model.handfile import load_hand
    >>> from handsearch.algebra.expr import parse
    >>> hand = load_hand("search_spaces/hands/2F-2RR.yaml")
    >>> v = Verdicts()
    >>> v(hand, parse("G(y)*R(C1,c1c2)", hand)), v(hand, parse("G(y)*R(C1,c1c2)", hand)), len(v)
    ('finite', 'finite', 1)
    >>> v(hand, parse("G(y)", hand)), len(v)
    ('no', 2)
    """

    __slots__ = ("_seen",)

    def __init__(self) -> None:
        self._seen: dict[tuple, str] = {}

    def __len__(self) -> int:
        return len(self._seen)

    def __call__(self, hand: HandSpec, product: Product, seed: int = 0, locked=()) -> str:
        key = (repr((hand.fingers, hand.actuated, hand.reference, hand.units, hand.couplings)),
               repr(tuple(_geometry(f) for f in product.factors)), seed, tuple(locked))
        got = self._seen.get(key)
        if got is None:
            got = self._seen[key] = check(hand, product, seed=seed, locked=locked).verdict
        return got


def _geometry(f) -> tuple:
    """What of a factor its twists depend on (its labels left out)."""
    if isinstance(f, S2):
        return ("S2", _geometry(f.first), _geometry(f.second))
    return (f.kind, f.point, f.direction, f.pitch, f.anchor)


def contained_in_motion(hand: HandSpec, product: Product, seed: int = 0, locked=(), directions: int = 4) -> str:
    """Only the containment half of :func:`check`: is ``product`` inside the motion set?

    ``finite``, ``first-order`` or ``no`` (same sampling and thresholds as :func:`check`,
    fewer directions): what :mod:`handsearch.design.space.primitives` needs, at half the cost.

    Examples
    --------
    >>> from handsearch.model.handfile import load_hand
    >>> from handsearch.algebra.expr import parse
    >>> hand = load_hand("search_spaces/hands/2F-2RR.yaml")
    >>> contained_in_motion(hand, parse("G(y)", hand)), contained_in_motion(hand, parse("T(y)", hand))
    ('finite', 'no')
    """
    model = numeric.build(hand, locked=locked)
    rng = np.random.default_rng(seed)
    scales = adapted_scales(model)
    ptw = product_twists(model, product)
    if len(ptw) == 0:
        return "finite"
    cdirs = [rng.standard_normal(len(ptw)) for _ in range(directions)]
    cdirs = [c / np.linalg.norm(c) for c in cdirs]
    G = np.stack([numeric.fk(ptw, t * c) for t in scales for c in cdirs])
    r_in = [float(x) for x in numeric.member_residual(model, G).reshape(len(scales), len(cdirs)).max(1)]
    return _order(r_in, scales)
