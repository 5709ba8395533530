"""The search's Pareto front against a random sample's, same wall time (``handsearch bench-front``).

For each seed: ``enumerate`` screens ``samples`` seeded random layouts of the discrete
space (``three_finger``: lengths in three steps) and judges its top, taking ``W`` seconds;
then ``search`` runs on the continuous space (``three_finger_continuous``: the same
chains, axes, contacts and motors, plus continuous lengths, tilts, contact height and palm
radius) for the same ``W`` seconds.  Both fronts are taken on the continuous space's
``objectives`` over feasible rows (when those ask for ranges, which the discrete sample has
not, on :data:`TOPOLOGY_OBJECTIVES`: the search then runs on a copy of the space with those
objectives), and :func:`bench_front` reports, per seed:

* the hypervolume of each front (:func:`handsearch.design.search.hypervolume.hypervolume`,
  the one the search's convergence plot uses; objectives in minimisation form, reference
  point: no primitive met, one motor over the budget, zero dexterity), and their ratio;
* the share of the sample's front that the search's front dominates (or equals);
* the same two figures over **judged rows only** (stages ``verified``/``full``): a row of
  the screen is a first-order estimate, and the honest front is the judged one.

Examples
--------
>>> dominated_share(np.array([[-2.0, 5.0, -0.1]]), np.array([[-1.0, 5.0, -0.1], [-3.0, 5.0, 0.0]]))
0.5
"""

from __future__ import annotations

import tempfile
import time
from typing import TYPE_CHECKING

import numpy as np

from handsearch.errors import HandsearchError

if TYPE_CHECKING:  # pragma: no cover - types only
    import pandas as pd

__all__ = ["TOPOLOGY_OBJECTIVES", "bench_front", "dominated_share"]


def dominated_share(front: np.ndarray, other: np.ndarray) -> float:
    """Share of the rows of ``other`` that some row of ``front`` dominates or equals (minimisation)."""
    if not len(other):
        return 1.0
    if not len(front):
        return 0.0
    hit = [(front <= o).all(1).any() for o in np.asarray(other, float)]
    return float(np.mean(hit))


def _points(table: pd.DataFrame, objectives, judged_only: bool) -> np.ndarray:
    """Objective values of the feasible (judged) rows, in minimisation form."""
    from handsearch.design.ranking import JUDGED

    df = table[table["feasible"].astype(str).str.lower().isin(["true", "1"])]
    if judged_only:
        df = df[df["stage"].isin(JUDGED)]
    sign = np.array([-1.0 if k.descending else 1.0 for k in objectives])
    return df[[k.column for k in objectives]].to_numpy(float).reshape(len(df), len(sign)) * sign


def _front(v: np.ndarray) -> np.ndarray:
    if not len(v):
        return v
    keep = [not ((v <= p).all(1) & (v < p).any(1)).any() for p in v]
    return np.unique(v[np.array(keep)], axis=0)


def bench_front(continuous: str = "search_spaces/three_finger_continuous.yaml",
                discrete: str = "search_spaces/three_finger.yaml", samples: int = 2000, seeds: int = 1,
                first_seed: int = 0, jobs: int = 1) -> pd.DataFrame:
    """One row per seed (see the module docstring).  A continuous space that asks for ranges
    is compared on :data:`TOPOLOGY_OBJECTIVES` (a copy of it with those objectives)."""
    from handsearch.design.space import load_space

    sp = load_space(continuous, search=True)
    with tempfile.TemporaryDirectory() as d:
        if sp.range_columns():  # the sample has no ranges: compare on the topology objectives
            continuous, sp = _without_ranges(continuous, d), None
            sp = load_space(continuous, search=True)
        return _bench_front(continuous, sp, discrete, samples, seeds, first_seed, jobs)


#: the objectives the front is compared on when the continuous space's ask for ranges (which the
#: discrete sample has not: its space has no limits): the topology figures both tables have
TOPOLOGY_OBJECTIVES = "[-primitives_met, n_actuators, -dexterity]"


def _without_ranges(path: str, folder: str) -> str:
    """A copy of the space file ``path`` in ``folder`` with :data:`TOPOLOGY_OBJECTIVES` and its
    ``rank_by`` without range columns (the same search parameters: the same draws)."""
    import re
    from pathlib import Path

    lines = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if line.startswith("objectives:"):
            line = f"objectives: {TOPOLOGY_OBJECTIVES}"
        elif line.startswith("rank_by:"):
            line = re.sub(r"\s*-?(range|workspace)_\w+,?", "", line)
        lines.append(line)
    out = Path(folder) / Path(path).name
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return str(out)


def _bench_front(continuous: str, sp, discrete: str, samples: int, seeds: int, first_seed: int,
                 jobs: int) -> pd.DataFrame:
    import pandas as pd

    from handsearch.design.exhaustive import enumerate_space
    from handsearch.design.search import search
    from handsearch.design.search.hypervolume import hypervolume

    if sp.range_columns():
        raise HandsearchError(f"{continuous}: the front is compared with a sample that has no ranges: give a space "
                              f"whose objectives, rank_by and primitives ask for none")
    if not sp.objectives:
        raise HandsearchError(f"{continuous}: objectives: the front needs the space's objectives (none given)")
    for k in sp.objectives:
        if k.column not in ("primitives_met", "n_actuators", "dexterity", "controllable_dof", "uncontrollable_dof",
                            "object_dof", "n_joints", "idle_dof"):
            raise HandsearchError(f"{continuous}: objectives: {k.column!r} has no reference point here")
    budget = sp.constraints.max_actuators or 12
    worst = {"primitives_met": 0.0, "dexterity": 0.0, "controllable_dof": 0.0, "object_dof": 0.0,
             "n_actuators": budget + 1.0, "n_joints": 4.0 * max(sp.finger_counts) + 1, "uncontrollable_dof": 7.0,
             "idle_dof": 13.0}
    ref = np.array([(-1.0 if k.descending else 1.0) * worst[k.column] for k in sp.objectives])
    rows = []
    for seed in range(first_seed, first_seed + seeds):
        with tempfile.TemporaryDirectory() as d:
            t = time.perf_counter()
            enum = enumerate_space(discrete, out=f"{d}/sample", jobs=jobs, seed=seed, limit=samples, progress=False,
                                   report=False)
            wall = time.perf_counter() - t
            t = time.perf_counter()
            res = search(continuous, timeout=wall, seed=seed, out=f"{d}/search", jobs=jobs, report=False)
            wall_search = time.perf_counter() - t
        row = {"seed": seed, "wall_s": round(wall, 1), "search_wall_s": round(wall_search, 1),
               "sampled": enum.counts.get("screened"), "searched": res.counts.get("distinct")}
        for tag, judged in (("", False), ("judged_", True)):
            a = _front(_points(res.table, sp.objectives, judged))
            b = _front(_points(enum.table, sp.objectives, judged))
            ha, hb = hypervolume(a, ref), hypervolume(b, ref)
            row.update({f"{tag}hv_search": round(ha, 4), f"{tag}hv_sample": round(hb, 4),
                        f"{tag}hv_ratio": round(ha / hb, 3) if hb > 0 else float("inf"),
                        f"{tag}sample_front_dominated": round(dominated_share(a, b), 3)})
        rows.append(row)
    return pd.DataFrame(rows)
