"""Export (stage 6 of design/: space → layouts → screen → ranking → judge → **export** →
exhaustive | search): what ``enumerate`` and ``search`` both write for a ranked table and
its top -- the hand file and the drawing of each top layout, the tables, the Markdown
summary, the HTML report -- so that the two write them one way.

The files are documented in ``results/README.md``; the writers themselves are
:mod:`handsearch.report`.

Examples
--------
>>> from handsearch.design.space import load_space
>>> sp = load_space("search_spaces/quickstart.yaml")
>>> row = {"key": "0:RR(t,t)/40/point", "object_dof": 3, "uncontrollable_dof": 0, "primitives": ""}
>>> print(hand_header(sp, 0, 7, row, "handsearch search"))
rank 7 of quickstart (search_spaces/quickstart.yaml), handsearch search, seed 0
key 0:RR(t,t)/40/point
object DOF 3, uncontrollable DOF 0, primitives met: none
analyse again: handsearch analyze hands/rank-0007.yaml
>>> figure_path(7), hand_path(7)
('figures/rank-0007.png', 'hands/rank-0007.yaml')
"""

from __future__ import annotations

import platform
from pathlib import Path
from typing import NamedTuple

import pandas as pd

from handsearch.design.space import Space
from handsearch.model.spec import HandSpec
from handsearch.report import drawings, html, tables

__all__ = ["DrawTask", "draw", "draw_tasks", "figure_path", "hand_header", "hand_path", "versions", "write_outputs",
           "write_top"]


class DrawTask(NamedTuple):
    """One drawing of a top layout (run in a worker: :func:`draw`)."""

    hand: HandSpec
    path: Path
    title: str


def figure_path(rank: int) -> str:
    """A top row's drawing, relative to the output folder."""
    return f"figures/rank-{rank:04d}.png"


def hand_path(rank: int) -> str:
    """A top row's hand file, relative to the output folder."""
    return f"hands/rank-{rank:04d}.yaml"


def hand_header(space: Space, seed: int, rank: int, row, command: str | None = None) -> str:
    """The comment at the head of a top row's hand file (``command``: the one that ran, when
    it is not ``enumerate``)."""
    how = f", {command}" if command else ""
    return (f"rank {rank} of {space.name} ({space.source}){how}, seed {seed}\nkey {row['key']}\n"
            f"object DOF {row['object_dof']}, uncontrollable DOF {row['uncontrollable_dof']}, "
            f"primitives met: {row['primitives'] or 'none'}\nanalyse again: handsearch analyze {hand_path(rank)}")


def draw(task: DrawTask) -> None:
    drawings.draw_hand(task.hand, task.path, task.title)


def draw_tasks(head: pd.DataFrame, hands: dict[str, HandSpec], out: Path) -> list[DrawTask]:
    """The drawings of the top rows ``head``, their hands by key."""
    return [DrawTask(hands[k], Path(out) / figure_path(int(r)), f"#{int(r)} {k}")
            for r, k in zip(head["rank"], head["key"])]


def write_top(head: pd.DataFrame, hands: dict[str, HandSpec], analyses: dict[str, dict], space: Space,
              seed: int, out: Path, command: str | None = None) -> list[dict]:
    """The hand file of every top row (its :func:`hand_header` above it), and the report's
    details of each: the row's judge or full analysis (``analyses``) and where its files are."""
    details, files = [], []
    for _, r in head.iterrows():
        rk = int(r["rank"])
        files.append((rk, hands[r["key"]], hand_header(space, seed, rk, r, command)))
        d = dict(analyses.get(r["key"]) or {})
        d.update(rank=rk, key=r["key"], figure=figure_path(rk), hand=hand_path(rk), dexterity=r["dexterity"],
                 stage=r["stage"], verified=bool(r["verified"]))
        details.append(d)
    tables.write_hands(files, out)
    return details


def write_outputs(ranked: pd.DataFrame, out: Path, title: str, counts: dict, details: list[dict],
                  warning: str | None = None, summary: str | None = None, images: tuple = (),
                  report: bool = True) -> None:
    """``ranked.csv``, ``ranked.parquet``, ``ranked.md`` and (with ``report``) ``report.html``:
    ``summary`` (a line) and ``images`` (``(file, alt text)`` pairs) lead them when given."""
    tables.write_tables(ranked, out)
    tables.write_markdown(ranked, out, title, counts, warning=warning, summary=summary)
    if report:
        html.write_report(ranked, out, title, counts, details, warning=warning, summary=summary, images=images)


def versions() -> dict:
    """The versions of handsearch and the libraries its outputs depend on (from the
    installed packages' metadata: importing matplotlib for its version costs a fifth of a
    second)."""
    from importlib.metadata import PackageNotFoundError, version

    def of(name: str) -> str:
        try:
            return version(name)
        except PackageNotFoundError:
            return "unknown"

    return {"handsearch": of("handsearch"), "python": platform.python_version(),
            **{m: of(m) for m in ("numpy", "pandas", "pyarrow", "matplotlib")}}
