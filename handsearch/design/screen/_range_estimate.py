"""The screen's estimate of the ranges a space asks for (``range_<p>``, ``_minus``, ``_plus``).

Every one-parameter primitive the row meets at first order is followed in batch by
:func:`handsearch.core.range_march.march` (the limbs on the minimal-norm path, each joint
inside the space's limits, ends by bisection to 0.1° or 0.01 % of the length scale, a cap of
±180° or ± the length scale); a primitive the row does not meet has range 0.  It is an
*estimate*, as the screen's other figures: it does not check control along the path and
follows one path; the judge replaces it by the full-precision engine's range
(:mod:`handsearch.engine.ranges`) for every row it judges (``stage`` says which rows
those are).  Workspaces (``workspace_<p>``) are the judge's only: the screen leaves them
empty (NaN), so a row is not ranked by one before it is judged.

Columns are in degrees (rotations) and the space's length unit (translations), rounded as
the judge's (:data:`RANGE_DIGITS` significant digits).

Examples
--------
>>> from handsearch.design.layouts import catalog
>>> from handsearch.design.space import loads
>>> sp = loads("{name: s, fingers: 1, finger: {topologies: [P], axes: [z], limits: {P: [-5, 5]}}, "
...            "primitives: [lift, {twist: {min_range: 10}}]}")
>>> cat = catalog(sp)
>>> est = estimate(cat, np.zeros((1, 1), np.int64), ("lift",))

The slider's travel is ±5: each end is located from inside, to 0.01 % of the length scale.

>>> float(est["range_lift_minus"][0]), float(est["range_lift_plus"][0]), float(est["range_lift"][0])
(-4.99717, 4.99717, 9.99434)
"""

from __future__ import annotations

import math
import weakref

import numpy as np

from handsearch.core.range_march import march
from handsearch.core.tolerances import ZERO_ROTATION
from handsearch.design.layouts import Catalog
from handsearch.design.screen._arrays import choice_arrays, scaled_twists
from handsearch.model.spec import JointType

__all__ = ["RANGE_DIGITS", "choice_limits", "estimate", "round_range"]

RANGE_DIGITS = 6  #: significant digits of a range column (the judge's)
ROTATION_TOL = math.radians(0.1)  #: where a rotation's end is located (radians)
TRANSLATION_TOL = 1e-4  #: where a translation's end is located (share of the length scale)

_LIMITS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def choice_limits(cat: Catalog) -> tuple[np.ndarray, np.ndarray]:
    """Per choice of a catalog, each coordinate's limits ``(nc, KC)`` as travel from the
    reference in hand-file units (radians, lengths): the space's ``limits`` for the
    choice's topology; ``∓inf`` where none (contacts, padding, unlimited joints)."""
    got = _LIMITS.get(cat)
    if got is None:
        ca = choice_arrays(cat)
        lo = np.full((len(cat.designs), ca.kc), -np.inf)
        hi = np.full((len(cat.designs), ca.kc), np.inf)
        for c, d in enumerate(cat.designs):
            lim = cat.space.options_at(d.base).joint_limits(d.topology)
            if lim is None:
                continue
            at = 0
            for t, x in zip(d.topology, lim):
                dof = JointType(t).dof
                pairs = () if x is None else ((x,) if dof == 1 else tuple(x))
                for k, p in enumerate(pairs):
                    lo[c, at + k], hi[c, at + k] = float(p[0]), float(p[1])
                at += dof
        got = _LIMITS[cat] = (lo, hi)
    return got


def round_range(x: float) -> float:
    """A range figure as its columns hold it: :data:`RANGE_DIGITS` significant digits (stable
    text in the CSV); 0, infinities and NaN as they are.

    >>> round_range(12.3456789), round_range(-0.000123456789)
    (12.3457, -0.000123457)
    """
    if x == 0 or not math.isfinite(x):
        return x
    return float(np.format_float_positional(x, precision=RANGE_DIGITS, unique=False, fractional=False, trim="k"))


def _round(x: np.ndarray) -> np.ndarray:
    return np.array([round_range(v) + 0.0 for v in np.asarray(x, float).tolist()])  # + 0.0: no "-0" in a table


def estimate(cat: Catalog, L: np.ndarray, names: tuple[str, ...], met: np.ndarray | None = None,
             limits: tuple[np.ndarray, np.ndarray] | None = None, arrays: tuple | None = None) -> dict[str, np.ndarray]:
    """The range columns of layouts ``L`` ``(B, m)`` for the one-parameter primitives ``names``
    (of the space's primitives): ``{range_<p>, range_<p>_minus, range_<p>_plus: (B,)}``.

    ``met`` ``(B, n_primitives)``: the rows that meet each primitive at first order (the
    others are 0 without a march; default: march every row); ``limits``: per-choice limits
    (default :func:`choice_limits`, the space's); ``arrays``: the batch's
    :func:`~handsearch.design.screen._arrays.scaled_twists` when the caller has them (the screen).
    """
    L = np.asarray(L, dtype=np.int64)
    ca = choice_arrays(cat)
    B = len(L)
    index = {p.name: k for k, p in enumerate(cat.space.primitives)}
    out: dict[str, np.ndarray] = {}
    if not B:
        for n in names:
            out[f"range_{n}"] = out[f"range_{n}_minus"] = out[f"range_{n}_plus"] = np.zeros(0)
        return out
    tw, scale, valid = scaled_twists(cat, ca, L) if arrays is None else arrays
    tw = tw * valid[..., None]
    clo, chi = choice_limits(cat) if limits is None else limits
    lo, hi = clo[L], chi[L]
    rot = ca.rot[L]
    lo = np.where(rot, lo, lo / scale[:, None, None])  # slides' travel in lengths / L
    hi = np.where(rot, hi, hi / scale[:, None, None])
    for n in names:
        k = index[n]
        basis = ca.prim_basis[k]
        if basis is None or len(basis) != 1:
            raise ValueError(f"screen ranges: primitive {n!r} is not a one-parameter motion")
        b = basis[0]
        turns = bool(np.linalg.norm(b[:3]) > ZERO_ROTATION)
        xi = np.broadcast_to(b, (B, 6)).copy()
        if turns:
            xi[:, :3] /= np.linalg.norm(b[:3])
            xi[:, 3:] = b[3:] / np.linalg.norm(b[:3]) / scale[:, None]
        else:
            xi[:, 3:] /= np.linalg.norm(b[3:])
        rows = np.arange(B) if met is None else np.flatnonzero(np.asarray(met, bool)[:, k])
        minus, plus = np.zeros(B), np.zeros(B)
        if len(rows):
            cap, tol = (math.pi, ROTATION_TOL) if turns else (1.0, TRANSLATION_TOL)
            est = march(tw[rows], lo[rows], hi[rows], xi[rows], cap, tol)
            f = np.degrees if turns else (lambda t, s=scale[rows]: t * s)
            minus[rows], plus[rows] = f(est.minus), f(est.plus)
        minus, plus = _round(minus), _round(plus)
        out[f"range_{n}"] = _round(plus - minus)
        out[f"range_{n}_minus"] = minus
        out[f"range_{n}_plus"] = plus
    return out
