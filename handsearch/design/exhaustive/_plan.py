"""``enumerate --plan``: what a run will cost, before the night.

The candidates are counted exactly (the catalog's segment sizes).  The unique layouts
(orbit representatives under the palm's symmetries) are counted exactly by streaming every
candidate through the symmetry test when the space has at most :data:`EXACT_BELOW`
candidates; above, they are estimated from :data:`UNIQUE_SAMPLE` candidates drawn
uniformly (seeded), with the 95 % interval of a binomial proportion.  The screen's rate is
measured here, on one core, on chunks drawn at random after one chunk of warm-up (the
kernels' compilation or cache load, and the first imports, are not counted): its time is
split into the dedupe (per candidate) and the screen (per unique layout), so that chunks
of many or few duplicates do not skew it; the core-hours are the space's candidates and
unique layouts at those costs (the
refinement of the top is not counted: minutes, whatever the space's size).  The disk is
the checkpoint's and the tables' bytes per screened row, measured on the same sample, times
the rows kept (every unique layout with ``--keep all``; in bounded mode the depth; the
chunk files not folded yet and the histogram come on top, small beside it).  A sampled
space (``sample: N``) has ``N`` layouts.
"""

from __future__ import annotations

import io
import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from handsearch.core.files import atomic_write
from handsearch.design import layouts
from handsearch.design.defaults import CHUNK
from handsearch.design.exhaustive._tasks import ScreenTask, screen_task, tasks
from handsearch.design.space import load_space
from handsearch.design.workers import Pool

__all__ = ["EXACT_BELOW", "RATE_ROWS", "RATE_SAMPLE", "UNIQUE_SAMPLE", "Plan", "format_plan", "plan", "write_plan"]

EXACT_BELOW = 2_000_000  #: candidates up to which the unique layouts are counted exactly
UNIQUE_SAMPLE = 65536  #: candidates drawn to estimate the unique layouts of a larger space
RATE_SAMPLE = 4  #: chunks screened here to measure the screen's rate (after one of warm-up), at least
RATE_ROWS = 4096  #: unique layouts screened here to measure the rate, at least (more chunks until then)


@dataclass(frozen=True, slots=True)
class Plan:
    """What :func:`plan` measured and estimated (``unique_error``: the half-width of the 95 %
    interval of ``unique``; 0 when counted exactly)."""

    space: str
    space_sha256: str
    raw: int
    candidates: int
    chunks: int
    chunk_size: int
    unique: int
    unique_exact: bool
    unique_error: int
    sample_candidates: int  #: candidates screened here to measure the rate
    screen_s: float  #: their screen's wall time, one core
    rate_per_core: float  #: candidates screened per second per core
    core_hours: float  #: the screen's estimated core-hours
    bytes_per_row: float  #: checkpoint + tables, per kept row
    disk_keep_all: int  #: bytes with ``--keep all``
    disk_bounded: int  #: bytes in bounded mode (``depth`` rows kept, and the histogram)
    depth: int
    sampled: bool = False  #: a sampled space (``sample: N``): its layouts are its samples

    def to_dict(self) -> dict:
        return asdict(self)


def _unique(cat, todo: list[ScreenTask], seed: int) -> tuple[int, bool, int]:
    """The unique layouts of ``todo``'s chunks: counted, or estimated from
    :data:`UNIQUE_SAMPLE` candidates drawn uniformly (seeded), with its 95 % half-width."""
    n = sum(t.size for t in todo)
    if n <= EXACT_BELOW:
        u = 0
        for t in todo:
            L = layouts.chunk_layouts(cat, layouts.Chunk(t.index, t.payload))
            u += int(layouts.canonical_mask(cat, L).sum()) if len(L) else 0
        return u, True, 0
    # the candidates of the tasks as (segment, start, stop) runs, and one draw per sample
    runs = [part for t in todo for part in t.payload]
    sizes = np.array([b - a for _, a, b in runs], dtype=np.int64)
    rng = np.random.default_rng([seed, 0x91A4])
    at = np.sort(rng.integers(0, n, size=UNIQUE_SAMPLE))
    ends = np.cumsum(sizes)
    r = np.searchsorted(ends, at, side="right")
    off = at - (ends[r] - sizes[r])
    parts = tuple((runs[k][0], runs[k][1] + int(o), runs[k][1] + int(o) + 1) for k, o in zip(r, off))
    hits = 0
    for g in range(0, len(parts), 4096):  # by finger count: a chunk never mixes them
        part = parts[g : g + 4096]
        width = {len(cat.segments[s]) for s, _, _ in part}
        for w in sorted(width):
            sub = tuple(x for x in part if len(cat.segments[x[0]]) == w)
            L = layouts.chunk_layouts(cat, layouts.Chunk(0, sub))
            hits += int(layouts.canonical_mask(cat, L).sum())
    m = len(at)
    p = hits / m
    se = math.sqrt((p * (1 - p) + 1 / m) / m)  # binomial, kept off zero at p = 0 or 1
    return round(n * p), False, math.ceil(1.96 * se * n)


def _rate(cat, todo: list[ScreenTask], seed: int, unique: int, total: int) -> tuple[float, int, float, list]:
    """The screen's candidates per second per core, measured here: chunks drawn at random
    (seeded) and screened, after one of warm-up, until :data:`RATE_SAMPLE` chunks and
    :data:`RATE_ROWS` rows; their time split into the symmetry dedupe (per candidate) and the
    screen (per unique layout), scaled to the space's candidates and unique layouts.
    Returns the rate, the candidates timed, their seconds and the rows screened."""
    rng = np.random.default_rng([seed, 0x5C2E])
    order = rng.permutation(len(todo))
    screen_task(todo[order[0]])  # warm-up: compilation, imports
    frames, cands, t_all, t_dedupe = [], 0, 0.0, 0.0
    for k, i in enumerate(order[1:] if len(order) > 1 else order):
        t = todo[i]
        t0 = time.perf_counter()
        frames.append(screen_task(t))
        t1 = time.perf_counter()
        if t.kind == "enum":  # a sampled space draws distinct layouts: no dedupe to time apart
            L = layouts.chunk_layouts(cat, layouts.Chunk(t.index, t.payload))
            if len(L):
                layouts.canonical_mask(cat, L)
        t_dedupe += time.perf_counter() - t1
        t_all += t1 - t0
        cands += t.size
        if k + 1 >= RATE_SAMPLE and sum(len(f) for f in frames) >= RATE_ROWS:
            break
    rows = sum(len(f) for f in frames)
    per_cand = t_dedupe / max(cands, 1)
    per_row = max(t_all - t_dedupe, 0.0) / max(rows, 1)
    seconds = per_cand * total + per_row * unique
    return total / max(seconds, 1e-12), cands, t_all, frames


def plan(space: str | Path, limit: int | None = None, chunk_size: int = CHUNK, seed: int | None = None,
         depth: int | None = None) -> Plan:
    """Measure and estimate a run of ``enumerate`` on the space file ``space`` (see the
    module docstring); ``depth``: the rows bounded mode keeps (default: its default)."""
    from handsearch.design.exhaustive._bounded import default_depth

    sp = load_space(space)
    seed = sp.seed if seed is None else seed
    cat = layouts.catalog(sp)
    todo, total = tasks(cat, seed, chunk_size, limit)
    if sp.sample is not None:  # sampled: the samples are the layouts (duplicates among them dropped)
        unique, exact, err = total, True, 0
    else:
        unique, exact, err = _unique(cat, todo, seed)
    depth = default_depth(sp.top) if depth is None else depth
    Pool(1, sp)  # the screen runs here: this process's worker state
    rate, n_timed, dt, frames = _rate(cat, todo, seed, unique, total)
    rows = pd.concat(frames, ignore_index=True)
    bpr = _bytes_per_row(rows, sp)
    kept_bounded = min(unique, depth)
    return Plan(space=str(space), space_sha256=sp.digest, raw=int(cat.raw), candidates=int(sum(cat.segment_sizes)),
                chunks=len(todo), chunk_size=chunk_size, unique=int(unique), unique_exact=exact,
                unique_error=int(err), sample_candidates=n_timed, screen_s=round(dt, 3),
                rate_per_core=round(rate, 1), core_hours=float(f"{total / rate / 3600:.6g}"),
                bytes_per_row=round(bpr, 1), disk_keep_all=int(unique * bpr), disk_bounded=int(kept_bounded * bpr),
                depth=depth, sampled=sp.sample is not None)


def _bytes_per_row(rows: pd.DataFrame, sp) -> float:
    """Bytes per row of the checkpoint's parquet, ``ranked.parquet`` and ``ranked.csv``
    (the ranked table has more columns than the checkpoint's)."""
    from handsearch.design import ranking

    if not len(rows):
        return 0.0
    ranked = ranking.rank(rows, sp.rank_by, sp.constraints)
    n = 0
    for df in (rows, ranked):
        buf = io.BytesIO()
        df.to_parquet(buf, index=False)
        n += buf.tell()
    return (n + len(ranked.to_csv(index=False).encode())) / len(rows)


def _size(n: float) -> str:
    """Bytes for people.

    >>> _size(512), _size(2.5e9)
    ('512 B', '2.5 GB')
    """
    for unit, k in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= k:
            return f"{n / k:.1f} {unit}"
    return f"{int(n)} B"


def format_plan(p: Plan) -> list[str]:
    """The plan in lines for people."""
    uniq = f"{p.unique:,}" + (" (a sampled space: its samples)" if p.sampled else " (counted)" if p.unique_exact else
                              f" ± {p.unique_error:,} (95 %, estimated from {UNIQUE_SAMPLE:,} candidates drawn)")
    return [
        (f"{p.space}: {p.raw:,} raw option combinations, {p.candidates:,} candidates in {p.chunks:,} chunks "
        f"of {p.chunk_size:,}"),
        f"unique layouts after symmetries: {uniq}",
        (f"screen rate measured here: {p.rate_per_core:,.0f} candidates/s/core ({p.sample_candidates:,} candidates "
        f"in {p.screen_s:.1f} s)"),
        (f"estimated screen: {p.core_hours:,.3g} core-hours ({p.core_hours * 3600:,.0f} core-seconds; "
         f"{p.core_hours * 3600 / 100:,.0f} s on 100 cores); the top's refinement adds minutes"),
        (f"disk: {_size(p.disk_keep_all)} with --keep all, {_size(p.disk_bounded)} bounded "
        f"({p.bytes_per_row:.0f} B per kept row, {p.depth:,} rows kept)"),
    ]


def write_plan(p: Plan, path: str | Path) -> Path:
    """The plan as JSON at ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, json.dumps(p.to_dict(), indent=2) + "\n")
    return path
