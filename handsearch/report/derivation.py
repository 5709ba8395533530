"""Derivations as plain text, Markdown or LaTeX, like the paper's equations (2)–(15).

Examples
--------
>>> from handsearch.model.handfile import load_hand
>>> from handsearch.analysis.analyze import analyze
>>> res = analyze(load_hand("search_spaces/hands/2F-2RR.yaml"))
>>> print(render_derivation(res, "text").splitlines()[0])
Derivation for 2F-2RR: graph of kinematic constraints with 6 nodes and 6 edges
>>> latex_expr("{G(y)}·{R(C1, c1c2)}")
'\\\\{\\\\mathbf{G}(\\\\boldsymbol{y})\\\\} \\\\cdot \\\\{\\\\mathbf{R}(C_{1}, \\\\widehat{\\\\boldsymbol{c_{1}c_{2}}})\\\\}'
"""  # noqa: E501

from __future__ import annotations

import re

__all__ = ["latex_expr", "render_derivation"]

_VERDICT = {
    "finite": "finite (checked numerically)",
    "first-order": "first-order only (checked numerically)",
    "no": "REJECTED by the numeric check",
    "numeric": "numeric description",
    "inconclusive": "inconclusive (too close to a singular pose to decide)",
}


def _graph_line(res) -> str:
    g = res.graph
    if g is None:
        return ""
    return f"graph of kinematic constraints with {g.number_of_nodes()} nodes and {g.number_of_edges()} edges"


def _title(step) -> str:
    what = {
        "serial": f"serial reduction of finger {', '.join(step.fingers)} (pairs {', '.join(step.inputs)})",
        "parallel": f"parallel reduction {step.inputs[0]} ∩ {step.inputs[1]} (fingers {', '.join(step.fingers)})",
    }[step.operation]
    return what


def _sub(name: str) -> str:
    return re.sub(r"([A-Za-z])(\d+)", r"\1_{\2}", name)


def _latex_arg(a: str) -> str:
    a = a.strip()
    if a in ("x", "y", "z"):
        return rf"\boldsymbol{{{a}}}"
    if re.fullmatch(r"[a-z]\d+[a-z]\d+", a):
        return rf"\widehat{{\boldsymbol{{{_sub(a)}}}}}"
    if re.fullmatch(r"[A-Za-z_]\w*", a):
        return _sub(a)
    return a


def latex_expr(expr: str) -> str:
    """LaTeX of a product in the paper's notation: ``{R(C1, c1c2)}`` → ``\\{\\mathbf{R}(C_1, …)\\}``."""

    def factor(m: re.Match) -> str:
        name, args = m.group(1), m.group(2)
        body = rf"\mathbf{{{name[0]}}}" + (f"_{{{name[1:]}}}" if len(name) > 1 else "")
        if args is not None:
            parts = re.split(r",\s*(?![^()]*\))", args)
            body += "(" + ", ".join(_latex_arg(p) for p in parts) + ")"
        return r"\{" + body + r"\}"

    out = re.sub(r"\{([A-Z][A-Z0-9]*)(?:\(((?:[^(){}]|\([^()]*\))*)\))?\}", factor, expr)
    return (out.replace("·", r" \cdot ").replace("∩", r" \cap ").replace("⊆", r" \subseteq ")
            .replace("⊂", r" \subset ").replace("⊊", r" \subsetneq ").replace("…", r"\dots"))


def _text(res) -> str:
    lines = [f"Derivation for {res.name}: {_graph_line(res)}"]
    section = None
    for s in res.derivation:
        sec = "locked" if s.locked else "motion"
        if sec != section:
            section = sec
            lines.append("")
            lines.append(
                "Object motion (all joints free):"
                if sec == "motion"
                else f"Uncontrollable motion (actuated joints {', '.join(res.actuated)} set to {{I}}):"
            )
        lines.append(f"  {s.label}: {_title(s)}")
        for k, (e, rule) in enumerate(s.chain):
            lead = f"    {s.label} = " if k == 0 else "       = "
            lines.append(f"{lead}{e}")
            if k:
                lines.append(f"         [{rule}]")
        lines.append(f"    dimension {s.dim}; verdict: {_VERDICT.get(s.verdict, s.verdict)}")
    lines.append("")
    lines.append(f"Result: object motion {res.motion}  ({_VERDICT.get(res.motion_verdict, res.motion_verdict)})")
    lines.append(
        f"        uncontrollable motion {res.uncontrollable_motion}  "
        f"({_VERDICT.get(res.uncontrollable_verdict, res.uncontrollable_verdict)})"
    )
    return "\n".join(lines)


def _md(res) -> str:
    lines = [f"## Derivation for {res.name}", "", f"The {_graph_line(res)}.", ""]
    section = None
    for s in res.derivation:
        sec = "locked" if s.locked else "motion"
        if sec != section:
            section = sec
            lines.append(
                "### Object motion"
                if sec == "motion"
                else f"### Uncontrollable motion (actuated joints {', '.join(res.actuated)} set to {{I}})"
            )
            lines.append("")
        lines.append(f"**{s.label}** — {_title(s)}")
        lines.append("")
        lines.append("| | expression | rule |")
        lines.append("|---|---|---|")
        for k, (e, rule) in enumerate(s.chain):
            lines.append(f"| {s.label if k == 0 else '='} | `{e}` | {rule if k else 'definition'} |")
        lines.append("")
        lines.append(f"Dimension {s.dim}; verdict: **{_VERDICT.get(s.verdict, s.verdict)}**.")
        lines.append("")
    lines.append(f"**Result.** Object motion `{res.motion}` ({_VERDICT.get(res.motion_verdict, res.motion_verdict)}); "
                 f"uncontrollable motion `{res.uncontrollable_motion}` "
                 f"({_VERDICT.get(res.uncontrollable_verdict, res.uncontrollable_verdict)}).")
    return "\n".join(lines)


_TEX_TEXT = {
    "\\": r"\textbackslash{}", "{": r"\{", "}": r"\}", "_": r"\_", "&": r"\&", "%": r"\%", "#": r"\#",
    "·": r"$\cdot$", "∩": r"$\cap$", "⊂": r"$\subset$", "⊆": r"$\subseteq$", "⊊": r"$\subsetneq$",
    "…": r"\dots{}", "≠": r"$\neq$", "⊥": r"$\perp$", "∥": r"$\parallel$", "→": r"$\to$",
}


def _tex_escape(t: str) -> str:
    """Text-mode LaTeX of a rule sentence (braces, underscores and symbols escaped)."""
    return "".join(_TEX_TEXT.get(ch, ch) for ch in t)


def _latex(res) -> str:
    lines = [f"% Derivation for {res.name} (handsearch)", r"\begin{align*}"]
    section = None
    for s in res.derivation:
        sec = "locked" if s.locked else "motion"
        if sec != section:
            section = sec
            head = "Object motion" if sec == "motion" else "Uncontrollable motion (actuated joints locked)"
            lines.append(rf"&\text{{{_tex_escape(head)}}} \\")
        name = rf"\mathcal{{{s.label[-2] if s.label[-2].isalpha() else s.label[0]}}}_{{{s.label.lstrip('LSP')}}}"
        if s.locked:
            name = rf"\mathcal{{{s.label[1]}}}'_{{{s.label[2:]}}}"
        for k, (e, rule) in enumerate(s.chain):
            lhs = name if k == 0 else ""
            lines.append(rf"{lhs} &= {latex_expr(e)} && \text{{{_tex_escape(rule if k else 'definition')}}} \\")
        lines.append(rf"&\quad \text{{dimension {s.dim}; {_tex_escape(_VERDICT.get(s.verdict, s.verdict))}}} \\")
    lines.append(r"\end{align*}")
    return "\n".join(lines)


def render_derivation(res, fmt: str = "text") -> str:
    """Render an :class:`~handsearch.analysis.analyze.AnalysisResult`'s derivation (text, md, latex)."""
    if not res.derivation:
        return f"No derivation for {res.name}: the reduction engine gave none (numeric description only)."
    return {"text": _text, "md": _md, "latex": _latex}[fmt](res)
