"""Layer 0, the foundations: named tolerances, exact-or-float geometry, screws (scalar and
batched), linear algebra of twists (ranks, kernels, row bases, span tests) and atomic file
writes.  Imports nothing of handsearch but :mod:`handsearch.errors`.
"""
