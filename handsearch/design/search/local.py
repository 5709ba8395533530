"""Local refinement: the layouts one change away from the best ones found so far.

A guided sampler (TPE) finds the region of the best layouts quickly, but within it the
figures that rank them (dexterity, on a plateau of layouts meeting as many primitives with
as few motors) differ by little, and a density model spreads its draws over the whole
region.  So the search spends part of each batch (:data:`LOCAL_SHARE`) on the
*neighbours* of its incumbents, the best judged rows: every layout whose parameters differ
from an incumbent's in **one** parameter (an axis word, a chain, a length, the bases; a
numeric range moved by an eighth, then a thirty-second of its width: a coarse and a fine
step for the continuous geometry), the parameters that the change makes
meaningless completed from the incumbent's own slot by slot (:class:`_Completer`).  An
incumbent whose neighbours have all been evaluated is a local optimum; the next one is
taken.  The moves are computed from the completed trials only, in a fixed order, so they
keep a seeded search reproducible.

Examples
--------
>>> from handsearch.design.search.params import search_plan, suggest_layout
>>> from handsearch.design.space import load_space
>>> import optuna
>>> plan = search_plan(load_space("search_spaces/quickstart.yaml"))
>>> params = complete(plan, {"f0.chain": "RR", "f1.chain": "UR"})
>>> suggest_layout(optuna.trial.FixedTrial(params), plan).key
'0:RR(t,t)/40/point|1:UR(t,n,t)/40/point'
>>> moves = neighbours(plan, params)
>>> len(moves) > 5, all(len([k for k in m if m.get(k) != params.get(k)]) >= 1 for m in moves)
(True, True)
"""

from __future__ import annotations

import re

from handsearch.design.search.params import Plan, suggest_layout

__all__ = ["LOCAL_SHARE", "LOCAL_START", "NUMERIC_STEPS", "complete", "neighbours"]

LOCAL_SHARE = 0.5  #: share of a batch's fresh slots given to neighbours of the incumbents
LOCAL_START = 4  #: batches of the sampler alone before the first local moves
NUMERIC_STEPS = (1 / 8, 1 / 32)  #: a numeric range parameter moves by these shares of its width


def _slot(name: str) -> tuple[str, str] | None:
    """``('f1', 'a2')`` for an axis-slot parameter ``f1.<chain>.a2…`` (tilts: ``'t2'``)."""
    m = re.match(r"^(f\d+)\.[A-Z]+\.([at]\d+)", name)
    return (m.group(1), m.group(2)) if m else None


class _Completer:
    """A trial that answers from ``params``, else from a hint (the incumbent's value of the
    same finger slot), else with the first choice (or the low end of a range)."""

    def __init__(self, params: dict, hints: dict) -> None:
        self.params = dict(params)
        self.hints = hints
        self.drawn: dict = {}
        self.distributions: dict = {}

    def _answer(self, name, ok, default):
        for v in (self.params.get(name), self.hints.get(_slot(name)) if _slot(name) else None):
            if v is not None and ok(v):
                self.drawn[name] = v
                return v
        self.drawn[name] = default
        return default

    def suggest_categorical(self, name, choices):
        choices = list(choices)
        self.distributions[name] = ("cat", tuple(choices))
        return self._answer(name, lambda v: v in choices, choices[0])

    def suggest_int(self, name, low, high, step=1, log=False):
        self.distributions[name] = ("int", (low, high, step))
        return self._answer(name, lambda v: isinstance(v, int) and low <= v <= high and (v - low) % step == 0, low)

    def suggest_float(self, name, low, high, step=None, log=False):
        self.distributions[name] = ("float", (low, high))
        return self._answer(name, lambda v: isinstance(v, (int, float)) and low <= v <= high, low)


def _hints(params: dict) -> dict:
    return {_slot(k): v for k, v in params.items() if _slot(k)}


def complete(plan: Plan, params: dict, hints: dict | None = None) -> dict:
    """The parameters of a valid layout: ``params`` where they apply, the rest from ``hints``
    (``{(finger, slot): value}``) or the first valid choice."""
    c = _Completer(params, hints or {})
    suggest_layout(c, plan)
    return c.drawn


def _alternatives(kind: str, spec, value) -> list:
    if kind == "cat":
        return [v for v in spec if v != value]
    if kind == "int":
        low, high, step = spec
        return [v for v in (value - step, value + step) if low <= v <= high]
    low, high = spec
    steps = [(high - low) * f for f in NUMERIC_STEPS]
    return [v for d in steps for v in (round(value - d, 10), round(value + d, 10)) if low <= v <= high]


def neighbours(plan: Plan, params: dict) -> list[dict]:
    """Complete parameter sets one change away from ``params`` (a complete set), in the order
    of the parameters as drawn and of their choices; no two alike, ``params`` not among them."""
    c = _Completer(params, {})
    suggest_layout(c, plan)
    base = c.drawn
    hints = _hints(base)
    out, seen = [], {tuple(sorted(base.items()))}
    for name, (kind, spec) in c.distributions.items():
        for v in _alternatives(kind, spec, base[name]):
            moved = complete(plan, {**base, name: v}, hints)
            sig = tuple(sorted(moved.items()))
            if sig not in seen:
                seen.add(sig)
                out.append(moved)
    return out
