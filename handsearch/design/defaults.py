"""Constants the command line needs before any heavy import (optuna, pandas, numba): the
search's sampler names and batch size, ``enumerate``'s chunk size and the per-layout time limit.
Defined here once; the modules that use them import them."""

from __future__ import annotations

__all__ = ["BATCH", "CHUNK", "LAYOUT_TIMEOUT", "SAMPLERS"]

SAMPLERS = ("tpe", "nsga2", "random", "gp")  #: the search's samplers (handsearch.design.search._optuna.samplers)
BATCH = 16  #: trials asked per batch (never depends on --jobs)
LAYOUT_TIMEOUT = 600.0  #: default time limit (s) of one layout's judge or full analysis

#: default chunk size (candidate layouts per screened batch of an exhaustive space: about a
#: third are distinct layouts; a screen call costs some 20 ms whatever its size, so larger
#: batches screen faster, and a space still splits into enough tasks for every worker)
CHUNK = 8192
