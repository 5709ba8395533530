"""A layout's ranges within its joint limits as table columns: the figures a space asks for
(:meth:`~handsearch.design.space.Space.range_needs`), from the full-precision engine
(:func:`handsearch.engine.ranges.primitive_ranges`: continuation, ends bisected, witnesses),
and the primitives a required range (``min_range``, ``min_workspace``) takes away.

Columns (``docs/outputs.md``): ``range_<p>`` (``t₊ − t₋``), ``range_<p>_minus`` (``t₋ <= 0``)
and ``range_<p>_plus`` (``t₊``) per one-parameter primitive, in degrees (rotations) or the
space's length unit; ``workspace_<p>`` per multi-dimensional primitive asked for (the
engine's measure, on its stated grid).  A space that asks for none has none of them: its
tables are those of a space without ranges.
"""

from __future__ import annotations

import math

from handsearch.design.screen._range_estimate import RANGE_DIGITS, round_range
from handsearch.design.space import Space
from handsearch.design.space.library import range_unit
from handsearch.model.spec import HandSpec

__all__ = ["RANGE_DIGITS", "apply_requirements", "range_scores"]


def _round(x: float) -> float:
    return round_range(float(x))


def range_scores(hand: HandSpec, space: Space, met: set[str] | None = None, seed: int = 0,
                 workspaces_only: bool = False) -> tuple[dict, dict]:
    """The range columns of ``hand`` that ``space`` asks for, and the engine's JSON of them
    (by primitive: ends, reasons, witnesses, as :func:`handsearch.engine.ranges.to_json`'s
    ``"ranges"``); ``({}, {})`` when the
    space asks for none.

    Only the primitives in ``met`` (those the hand meets, before any required range; ``None``:
    all) are followed: the object cannot move along a primitive it does not meet while keeping
    control of it, so that primitive's range and workspace are 0 without a computation (its
    ends say ``not met``).  ``workspaces_only``: the ``workspace_<p>`` columns alone.
    """
    one, multi = space.range_needs()
    if workspaces_only:  # a search trial: its one-parameter ranges are the screen's estimate
        one = ()
    if not one and not multi:
        return {}, {}
    from handsearch.engine.ranges import primitive_ranges, to_json

    names = [n for n in one + multi if met is None or n in met]
    got = primitive_ranges(hand, names=names, seed=seed, workspace=any(n in multi for n in names)) if names else {}
    cols: dict = {}
    for n in one:
        pr = got.get(n)
        r = pr.generators[0] if pr is not None and pr.generators else None
        lo, hi = (0.0, 0.0) if r is None else (float(r.minus), float(r.plus))
        cols[f"range_{n}"] = _round(hi - lo)
        cols[f"range_{n}_minus"] = _round(lo)
        cols[f"range_{n}_plus"] = _round(hi)
    for n in multi:
        pr = got.get(n)
        cols[f"workspace_{n}"] = _round(pr.workspace.value) if pr is not None and pr.workspace is not None else 0.0
    js = to_json(got)
    js = dict(js.get("ranges", js))
    for n in one + multi:  # the ones not followed, in the engine's JSON shape: 0, and why
        if n not in js:
            js[n] = _not_met(n, hand.units, n in multi)
    return cols, {n: js[n] for n in one + multi}


def _not_met(name: str, units: str, multi: bool) -> dict:
    """A primitive the layout does not meet, as :func:`range_scores` reports it: range 0, both
    ends ``not met`` (it was not followed), no witness."""
    end = {"reason": "not met", "joint": None, "bound": None}
    if multi:
        return {"generators": [], "workspace": {"value": 0.0, "unit": "", "grid": {}}, "met": False}
    return {"generator": "", "unit": range_unit(name, units), "minus": 0.0, "plus": 0.0,
            "ends": {"minus": end, "plus": dict(end)}, "witness": {}, "met": False}


def apply_requirements(row: dict, space: Space) -> dict:
    """``row`` with each primitive whose required range or workspace its range columns miss
    taken away (``p_<name>``, ``primitives``, ``primitives_met``, ``required_missing``), as a
    new dict; a row without the columns, or a space without requirements, is returned as is.

    >>> from handsearch.design.space import loads
    >>> sp = loads("{name: s, fingers: 1, finger: {topologies: [R], axes: [z]}, "
    ...            "primitives: [twist, {lift: {min_range: 10}}], constraints: {required_primitives: [lift]}}")
    >>> row = {"p_twist": True, "p_lift": True, "primitives": "twist;lift", "primitives_met": 2,
    ...        "required_missing": "", "range_lift": 4.0}
    >>> out = apply_requirements(row, sp)
    >>> out["p_lift"], out["primitives"], out["primitives_met"], out["required_missing"]
    (False, 'twist', 1, 'lift')
    """
    short = []
    for p in space.primitives:
        col, need = (f"range_{p.name}", p.min_range) if p.min_range is not None else \
            (f"workspace_{p.name}", p.min_workspace)
        if need is None or col not in row or row[col] is None or not math.isfinite(float(row[col])):
            continue
        if float(row[col]) < need:
            short.append(p.name)
    if not short:
        return row
    out = dict(row)
    names = [p.name for p in space.primitives]
    for n in short:
        if f"p_{n}" in out:
            out[f"p_{n}"] = False
    met = [n for n in names if out.get(f"p_{n}", n in str(row.get("primitives", "")).split(";"))]
    out["primitives"] = ";".join(met)
    out["primitives_met"] = len(met)
    out["required_missing"] = ";".join(r for r in space.constraints.required_primitives if r not in met)
    return out
