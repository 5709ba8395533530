"""Layer 6, design spaces and their search.  May import the layers below (core … report).

The data flows one way, stage by stage, one subpackage each:

1. :mod:`~handsearch.design.space` -- a design-space file: its schema, loader and the
   target manipulation primitives;
2. :mod:`~handsearch.design.layouts` -- the space's layouts: the catalog of finger designs
   (one finger geometry rule, :mod:`~handsearch.design.layouts.geometry`), palm symmetries,
   the streamed candidates;
3. :mod:`~handsearch.design.screen` -- the batched screen (arrays, ranks, walk, budget
   actuation, first-order primitives) and the batched finite test;
4. :mod:`~handsearch.design.ranking` -- the table's rows, feasibility and order;
5. :mod:`~handsearch.design.judge` -- the numeric judge and the full analysis of a row,
   and their cache;
6. :mod:`~handsearch.design.export` -- what both runs write for the top;
7. :mod:`~handsearch.design.exhaustive` (``enumerate``) | :mod:`~handsearch.design.search`
   (the optuna search).

:mod:`~handsearch.design.workers` is the one process pool both runs use;
:mod:`~handsearch.design.progress` their progress bar (its ETA leaves out the first batch's compilation);
:mod:`~handsearch.design.defaults` holds the constants the command line needs before any
heavy import.
"""
