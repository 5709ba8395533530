"""The workspace of a multi-dimensional primitive: the measure of its reachable set on a grid.

The primitive's own coordinates are its generators' parameters (:func:`pose`): translations
``p`` along its ``T(·)`` generators (the hand's length unit) and exponential coordinates
``ω`` of the rotation about O along its ``R(O, ·)`` generators (degrees), the object at
``T(p)·R_O(ω)``.  The grid is centred on the reference, :func:`cells_per_axis` cells a
coordinate (odd, at most :data:`MAX_CELLS` in all), spanning ±1.25 times the coordinate's
largest one-parameter range.  A cell is reached when the path from a reached face
neighbour to it (the screw motion between the two poses, :func:`~.path.follow`) holds:
contacts kept, joints inside their limits, control kept.  The flood fill starts at the
reference cell; the measure is the number of cells reached times a cell's size, in
``mm^a*deg^b`` (lengths and angles kept apart).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from handsearch.core import screws
from handsearch.engine._ranges.chain import Chain, State, start
from handsearch.engine._ranges.path import Baseline, figures_of, follow
from handsearch.engine._ranges.types import Workspace

__all__ = ["MARGIN", "MAX_CELLS", "cells_per_axis", "pose", "workspace_of"]

MAX_CELLS = 1000  #: the grid has at most this many cells
MARGIN = 1.25  #: the grid spans ± this times each coordinate's largest one-parameter range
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


def workspace_of(chain: Chain, hand, gens: dict[str, np.ndarray], ranges, met: bool):
    """The :class:`~handsearch.engine.ranges.Workspace` of a primitive with generators ``gens``
    (palm twists by label) and their one-parameter ``ranges``."""
    labels = list(gens)
    L = chain.model.scale
    unit = _unit(labels, hand.units)
    n = cells_per_axis(len(labels))
    half = n // 2
    rot = [not lab.startswith("T") for lab in labels]
    span = [MARGIN * max(-r.minus, r.plus) for r in ranges]  # degrees or lengths
    step = [s / half if half else 0.0 for s in span]
    grid = {"coordinates": labels, "units": ["deg" if r else hand.units for r in rot],
            "cells_per_axis": n, "step": [round(s, 9) for s in step],
            "bounds": [[round(-s, 9), round(s, 9)] for s in span]}
    if not met or not all(step):
        return Workspace(0.0, unit, {**grid, "reached": 0})
    f0 = figures_of(chain, start(chain))
    base = Baseline(f0.config_dof, f0.object_dof, f0.uncontrollable_dof)
    phys = np.array([np.radians(s) if r else s for s, r in zip(step, rot)])  # radians, palm lengths

    def at(idx) -> np.ndarray:
        return pose(labels, gens, np.array(idx) * phys, L)

    origin = (0,) * len(labels)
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
                if abs(nb[k]) > half or nb in seen:
                    continue
                D = at(nb) @ screws.inv(g)
                xi = screws.log6(D)
                size = float(np.linalg.norm(xi))
                palm = xi.copy()
                palm[3:] *= L
                end, stop = follow(chain, xi / size, palm, size, size * 1e-3, base,
                                   state=State(st.twists, st.theta, 0.0))
                if stop.reason == "cap":
                    seen[nb] = end
                    todo.append(nb)
    cell_size = float(np.prod(step))
    return Workspace(round(len(seen) * cell_size, 9), unit, {**grid, "reached": len(seen)})
