"""The pieces of :mod:`handsearch.engine.ranges`, one stage a module.

:mod:`.types` (the values returned), :mod:`.chain` (the closed chain re-anchored at the
current pose, one step's closure equations), :mod:`.path` (following one motion to its end)
and :mod:`.workspace` (the flood fill of a multi-dimensional primitive), each using the ones
before it.  Import them through :mod:`handsearch.engine.ranges`.
"""
