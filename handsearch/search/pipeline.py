"""``handsearch enumerate SPACE``: screen every layout of a design space, rank, report.

Stages:

1. **screen** -- the candidate stream of :mod:`handsearch.search.generate` is cut into fixed
   chunks (``--chunk-size`` layouts; the cut never depends on ``--jobs``); each chunk is
   deduped (palm symmetries) and screened in one batch (:mod:`handsearch.search.screen`) with
   the seed ``(seed, chunk index)``, in a process pool of ``--jobs`` workers.  Each
   finished chunk is written to ``OUT/checkpoint/chunk-NNNNNN.parquet`` (atomically), so
   a killed run started again skips the chunks it has and gives the same table.
2. **rank** -- feasible first, then the space's ``rank_by``, then the key.
3. **judge** -- layouts in the top ``--top`` get the numeric judge (generic figures and
   finite primitive checks, ``stage = 'verified'``), the table is re-ranked, and layouts
   entering the top are judged too, until the top is stable or ``MAX_FULL_FACTOR · top``
   layouts have been judged (cached in ``OUT/checkpoint/verify/``; ``manifest.json`` says
   ``top_stable``).  The screen's primitives are first-order tests, an upper bound of the
   finite ones, so a layout only moves down when judged: the loop converges to the true top.
   The final top then gets :func:`handsearch.analysis.analyze.analyze` (composition, verdict,
   derivation; ``stage = 'full'``, cached in ``OUT/checkpoint/full/``).
4. **export** -- :mod:`handsearch.report`.

Spaces with ``sample: N`` are sampled instead (N seeded random layouts, deduped by key).
"""

from __future__ import annotations

import hashlib
import json
import logging
import platform
import shutil
import signal
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from handsearch.core.files import atomic_parquet, atomic_write, ensure_dir
from handsearch.errors import LayoutTimeout
from handsearch.report import drawings, html, tables
from handsearch.search import generate, score
from handsearch.search.screen import screen
from handsearch.search.space import Space, load_space

__all__ = ["CHUNK", "RunSummary", "enumerate_space"]

log = logging.getLogger(__name__)
CHUNK = 2048  #: default chunk size (candidate layouts per screened batch)
MAX_FULL_FACTOR = 25  #: at most MAX_FULL_FACTOR·top layouts (and at least 100) are judged
LAYOUT_TIMEOUT = 600.0  #: default time limit (s) of one layout's judge or full analysis


@dataclass(frozen=True, slots=True)
class RunSummary:
    out: Path
    counts: dict
    timings: dict
    table: pd.DataFrame

    def to_dict(self) -> dict:
        """The run's folder, counts and timings (the table is :attr:`table`)."""
        return {"out": str(self.out), "counts": dict(self.counts), "timings": dict(self.timings)}


# ------------------------------------------------------------------------- workers
_CAT: generate.Catalog | None = None
_TIMEOUT: float | None = LAYOUT_TIMEOUT


def _init(space: Space, timeout: float | None = LAYOUT_TIMEOUT) -> None:
    global _CAT, _TIMEOUT
    _CAT = generate.catalog(space)
    _TIMEOUT = timeout


class _Alarm(BaseException):
    """The per-layout time limit went off (a BaseException: no ``except Exception`` in the
    analysis can swallow it; :func:`_full_task` turns it into a :class:`LayoutTimeout`)."""


def _on_alarm(signum, frame):
    raise _Alarm


def _limited(fn, *args):
    """``fn(*args)`` under the per-layout time limit (SIGALRM; none off the main thread)."""
    if not _TIMEOUT or not hasattr(signal, "setitimer"):
        return fn(*args)
    try:
        old = signal.signal(signal.SIGALRM, _on_alarm)
    except ValueError:  # not the main thread: no alarm there
        return fn(*args)
    signal.setitimer(signal.ITIMER_REAL, _TIMEOUT)
    try:
        return fn(*args)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _screen_task(task) -> tuple[int, pd.DataFrame]:
    kind, index, payload, seed = task
    cat = _CAT
    if kind == "enum":
        L = generate.chunk_layouts(cat, generate.Chunk(index, payload))
        groups = [L[generate.canonical_mask(cat, L)]] if len(L) else []
    else:
        groups = list(generate.sample_layouts(cat, payload, seed, index).values())
    frames = []
    for L in groups:
        if len(L):
            frames.append(score.screen_table(cat, L, screen(cat, L, seed=[seed, index])))
    df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    return index, df


def _full_task(task) -> tuple[str, dict]:
    """One layout's judge (or full analysis).  A layout whose analysis raises or runs past
    the time limit does not stop the run: it comes back ``stage = 'failed'`` with the
    reason in ``failure`` (kept in its checkpoint, listed in ``manifest.json``)."""
    key, row, seed, analyse = task
    try:
        try:
            return key, _limited(score.full_scores, _CAT, pd.Series(row), seed, analyse)
        except _Alarm:
            raise LayoutTimeout(f"ran past the per-layout time limit of {_TIMEOUT:g} s") from None
    except Exception as exc:  # noqa: BLE001 - any failure of one layout is recorded, not raised
        reason = " ".join(f"{type(exc).__name__}: {exc}".split())
        log.warning("layout %s failed: %s", key, reason)
        return key, {"stage": "failed", "failure": reason, "motion_verdict": "failed"}


# -------------------------------------------------------------------------- helpers
def _versions() -> dict:
    import matplotlib
    import numpy
    import pandas
    import pyarrow

    try:
        from importlib.metadata import version

        hs = version("handsearch")
    except Exception:  # noqa: BLE001
        hs = "unknown"
    return {
        "handsearch": hs, "python": platform.python_version(), "numpy": numpy.__version__,
        "pandas": pandas.__version__, "pyarrow": pyarrow.__version__, "matplotlib": matplotlib.__version__,
    }


def _tasks(cat: generate.Catalog, seed: int, chunk_size: int, limit: int | None):
    sp = cat.space
    if sp.sample is not None:
        n = sp.sample if limit is None else min(sp.sample, limit)
        out, i = [], 0
        while n > 0:
            k = min(chunk_size, n)
            out.append(("sample", i, k, seed))
            n -= k
            i += 1
        return out, sum(t[2] for t in out)
    out, total = [], 0
    for ch in generate.chunks(cat, chunk_size):
        parts = ch.parts
        if limit is not None:
            room = limit - total
            if room <= 0:
                break
            cut, acc = [], 0
            for s, a, b in parts:
                take = min(b - a, room - acc)
                if take > 0:
                    cut.append((s, a, a + take))
                    acc += take
            parts = tuple(cut)
        size = sum(b - a for _, a, b in parts)
        out.append(("enum", ch.index, parts, seed))
        total += size
    return out, total


def _task_size(t) -> int:
    return t[2] if t[0] == "sample" else sum(b - a for _, a, b in t[2])


def _prepare_checkpoint(ck: Path, meta: dict) -> None:
    mpath = ck / "meta.json"
    if mpath.exists():
        try:
            old = json.loads(mpath.read_text())
        except (OSError, ValueError):
            old = None
        if old == meta:
            return
        log.warning("checkpoint in %s is from another run (space, seed, chunking or limit differ): starting afresh", ck)
        shutil.rmtree(ck)
    ck.mkdir(parents=True, exist_ok=True)
    atomic_write(mpath, json.dumps(meta, indent=2, sort_keys=True))


def _pool(jobs: int, space: Space, timeout: float | None = LAYOUT_TIMEOUT):
    if jobs <= 1:
        _init(space, timeout)
        return None
    return ProcessPoolExecutor(max_workers=jobs, initializer=_init, initargs=(space, timeout))


def _map(pool, fn, tasks):
    if pool is None:
        for t in tasks:
            yield fn(t)
    else:
        yield from pool.map(fn, tasks, chunksize=1)


def _apply_full(df: pd.DataFrame, full: dict[str, dict]) -> pd.DataFrame:
    if not full:
        return df
    df = df.copy()
    idx = {k: i for i, k in enumerate(df["key"])}
    for key, vals in full.items():
        i = idx.get(key)
        if i is None:
            continue
        for col, v in vals.items():
            if col in df.columns:
                df.iat[i, df.columns.get_loc(col)] = v
    return df


def _full_path(ck: Path, key: str, stage: str = "full") -> Path:
    return ck / stage / (hashlib.sha1(key.encode()).hexdigest() + ".json")


# ------------------------------------------------------------------------------ run
def enumerate_space(
    space_path: str | Path,
    out: str | Path | None = None,
    jobs: int = 1,
    top: int | None = None,
    seed: int | None = None,
    limit: int | None = None,
    progress: bool = True,
    chunk_size: int = CHUNK,
    report: bool = True,
    layout_timeout: float | None = LAYOUT_TIMEOUT,
) -> RunSummary:
    """Run the whole pipeline (see the module docstring); returns the ranked table."""
    t0 = time.perf_counter()
    space = load_space(space_path)
    seed = space.seed if seed is None else seed
    top = space.top if top is None else top
    out = Path(out) if out is not None else Path("results") / space.name
    ensure_dir(out)
    ck = out / "checkpoint"
    cat = generate.catalog(space)
    tasks, total = _tasks(cat, seed, chunk_size, limit)
    meta = {"space": space.digest, "seed": seed, "chunk_size": chunk_size, "limit": limit, "tasks": len(tasks)}
    _prepare_checkpoint(ck, meta)
    t_cat = time.perf_counter() - t0

    from tqdm import tqdm

    done = {t[1] for t in tasks if (ck / f"chunk-{t[1]:06d}.parquet").exists()}
    todo = [t for t in tasks if t[1] not in done]
    bar = tqdm(total=total, initial=sum(_task_size(t) for t in tasks if t[1] in done), unit="layout",
               file=sys.stderr, disable=not progress, desc=f"screen {space.name}", dynamic_ncols=True)
    t1 = time.perf_counter()
    pool = _pool(jobs, space, layout_timeout)
    sizes = {t[1]: _task_size(t) for t in tasks}
    try:
        for index, df in _map(pool, _screen_task, todo):
            path = ck / f"chunk-{index:06d}.parquet"
            atomic_parquet(df, path)
            bar.update(sizes[index])
        bar.close()
        t_screen = time.perf_counter() - t1

        frames = [pd.read_parquet(ck / f"chunk-{t[1]:06d}.parquet") for t in tasks]
        frames = [f for f in frames if len(f)]
        df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(score.COLUMNS))
        if space.sample is not None:
            df = df.drop_duplicates("key", keep="first").reset_index(drop=True)
        ranked = score.rank(df, space.rank_by, space.constraints)

        # the judge on layouts entering the top, until the top is stable; then the full
        # analysis (composition, verdict, derivation) of the final top
        t2 = time.perf_counter()
        judged: dict[str, dict] = {}
        for stage in ("verify", "full"):
            (ck / stage).mkdir(exist_ok=True)
        budget = max(100, MAX_FULL_FACTOR * top)
        fbar = tqdm(total=min(top, len(ranked)), unit="layout", file=sys.stderr, disable=not progress,
                    desc=f"verify top {space.name}", dynamic_ncols=True)

        def judge(keys, stage, store):
            fresh = []
            for k in keys:
                p = _full_path(ck, k, stage)
                if p.exists():
                    store[k] = json.loads(p.read_text())
                    fbar.update(1)
                else:
                    fresh.append(k)
            rows = {k: ranked.loc[ranked["key"] == k].iloc[0].to_dict() for k in fresh}
            for k, vals in _map(pool, _full_task, [(k, rows[k], seed, stage == "full") for k in fresh]):
                atomic_write(_full_path(ck, k, stage), json.dumps(vals, sort_keys=True, default=str))
                store[k] = json.loads(_full_path(ck, k, stage).read_text())
                fbar.update(1)

        def rerank(store):
            cols = {k: {c: v for c, v in d.items() if c not in ("analysis", "primitive_results")}
                    for k, d in store.items()}
            return score.rank(_apply_full(ranked.drop(columns=["rank", "feasible", "violations"]), cols),
                              space.rank_by, space.constraints)

        while True:
            need = [k for k in ranked.head(top)["key"] if k not in judged][: max(0, budget - len(judged))]
            if not need:
                break
            fbar.total = max(fbar.total, len(judged) + len(need))
            log.info("judging %d layout(s) entering the top %d (%d judged so far)", len(need), top, len(judged))
            judge(need, "verify", judged)
            ranked = rerank(judged)
        stable = all(k in judged for k in ranked.head(top)["key"])
        final: dict[str, dict] = {}
        fbar.set_description(f"full analysis {space.name}")
        fbar.reset(total=min(top, len(ranked)))
        judge(list(ranked.head(top)["key"]), "full", final)
        full = {**judged, **final}
        ranked = rerank(full)
        fbar.close()
        t_full = time.perf_counter() - t2
    finally:
        if pool is not None:
            pool.shutdown()

    # export
    t3 = time.perf_counter()
    counts = {
        "raw": cat.raw, "candidates": int(sum(cat.segment_sizes)), "streamed": total,
        "unique": len(ranked) if limit is None and space.sample is None else None,
        "screened": len(ranked), "feasible": int(ranked["feasible"].sum()) if len(ranked) else 0,
        "full": int((ranked["stage"] == "full").sum()) if len(ranked) else 0,
        "reference_singular": int(ranked["reference_singular"].sum()) if len(ranked) else 0,
        "not_converged": int((~ranked["converged"].astype(bool)).sum()) if len(ranked) else 0,
        "judged": len(judged),
        "top_stable": bool(stable),
        "failed": sum(1 for d in full.values() if d.get("stage") == "failed"),
    }
    failed = [{"key": k, "failure": d.get("failure", "")} for k, d in sorted(full.items()) if d.get("stage") == "failed"]
    if not counts["top_stable"]:
        log.warning("the top %d is not stable after %d judged layouts: rows with stage 'screen' "
                    "in it carry screen figures (first-order primitives)", top, max(100, MAX_FULL_FACTOR * top))
    title = f"handsearch enumerate {space.name}"
    tables.write_tables(ranked, out)
    tables.write_markdown(ranked, out, title, counts)
    details = []
    hands = []
    for _, r in ranked.head(top).iterrows():
        rk = int(r["rank"])
        hand = generate.build_hand(cat, [int(c) for c in str(r["choices"]).split()],
                                   actuated=tuple(str(r["actuated"]).split()), name=f"{space.name}-rank-{rk:04d}")
        header = (f"rank {rk} of {space.name} ({space.source}), seed {seed}\nkey {r['key']}\n"
                  f"object DOF {r['object_dof']}, uncontrollable DOF {r['uncontrollable_dof']}, "
                  f"primitives met: {r['primitives'] or 'none'}\nanalyse again: handsearch analyze hands/rank-{rk:04d}.yaml")
        hands.append((rk, hand, header))
        fig = f"figures/rank-{rk:04d}.png"
        if report:
            drawings.draw_hand(hand, out / fig, f"#{rk} {r['key']}")
        d = dict(full.get(r["key"], {}))
        d.update(rank=rk, key=r["key"], figure=fig, hand=f"hands/rank-{rk:04d}.yaml", dexterity=r["dexterity"])
        details.append(d)
    tables.write_hands(hands, out)
    if report:
        html.write_report(ranked, out, title, counts, details)
    t_export = time.perf_counter() - t3
    timings = {"catalog_s": round(t_cat, 3), "screen_s": round(t_screen, 3), "full_s": round(t_full, 3),
               "export_s": round(t_export, 3), "total_s": round(time.perf_counter() - t0, 3)}
    manifest = {
        "space": str(space_path), "space_name": space.name, "space_sha256": space.digest, "seed": seed,
        "top": top, "limit": limit, "jobs": jobs, "chunk_size": chunk_size, "mode": "sample" if space.sample else "exhaustive",
        "symmetries": [s.name for s in cat.symmetries], "counts": counts, "timings": timings,
        "versions": _versions(), "columns": list(ranked.columns),
        "rank_by": [str(k) for k in space.rank_by], "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "layout_timeout_s": layout_timeout, "failed": failed,
    }
    tables.write_manifest(out, manifest)
    return RunSummary(out, counts, timings, ranked)
