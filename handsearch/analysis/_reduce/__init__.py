"""The stages of :mod:`handsearch.analysis.reduce`, one a module.

:mod:`.factors` (the subgroups of a finger's pairs, and what the rules ask of a list of
factors), :mod:`.graph` (the graph of kinematic constraints and its edge labels),
:mod:`.serial` (a finger chain's product simplified) and :mod:`.parallel` (two motion sets
intersected, with the numeric checks on sub-hands).  :func:`handsearch.analysis.reduce.
reduce_hand` runs them; import them through :mod:`handsearch.analysis.reduce`.
"""
