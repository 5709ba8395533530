"""Search parameters of a design space, and the layout a trial's parameters give.

``handsearch search`` draws a layout as a chain of *conditional* optuna parameters, so that
an invalid combination cannot be drawn at all (a uniform draw of the option words of
``two_finger`` is invalid about half of the time):

* ``n`` -- the finger count, when the space allows several;
* ``bases|n=N`` -- which bases the fingers take (a ``,``-joined combination), when there
  is a choice;
* per finger ``i`` in base order (parameter names start ``f<i>.``): ``chain``; the axis word
  of each axis slot ``<chain>.a<s>`` (never ``parallel`` on a first slot; the second axis of a
  ``U`` is named after the first one's direction and the base, ``<chain>.a<s>|<dir>@b<b>``,
  and offers only the words not parallel to it; any other name whose choices the finger's
  base restricts ends ``@b<b>`` too); ``length``, ``contact``, ``height``, ``radius`` when the
  space gives a choice or a range; and, with ``tilt``, the tilt ``<chain>.t<s>`` of every axis
  slot that is not ``parallel``;
* ``palm.radius`` and ``palm.offset`` for a base pattern with ranges.

Continuous values are rounded to :data:`RESOLUTION` (file units, degrees) before the layout is
built, so a layout key names its geometry exactly.  A space without search-only parameters
(see :func:`handsearch.design.space.search_only_keys`) maps every draw onto the catalog of
:mod:`handsearch.design.layouts`: its key is the canonical key of ``enumerate`` (palm
symmetries and equal designs merged).  Other layouts are keyed by every drawn value
(fingers by base; no palm symmetry dedupe): ``palm(radius=…,offset=…)|`` first, a tilt after
its axis word (``t+1.27``), ``/h…`` and ``/c…`` for a drawn contact height and radius.

Geometry (the same rules as ``generate``): joint ``j`` of ``k`` at ``b + length·j/(k−1)·ẑ``,
middle joints of chains of three or more out by ``length/4`` along ``r̂``; the contact at
``radius·r̂ + height·ẑ``.  A tilt of ``θ`` degrees turns an axis ``a`` about ``a × ẑ`` (lifting
it out of the palm plane; an axis along ``ẑ`` turns about the tangential ``ẑ × r̂``), and a
``parallel`` slot copies the previous axis, tilt included.

Examples
--------
>>> import optuna
>>> from handsearch.design.space import load_space
>>> plan = search_plan(load_space("search_spaces/quickstart.yaml"))
>>> study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=1))
>>> lay = suggest_layout(study.ask(), plan)
>>> lay.key
'0:UR(n,t,t)/40/point|1:UR(t,n,n)/40/point'
>>> lay.choices is not None  # a discrete space: the catalog's choice numbers
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from itertools import combinations

import numpy as np

from handsearch.design import layouts
from handsearch.design.layouts import Catalog, Design, geometry
from handsearch.design.space import (
    AxisOption,
    FingerOptions,
    Range,
    Space,
    base_points,
    search_only_keys,
)
from handsearch.model.spec import ContactType, Vec

__all__ = ["RESOLUTION", "Layout", "Plan", "layout_catalog", "search_plan", "suggest_layout"]

RESOLUTION = 0.01  #: continuous values are rounded to this (file units, degrees)
_SLOTS = {"U": 2, "S": 0}


@dataclass(frozen=True, slots=True)
class Layout:
    """One drawn layout: its key, its finger designs (base order) and catalog choices."""

    key: str
    designs: tuple[Design, ...]
    choices: tuple[int, ...] | None = None  #: canonical choice numbers (discrete spaces)


@dataclass(frozen=True, slots=True, eq=False)
class Plan:
    """What :func:`suggest_layout` needs of a space, computed once."""

    space: Space
    catalog: Catalog | None  #: the generate catalog of a discrete space, else None
    lookup: dict = field(repr=False)  #: (base, geometry signature) -> choice number
    combos: dict = field(repr=False)  #: finger count -> base combinations


# ------------------------------------------------------------------------- geometry
def _unit(v) -> np.ndarray:
    a = np.array([float(c) for c in v])
    return a / np.linalg.norm(a)


def _dir_class(v) -> tuple:
    a = _unit(v)
    i = int(np.flatnonzero(np.abs(a) > 1e-9)[0])
    if a[i] < 0:
        a = -a
    return tuple(round(float(c), 9) + 0.0 for c in a)


def _signature(d: Design) -> tuple:
    rd = lambda x: round(float(x), 9) + 0.0
    joints = tuple((t, tuple(_dir_class(a) for a in ax), tuple(rd(c) for c in p))
                   for t, ax, p in zip(d.topology, d.axes, d.points))
    cn = _dir_class(d.contact_normal) if d.contact_normal is not None else None
    return (joints, d.contact_type.value, tuple(rd(c) for c in d.contact_point), cn)


def _design(base_idx: int, base: Vec, fo: FingerOptions, top: str, words: list[AxisOption],
            tilts: list[float], length, ct: ContactType, radius, height, O: Vec) -> Design:
    r = geometry.radial(base)
    axes: list[tuple] = []
    labels: list[str] = []
    prev = None
    it = iter(zip(words, tilts))
    for t in top:
        ax = []
        for _ in range(_SLOTS.get(t, 1)):
            w, tilt = next(it)
            v = prev if w.kind == "parallel" else geometry.tilted(geometry.resolve(w, base, None), tilt, r)
            ax.append(v)
            labels.append(w.label + (f"{tilt:+g}" if tilt and w.kind != "parallel" else ""))
            prev = v
        axes.append(tuple(ax))
    points = geometry.joint_points(base, len(top), length, r)  # the catalog's rule
    cp, normal = geometry.contact(ct, radius, height, r, O)
    lab = f"{top}({','.join(labels)})/{_fmt(length)}/{ct.value}"
    if fo.range("contact.height") is not None:  # a key names every drawn value
        lab += f"/h{_fmt(height)}"
    if fo.range("contact.radius") is not None:
        lab += f"/c{_fmt(radius)}"
    return Design(base_idx, lab, top, tuple(axes), points, ct, cp, normal, fo.pitch)


def _fmt(v) -> str:
    return str(v) if isinstance(v, Fraction) else f"{v:g}"


# ---------------------------------------------------------------------------- plan
def search_plan(space: Space) -> Plan:
    """Precompute the catalog lookup (discrete spaces) and the base combinations."""
    cat = None
    lookup: dict = {}
    if not search_only_keys(space):
        cat = layouts.catalog(space)
        for i, d in enumerate(cat.designs):
            lookup.setdefault((d.base, _signature(d)), i)
    nb = len(space.bases)
    combos = {n: [tuple(range(nb))] if space.fixed_slots else list(combinations(range(nb), n))
              for n in space.finger_counts}
    return Plan(space, cat, lookup, combos)


def _classes(fo: FingerOptions, base: Vec) -> dict[str, str]:
    """Axis word label -> label of its direction class at a base (first word of the class)."""
    seen: dict[tuple, str] = {}
    out: dict[str, str] = {}
    words = dict.fromkeys(list(fo.axes) + [w for sl in (fo.slot_axes or ()) for w in sl])
    for w in words:
        if w.kind == "parallel":
            continue
        c = _dir_class(geometry.resolve(w, base, None))
        out[w.label] = seen.setdefault(c, w.label)
    return out


def _suggest_num(trial, name: str, values: tuple, rng: Range | None):
    if rng is not None and not rng.discrete:
        lo, hi = float(rng.low), float(rng.high)
        v = trial.suggest_float(name, lo, hi)
        return min(hi, max(lo, round(round(v / RESOLUTION) * RESOLUTION, 10)))
    if rng is not None and all(Fraction(x).denominator == 1 for x in (rng.low, rng.step)):
        v = trial.suggest_int(name, int(rng.low), int(rng.high), step=int(rng.step))
        return Fraction(v)
    if rng is not None:
        i = trial.suggest_int(name + "#", 0, len(values) - 1)
        return values[i]
    if len(values) == 1:
        return values[0]
    labels = [str(x) for x in values]
    return values[labels.index(trial.suggest_categorical(name, labels))]


def _finger(trial, plan: Plan, i: int, b: int, base: Vec, fo: FingerOptions) -> Design:
    """Finger ``i`` (in base order) at base ``b``; parameter names start ``f<i>.`` and carry
    ``@b<b>`` where the base restricts the choices (so one name keeps one distribution)."""
    sp = plan.space
    p = f"f{i}."
    at = f"@b{b}"
    classes = _classes(fo, base)
    tops = [t for t in fo.topologies if _chain_ok(fo, t, classes)]
    name = p + "chain" + ("" if len(tops) == len(fo.topologies) else at)
    top = tops[0] if len(tops) == 1 else trial.suggest_categorical(name, tops)
    slots = fo.slot_options(top)
    tilt_range = fo.range("tilt")
    words: list[AxisOption] = []
    tilts: list[float] = []
    prev_class = None
    s = 0
    for t in top:
        for u in range(_SLOTS.get(t, 1)):
            opts = _slot_choices(slots, s, t, u, prev_class, classes)
            name = f"{p}{top}.a{s}"
            if t == "U" and u == 1:
                name += f"|{prev_class}{at}"
            elif t == "U" and len(opts) != len(_slot_choices(slots, s, "", u, prev_class, classes)):
                name += at
            labels = [w.label for w in opts]
            w = opts[labels.index(labels[0] if len(labels) == 1 else trial.suggest_categorical(name, labels))]
            words.append(w)
            theta = 0.0
            if tilt_range is not None and w.kind != "parallel":
                theta = float(_suggest_num(trial, f"{p}{top}.t{s}", (), tilt_range))
            tilts.append(theta)
            prev_class = prev_class if w.kind == "parallel" else classes[w.label]
            s += 1
    length = _suggest_num(trial, p + "length", fo.lengths, fo.range("length"))
    cts = [c.value for c in fo.contact_types]
    ct = ContactType(cts[0] if len(cts) == 1 else trial.suggest_categorical(p + "contact", cts))
    height = _suggest_num(trial, p + "height", (fo.contact_height,), fo.range("contact.height"))
    radius = _suggest_num(trial, p + "radius", (fo.contact_radius,), fo.range("contact.radius"))
    return _design(b, base, fo, top, words, tilts, length, ct, radius, height, sp.reference)


def _u_partner(w: AxisOption, prev_class, nxt: list[AxisOption], classes: dict) -> bool:
    """A U's first axis ``w`` leaves a second axis that is not parallel to it."""
    c = prev_class if w.kind == "parallel" else classes.get(w.label)
    if c is None:  # parallel on a first slot: excluded elsewhere
        return False
    return any(classes[x.label] != c for x in nxt)


def _slot_choices(slots, s: int, t: str, u: int, prev_class, classes: dict) -> list[AxisOption]:
    """The words slot ``s`` may take (``u``: index inside a ``U``) after ``prev_class``."""
    opts = [w for w in slots[s] if not (w.kind == "parallel" and prev_class is None)]
    if t == "U" and u == 0:
        nxt = [w for w in slots[s + 1] if w.kind != "parallel"]
        opts = [w for w in opts if _u_partner(w, prev_class, nxt, classes)]
    if t == "U" and u == 1:
        opts = [w for w in opts if w.kind != "parallel" and classes[w.label] != prev_class]
    return opts


def _chain_ok(fo: FingerOptions, top: str, classes: dict) -> bool:
    """Some choice of axis words gives a valid chain (depth-first, first hit wins)."""
    slots = fo.slot_options(top)
    plan = [(t, u) for t in top for u in range(_SLOTS.get(t, 1))]

    def dfs(s: int, prev_class) -> bool:
        if s == len(plan):
            return True
        t, u = plan[s]
        return any(dfs(s + 1, prev_class if w.kind == "parallel" else classes[w.label])
                   for w in _slot_choices(slots, s, t, u, prev_class, classes))

    return dfs(0, None)


def _palm(trial, sp: Space) -> tuple[tuple[Vec, ...], str]:
    """Base points (and the key prefix naming the drawn palm values)."""
    pr = dict(sp.palm_ranges)
    if not pr:
        return sp.bases, ""
    vals = {k: _suggest_num(trial, f"palm.{k}", (), pr[k]) for k in ("radius", "offset") if k in pr}
    b0 = sp.bases[0]
    radius = vals.get("radius", math.hypot(float(b0[0]), float(b0[1])))
    prefix = "palm(" + ",".join(f"{k}={_fmt(v)}" for k, v in vals.items()) + ")|"
    return base_points(sp.base_angles, radius, sp.base_height, vals.get("offset", 0)), prefix


def suggest_layout(trial, plan: Plan) -> Layout:
    """Draw one layout with ``trial.suggest_*`` (see the module docstring for the names)."""
    sp = plan.space
    counts = sp.finger_counts
    if len(counts) == 1:
        n = counts[0]
    elif counts == tuple(range(counts[0], counts[-1] + 1)):
        n = trial.suggest_int("n", counts[0], counts[-1])
    else:
        n = int(trial.suggest_categorical("n", list(counts)))
    combos = plan.combos[n]
    if len(combos) == 1:
        combo = combos[0]
    else:
        labels = [",".join(map(str, c)) for c in combos]
        combo = combos[labels.index(trial.suggest_categorical(f"bases|n={n}", labels))]
    bases, prefix = _palm(trial, sp)
    designs = tuple(_finger(trial, plan, i, b, bases[b], sp.options_at(b)) for i, b in enumerate(combo))
    if plan.catalog is None:
        return Layout(prefix + "|".join(f"{d.base}:{d.label}" for d in designs), designs)
    try:
        row = [plan.lookup[(d.base, _signature(d))] for d in designs]
    except KeyError as exc:  # pragma: no cover - a geometry rule differs from generate's
        raise RuntimeError(f"a drawn finger design is not in the catalog: {exc}") from None
    cat = plan.catalog
    canon = layouts.canonical_form(cat, np.array([sorted(row)], dtype=np.int64))[0]
    choices = tuple(int(c) for c in canon)
    return Layout(layouts.layout_key(cat, choices), tuple(cat.designs[c] for c in choices), choices)


def layout_catalog(space: Space, designs: tuple[Design, ...]) -> Catalog:
    """A catalog holding just ``designs`` (choices ``0 … m−1``), for the screen and the judge."""
    return Catalog(space, tuple(designs), np.array([0, len(designs)], dtype=np.int64), (), (), (), 0)
