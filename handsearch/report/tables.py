"""Write a run's tables: ranked CSV/Parquet/Markdown, hand files and the manifest.

Files (documented column by column in ``results/README.md``)::

    ranked.csv  ranked.parquet  ranked.md  report.html  manifest.json
    hands/rank-0001.yaml ...    figures/rank-0001.png ...

The report is :mod:`handsearch.report.html`, the drawings :mod:`handsearch.report.drawings`.
``ranked.csv`` depends only on the rows (never on timings, paths or the number of jobs).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from handsearch.core.files import atomic_parquet, atomic_write
from handsearch.model.handfile import dump_hand
from handsearch.model.spec import HandSpec

__all__ = ["MD_COLUMNS", "MD_ROWS", "format_cell", "write_hands", "write_manifest", "write_markdown", "write_tables"]

MD_ROWS = 30
MD_COLUMNS = (
    "rank", "key", "verified", "object_dof", "controllable_dof", "uncontrollable_dof", "idle_dof",
    "n_joints", "n_actuators", "primitives_met", "primitives", "reference_singular",
    "dexterity", "motion", "feasible",
)




def write_tables(df: pd.DataFrame, out: Path) -> None:
    """``ranked.csv`` and ``ranked.parquet`` (same rows, same columns)."""
    atomic_write(out / "ranked.csv", df.to_csv(index=False, lineterminator="\n"))
    atomic_parquet(df, out / "ranked.parquet")


def format_cell(v) -> str:
    """A table cell as text (booleans as yes/no)."""
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    return str(v)


def _md_cell(v) -> str:
    return format_cell(v).replace("|", "\\|")


def write_markdown(df: pd.DataFrame, out: Path, title: str, counts: dict, rows: int = MD_ROWS,
                   warning: str | None = None, summary: str | None = None) -> None:
    """``ranked.md``: the ``warning`` (if any), the ``summary`` line (default: the counts)
    and the first ``rows`` rows."""
    cols = [c for c in MD_COLUMNS if c in df.columns]
    lines = [f"# {title}", ""]
    if warning:
        lines += [f"> **Warning:** {warning}.", ""]
    lines.append(summary or (
        f"{counts.get('raw', '?')} raw option combinations, {counts.get('candidates', '?')} candidate layouts, "
        f"{counts.get('unique', '?')} unique after palm symmetries; {counts.get('screened', len(df))} screened, "
        f"{counts.get('feasible', '?')} feasible, top {counts.get('full', 0)} fully analysed."
    ))
    lines += ["", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.head(rows).iterrows():
        lines.append("| " + " | ".join(_md_cell(r[c]) for c in cols) + " |")
    lines.append("")
    atomic_write(out / "ranked.md", "\n".join(lines))


def write_hands(hands: list[tuple[int, HandSpec, str]], out: Path) -> list[str]:
    """``hands/rank-0001.yaml`` … (each re-analysable with ``handsearch analyze``)."""
    paths = []
    for rank, hand, header in hands:
        p = out / "hands" / f"rank-{rank:04d}.yaml"
        atomic_write(p, dump_hand(hand, header))
        paths.append(str(p.relative_to(out)))
    return paths








def write_manifest(out: Path, manifest: dict) -> None:
    atomic_write(out / "manifest.json", json.dumps(manifest, indent=2, sort_keys=True, default=str) + "\n")
