"""Constants the command line needs before any heavy import (optuna, pandas): the search's
sampler names and batch size.  Defined here once; the modules that use them import them."""

from __future__ import annotations

__all__ = ["BATCH", "SAMPLERS"]

SAMPLERS = ("tpe", "nsga2", "random", "gp")  #: the search's samplers (handsearch.design.search._optuna.samplers)
BATCH = 16  #: trials asked per batch (never depends on --jobs)
