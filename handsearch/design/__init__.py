"""Layer 6, design spaces and their search: the primitive library, space files, the layout
generator, the batched screen, scoring and the enumeration pipeline.  May import the
layers below (core … report).
"""
