"""Manipulation primitives: named displacement subgroups relative to the palm and O.

A primitive is a set of object displacements relative to the palm, written as a product
of Hervé subgroups with ``O`` the object reference point (``hand.reference``).  The
library:

==================  ==============  ==========================================================
name                motion          what the object does
==================  ==============  ==========================================================
``lift``            ``{T(z)}``      translate along the palm normal
``slide_x``         ``{T(x)}``      translate along the palm's x axis
``slide_y``         ``{T(y)}``      translate along the palm's y axis
``writing``         ``{G(z)}``      planar gliding parallel to the palm (pen on paper)
``twist``           ``{R(O, z)}``   turn about the palm normal through O (screwdriver)
``roll``            ``{R(O, x)}``   turn about the x axis through O
``pitch``           ``{R(O, y)}``   turn about the y axis through O
``reorient``        ``{S(O)}``      any rotation about O
``key_insertion``   ``{C(O, z)}``   push along and turn about the normal through O
``translate``       ``{T3}``        any translation
``schoenflies``     ``{X(z)}``      translations and turns about vertical axes
``full``            ``{D}``         any displacement
==================  ==============  ==========================================================

A space file may add its own as ``{name, motion}`` with a subgroup expression in the
``check`` notation; it may name the point ``O`` and coordinates, not joints.

Definition of *meets*
---------------------
A hand **meets** a primitive ``P`` (a product of subgroups, or one subgroup) when both hold:

1. **finite containment** -- every displacement of ``P`` near the identity is a finite
   displacement the object can make: ``check.check(hand, P).contained == 'finite'``
   (finite membership by per-limb inverse kinematics at shrinking scales, not only the
   tangent space);
2. **controllability** -- no direction of ``P`` is left over when the actuated joints
   are locked: the tangent space of ``P`` at the identity (the sum of its factors' Lie
   algebras) meets the uncontrollable twist space ``𝔲`` only in ``0``
   (``dim(𝔭 ∩ 𝔲) = 0``, ranks in units scaled by the hand's length scale, tolerance
   ``RANK_TOL``).  ``𝔲`` is taken at the reference pose when it is regular (its
   figures equal the generic ones, so it is a generic configuration and the twists are
   in the primitive's frame), and at the generic configuration of
   :func:`handsearch.engine.numeric.figures` when the reference is singular.

The batched screen (:mod:`handsearch.design.screen`) uses the first-order version of 1 (the
tangent of ``P`` lies in every limb's twist span at the reference) with 2 at its generic
configuration; the full stage replaces it by the definition above for the ranked top.

Examples
--------
>>> from handsearch.model.handfile import load_hand
>>> hand = load_hand("search_spaces/hands/2F-2RR.yaml")
>>> str(product(PrimitiveSpec("twist", LIBRARY["twist"].motion), hand))
'{R(O, z)}'
>>> algebra(product(PrimitiveSpec("writing", "G(z)"), hand)).shape
(3, 6)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from handsearch.algebra import subgroups as sg
from handsearch.algebra.expr import parse
from handsearch.core import linalg
from handsearch.design.space.library import LIBRARY, Primitive, PrimitiveSpec, probe_hand
from handsearch.engine import numeric
from handsearch.model.spec import HandSpec

__all__ = [
    "LIBRARY",
    "Primitive",
    "PrimitiveResult",
    "PrimitiveSpec",
    "algebra",
    "meets",
    "primitive_bases",
    "product",
]





_X, _Y, _Z = (1, 0, 0), (0, 1, 0), (0, 0, 1)


def _library_product(name: str, O) -> sg.Product:
    f = {
        "lift": lambda: sg.T(_Z, "z"),
        "slide_x": lambda: sg.T(_X, "x"),
        "slide_y": lambda: sg.T(_Y, "y"),
        "writing": lambda: sg.G(_Z, "z"),
        "twist": lambda: sg.R(O, _Z, "O", "z"),
        "roll": lambda: sg.R(O, _X, "O", "x"),
        "pitch": lambda: sg.R(O, _Y, "O", "y"),
        "reorient": lambda: sg.S(O, "O"),
        "key_insertion": lambda: sg.C(O, _Z, "O", "z"),
        "translate": sg.T3,
        "schoenflies": lambda: sg.X(_Z, "z"),
        "full": sg.D,
    }[name]
    return sg.Product((f(),))


def product(spec: PrimitiveSpec, hand: HandSpec) -> sg.Product:
    """The primitive's set of displacements for ``hand`` (``O`` = ``hand.reference``)."""
    lib = LIBRARY.get(spec.name)
    if lib is not None and lib.motion == spec.motion:
        return _library_product(spec.name, hand.reference)
    return parse(spec.motion, hand)


def algebra(p: sg.Product) -> np.ndarray:
    """Twists ``(k, 6)`` (palm units, ω then v) spanning the tangent of ``p`` at the identity."""
    blocks = [b for b in p.generators() if len(b)]
    return np.concatenate(blocks) if blocks else np.zeros((0, 6))


@lru_cache(maxsize=32)
def primitive_bases(primitives: tuple[PrimitiveSpec, ...], reference) -> tuple[np.ndarray | None, ...]:
    """Each primitive's :func:`algebra` for a space's object reference point (``None``
    where its expression does not parse for the probe hand), read-only: built once per
    space and shared by the catalog's symmetries, the screen and the finite test.

    >>> specs = tuple(PrimitiveSpec(n, LIBRARY[n].motion) for n in ("twist", "writing"))
    >>> [b.shape for b in primitive_bases(specs, (0, 0, 60))]
    [(1, 6), (3, 6)]
    """
    probe = probe_hand(reference)
    out = []
    for p in primitives:
        try:
            b = algebra(product(p, probe))
        except Exception:  # noqa: BLE001 - unparsable for the probe hand: the caller decides
            out.append(None)
            continue
        b.setflags(write=False)
        out.append(b)
    return tuple(out)








@dataclass(frozen=True, slots=True)
class PrimitiveResult:
    """Outcome of :func:`meets` for one primitive on one hand."""

    name: str
    motion: str
    met: bool
    contained: str  #: ``finite``, ``first-order`` or ``no`` (from ``check``)
    uncontrollable_overlap: int  #: ``dim(𝔭 ∩ 𝔲)`` at the generic configuration


def meets(
    hand: HandSpec, spec: PrimitiveSpec, fig: numeric.NumericFigures | None = None, seed: int = 0
) -> PrimitiveResult:
    """Does ``hand`` meet primitive ``spec``?  (definition in the module docstring)."""
    from handsearch.engine.check import contained_in_motion

    p = product(spec, hand)
    fig = numeric.figures(hand, seed=seed) if fig is None else fig
    L = hand.length_scale()
    unc = fig.generic.uncontrollable_twists if fig.reference_singular else fig.reference.uncontrollable_twists
    ov = linalg.overlap_dim(algebra(p), unc, L)
    contained = contained_in_motion(hand, p, seed=seed)
    return PrimitiveResult(spec.name, str(p), contained == "finite" and ov == 0, contained, ov)




