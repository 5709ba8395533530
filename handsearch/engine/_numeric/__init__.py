"""The pieces of :mod:`handsearch.engine.numeric`, one stage a module.

:mod:`.model` (the scaled screw model of a hand, configurations, forward kinematics),
:mod:`.closure` (the closure equations and the Newton projection onto 𝒞),
:mod:`.figures` (dimensions at configurations, generic samples, the figures) and
:mod:`.membership` (finite membership by inverse kinematics), each using the ones before
it.  Import them through :mod:`handsearch.engine.numeric`.
"""
