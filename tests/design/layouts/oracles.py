"""Reference implementations the layouts are tested against: the materialised list of
chunks (the lazy :class:`~handsearch.design.layouts.Chunks` must equal it) and the rounded
geometry key of a design compared tuple by tuple (the catalog compares numbered vectors)."""

from __future__ import annotations

import numpy as np

from handsearch.design.layouts import Catalog, Chunk, Design
from handsearch.design.layouts._keys import _det, _dir_key, _mv, _pt_key, _rd


def chunks_list(cat: Catalog, size: int = 4096) -> tuple[Chunk, ...]:
    """Every chunk, materialised."""
    out: list[Chunk] = []
    parts: list[tuple[int, int, int]] = []
    fill = 0
    n_prev = None
    for s, (combo, total) in enumerate(zip(cat.segments, cat.segment_sizes)):
        if n_prev is not None and len(combo) != n_prev and parts:
            out.append(Chunk(len(out), tuple(parts)))
            parts, fill = [], 0
        n_prev = len(combo)
        a = 0
        while a < total:
            b = min(total, a + size - fill)
            parts.append((s, a, b))
            fill += b - a
            a = b
            if fill == size:
                out.append(Chunk(len(out), tuple(parts)))
                parts, fill = [], 0
    if parts:
        out.append(Chunk(len(out), tuple(parts)))
    return tuple(out)


def geometry_key(d: Design, M) -> tuple:
    """Rounded geometry of a design mapped by the orthogonal matrix ``M`` (sense-free axes).

    Two designs are one when their keys under the identity agree, and a palm map sends
    design ``a`` to ``b`` when ``a``'s key under it is ``b``'s under the identity; the
    catalog build computes the same test on numbered vectors (:class:`_Vectors`).
    """
    M = M.tolist() if isinstance(M, np.ndarray) else M
    det = _det(M)
    joints = []
    for t, ax, p in zip(d.topology, d.axes, d.points):
        pitch = _rd(float(d.pitch) * det) if t == "H" else 0.0
        joints.append((t, tuple(_dir_key(_mv(M, x)) for x in ax), _pt_key(_mv(M, p)), pitch))
    cn = _dir_key(_mv(M, d.contact_normal)) if d.contact_normal is not None else None
    return (tuple(joints), d.contact_type.value, _pt_key(_mv(M, d.contact_point)), cn)
