"""The screen stage's stream on a Dask cluster (``enumerate --cluster``; the pool:
:class:`handsearch.design.cluster.ClusterPool`)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from handsearch.core.files import atomic_parquet
from handsearch.design.cluster import ClusterPool
from handsearch.design.exhaustive._tasks import chunk_file, screen_task

__all__ = ["screen_stream"]


def screen_stream(pool: ClusterPool, todo: list, ck: Path) -> Iterator[tuple[int, int]]:
    """The screen's tasks ``todo`` on the cluster, each chunk's rows written to the client's
    checkpoint as it comes in (atomically); yields each chunk's index and row count (the
    stream of :func:`~handsearch.design.exhaustive._tasks.screen_stage`)."""
    for task, df in pool.unordered(screen_task, todo):
        atomic_parquet(df, chunk_file(ck, task.index))
        yield task.index, len(df)
