"""Layer 1, the hand model: the immutable :class:`~handsearch.model.spec.HandSpec`, the
exact-number file reader and the hand-file schema (reading and writing).  May import
:mod:`handsearch.core`.
"""
