"""The numba kernels of :mod:`handsearch.core.kernels` (imported only by it, on first use).

Each performs the numpy path's operations in its order: the small products as
:func:`handsearch.core.batched.mm` and :func:`~handsearch.core.batched.mv` write them
(every sum in index order, one rounding per multiplication and per addition, no fused
multiply-add), so the floats are the same on every CPU; :mod:`handsearch.core.kernels`
checks that before it uses them.  Without ``fastmath`` LLVM neither reorders nor fuses
floating-point operations.  Compiled once and cached beside each module (``__pycache__``).

One module per kernel family, in the order they build on each other: :mod:`.jit` (the
decorators and their options), :mod:`.fk` (forward kinematics and the residual's
logarithm), :mod:`.coupling` (coupling matrices, point-set diameters), :mod:`.qr` (ranks),
:mod:`.newton` (the closure's Newton step), :mod:`.basis` (row bases, kernel projections),
:mod:`.project` (the fused Newton projection) and :mod:`.budget` (the budget's greedy bases).

numba's cache is invalidated by a change of the cached function's own file only, not of
the files it calls into (a known limitation of numba): after editing a helper here, delete
this package's ``__pycache__`` so that its callers in the other modules compile again.
"""
