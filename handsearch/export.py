"""Write a run's outputs: ranked tables, report, hand files, drawings, manifest.

Files (documented column by column in ``results/README.md``)::

    ranked.csv  ranked.parquet  ranked.md  report.html  manifest.json
    hands/rank-0001.yaml ...    figures/rank-0001.png ...

Drawings use matplotlib's Agg backend and the report has no network references.
``ranked.csv`` depends only on the rows (never on timings, paths or the number of jobs).
"""

from __future__ import annotations

import html
import json
import os
from pathlib import Path

import numpy as np
import pandas as pd

from .load import dump_hand
from .spec import HandSpec, JointType, as_float

__all__ = ["write_tables", "write_markdown", "write_report", "write_hands", "draw_hand", "write_manifest", "atomic_write"]

MD_ROWS = 30
MD_COLUMNS = (
    "rank", "key", "object_dof", "controllable_dof", "uncontrollable_dof", "idle_dof",
    "n_joints", "n_actuators", "primitives_met", "primitives", "reference_singular",
    "dexterity", "motion", "feasible",
)


def atomic_write(path: Path, data: str | bytes) -> None:
    """Write a file via a temporary name and ``os.replace`` (no half-written files)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    if isinstance(data, str):
        tmp.write_text(data, encoding="utf-8")
    else:
        tmp.write_bytes(data)
    os.replace(tmp, path)


def write_tables(df: pd.DataFrame, out: Path) -> None:
    """``ranked.csv`` and ``ranked.parquet`` (same rows, same columns)."""
    atomic_write(out / "ranked.csv", df.to_csv(index=False, lineterminator="\n"))
    tmp = out / "ranked.parquet.tmp"
    df.to_parquet(tmp, index=False)
    os.replace(tmp, out / "ranked.parquet")


def _cell(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    return str(v)


def _md_cell(v) -> str:
    return _cell(v).replace("|", "\\|")


def write_markdown(df: pd.DataFrame, out: Path, title: str, counts: dict, rows: int = MD_ROWS) -> None:
    cols = [c for c in MD_COLUMNS if c in df.columns]
    lines = [f"# {title}", ""]
    lines.append(
        f"{counts.get('raw', '?')} raw option combinations, {counts.get('candidates', '?')} candidate layouts, "
        f"{counts.get('unique', '?')} unique after palm symmetries; {counts.get('screened', len(df))} screened, "
        f"{counts.get('feasible', '?')} feasible, top {counts.get('full', 0)} fully analysed."
    )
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


def draw_hand(hand: HandSpec, path: Path, title: str = "") -> None:
    """PNG drawing of a hand at its reference pose: 3-D view and top view (Agg backend)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(8, 4), dpi=90)
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    L = hand.length_scale()
    pts_all = []
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    marker = {JointType.R: "o", JointType.P: "s", JointType.H: "D", JointType.C: "^", JointType.U: "P", JointType.S: "*"}
    for i, f in enumerate(hand.fingers):
        col = colors[i % len(colors)]
        chain = [as_float(j.point) for j in f.joints if j.point is not None] + [as_float(f.contact.point)]
        if f.joints and f.joints[0].point is not None:
            base = as_float(f.joints[0].point)
            chain = [np.array([base[0], base[1], 0.0])] + chain
        P = np.array(chain)
        pts_all.append(P)
        ax3.plot(P[:, 0], P[:, 1], P[:, 2], "-", color=col, lw=2)
        ax2.plot(P[:, 0], P[:, 1], "-", color=col, lw=2, alpha=0.6)
        for j in f.joints:
            if j.point is None:
                continue
            q = as_float(j.point)
            ax3.scatter(*q, color=col, marker=marker[j.type], s=40)
            ax2.scatter(q[0], q[1], color=col, marker=marker[j.type], s=40)
            for a in j.axes:
                u = as_float(a)
                u = u / np.linalg.norm(u) * 0.12 * L
                seg = np.array([q - u, q + u])
                ax3.plot(seg[:, 0], seg[:, 1], seg[:, 2], color="k", lw=1)
                ax2.plot(seg[:, 0], seg[:, 1], color="k", lw=1)
            ax3.text(*q, f" {j.name}", fontsize=7)
        c = as_float(f.contact.point)
        ax3.scatter(*c, color=col, marker="x", s=50)
        ax3.text(*c, f" {f.contact.name}", fontsize=7)
        ax2.scatter(c[0], c[1], color=col, marker="x", s=50)
    O = as_float(hand.reference)
    ax3.scatter(*O, color="k", marker="*", s=60)
    ax3.text(*O, " O", fontsize=8)
    ax2.scatter(O[0], O[1], color="k", marker="*", s=60)
    allp = np.vstack(pts_all + [O[None]])
    r = max(np.abs(allp[:, :2]).max(), 1.0) * 1.3
    t = np.linspace(0, 2 * np.pi, 100)
    ax3.plot(r * np.cos(t), r * np.sin(t), 0 * t, color="0.7", lw=1)
    ax2.plot(r * np.cos(t), r * np.sin(t), color="0.7", lw=1)
    ax3.set_xlim(-r, r)
    ax3.set_ylim(-r, r)
    ax3.set_zlim(0, max(allp[:, 2].max() * 1.1, 1.0))
    ax3.set_xlabel("x")
    ax3.set_ylabel("y")
    ax3.set_zlabel("z")
    ax2.set_aspect("equal")
    ax2.set_xlabel("x")
    ax2.set_ylabel("y")
    ax2.set_title("top view", fontsize=9)
    fig.suptitle(title or hand.name, fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def _derivation_html(steps: list) -> str:
    """The derivation as the CLI prints it: each step's chain of equal forms and rules."""
    if not steps:
        return "<p><em>No derivation (numeric description only).</em></p>"
    items = []
    for s in steps:
        if not isinstance(s, dict):
            items.append(f"<li>{html.escape(str(s))}</li>")
            continue
        lines = []
        for k, c in enumerate(s.get("chain", [])):
            lead = f"{s.get('label', '')} = " if k == 0 else "   = "
            lines.append(html.escape(lead + c["expression"]))
            if k:
                lines.append("<span class='rule'>" + html.escape(f"     [{c['rule']}]") + "</span>")
        what = f"{s.get('operation', '')} reduction, fingers {', '.join(s.get('fingers', []))}"
        if s.get("locked"):
            what += ", actuated joints locked"
        items.append(
            f"<li><b>{html.escape(s.get('label', ''))}</b> ({html.escape(what)})<pre>" + "\n".join(lines)
            + f"</pre>dimension {s.get('dim')}; verdict <b>{html.escape(str(s.get('verdict', '')))}</b></li>"
        )
    return "<ol class='deriv'>" + "".join(items) + "</ol>"


def write_report(df: pd.DataFrame, out: Path, title: str, counts: dict, details: list[dict]) -> None:
    """``report.html``: summary, top table and, per top layout, drawing and analysis."""
    cols = [c for c in MD_COLUMNS if c in df.columns]
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = []
    for _, r in df.head(MD_ROWS).iterrows():
        body.append("<tr>" + "".join(f"<td>{html.escape(_cell(r[c]))}</td>" for c in cols) + "</tr>")
    sections = []
    for d in details:
        a = d.get("analysis", {})
        prims = "".join(
            f"<li>{html.escape(p['name'])} {html.escape(p['motion'])}: {'met' if p['met'] else 'not met'} "
            f"(contained: {html.escape(p['contained'])}, uncontrollable overlap {p['uncontrollable_overlap']})</li>"
            for p in d.get("primitive_results", [])
        )
        sections.append(
            f"<section><h2>#{d['rank']}: <code>{html.escape(d['key'])}</code></h2>"
            f"<img src='{html.escape(d['figure'])}' alt='layout drawing'>"
            f"<p>object DOF {a.get('object_dof')}, uncontrollable DOF {a.get('uncontrollable_dof')} "
            f"({html.escape(str(a.get('uncontrollable_motion', '')))}), idle DOF {a.get('idle_dof')}, "
            f"CGK mobility {a.get('cgk_mobility')}, reference singular {a.get('reference_singular')}, "
            f"dexterity {d.get('dexterity')}</p>"
            f"<p>motion <b>{html.escape(str(a.get('motion', '')))}</b> — verdict {html.escape(str(a.get('motion_verdict', '')))}</p>"
            f"<p>actuated: {html.escape(' '.join(a.get('actuated', [])))}; hand file "
            f"<code>{html.escape(d['hand'])}</code></p>"
            f"<h3>primitives</h3><ul>{prims or '<li>none targeted</li>'}</ul>"
            f"<h3>derivation</h3>{_derivation_html(a.get('derivation', []))}</section>"
        )
    summary = html.escape(
        f"{counts.get('raw')} raw option combinations, {counts.get('candidates')} candidates, "
        f"{counts.get('unique')} unique layouts; {counts.get('screened')} screened, "
        f"{counts.get('feasible')} feasible, {counts.get('full')} fully analysed."
    )
    doc = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;max-width:1500px;margin:auto;padding:0 1em}}
table{{border-collapse:collapse;font-size:12px}} .wide{{overflow-x:auto}}
td,th{{border:1px solid #ccc;padding:2px 5px;white-space:nowrap}} section{{border-top:1px solid #999;margin-top:1em}}
code{{font-size:12px}} .deriv{{font-size:12px}} pre{{background:#f6f6f6;padding:4px;overflow-x:auto}}
.rule{{color:#666}}</style></head><body>
<h1>{html.escape(title)}</h1><p>{summary}</p>
<div class="wide"><table><tr>{head}</tr>{''.join(body)}</table></div>
{''.join(sections)}
</body></html>
"""
    atomic_write(out / "report.html", doc)


def write_manifest(out: Path, manifest: dict) -> None:
    atomic_write(out / "manifest.json", json.dumps(manifest, indent=2, sort_keys=True, default=str) + "\n")
