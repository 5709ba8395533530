"""``handsearch search SPACE --cluster ADDRESS``: the search's workers as long-running Dask tasks.

Each task is the existing search worker -- :func:`~handsearch.design.search.search` with one
process, on the shared study -- so the study's semantics are those of as many
``handsearch search --storage URL`` commands started by hand: the heartbeats and retries of
the RDB storage, the study-wide ``--trials`` cap (each worker stops when the study holds
that many completed trials), ``--timeout``.  One task per worker thread of the cluster
(``workers`` to choose), each in a temporary folder of its own machine; when all have
stopped, the client rebuilds the outputs from the study alone
(:func:`~handsearch.design.search.outputs.rebuild`, as ``handsearch report``) into its
output folder.

The storage must be one every worker reaches: a PostgreSQL URL
(``postgresql+psycopg2://USER@HOST/DB``), or a journal file on a filesystem they all share
(a ``local:N`` cluster's default: ``OUT/study.log``).  The workers check the handsearch
version and the space file as ``enumerate``'s do (:mod:`handsearch.design.cluster`).
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from handsearch.design.cluster import ClusterPool, parse_address
from handsearch.design.space import load_space
from handsearch.errors import HandsearchError

__all__ = ["SearchTask", "search_on_cluster", "search_worker"]


@dataclass(frozen=True, slots=True)
class SearchTask:
    """The options of one search worker (those of :func:`~handsearch.design.search.search`)."""

    space: str
    storage: str
    study: str
    trials: int | None
    timeout: float | str | None
    seed: int | None
    sampler: str
    top: int | None
    batch: int
    heartbeat: int
    local: bool | None
    storage_retry: float | str


def search_worker(t: SearchTask) -> dict:
    """One search worker on the shared study (a Dask task; its folder is a temporary one:
    the client writes the outputs).  Returns its counts and timings."""
    from handsearch.design.search._loop import search

    out = tempfile.mkdtemp(prefix="handsearch-search-")
    try:
        res = search(t.space, trials=t.trials, timeout=t.timeout, seed=t.seed, sampler=t.sampler, storage=t.storage,
                     study=t.study, out=out, jobs=1, progress=False, top=t.top, report=False, batch=t.batch,
                     heartbeat=t.heartbeat, local=t.local, storage_retry=t.storage_retry)
        return {"counts": res.counts, "timings": res.timings}
    finally:
        shutil.rmtree(out, ignore_errors=True)


def _storage(storage: str | None, cluster: str, out: Path) -> str:
    """The study's storage as every worker names it."""
    if storage is None:
        if parse_address(cluster)[1] is None:
            raise HandsearchError(f"--cluster {cluster} needs --storage: a PostgreSQL URL "
                                  "(postgresql+psycopg2://USER@HOST/DB), or a journal file on a filesystem every "
                                  "worker shares")
        return str((out / "study.log").resolve())
    if "://" in storage:
        return storage
    return str(Path(storage).resolve())


def search_on_cluster(space: str | Path, cluster: str, storage: str | None = None, study: str | None = None,
                      out: str | Path | None = None, workers: int | None = None, trials: int | None = None,
                      timeout: float | str | None = None, seed: int | None = None, sampler: str = "tpe",
                      top: int | None = None, batch: int = 16, heartbeat: int = 30, local: bool | None = None,
                      storage_retry: float | str = "10m"):
    """Run the search workers on the cluster at ``cluster`` until they stop, then rebuild
    the outputs here.  Returns the table, the counts, the output folder and the workers'
    results."""
    from handsearch.design.search.outputs import rebuild

    sp = load_space(space, search=True)
    out = Path(out) if out is not None else Path("results") / sp.name
    out.mkdir(parents=True, exist_ok=True)
    url = _storage(storage, cluster, out)
    if trials is None and timeout is None:
        trials = 200
    name = study or sp.name
    task = SearchTask(str(Path(space).resolve()), url, name, trials, timeout, seed, sampler, top, batch, heartbeat,
                      local, storage_retry)
    with ClusterPool(cluster, space, sp, None) as pool:
        n = workers or pool.jobs
        if n < 1:
            raise HandsearchError(f"--cluster-workers must be >= 1, got {n}")
        done = list(pool.map(search_worker, [task] * n))
    table, counts, out = rebuild(out, storage=url, study=name, top=top)
    counts = {**counts, "workers": n}
    return table, counts, out, done
