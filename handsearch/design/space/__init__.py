"""Design spaces (stage 1 of design/: **space** → layouts → screen → ranking → judge → export
→ exhaustive | search): the schema of a space of hand layouts, its loader, and the target
manipulation primitives.

* ``_schema`` -- the values (:class:`Space` and its options); ``_parse`` -- the file reader;
* :mod:`~handsearch.design.space.library` -- the primitive library;
  :mod:`~handsearch.design.space.primitives` -- a primitive as a product of subgroups, and
  whether a hand meets it.

A design space says how many fingers a hand has, where their bases may sit on the palm,
which chains (joint-letter strings such as ``RR`` or ``UR``) and joint axes each finger
may use, the finger length and contact, the actuation policy, the target manipulation
primitives, the constraints and the ranking order.  The schema is documented in
``search_spaces/README.md``; every rule broken raises a one-line
:class:`~handsearch.errors.SpecError` naming the file, the key path and the rule.

Geometry of a generated finger (palm frame, palm normal ``z``, palm centre at the origin):

* joint ``j`` of ``k`` sits on the vertical through the finger's base ``b``, at height
  ``length · j / (k − 1)`` (a single joint sits at the base);
* the contact sits at ``radius · r̂ + height · ẑ`` where ``r̂`` is the base's horizontal
  direction from the palm centre (``x`` for a base at the centre);
* axis words: ``x``, ``y``, ``z``, ``-x`` …, a 3-vector, ``normal`` (the palm normal),
  ``radial`` (``r̂``), ``tangential`` (``ẑ × r̂``) and ``parallel`` (parallel to the
  previous joint's last axis; not allowed on a finger's first joint).

Examples
--------
>>> text = '''
... name: tiny
... fingers: 2
... palm: {bases: {pattern: opposed, radius: 30}}
... finger:
...   topologies: [RR]
...   axes: [tangential, parallel]
...   length: 40
...   contact: {radius: 15, height: 60}
... '''
>>> sp = loads(text, "tiny.yaml")
>>> sp.finger_counts, [tuple(float(c) for c in b) for b in sp.bases]
((2,), [(30.0, 0.0, 0.0), (-30.0, 0.0, 0.0)])
>>> [a.label for a in sp.finger_options[0].axes]
['t', 'p']
>>> loads("name: bad\\nfingers: 0\\nfinger: {topologies: [R]}", "bad.yaml")
Traceback (most recent call last):
...
handsearch.errors.SpecError: bad.yaml: fingers: must be a positive integer, a list of them or {min, max}, got 0
"""

from __future__ import annotations

from handsearch.design.space._parse import (
    base_points,
    load_space,
    loads,
    search_only_keys,
    space_from_mapping,
)
from handsearch.design.space._schema import (
    MAX_BASES,
    MAX_FINGERS,
    MAX_GRID,
    MAX_JOINTS,
    RELATIONAL_AXES,
    SCORE_COLUMNS,
    Actuation,
    AxisOption,
    Bound,
    Constraints,
    FingerOptions,
    Range,
    RankKey,
    Space,
)
from handsearch.design.space.library import LIBRARY, Primitive, PrimitiveSpec, probe_hand

__all__ = [
    "LIBRARY",
    "MAX_BASES",
    "MAX_FINGERS",
    "MAX_GRID",
    "MAX_JOINTS",
    "RELATIONAL_AXES",
    "SCORE_COLUMNS",
    "Actuation",
    "AxisOption",
    "Bound",
    "Constraints",
    "FingerOptions",
    "Primitive",
    "PrimitiveSpec",
    "Range",
    "RankKey",
    "Space",
    "base_points",
    "load_space",
    "loads",
    "probe_hand",
    "search_only_keys",
    "space_from_mapping",
]
