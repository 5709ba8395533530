"""``handsearch bench-cluster``: ``enumerate`` on a Dask ``LocalCluster`` against ``--jobs``,
and the client's peak memory in bounded mode as the space grows.

* **Throughput.** The same space, seed and chunks run twice, ``--jobs N`` (a local process
  pool) and ``--cluster local:N`` (N Dask worker processes of one thread each, over TCP on
  loopback); each run's screen throughput is its candidates over its screen's wall time
  (the refinement and the export are the same work either way and are reported apart).
  The cluster's start (its processes, their first imports) is timed apart too: a real
  cluster is started once for many runs.  Both ``ranked.csv`` must be the same bytes.
* **Memory.** ``enumerate --keep top --limit L`` as a separate client process against a
  ``LocalCluster`` started here, for each ``L``: the client's peak resident set (``wait4``'s
  ``ru_maxrss`` of that process alone: the workers are not its children).  Bounded mode
  should keep it flat as ``L`` grows.
* **The merge alone** (:func:`merge_peak_rss`): the client's state of bounded mode
  (:class:`~handsearch.design.exhaustive._bounded.Bounded`) fed the cut chunks of ``N``
  candidates without screening them -- one real chunk's rows, given fresh keys and random
  ``dexterity`` per chunk -- so that 10⁷ candidates take minutes, not hours; the peak RSS of
  that process.  It leaves out the list of the run's chunks and the set of those done,
  which grow with the space (a few hundred bytes per chunk).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["client_peak_rss", "merge_peak_rss", "throughput"]


def throughput(space: str, workers: int = 2, limit: int | None = None, chunk_size: int | None = None,
               seed: int | None = None) -> dict:
    """The screen throughput of ``--jobs workers`` and of ``--cluster local:workers`` on the
    same run (see the module docstring); their ratio is ``ratio`` (target ≥ 0.9)."""
    from handsearch.design.defaults import CHUNK
    from handsearch.design.exhaustive import enumerate_space

    chunk = chunk_size or CHUNK
    with tempfile.TemporaryDirectory(prefix="hs-bench-cluster-") as tmp:
        kw = {"top": 1, "seed": seed, "limit": limit, "chunk_size": chunk, "report": False, "progress": False,
              "keep": "all"}
        t0 = time.perf_counter()
        a = enumerate_space(space, Path(tmp) / "jobs", jobs=workers, **kw)
        t_jobs = time.perf_counter() - t0
        import distributed

        t0 = time.perf_counter()
        with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                      protocol="tcp", dashboard_address=None, silence_logs=50) as lc:
            t_start = time.perf_counter() - t0
            t0 = time.perf_counter()
            b = enumerate_space(space, Path(tmp) / "cluster", cluster=lc.scheduler_address, **kw)
            t_cluster = time.perf_counter() - t0
        same = (Path(tmp) / "jobs" / "ranked.csv").read_bytes() == (Path(tmp) / "cluster" / "ranked.csv").read_bytes()
    n = a.counts["streamed_now"]
    rate_a = n / a.timings["screen_s"]
    rate_b = b.counts["streamed_now"] / b.timings["screen_s"]
    return {"space": space, "workers": workers, "candidates": n, "chunk_size": chunk,
            "jobs_screen_s": a.timings["screen_s"], "cluster_screen_s": b.timings["screen_s"],
            "jobs_rate": round(rate_a), "cluster_rate": round(rate_b), "ratio": round(rate_b / rate_a, 3),
            "jobs_total_s": round(t_jobs, 2), "cluster_total_s": round(t_cluster, 2),
            "cluster_start_s": round(t_start, 2), "identical": same}


def client_peak_rss(space: str, limits: list[int], workers: int = 2, chunk_size: int | None = None,
                    keep: str = "top") -> list[dict]:
    """The client's peak RSS (MB) of ``enumerate SPACE --keep KEEP --limit L --cluster`` for
    each ``L`` of ``limits``, on one ``LocalCluster`` of ``workers`` processes."""
    import distributed

    from handsearch.design.defaults import CHUNK

    out = []
    with tempfile.TemporaryDirectory(prefix="hs-bench-rss-") as tmp, \
            distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                     protocol="tcp", dashboard_address=None, silence_logs=50) as lc:
        for limit in limits:
            args = [sys.executable, "-m", "handsearch.cli.enumerate", space, "--limit", str(limit), "--keep", keep,
                    "--top", "1", "--no-progress", "--cluster", lc.scheduler_address, "--out",
                    str(Path(tmp) / str(limit)), "--chunk-size", str(chunk_size or CHUNK)]
            t0 = time.perf_counter()
            p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            _, status, ru = os.wait4(p.pid, 0)
            p.returncode = os.waitstatus_to_exitcode(status)
            err = p.stderr.read().decode() if p.stderr else ""
            if p.returncode:
                raise RuntimeError(f"enumerate --limit {limit} failed ({p.returncode}): {err.strip()[-400:]}")
            out.append({"limit": limit, "keep": keep, "client_peak_rss_mb": round(ru.ru_maxrss / 1024, 1),
                        "wall_s": round(time.perf_counter() - t0, 1)})
    return out


def merge_peak_rss(candidates: int, space: str = "search_spaces/two_finger.yaml", chunk_size: int | None = None,
                   seed: int = 0) -> dict:
    """Peak RSS (MB) of this process after merging ``candidates`` worth of synthetic chunks
    into bounded mode's client state (see the module docstring; run it in a fresh process)."""
    import resource

    import numpy as np

    from handsearch.design import layouts
    from handsearch.design.defaults import CHUNK
    from handsearch.design.exhaustive._bounded import Bounded, cut, default_depth, histogram
    from handsearch.design.exhaustive._tasks import screen_task, tasks
    from handsearch.design.space import load_space
    from handsearch.design.workers import Pool

    sp = load_space(space)
    Pool(1, sp)
    size = chunk_size or CHUNK
    todo, _ = tasks(layouts.catalog(sp), seed, size, size)
    base = screen_task(todo[0])
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="hs-bench-merge-") as tmp:
        st = Bounded(sp, Path(tmp), default_depth(sp.top))
        i = n = 0
        while n < candidates:
            df = base.assign(key=[f"{k}#{i}" for k in base["key"]], dexterity=rng.random(len(base)))
            st.add(i, cut(df, sp, st.depth, st.threshold()), histogram(df, sp))
            st.done.clear()  # the merged rows and histogram only (see the module docstring)
            n += size
            i += 1
        rows = len(st.table())
    return {"candidates": n, "chunks": i, "rows_kept": rows, "histogram_bins": len(st.hist),
            "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
            "wall_s": round(time.perf_counter() - t0, 1)}
