"""Analyse a hand: object DOF, idle DOF, the motion's composition, the uncontrollable motion.

:func:`analyze` combines the numeric engine (the judge, :mod:`handsearch.engine.numeric`) with
the description of what it finds (:mod:`handsearch.algebra.describe`) and the
symbolic reduction (:mod:`handsearch.analysis.reduce`), every printed composition checked by
:func:`handsearch.engine.check.check`.

Examples
--------
>>> from handsearch.model.handfile import load_hand
>>> res = analyze(load_hand("search_spaces/hands/2F-2RR.yaml"))
>>> res.object_dof, res.uncontrollable_dof, res.uncontrollable_motion
(4, 1, '{R(C1, c1c2)}')
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from handsearch.algebra.describe import Description, describe
from handsearch.algebra.expr import parse
from handsearch.algebra.subgroups import Product
from handsearch.analysis.degenerate import geometry_notes, rank_notes
from handsearch.analysis.reduce import reduce_hand
from handsearch.engine import numeric
from handsearch.engine.check import CheckResult, Verdicts, check, conditioning
from handsearch.engine.repose import repose
from handsearch.model.spec import HandSpec

__all__ = ["AnalysisResult", "ClaimCheck", "analyze", "check_claim", "generic_pose"]


@dataclass(frozen=True, slots=True)
class AnalysisResult:
    """Everything ``handsearch analyze`` reports (see :meth:`to_dict` for the JSON contract)."""

    name: str
    units: str
    object_dof: int
    config_dof: int
    cgk_mobility: int
    idle_dof: int
    reference_singular: bool
    reference: dict
    actuated: tuple[str, ...]
    uncontrollable_dof: int
    uncontrollable_motion: str
    uncontrollable_description: str
    uncontrollable_verdict: str
    motion: str
    motion_description: str
    motion_verdict: str
    derivation: tuple = ()
    notes: tuple[str, ...] = ()
    samples_agree: bool = True
    graph: object = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "units": self.units,
            "object_dof": self.object_dof,
            "cgk_mobility": self.cgk_mobility,
            "idle_dof": self.idle_dof,
            "config_dof": self.config_dof,
            "reference_singular": self.reference_singular,
            "reference": dict(self.reference),
            "actuated": list(self.actuated),
            "uncontrollable_dof": self.uncontrollable_dof,
            "uncontrollable_motion": self.uncontrollable_motion,
            "uncontrollable_description": self.uncontrollable_description,
            "uncontrollable_verdict": self.uncontrollable_verdict,
            "motion": self.motion,
            "motion_description": self.motion_description,
            "motion_verdict": self.motion_verdict,
            "derivation": [s.to_dict() if hasattr(s, "to_dict") else s for s in self.derivation],
            "notes": list(self.notes),
            "samples_agree": self.samples_agree,
        }


def _verify(hand: HandSpec, d: Description, verdicts: Verdicts, locked=(), seed: int = 0) -> str:
    """Verdict of a described space: check its subgroup against the finite manifold."""
    if d.subgroup is None:
        return "numeric"
    return verdicts(hand, Product((d.subgroup,)) if d.subgroup.dim else Product(()), seed=seed, locked=locked)


def _pick(fig: numeric.NumericFigures, attr: str) -> tuple[np.ndarray, bool]:
    """Twists to describe: the reference's when it is regular, else a generic sample's."""
    if not fig.reference_singular:
        return getattr(fig.reference, attr), True
    return getattr(fig.generic, attr), False


def generic_pose(hand: HandSpec, fig, seed: int, target: float = 0.05, steps: int = 30) -> HandSpec:
    """The hand re-posed at a well-conditioned generic configuration with the generic figures.

    Walks on from the sampled configurations and keeps the best-conditioned pose whose
    figures are the generic ones (stops once ``σ_min/σ_max ≥ target``); ``hand`` itself if
    none is found.
    """
    model = numeric.build(hand)
    rng = np.random.default_rng([seed, 7])
    best, best_c = hand, -1.0
    starts = [c for i, c in enumerate(fig.configs) if fig.samples[i].key() == fig.generic.key()]
    for start in starts[:2]:
        cfg = start
        for _ in range(steps):
            if numeric.figures_at(model, cfg).key() == fig.generic.key():
                moved = repose(hand, cfg, model)
                c = conditioning(numeric.build(moved))
                if c > best_c:
                    best, best_c = moved, c
                if c >= target:
                    return best
            cfg = numeric.walk(model, cfg, rng, 1)
    return best


def _figure_notes(hand: HandSpec, fig: numeric.NumericFigures) -> list[str]:
    """Stage 1: what the numeric figures need said beside them (singular reference, CGK …)."""
    notes: list[str] = []
    if fig.reference_singular:
        r, g = fig.reference, fig.generic
        notes.append(
            "the reference pose is singular: it gives object DOF "
            f"{r.object_dof}, idle DOF {r.idle_dof}, uncontrollable DOF {r.uncontrollable_dof}, "
            f"where generic configurations near it give {g.object_dof}, {g.idle_dof}, {g.uncontrollable_dof}"
        )
    if fig.moved and not all(fig.moved) and fig.config_dof > 0:
        notes.append(
            f"{fig.moved.count(False)} of {len(fig.moved)} sampled configurations could not leave the reference "
            "pose (Newton failed): the generic figures rest on the others"
        )
    if fig.regular and not any(fig.regular) and fig.config_dof > 0:
        notes.append(
            "every sampled configuration is a singular point of the closure manifold (a shaky or "
            "branched structure: some tangent directions do not extend to finite motion); the DOF "
            "given are upper bounds"
        )
    if not fig.samples_agree:
        notes.append("sampled configurations disagree; the figures given are the most frequent ones")
    notes.extend(geometry_notes(hand))
    model = numeric.build(hand)
    notes.extend(rank_notes(model, fig.configs, model.actuated))
    cgk = hand.cgk_mobility()
    if cgk != fig.config_dof:
        notes.append(
            f"CGK mobility {cgk} differs from the closed chain's generic mobility {fig.config_dof} "
            "(dependent constraints or special geometry)"
        )
    return notes


def _described(hand: HandSpec, fig, attr: str, seed: int, verdicts: Verdicts, locked=()) -> tuple[Description, str]:
    """Stage 2: a twist space in subgroup notation, with its verdict (``numeric`` when the
    twists come from a generic configuration rather than the reference pose)."""
    tw, at_ref = _pick(fig, attr)
    d = describe(tw, hand.points())
    return d, (_verify(hand, d, verdicts, locked=locked, seed=seed) if at_ref else "numeric")


def _reduction(hand: HandSpec, fig, seed: int, notes: list[str], verdicts: Verdicts):
    """Stage 3: the symbolic reduction, at a generic pose when the reference is singular."""
    red_hand = hand
    if fig.reference_singular:
        # derive at a generic configuration: the hand re-posed there (names kept)
        red_hand = generic_pose(hand, fig, seed)
        if red_hand is not hand:
            notes.append(
                "the composition and derivation are taken at a generic configuration near the "
                "singular reference pose: every joint, contact and O moved with the fingers"
            )
    red = reduce_hand(red_hand, seed=seed, verdicts=verdicts)
    notes.extend(red.notes)
    return red


def analyze(
    hand: HandSpec, seed: int = 0, samples: int = 5, symbolic: bool = True,
    figures: numeric.NumericFigures | None = None,
) -> AnalysisResult:
    """Analyse ``hand``; figures are generic, the reference pose's are reported beside them.

    Stages: the numeric figures (the judge) and their notes; the motion and the
    uncontrollable motion described in subgroup notation and checked; with ``symbolic``,
    the reduction of the graph of kinematic constraints (composition, verdict, derivation).
    ``figures`` may pass the numeric figures already computed for ``hand`` (same seed).
    """
    fig = numeric.figures(hand, samples=samples, seed=seed) if figures is None else figures
    notes = _figure_notes(hand, fig)
    verdicts = Verdicts()  # one analysis asks some claims twice: each is checked once
    motion, m_verdict = _described(hand, fig, "object_twists", seed, verdicts)
    unc, u_verdict = _described(hand, fig, "uncontrollable_twists", seed, verdicts, locked=hand.actuated)
    motion_text, motion_prose = motion.notation, motion.prose
    derivation: tuple = ()
    graph = None
    if hand.couplings:
        notes.append(
            "the hand has coupled joints (" + ", ".join(k.name for k in hand.couplings) + "): the symbolic "
            "reduction does not model couplings, so the motion is the numeric engine's description "
            "(linkage couplings as constraints of the mechanism, checked with them), not a derived product"
        )
    if symbolic and not hand.couplings:
        red = _reduction(hand, fig, seed, notes, verdicts)
        motion_text, m_verdict, derivation = red.motion, red.verdict, tuple(red.steps)
        motion_prose = red.description or motion_prose
        graph = red.graph
        if red.uncontrollable is not None:
            unc = Description(unc.dim, red.uncontrollable, unc.prose, unc.subgroup)
            u_verdict = red.uncontrollable_verdict
    ref = fig.reference
    return AnalysisResult(
        name=hand.name,
        units=hand.units,
        object_dof=fig.object_dof,
        config_dof=fig.config_dof,
        cgk_mobility=hand.cgk_mobility(),
        idle_dof=fig.idle_dof,
        reference_singular=fig.reference_singular,
        reference={
            "object_dof": ref.object_dof,
            "idle_dof": ref.idle_dof,
            "config_dof": ref.config_dof,
            "uncontrollable_dof": ref.uncontrollable_dof,
        },
        actuated=hand.actuated,
        uncontrollable_dof=fig.uncontrollable_dof,
        uncontrollable_motion=unc.notation,
        uncontrollable_description=unc.prose,
        uncontrollable_verdict=u_verdict,
        motion=motion_text,
        motion_description=motion_prose,
        motion_verdict=m_verdict,
        derivation=derivation,
        notes=tuple(notes),
        samples_agree=fig.samples_agree,
        graph=graph,
    )


@dataclass(frozen=True, slots=True)
class ClaimCheck:
    """A claim checked where ``analyze`` answers: at the reference pose, and -- when that
    pose is singular -- at the generic configuration near it that ``analyze`` re-poses the
    hand to for its composition (see :func:`check_claim`)."""

    reference: CheckResult  #: the claim at the reference pose
    reference_singular: bool
    generic: CheckResult | None  #: the claim at analyze's generic configuration (singular reference only)
    figures: dict  #: object DOF at the reference and at generic configurations
    notes: tuple[str, ...] = ()

    @property
    def analyze_verdict(self) -> str:
        """The verdict where ``analyze`` answers: the generic one at a singular reference."""
        return (self.generic or self.reference).verdict

    def __getattr__(self, name: str):
        # the reference answer's fields (verdict, contained, object_dof ...), as in to_dict
        if name in CheckResult.__slots__:
            return getattr(self.reference, name)
        raise AttributeError(name)

    def to_dict(self) -> dict:
        out = self.reference.to_dict()
        out["at"] = "reference"
        out["reference_singular"] = self.reference_singular
        out["figures"] = dict(self.figures)
        out["generic"] = None if self.generic is None else {"at": "generic", **self.generic.to_dict()}
        out["notes"] = list(self.notes)
        return out


def check_claim(
    hand: HandSpec, motion: str | Product, seed: int = 0, locked=(), samples: int = 5
) -> ClaimCheck:
    """Check ``motion`` (an expression) at the reference pose and, if it is singular, where
    :func:`analyze` (same ``seed`` and ``samples``) takes its composition.

    A motion ``analyze`` printed for a hand with a singular reference names points and
    lines of the hand re-posed at a generic configuration; pasted into a check at the
    reference it can fail there although it holds everywhere near it.  Both answers are
    returned, each labelled, with a note saying why they differ.

    Examples
    --------
    >>> from handsearch.model.handfile import load_hand
    >>> r = check_claim(load_hand("search_spaces/hands/2F-2RR.yaml"), "G(y)*R(C1,c1c2)")
    >>> r.reference_singular, r.verdict, r.analyze_verdict, r.generic is None
    (False, 'finite', 'finite', True)
    """
    product = parse(motion, hand) if isinstance(motion, str) else motion
    ref = check(hand, product, seed=seed, locked=locked)
    fig = numeric.figures(hand, samples=samples, seed=seed)
    key = "uncontrollable_dof" if locked else "object_dof"
    figures = {"reference": getattr(fig.reference, key), "generic": getattr(fig.generic, key), "of": key}
    if not fig.reference_singular:
        return ClaimCheck(ref, False, None, figures)
    r, g = fig.reference, fig.generic
    notes = [
        (f"the reference pose is singular (object DOF {r.object_dof}, uncontrollable DOF "
        f"{r.uncontrollable_dof} there; {g.object_dof} and {g.uncontrollable_dof} at generic "
        "configurations near it): analyze reports the motion at a generic configuration near the "
        "reference, so the claim is also checked there")
    ]
    moved = generic_pose(hand, fig, seed)
    if moved is hand:
        notes.append("no well-conditioned generic configuration was found near the reference; only its answer is given")
        return ClaimCheck(ref, True, None, figures, tuple(notes))
    # names resolve against the moved hand (a Product is re-read from its own notation)
    gen = check(moved, parse(motion if isinstance(motion, str) else str(motion), moved), seed=seed, locked=locked)
    notes.append(
        "at the generic configuration every joint, contact and O moved with the fingers (names kept); "
        "coordinates written as numbers in the expression did not move"
    )
    if gen.verdict != ref.verdict:
        notes.append(
            f"the verdicts differ ({gen.verdict} at the generic configuration, {ref.verdict} at the "
            "reference): the claim describes the hand near its reference pose, not at the singular pose itself"
        )
    return ClaimCheck(ref, True, gen, figures, tuple(notes))
