"""The pieces of :mod:`handsearch.algebra.rules`, one rule family a module.

:mod:`.parts` holds the exact engine's vocabulary (a subgroup's rotation and translation
parts, the axial subgroups built from them); :mod:`.inclusion`, :mod:`.intersection` and
:mod:`.products` (joins and products) are the rule families built on it, in that order;
:mod:`.identify` is the numeric side (the Lie closure of float twists, and the subgroup a
span is).  Import them through :mod:`handsearch.algebra.rules`.
"""
