"""The workspace of a multi-dimensional primitive: the measure of its reachable set on a grid.

The primitive's own coordinates are its generators' parameters (:func:`pose`): translations
``p`` along its ``T(·)`` generators (the hand's length unit) and exponential coordinates
``ω`` of the rotation about O along its ``R(O, ·)`` generators (degrees), the object at
``T(p)·R_O(ω)``.  The grid has :func:`cells_per_axis` nodes a coordinate (odd, at most
:data:`MAX_CELLS` in all), the reference one of them, spread evenly on each side of it to
the end of that sense's one-parameter range (:func:`axis_nodes`): the measure is of the
reachable set inside the box of the one-parameter ranges.  A node is reached when the path
from a reached face neighbour to it (the screw motion between the two poses,
:func:`~.path.follow`) keeps the contacts and the joint limits, and control holds at the
node.  The flood fill starts at the reference node; the measure is the sum of the cells of the nodes reached, in
``mm^a*deg^b`` (lengths and angles kept apart).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from handsearch.core import screws
from handsearch.engine._ranges.chain import Chain, State, start
from handsearch.engine._ranges.path import baseline, control_stop, follow, look
from handsearch.engine._ranges.types import Workspace

__all__ = ["EDGE", "MAX_CELLS", "axis_nodes", "cells_per_axis", "pose", "workspace_of"]

MAX_CELLS = 1000  #: the grid has at most this many cells
EDGE = 0.99  #: the outermost nodes sit at this share of each sense's one-parameter range
_MAX_PER_AXIS = 13


def cells_per_axis(dim: int) -> int:
    """The largest odd count ``N <= 13`` with ``N**dim <= MAX_CELLS``.

    >>> [cells_per_axis(d) for d in (2, 3, 4, 5, 6)]
    [13, 9, 5, 3, 3]
    """
    n = _MAX_PER_AXIS
    while n > 1 and n**dim > MAX_CELLS:
        n -= 2
    return n


def pose(labels: list[str], gens: dict[str, np.ndarray], c: np.ndarray, L: float) -> np.ndarray:
    """The object displacement (scaled units) at primitive coordinates ``c`` (radians, palm lengths)."""
    p = np.zeros(3)
    w = np.zeros(3)
    O = None
    for lab, x in zip(labels, c):
        xi = gens[lab]
        if lab.startswith("T"):
            p += x * xi[3:]
        else:
            w += x * xi[:3]
            O = np.cross(xi[:3], xi[3:])  # the rotation axis passes through O: v = O × ω
    g = np.eye(4)
    if O is not None and np.linalg.norm(w) > 0:
        R = screws.exp6(np.concatenate([w, np.zeros(3)]))[:3, :3]
        g[:3, :3] = R
        g[:3, 3] = O - R @ O
    g[:3, 3] += p
    g[:3, 3] /= L
    return g


def _unit(labels: list[str], length: str) -> str:
    a = sum(lab.startswith("T") for lab in labels)
    b = len(labels) - a
    parts = [f"{length}^{a}" if a > 1 else length] * (a > 0) + [f"deg^{b}" if b > 1 else "deg"] * (b > 0)
    return "*".join(parts)


def axis_nodes(minus: float, plus: float, half: int) -> tuple[np.ndarray, np.ndarray]:
    """Grid nodes of one coordinate, ``half`` a side of 0, evenly to :data:`EDGE` of each
    sense's one-parameter range, and the width each stands for: half-way to its neighbours,
    the outermost ones to the range's end (so the widths add up to the range's extent; a
    sense of extent 0 has no nodes).

    >>> x, w = axis_nodes(-2.0, 4.0, 2)
    >>> np.round(x, 3).tolist(), np.round(w, 3).tolist(), float(w.sum())
    ([-1.98, -0.99, 0.0, 1.98, 3.96], [0.515, 0.99, 1.485, 1.98, 1.03], 6.0)
    """
    neg = np.array([EDGE * minus * i / half for i in range(half, 0, -1)]) if minus < 0 else np.zeros(0)
    pos = np.array([EDGE * plus * i / half for i in range(1, half + 1)]) if plus > 0 else np.zeros(0)
    x = np.concatenate([neg, [0.0], pos])
    ext = np.concatenate([[2 * minus - x[0]], x, [2 * plus - x[-1]]])  # the outermost cells end at the range's end
    return x, (ext[2:] - ext[:-2]) / 2


def workspace_of(chain: Chain, hand, gens: dict[str, np.ndarray], ranges, met: bool) -> Workspace:
    """The :class:`~handsearch.engine.ranges.Workspace` of a primitive with generators ``gens``
    (palm twists by label) and their one-parameter ``ranges``."""
    labels = list(gens)
    L = chain.model.scale
    unit = _unit(labels, hand.units)
    n = cells_per_axis(len(labels))
    half = n // 2
    rot = [not lab.startswith("T") for lab in labels]
    axes = [axis_nodes(r.minus, r.plus, half) for r in ranges]  # degrees or lengths
    grid = {"coordinates": labels, "units": ["deg" if r else hand.units for r in rot],
            "cells_per_axis": n, "bounds": [[round(r.minus, 9) + 0.0, round(r.plus, 9) + 0.0] for r in ranges],
            "rule": f"nodes evenly from 0 to {EDGE} of each sense's one-parameter range, {half} a side; "
                    "a node stands for half-way to its neighbours, the outermost to the range's end"}
    if not met:
        return Workspace(0.0, unit, {**grid, "reached": 0})
    zero = [int(np.flatnonzero(x == 0.0)[0]) for x, _ in axes]
    phys = [np.radians(x) if r else x for (x, _), r in zip(axes, rot)]  # radians, palm lengths
    base = baseline(chain, [start(chain)])

    def at(idx) -> np.ndarray:
        return pose(labels, gens, np.array([phys[k][i] for k, i in enumerate(idx)]), L)

    origin = tuple(zero)
    seen: dict[tuple, State] = {origin: start(chain)}
    todo = deque([origin])
    while todo:
        cell = todo.popleft()
        st = seen[cell]
        g = at(cell)
        for k in range(len(labels)):
            for d in (1, -1):
                nb = list(cell)
                nb[k] += d
                nb = tuple(nb)
                if not 0 <= nb[k] < len(axes[k][0]) or nb in seen:
                    continue
                xi = screws.log6(at(nb) @ screws.inv(g))
                size = float(np.linalg.norm(xi))
                end, stop = follow(chain, xi / size, size, size / 32, None, state=State(st.twists, st.theta, 0.0),
                                   quick=True)
                if stop.reason == "cap" and control_stop(chain, look(chain, end), xi / size, base) is None:
                    seen[nb] = end
                    todo.append(nb)
    value = sum(float(np.prod([axes[k][1][i] for k, i in enumerate(c)])) for c in seen)
    return Workspace(round(value, 9), unit, {**grid, "reached": len(seen)})
