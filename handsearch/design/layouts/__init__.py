"""The layouts of a design space: its catalog of finger designs, palm symmetries, and the
streamed candidates (stage 2 of design/: space → **layouts** → screen → ranking → judge →
export → exhaustive | search).

* :mod:`~handsearch.design.layouts.geometry` -- the finger geometry rule (axis words,
  joint points, contact), shared with the search's drawn designs;
* ``_catalog`` -- the designs at every base; ``_keys`` -- rounded geometry keys;
  ``_symmetry`` -- palm maps and orbit representatives; ``_stream`` -- chunks, counts,
  samples; :mod:`~handsearch.design.layouts.hands` -- keys, names, the built hand.

Vocabulary
----------
*finger design*
    One finger at one base: chain, resolved joint axes and points, finger length,
    contact.  Option combinations that resolve to the same geometry (``parallel`` after
    ``y`` versus ``y`` twice, say) are one design; the first combination names it.
*choice*
    A (base, design) pair.  Choices are numbered base-major, so sorting a layout's
    choice numbers sorts its fingers by base.
*layout*
    A set of choices on distinct bases, one per finger, stored as the sorted tuple of
    choice numbers.  Storing it sorted is the **finger-permutation** dedupe: fingers
    are not labelled, so ``(f1 at b0, f2 at b1)`` and its relabelling are one hand.

Palm symmetries
---------------
The group used is the set of isometries of the palm that fix the palm normal ``z``
through the palm centre -- rotations about ``z`` and mirror reflections in vertical
planes through it -- that (1) map the set of base points onto itself, (2) fix the object
reference point ``O`` and (3) map every target primitive to itself.  Only such maps
keep every score column (DOF figures, primitives met, dexterity) unchanged, so two
layouts are merged exactly when one is the image of the other under the group and both
are in the space.  A layout is emitted iff it is the lexicographically smallest member
of its orbit inside the space: this needs no memory, so enumeration streams.

Counts
------
``raw``
    ordered option combinations: fingers labelled, every option word counted, invalid
    combinations (``parallel`` on a first joint, a ``U`` with parallel axes) included;
``candidates``
    layouts after dropping invalid combinations, merging equal designs and finger
    permutations;
``unique``
    candidates after the palm symmetries (what is screened).

Examples
--------
>>> from handsearch.design.space import loads
>>> sp = loads('''
... name: tiny
... fingers: 2
... palm: {bases: {pattern: opposed, radius: 30}}
... finger: {topologies: [RR], axes: [y, z], length: 40, contact: {radius: 15, height: 60}}
... ''')
>>> cat = catalog(sp)
>>> c = counts(cat)
>>> (c.raw, c.candidates, c.unique)
(32, 16, 10)
>>> [layout_key(cat, row) for row in iter_layouts(cat)][:2]
['0:RR(y,y)/40/point|1:RR(y,y)/40/point', '0:RR(y,y)/40/point|1:RR(y,z)/40/point']
"""

from __future__ import annotations

from handsearch.design.layouts._catalog import catalog
from handsearch.design.layouts._stream import (
    Chunks,
    chunk_layouts,
    chunks,
    counts,
    iter_layouts,
    sample_layouts,
)
from handsearch.design.layouts._symmetry import canonical_form, canonical_mask
from handsearch.design.layouts._types import JOINT_LETTERS, Catalog, Chunk, Counts, Design, Symmetry
from handsearch.design.layouts.hands import build_hand, default_actuated, joint_names, layout_key

__all__ = [
    "JOINT_LETTERS",
    "Catalog",
    "Chunk",
    "Chunks",
    "Counts",
    "Design",
    "Symmetry",
    "build_hand",
    "canonical_form",
    "canonical_mask",
    "catalog",
    "chunk_layouts",
    "chunks",
    "counts",
    "default_actuated",
    "iter_layouts",
    "joint_names",
    "layout_key",
    "sample_layouts",
]
