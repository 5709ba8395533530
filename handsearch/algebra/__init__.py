"""Layer 2, Hervé's subgroup algebra: subgroups and products, the rules of inclusion,
product and intersection, motion expressions (parsing) and descriptions of twist spaces in
subgroup notation.  May import :mod:`handsearch.core` and :mod:`handsearch.model`.
"""
