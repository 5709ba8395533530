"""The HTML report of a run: the ranked table, drawings and derivations of the top.

Self-contained (no network references): images are linked files beside it.
"""

from __future__ import annotations

import html
from pathlib import Path

import pandas as pd

from handsearch.core.files import atomic_write
from handsearch.report.tables import MD_COLUMNS, MD_ROWS, format_cell

__all__ = ["write_report"]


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


def _status(d: dict) -> str:
    """A warning paragraph for a top row that is not analysed in full (empty otherwise)."""
    if d.get("stage", "full") == "full":
        return ""
    why = "judged, not analysed in full" if d.get("verified") else \
        "not verified: figures and primitives are the screen's bounds"
    return f"<p class='warning'>stage <b>{html.escape(str(d.get('stage')))}</b>: {why}.</p>"


def write_report(df: pd.DataFrame, out: Path, title: str, counts: dict, details: list[dict],
                 warning: str | None = None, summary: str | None = None, images: tuple = ()) -> None:
    """``report.html``: the ``summary`` line and ``images`` (``(file, alt text)`` pairs) when
    given, the counts, the ``warning`` (if any), top table and, per top layout, drawing and
    analysis."""
    cols = [c for c in MD_COLUMNS if c in df.columns]
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = []
    for _, r in df.head(MD_ROWS).iterrows():
        body.append("<tr>" + "".join(f"<td>{html.escape(format_cell(r[c]))}</td>" for c in cols) + "</tr>")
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
            f"{_status(d)}<p>object DOF {a.get('object_dof')}, uncontrollable DOF {a.get('uncontrollable_dof')} "
            f"({html.escape(str(a.get('uncontrollable_motion', '')))}), idle DOF {a.get('idle_dof')}, "
            f"CGK mobility {a.get('cgk_mobility')}, reference singular {a.get('reference_singular')}, "
            f"dexterity {d.get('dexterity')}</p>"
            f"<p>motion <b>{html.escape(str(a.get('motion', '')))}</b> — "
            f"verdict {html.escape(str(a.get('motion_verdict', '')))}</p>"
            f"<p>actuated: {html.escape(' '.join(a.get('actuated', [])))}; hand file "
            f"<code>{html.escape(d['hand'])}</code></p>"
            f"<h3>primitives</h3><ul>{prims or '<li>none targeted</li>'}</ul>"
            f"<h3>derivation</h3>{_derivation_html(a.get('derivation', []))}</section>"
        )
    counted = html.escape(
        f"{counts.get('raw')} raw option combinations, {counts.get('candidates')} candidates, "
        f"{counts.get('unique')} unique layouts; {counts.get('screened')} screened, "
        f"{counts.get('feasible')} feasible, {counts.get('full')} fully analysed."
    )
    lead = f"<p>{html.escape(summary)}</p>" if summary else ""
    if images:
        lead += "<p>" + "".join(f"<img src='{html.escape(f)}' alt='{html.escape(a)}'>" for f, a in images) + "</p>"
    warn = f"<p class='warning'><b>Warning:</b> {html.escape(warning)}.</p>" if warning else ""
    doc = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;max-width:1500px;margin:auto;padding:0 1em}}
table{{border-collapse:collapse;font-size:12px}} .wide{{overflow-x:auto}}
td,th{{border:1px solid #ccc;padding:2px 5px;white-space:nowrap}} section{{border-top:1px solid #999;margin-top:1em}}
code{{font-size:12px}} .deriv{{font-size:12px}} pre{{background:#f6f6f6;padding:4px;overflow-x:auto}}
.rule{{color:#666}} .warning{{background:#fff3cd;border:1px solid #e0b000;padding:4px}}</style></head><body>
<h1>{html.escape(title)}</h1>{lead}<p>{counted}</p>{warn}
<div class="wide"><table><tr>{head}</tr>{''.join(body)}</table></div>
{''.join(sections)}
</body></html>
"""
    atomic_write(out / "report.html", doc)
