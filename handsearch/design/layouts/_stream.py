"""The candidate stream: lazy chunks, the layouts of a chunk, counts, iteration and seeded samples.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterator, Sequence

import numpy as np

from handsearch.design.layouts._symmetry import canonical_form, canonical_mask
from handsearch.design.layouts._types import Catalog, Chunk, Counts

__all__ = ["Chunks", "chunk_layouts", "chunks", "counts", "iter_layouts", "sample_layouts"]


class Chunks(Sequence):
    """The chunks of a candidate stream, computed on demand (see :func:`chunks`).

    Holds only per-group offsets, so even a space of 10¹³ candidates costs a few bytes;
    ``len``, indexing (negative too), slicing and iteration behave as on the tuple of
    every chunk.
    """

    __slots__ = ("_cat", "_groups", "_n", "_size", "_starts")

    def __init__(self, cat: Catalog, size: int):
        if size < 1:
            raise ValueError(f"chunk size must be >= 1, got {size}")
        self._cat, self._size = cat, size
        # maximal runs of segments with one finger count: (first segment, cumulative sizes)
        groups: list[tuple[int, list[int]]] = []
        prev = None
        for s, (combo, total) in enumerate(zip(cat.segments, cat.segment_sizes)):
            if prev is None or len(combo) != prev:
                groups.append((s, [0]))
            prev = len(combo)
            groups[-1][1].append(groups[-1][1][-1] + int(total))
        self._groups = groups
        starts = [0]
        for _, cum in groups:
            starts.append(starts[-1] + -(-cum[-1] // size))
        self._starts = starts
        self._n = starts[-1]

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, i):
        if isinstance(i, slice):
            return tuple(self[j] for j in range(*i.indices(self._n)))
        i = int(i)
        if i < 0:
            i += self._n
        if not 0 <= i < self._n:
            raise IndexError(f"chunk index out of range: {i} of {self._n}")
        g = bisect.bisect_right(self._starts, i) - 1
        first, cum = self._groups[g]
        lo = (i - self._starts[g]) * self._size
        hi = min(lo + self._size, cum[-1])
        parts = []
        k = bisect.bisect_right(cum, lo) - 1
        while k < len(cum) - 1 and cum[k] < hi:
            a, b = max(lo, cum[k]), min(hi, cum[k + 1])
            if b > a:
                parts.append((first + k, a - cum[k], b - cum[k]))
            k += 1
        return Chunk(i, tuple(parts))

    def __iter__(self) -> Iterator[Chunk]:
        for i in range(self._n):
            yield self[i]


def chunks(cat: Catalog, size: int = 4096) -> Chunks:
    """Split the candidate stream into chunks of at most ``size`` (never mixing finger counts).

    A lazy sequence (:class:`Chunks`): nothing is materialised, so the space's size
    costs no memory.
    """
    return Chunks(cat, size)


def _rows_at(cat: Catalog, s: int, pos: np.ndarray) -> np.ndarray:
    """The candidates at positions ``pos`` of segment ``s``: a mixed-radix number, one digit
    per base of the segment (its designs), read into choice numbers."""
    combo = cat.segments[s]
    radices = [int(cat.base_start[c + 1] - cat.base_start[c]) for c in combo]
    digits = np.unravel_index(pos, radices)
    return np.stack([cat.base_start[c] + d for c, d in zip(combo, digits)], axis=1).astype(np.int64)


def chunk_layouts(cat: Catalog, chunk: Chunk) -> np.ndarray:
    """All candidate layouts ``(B, n)`` of a chunk (choice numbers, sorted per row)."""
    rows = [_rows_at(cat, s, np.arange(a, b, dtype=np.int64)) for s, a, b in chunk.parts]
    return np.concatenate(rows) if rows else np.zeros((0, 0), np.int64)


def counts(cat: Catalog, unique: bool = True) -> Counts:
    """Layout counts before and after dedupe (``unique`` streams the whole space)."""
    cand = sum(cat.segment_sizes)
    if not unique:
        return Counts(cat.raw, cand)
    u = 0
    for ch in chunks(cat, 65536):
        u += int(canonical_mask(cat, chunk_layouts(cat, ch)).sum())
    return Counts(cat.raw, cand, u)


def iter_layouts(cat: Catalog, size: int = 4096) -> Iterator[np.ndarray]:
    """Stream the unique layouts one by one (each a 1-D array of choice numbers)."""
    for ch in chunks(cat, size):
        L = chunk_layouts(cat, ch)
        yield from L[canonical_mask(cat, L)]


def sample_layouts(cat: Catalog, n: int, seed: int, index: int = 0) -> dict[int, np.ndarray]:
    """``n`` layouts drawn uniformly from the candidates, seeded by ``(seed, index)``, mapped
    to their orbit representatives; keyed by finger count (duplicates possible)."""
    rng = np.random.default_rng([seed, index])
    sizes = np.array(cat.segment_sizes, dtype=float)
    segs = rng.choice(len(sizes), size=n, p=sizes / sizes.sum())
    groups: dict[int, list[np.ndarray]] = {}
    for s in np.unique(segs):
        m = int((segs == s).sum())
        pos = rng.integers(0, cat.segment_sizes[s], size=m)
        rows = _rows_at(cat, int(s), pos)
        groups.setdefault(rows.shape[1], []).append(rows)
    return {k: canonical_form(cat, np.concatenate(v)) for k, v in sorted(groups.items())}

