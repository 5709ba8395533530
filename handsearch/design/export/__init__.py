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
>>> print(hand_header(sp, 0, 7, row, "handsearch search", out="results/quickstart"))
rank 7 of quickstart (search_spaces/quickstart.yaml), handsearch search, seed 0
key 0:RR(t,t)/40/point
object DOF 3, uncontrollable DOF 0, primitives met: none
analyse again: handsearch analyze results/quickstart/hands/rank-0007.yaml
>>> figure_path(7), hand_path(7)
('figures/rank-0007.png', 'hands/rank-0007.yaml')
"""

from __future__ import annotations

import os
import platform
import shlex
from pathlib import Path
from typing import NamedTuple

import pandas as pd

from handsearch.design.space import Space
from handsearch.model.spec import HandSpec
from handsearch.report import drawings, html, tables, view3d

__all__ = ["DrawTask", "draw", "draw_tasks", "figure_path", "hand_header", "hand_path", "motions", "versions",
           "write_outputs", "write_top"]


class DrawTask(NamedTuple):
    """One drawing of a top layout (run in a worker: :func:`draw`): what the layout does
    besides the hand -- the ``(name, motion)`` of each primitive it meets, its uncontrollable
    motion's expression (``None``: unknown, found at the reference pose; ``""``: none) and a
    line of its figures (``note``) -- is optional."""

    hand: HandSpec
    path: Path
    title: str
    primitives: tuple[tuple[str, str], ...] = ()
    uncontrollable: str | None = None
    note: str = ""


def figure_path(rank: int) -> str:
    """A top row's drawing, relative to the output folder."""
    return f"figures/rank-{rank:04d}.png"


def hand_path(rank: int) -> str:
    """A top row's hand file, relative to the output folder."""
    return f"hands/rank-{rank:04d}.yaml"


def hand_header(space: Space, seed: int, rank: int, row, command: str | None = None,
                out: str | Path | None = None) -> str:
    """The comment at the head of a top row's hand file (``command``: the one that ran, when
    it is not ``enumerate``).  Its ``analyse again`` command runs from where the run was
    started: the hand file under the output folder ``out``, relative to the current
    directory (absolute when ``out`` is not under it; without ``out``, relative to it)."""
    how = f", {command}" if command else ""
    return (f"rank {rank} of {space.name} ({space.source}){how}, seed {seed}\nkey {row['key']}\n"
            f"object DOF {row['object_dof']}, uncontrollable DOF {row['uncontrollable_dof']}, "
            f"primitives met: {row['primitives'] or 'none'}\n"
            f"analyse again: handsearch analyze {shlex.quote(_from_here(out, hand_path(rank)))}")


def _from_here(out: str | Path | None, rel: str) -> str:
    """``out / rel`` as typed from the current directory: relative when under it, else absolute."""
    if out is None:
        return rel
    p = Path(out) / rel
    try:
        here = os.path.relpath(p)
    except ValueError:  # another drive (Windows)
        return str(p.absolute())
    return str(p.absolute()) if Path(here).parts[:1] == ("..",) else Path(here).as_posix()


def draw(task: DrawTask) -> None:
    drawings.draw_hand(task.hand, task.path, task.title, task.primitives, task.uncontrollable, task.note)


def _draw_info(row: dict, motions: dict[str, str]) -> dict:
    """A row's primitives met (by name, their motions from ``motions`` or the library), its
    uncontrollable motion and figures.  The uncontrollable axis is found from the hand at the
    reference pose (``None``), not read from the row's ``uncontrollable_motion``: that is
    filled only once the full analysis is done, and a drawing queued before it must be the
    same as one drawn after (``""``: no uncontrollable DOF, none drawn)."""
    from handsearch.design.space.library import LIBRARY

    names = [n for n in str(row.get("primitives") or "").split(";") if n]
    prims = tuple((n, motions.get(n) or (LIBRARY[n].motion if n in LIBRARY else "")) for n in names)
    unc_dof = row.get("uncontrollable_dof")
    unc = None if unc_dof is None or str(unc_dof) == "" or int(unc_dof) > 0 else ""
    figs = [f"{label} {row[c]}" for c, label in (("object_dof", "object DOF"), ("controllable_dof", "controllable"),
                                                   ("uncontrollable_dof", "uncontrollable"),
                                                   ("n_actuators", "actuators")) if c in row]
    return {"primitives": prims, "uncontrollable": unc, "note": ", ".join(figs)}


def _view_info(row: dict, motions: dict[str, str]) -> dict:
    """:func:`_draw_info` for the report's 3-D view, written once the top is analysed: the
    row's own uncontrollable motion when it has one (no numeric search for its axis)."""
    info = _draw_info(row, motions)
    if info["uncontrollable"] is None and row.get("uncontrollable_motion"):
        info["uncontrollable"] = str(row["uncontrollable_motion"])
    return info


def draw_tasks(head: pd.DataFrame, hands: dict[str, HandSpec], out: Path,
               motions: dict[str, str] | None = None) -> list[DrawTask]:
    """The drawings of the top rows ``head``, their hands by key; ``motions``: the space's
    primitives' expressions by name (default: the library's)."""
    return [DrawTask(hands[r["key"]], Path(out) / figure_path(int(r["rank"])), f"#{int(r['rank'])} {r['key']}",
                     **_draw_info(r, motions or {}))
            for r in head.to_dict("records")]


def motions(space: Space) -> dict[str, str]:
    """The space's primitives' expressions by name (what the drawings and 3-D views draw)."""
    return {p.name: p.motion for p in space.primitives}


def write_top(head: pd.DataFrame, hands: dict[str, HandSpec], analyses: dict[str, dict], space: Space,
              seed: int, out: Path, command: str | None = None) -> list[dict]:
    """The hand file of every top row (its :func:`hand_header` above it), and the report's
    details of each: the row's judge or full analysis (``analyses``), where its files are, and
    its rotatable 3-D view (``view3d``, an HTML fragment: :func:`handsearch.report.view3d.scene_html`)."""
    details, files = [], []
    prims = motions(space)
    for r in head.to_dict("records"):
        rk = int(r["rank"])
        files.append((rk, hands[r["key"]], hand_header(space, seed, rk, r, command, out)))
        d = dict(analyses.get(r["key"]) or {})
        d.update(rank=rk, key=r["key"], figure=figure_path(rk), hand=hand_path(rk), dexterity=r["dexterity"],
                 stage=r["stage"], verified=bool(r["verified"]),
                 view3d=view3d.scene_html(hands[r["key"]], f"#{rk} {r['key']}", _view_info(r, prims)))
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
