"""The HTML report of a run: the answer, the ranked table, drawings and derivations of the top.

It opens with the space's question (its ``description``) and the answer per target
primitive, the ranking rule in a sentence and a layouts x primitives matrix; then the
table (ties share a place, ``=1``), its legend, and per top layout its drawing, what it
does in words (the sentences ``handsearch analyze`` prints), its primitives and derivation.
Every sentence is made from the table, the analyses and ``table.attrs`` (``ranking``: the
order it was sorted by; ``run``: the space and seed, :func:`handsearch.design.ranking.run_context`).

Self-contained (no network references): images are linked files beside it.
"""

from __future__ import annotations

import html
from pathlib import Path

import pandas as pd

from handsearch.core.files import atomic_write
from handsearch.report import view3d
from handsearch.report.tables import (
    MARKS,
    MD_ROWS,
    RANGE_LEGEND,
    answer_lines,
    configurations,
    default_of,
    display_rows,
    place_texts,
    primitive_names,
    primitive_states,
    provisional,
    range_shown,
    rows_line,
    rule_sentence,
    stage_legend,
)

__all__ = ["RANGE_DRAWINGS", "how_checked", "range_lines", "verdict_text", "write_report"]

RANGE_DRAWINGS = 10  #: top layouts drawn at the ends of their ranges (one figure each)

_VERDICTS = {
    "finite": "holds for finite displacements, checked numerically",
    "first-order": "only the tangent spaces agree: it holds to first order, not for finite motion",
    "no": "the numeric check rejects it",
    "numeric": "a numeric description only (no exact product of subgroups was found or checked)",
    "inconclusive": "undecided: the hand is too close to a singular pose at the reference",
    "failed": "the analysis failed",
}


def verdict_text(v: str) -> str:
    """A verdict in words (``finite``: holds for finite displacements, checked numerically)."""
    return f"{v}: {_VERDICTS[v]}" if v in _VERDICTS else str(v)


def how_checked(seed) -> str:
    """How verdicts and figures were checked: the numeric check's directions, sample sizes,
    tolerance and seed, and the generic configurations behind the figures (read from
    :mod:`handsearch.engine.check` and :func:`handsearch.engine.numeric.figures`)."""
    from handsearch.engine import check

    d = default_of(check.check, "directions") or "several"
    dp = default_of(check.contained_in_motion, "directions") or "fewer"
    sc = check.SCALES
    s = f"seed {seed}" if seed is not None else "the run's seed (manifest.json)"
    return (f"Verdicts are numeric checks, not proofs: near the reference pose, points of the claimed motion in {d} "
            f"random directions at {len(sc)} shrinking sizes ({sc[0]:g} to {sc[-1]:g}, scaled units; smaller near "
            f"a singular pose) must be reached by the fingers, and the object's own motions in {d} random "
            f"directions must be points of the claim, every residual below {check.FINITE_TOL:g} ({s}); 'finite' "
            f"means both hold at every size. A primitive's 'contained' is the first half alone, in {dp} directions. "
            f"The DOF figures are the most frequent over {configurations()} (generic, {s}).")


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
    if d.get("stage") == "failed":
        why = f"the analysis failed ({d.get('failure') or 'manifest.json says why'}); the figures are the screen's"
    return f"<p class='warning'>stage <b>{html.escape(str(d.get('stage')))}</b>: {html.escape(why)}.</p>"


def _primitive_item(p: dict) -> str:
    """One primitive of an analysed layout, its reason in words."""
    k = int(p["uncontrollable_overlap"])
    c = p["contained"]
    if p["met"]:
        why = "met: the object can make this motion and the motors drive all of it"
    elif p.get("range_short"):
        why = ("not met: the object can make this motion and the motors drive it, but not as far as the space "
               "requires (min_range or min_workspace) within the joint limits")
    elif c == "finite" and k:
        why = (f"not met: the object can make this motion, but the motors cannot drive it ({k} of its directions "
               f"{'stays' if k == 1 else 'stay'} free with the actuators locked)")
    elif c == "first-order":
        why = "not met: only to first order (the directions are there at the reference, the finite motion is not)"
    else:
        why = "not met: the object cannot make this motion"
    return (f"<li><b>{html.escape(p['name'])}</b> {html.escape(p['motion'])}: {html.escape(why)} "
            f"<span class='rule'>(contained: {html.escape(c)}, uncontrollable overlap {k})</span></li>")


def _does_html(a: dict) -> str:
    """What a fully analysed layout does, in the sentences ``handsearch analyze`` prints."""
    if not a:
        return "<p><em>Motion not analysed (only the top rows at stage full are).</em></p>"
    m, md = str(a.get("motion", "")), str(a.get("motion_description", "") or "")
    u, ud = str(a.get("uncontrollable_motion", "")), str(a.get("uncontrollable_description", "") or "")
    out = (f"<p class='does'>The object can make <b>{html.escape(md or m)}</b>: {a.get('object_dof')} DOF, "
           f"<code>{html.escape(m)}</code> (verdict {html.escape(verdict_text(str(a.get('motion_verdict', ''))))})."
           "</p>")
    if int(a.get("uncontrollable_dof") or 0):
        out += (f"<p class='does'>With the actuators locked it can still make <b>{html.escape(ud or u)}</b>: "
                f"{a.get('uncontrollable_dof')} DOF, <code>{html.escape(u)}</code> (verdict "
                f"{html.escape(verdict_text(str(a.get('uncontrollable_verdict', ''))))}) -- motion the motors "
                "cannot drive.</p>")
    else:
        out += f"<p class='does'>With the actuators locked the object cannot move (<code>{html.escape(u)}</code>).</p>"
    if int(a.get("idle_dof") or 0):
        out += f"<p class='does'>{a.get('idle_dof')} finger motion(s) leave the object still (idle DOF).</p>"
    return out


def _end_text(e: dict | None) -> str:
    e = e or {}
    if e.get("reason") == "limit" and e.get("joint"):
        return f"{e['joint']} {e.get('bound') or ''} limit".strip()
    return str(e.get("reason", "?"))


def range_lines(ranges: dict) -> list[str]:
    """One line per primitive of a layout's ranges (the engine's JSON, by primitive), as
    ``handsearch analyze --ranges`` prints them: ``twist  −23.1° … +31.4°  (ends: B2 upper
    limit; reach)``; a multi-dimensional primitive: its generators and workspace.

    >>> range_lines({"lift": {"unit": "mm", "minus": -2.5, "plus": 4.0, "ends": {"minus": {"reason": "reach"},
    ...              "plus": {"reason": "limit", "joint": "A1", "bound": "upper"}}}})
    ['lift  −2.5 mm … +4 mm  (ends: reach; A1 upper limit)']
    """
    def one(label: str, r: dict) -> str:
        u = "°" if r.get("unit") == "deg" else f" {r.get('unit', '')}"
        lo, hi = float(r.get("minus") or 0.0), float(r.get("plus") or 0.0)
        ends = r.get("ends") or {}
        return (f"{label}  {lo:+.4g}{u} … {hi:+.4g}{u}".replace("-", "−") +
                f"  (ends: {_end_text(ends.get('minus'))}; {_end_text(ends.get('plus'))})")

    out = []
    for name, r in ranges.items():
        if "generators" in r:
            out += [one(f"{name} {g.get('generator', '')}", g) for g in r["generators"]]
            w = r.get("workspace")
            if w:
                out.append(f"{name} workspace  {float(w.get('value', 0)):.4g} {w.get('unit', '')}")
        else:
            out.append(one(name, r))
    return out


def _ranges_html(d: dict) -> str:
    """The ranges of a layout (its judge's), and its drawing at their ends when drawn."""
    rr = d.get("range_results")
    if not rr:
        return ""
    items = "".join(f"<li><code>{html.escape(x)}</code></li>" for x in range_lines(rr))
    pic = (f"<p><img src='{html.escape(d['range_figure'])}' alt='the layout at the ends of its ranges'></p>"
           if d.get("range_figure") else "")
    return ("<h3>how far it goes (ranges within the joint limits)</h3>"
            "<p class='rule'>the judge's full-precision continuation; every end is drawn at its witness "
            f"(the joint values there, in the hand file's joint names)</p><ul>{items}</ul>{pic}")


def _draw_ranges(out: Path, details: list[dict]) -> None:
    """Each of the first :data:`RANGE_DRAWINGS` layouts with ranges drawn at their ends
    (``figures/ranges-rank-NNNN.png``, from its hand file): sets ``range_figure``."""
    from handsearch.model.handfile import load_hand
    from handsearch.report.range_drawings import draw_range_ends

    for d in [d for d in details if d.get("range_results")][:RANGE_DRAWINGS]:
        hand_file = Path(out) / str(d.get("hand", ""))
        if not hand_file.is_file():
            continue
        rel = f"figures/ranges-rank-{int(d['rank']):04d}.png"
        if draw_range_ends(load_hand(hand_file), d["range_results"], Path(out) / rel,
                           f"#{d['rank']}: the reference pose and the ends of its ranges"):
            d["range_figure"] = rel


def _section(d: dict, place: str, note: str) -> str:
    a = d.get("analysis", {})
    prims = "".join(_primitive_item(p) for p in d.get("primitive_results", []))
    tie = f"<p class='tie'>{html.escape(note)}</p>" if note else ""
    return (
        f"<section><h2>#{d['rank']} (place {html.escape(place)}): <code>{html.escape(d['key'])}</code></h2>{tie}"
        f"<img src='{html.escape(d['figure'])}' alt='layout drawing'>{_ranges_html(d)}{d.get('view3d', '')}"
        f"{_status(d)}{_does_html(a)}<p>object DOF {a.get('object_dof', 'not analysed')}, uncontrollable DOF "
        f"{a.get('uncontrollable_dof', 'not analysed')}, idle DOF {a.get('idle_dof', 'not analysed')}, "
        f"CGK mobility {a.get('cgk_mobility', 'not analysed')}, reference singular "
        f"{a.get('reference_singular', 'not analysed')}, dexterity {d.get('dexterity')}</p>"
        f"<p>actuated: {html.escape(' '.join(a.get('actuated', [])) or 'not analysed')}; hand file "
        f"<code>{html.escape(d['hand'])}</code></p>"
        f"<h3>primitives</h3><ul>{prims or '<li>not judged</li>'}</ul>"
        f"<h3>derivation</h3>{_derivation_html(a.get('derivation', []))}</section>"
    )


def _counts_line(counts: dict) -> str:
    """The counts that are known (a search of a continuous space has no raw/candidate counts)."""
    parts = []
    for k, what in (("raw", "raw option combinations"), ("candidates", "candidates"), ("unique", "unique layouts")):
        if isinstance(counts.get(k), int):
            parts.append(f"{counts[k]:,} {what}")
    seen = f"{counts.get('screened', 0):,} " + ("distinct layouts evaluated" if "distinct" in counts else "screened")
    rest = f"{seen}, {counts.get('feasible', 0):,} feasible, {counts.get('full', 0):,} fully analysed."
    return (", ".join(parts) + "; " if parts else "") + rest


def _matrix(df: pd.DataFrame, rows: int, details: list[dict]) -> str:
    """The layouts x primitives matrix (:data:`MARKS`): the analysed top and every other row
    of the first ``rows`` that meets a primitive or may (the rows left out meet none)."""
    names = primitive_names(df)
    if not names or not len(df):
        return ""
    head = df.head(rows)
    states = primitive_states(head, details)
    places = place_texts(df, len(head))
    prov = provisional(df)
    keep = [i for i in range(len(head)) if i < len(details) or any(states[n][i] != "no" for n in names)]
    th = "".join(f"<th>{html.escape(n)}</th>" for n in names)
    body = []
    for i in keep:
        r = head.iloc[i]
        cells = "".join(f"<td class='m-{states[n][i]}' title='{html.escape(MARKS[states[n][i]][1])}'>"
                        f"{MARKS[states[n][i]][0]}</td>" for n in names)
        stage = str(r.get("stage", "")) + (", provisional" if prov[i] else "")
        body.append(f"<tr><td>{html.escape(places[i])}</td><td class='k'><code>{html.escape(str(r['key']))}</code>"
                    f"</td><td>{html.escape(stage)}</td>{cells}"
                    f"<td class='note'>{html.escape(str(r.get('tie_note', '') or ''))}</td></tr>")
    left = len(head) - len(keep)
    among = f"of the first {len(head):,} (of {len(df):,}) " if len(head) < len(df) else ""
    what = (f"The analysed top and every other row {among}that meets a primitive or may: {len(keep):,} rows"
            + (f"; the other {left:,} meet none." if left else "."))
    return (f"<h3>Layouts x primitives</h3><p>{html.escape(what)}</p><table class='matrix'><tr><th>place</th>"
            f"<th>key</th><th>stage</th>{th}<th>tie note</th></tr>{''.join(body)}</table>")


def _legend(df: pd.DataFrame, seed) -> str:
    seen = set(df["stage"].astype(str)) if "stage" in df.columns else set()
    stages = "".join(f"<li><b>{html.escape(s)}</b>: {html.escape(t)}</li>" for s, t in stage_legend()
                     if s in seen or s != "failed")
    marks = "".join(f"<li><b>{m}</b> {html.escape(t)}</li>" for m, t in MARKS.values())
    return (
        "<div class='legend'><h3>Legend</h3><ul>"
        f"<li>stage (how far a row was checked):<ul>{stages}</ul></li>"
        f"<li>primitive marks:<ul>{marks}</ul></li>"
        "<li><b>place</b> <code>=1</code>: tied with the other rows at =1 -- equal on every ranking criterion; "
        "tie_note says what tells them apart. <b>rank</b> keeps the order and the file names "
        "(hands/rank-0002.yaml).</li>"
        "<li><b>provisional</b>: not verified, yet ranked above a verified row; its screen figures are upper "
        "bounds, so it may fall when judged.</li>"
        "<li><b>not analysed</b>: the motion is analysed for the top rows only (stage full).</li>"
        + (f"<li><b>range</b> columns: {html.escape(RANGE_LEGEND)}.</li>" if range_shown(df) else "")
        + f"<li>{html.escape(how_checked(seed))}</li>"
        "</ul></div>"
    )


def write_report(df: pd.DataFrame, out: Path, title: str, counts: dict, details: list[dict],
                 warning: str | None = None, summary: str | None = None, images: tuple = ()) -> None:
    """``report.html``: the ``summary`` line when given, the counts, the ``warning`` (if any);
    the question and its answer, the ranking rule and the primitives matrix; the ``images``
    (``(file, alt text)`` pairs); the top table and its legend; per top layout (``details``)
    drawing, what it does, primitives and derivation."""
    ctx = df.attrs.get("run") or {}
    seed = ctx.get("seed")
    details = [dict(d) for d in details]
    _draw_ranges(out, details)
    header, rows = display_rows(df, MD_ROWS, details, marks=False)  # the marks: the matrix above it
    head = "".join(f"<th>{html.escape(c)}</th>" for c in header)
    prov = header.index("stage") if "stage" in header else -1
    body = []
    for cells in rows:
        tds = "".join(f"<td class='provisional'>{html.escape(c)}</td>" if k == prov and c.endswith("provisional")
                      else f"<td>{html.escape(c)}</td>" for k, c in enumerate(cells))
        body.append(f"<tr>{tds}</tr>")
    info = df.head(max(len(details), 1))
    places = dict(zip(info["key"], place_texts(df, len(info)))) if len(info) else {}
    notes = dict(zip(info["key"], info["tie_note"])) if "tie_note" in info.columns else {}
    sections = [_section(d, places.get(d["key"], str(d["rank"])), str(notes.get(d["key"], "") or ""))
                for d in details]
    lead = f"<p>{html.escape(summary)}</p>" if summary else ""
    pics = ("<p>" + "".join(f"<img src='{html.escape(f)}' alt='{html.escape(a)}'>" for f, a in images) + "</p>"
            if images else "")
    warn = f"<p class='warning'><b>Warning:</b> {html.escape(warning)}.</p>" if warning else ""
    question = (f"<p class='question'><b>Question</b> (the space's description): {html.escape(ctx['description'])}"
                "</p>") if ctx.get("description") else ""
    answers = "".join(f"<li>{html.escape(a)}</li>" for a in answer_lines(df, counts, details, ctx))
    answer = (f"<section class='answer'><h2>Answer</h2>{question}"
              + (f"<ul>{answers}</ul>" if answers else "<p>The space targets no primitive.</p>")
              + f"<p class='rule-sentence'><b>Ranking:</b> {html.escape(rule_sentence(df))}</p>"
              + _matrix(df, MD_ROWS, details) + "</section>")
    doc = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;max-width:1500px;margin:auto;padding:0 1em}}
table{{border-collapse:collapse;font-size:12px}} .wide{{overflow-x:auto}}
td,th{{border:1px solid #ccc;padding:2px 5px;white-space:nowrap}} section{{border-top:1px solid #999;margin-top:1em}}
code{{font-size:12px}} .deriv{{font-size:12px}} pre{{background:#f6f6f6;padding:4px;overflow-x:auto}}
.rule{{color:#666}} .warning{{background:#fff3cd;border:1px solid #e0b000;padding:4px}}
.answer{{background:#f3f8ff;border:1px solid #9bc;padding:0 1em 1em}} .question{{font-size:15px}}
.matrix td{{text-align:center}} .matrix td.k{{text-align:left}}
.matrix td.note{{text-align:left;white-space:normal;min-width:30em;font-size:11px;color:#555}}
.m-met{{color:#070;font-weight:bold}} .m-screen{{color:#a60}}
.m-uncontrollable{{color:#b40}} .m-no{{color:#999}} .provisional{{background:#fff3cd}}
.legend{{font-size:13px}} .tie{{color:#555;font-style:italic}} img{{max-width:100%;height:auto}}</style></head><body>
<h1>{html.escape(title)}</h1>{lead}<p>{html.escape(_counts_line(counts))}</p>{warn}
{answer}{pics}
<h2>Ranked layouts</h2><p>{html.escape(rows_line(len(rows), len(df)))}</p>
<div class="wide"><table><tr>{head}</tr>{''.join(body)}</table></div>
{_legend(df, seed)}
{view3d.scene_script() if any(d.get('view3d') for d in details) else ''}{''.join(sections)}
</body></html>
"""
    atomic_write(out / "report.html", doc)
