"""What the commands print: tables and lines that fit the terminal, and ``wrote PATH`` lines.

Conventions of every command: **stdout carries the data** (a summary, a table, JSON) and
**stderr the rest** -- progress bars, notices, errors and one ``wrote PATH`` line per file
or folder written.

* :func:`terminal_width`: the terminal's width (``shutil.get_terminal_size``); when stdout is no
  terminal, ``$COLUMNS`` or :data:`WIDTH`.
* :func:`table`: a table (a ``DataFrame`` or a list of rows) as text lines within the width:
  the full column names and whole cells when that fits; else each column's short label, and
  the text columns elided in the middle (``…``) or wrapped in their column down to their
  minimum (wrapped, not elided, where elided cells would look alike); ``wide=True`` prints
  it whole, under the full names.
* :func:`wrap`: one long line wrapped at the width with a hanging indent, never cut.
* :func:`wrote`: the ``wrote PATH`` line on stderr.

Examples
--------
>>> elide("0:UR(n,t,t)/40/point|1:UR(n,t,t)/40/point", 20)
'0:UR(n,t,t…/40/point'
>>> cols = [Column("rank"), Column("key", "<", fit="elide", min=12), Column("object_dof", ">", "DOF", "object DOF")]
>>> rows = [{"rank": 1, "key": "0:UR(n,t,t)/40/point|1:UR(n,t,t)/40/point", "object_dof": 6}]
>>> print("\\n".join(table(rows, cols, width=36)))
rank key                         DOF
   1 0:UR(n,t,t)/4…t,t)/40/point   6
DOF: object DOF;
key elided (…): --wide prints the
table whole
>>> print("\\n".join(table(rows, cols, wide=True)))
rank key                                       object_dof
   1 0:UR(n,t,t)/40/point|1:UR(n,t,t)/40/point          6
>>> print("\\n".join(wrap("    S1 = {R(A1, y)}·{R(B1, y)}·{R(C1, y)}·{S(C1)}", 32)))
    S1 = {R(A1, y)}·{R(B1, y)}·
         {R(C1, y)}·{S(C1)}
"""

from __future__ import annotations

import math
import os
import re
import shutil
import sys
import textwrap
from dataclasses import dataclass

__all__ = ["RESULT_COLUMNS", "WIDTH", "Column", "elide", "result_table", "table", "terminal_width", "wrap", "wrap_all",
           "wrote"]

WIDTH = 100  #: the width when stdout is no terminal and ``$COLUMNS`` is unset


def terminal_width() -> int:
    """Columns to fit: the terminal's when stdout is one, else ``$COLUMNS``, else :data:`WIDTH`."""
    isatty = getattr(sys.stdout, "isatty", None)
    if isatty is not None and isatty():
        return max(shutil.get_terminal_size((WIDTH, 24)).columns, 20)
    try:
        n = int(os.environ.get("COLUMNS", ""))
    except ValueError:
        return WIDTH
    return n if n >= 20 else WIDTH


def wrote(path, what: str = "") -> None:
    """``wrote PATH`` (``: what``) on stderr: every file a command writes is named there."""
    print(f"wrote {path}" + (f": {what}" if what else ""), file=sys.stderr)


def elide(text: str, n: int) -> str:
    """``text`` in at most ``n`` characters, its middle replaced by ``…``."""
    if len(text) <= n:
        return text
    if n <= 1:
        return "…"[:n]
    left = n // 2
    right = n - 1 - left
    return text[:left] + "…" + (text[len(text) - right:] if right else "")


@dataclass(frozen=True)
class Column:
    """A column of :func:`table`: ``name`` (the row's field, the header with ``wide``),
    ``align`` (``"<"`` or ``">"``), ``label`` (the header when the table must be narrowed)
    and what it means (``meaning``, said under a narrowed table), and how it narrows:
    ``fit`` ``"elide"`` (middle ``…``; wrapped instead where elided cells would look alike)
    or ``"wrap"`` (lines within the column), down to ``min`` characters."""

    name: str
    align: str = ">"
    label: str = ""
    meaning: str = ""
    fit: str = ""
    min: int = 0

    def header(self, wide: bool) -> str:
        return self.name if wide or not self.label else self.label


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        if math.isnan(v):
            return ""
        return str(int(v)) if v.is_integer() else f"{v:.4g}"
    return str(v)


def _wrap_cell(text: str, n: int) -> list[str]:
    """``text`` in lines of at most ``n`` characters, broken after a space or a key's ``|``
    (a piece longer than ``n``: cut into lines of ``n``, nothing lost)."""
    out = [""]
    for piece in re.split(r"(?<=[ |])", text):
        if len(out[-1]) + len(piece.rstrip()) > n and out[-1]:
            out[-1] = out[-1].rstrip()
            out.append("")
        while len(piece.rstrip()) > n:
            out[-1], piece = piece[:n], piece[n:]
            out.append("")
        out[-1] += piece
    out[-1] = out[-1].rstrip()
    return out


def table(rows, columns: list[Column], width: int | None = None, wide: bool = False, sep: str = " ") -> list[str]:
    """``rows`` (a ``DataFrame``, or dicts by column name) as lines of at most ``width``
    characters (default :func:`terminal_width`) where the narrowable columns allow it; ``wide``: whole,
    under the full names.  Under a narrowed table, a line says what the short labels mean
    and which columns were elided."""
    if hasattr(rows, "to_dict"):
        rows = rows.to_dict("records")
    cells = [[_cell(r.get(c.name)) for c in columns] for r in rows]
    whole = [max([len(c.name)] + [len(row[i]) for row in cells]) for i, c in enumerate(columns)]
    limit = None if wide else (width if width is not None else terminal_width())
    short = False
    if limit is not None and sum(whole) + len(sep) * (len(columns) - 1) > limit:
        short = True  # the short labels first, then the text columns narrowed
    heads = [c.header(not short) for c in columns]
    widths = [max([len(heads[i])] + [len(row[i]) for row in cells]) for i in range(len(columns))]
    if short:
        over = sum(widths) + len(sep) * (len(columns) - 1) - limit
        while over > 0:
            fits = [i for i, c in enumerate(columns) if c.fit and widths[i] > max(c.min, len(heads[i]))]
            if not fits:
                break
            i = max(fits, key=lambda i: widths[i])
            widths[i] -= 1
            over -= 1
    fit = [c.fit for c in columns]
    for i in range(len(columns)):  # elided, distinct cells would look alike (keys that differ in the middle)
        if fit[i] == "elide" and len({elide(r[i], widths[i]) for r in cells}) < len({r[i] for r in cells}):
            fit[i] = "wrap"
    narrowed = [i for i in range(len(columns)) if fit[i] == "elide" and any(len(r[i]) > widths[i] for r in cells)]
    lines = [_line(heads, columns, widths, sep)]
    for row in cells:
        parts = []
        for i in range(len(columns)):
            if fit[i] == "wrap" and len(row[i]) > widths[i]:
                parts.append(_wrap_cell(row[i], widths[i]))
            elif fit[i] == "elide":
                parts.append([elide(row[i], widths[i])])
            else:
                parts.append([row[i]])
        for k in range(max(len(p) for p in parts)):
            lines.append(_line([p[k] if k < len(p) else "" for p in parts], columns, widths, sep))
    if short:
        said = [f"{c.label}: {c.meaning}" for c in columns if c.label and c.meaning and c.label != c.name]
        said = [", ".join(said)] if said else []
        if narrowed:
            said.append(f"{' and '.join(columns[i].name for i in narrowed)} elided (…): --wide prints the table whole")
        lines += _items("; ".join(said), limit)
    return lines


def _items(text: str, n: int) -> list[str]:
    """``text`` wrapped at ``n`` columns, between its ``", "`` and ``"; "`` separated items where it can."""
    out: list[str] = []
    for piece in re.split(r"(?<=[,;]) ", text) if text else []:
        if out and len(out[-1]) + 1 + len(piece) <= n:
            out[-1] += " " + piece
        else:
            out += textwrap.wrap(piece, n, break_long_words=False, break_on_hyphens=False)
    return out


#: the columns of the result tables of ``enumerate``, ``search`` and ``report`` (the names of ranked.csv)
RESULT_COLUMNS = {c.name: c for c in (
    Column("rank"),
    Column("key", "<", fit="elide", min=16),
    Column("verified"),
    Column("object_dof", ">", "DOF", "object DOF"),
    Column("controllable_dof", ">", "ctrl", "controllable DOF"),
    Column("uncontrollable_dof", ">", "unctrl", "uncontrollable DOF"),
    Column("n_actuators", ">", "act", "actuators"),
    Column("primitives_met", ">", "prims", "primitives met"),
    Column("pareto"),
    Column("trial"),
    Column("motion", "<", fit="elide", min=12),
)}


def result_table(df, names: list[str], wide: bool = False, width: int | None = None, head: int = 5) -> list[str]:
    """The first ``head`` rows of a ranked table, its columns ``names`` (those it has), as :func:`table` lines."""
    names = [n for n in names if n in df.columns]
    if not len(df) or not names:
        return []
    if "primitives_met" in names:  # a space asking for ranges: each range's extent after the primitives
        at = names.index("primitives_met") + 1
        names[at:at] = [c for c in df.columns if c.startswith("range_") and not c.endswith(("_minus", "_plus"))]
    cols = [RESULT_COLUMNS.get(n) or (Column(n, ">", n[len("range_"):], f"{n[len('range_'):]} range")
                                      if n.startswith("range_") else Column(n)) for n in names]
    return table(df[names].head(head), cols, width, wide)


def _line(values: list[str], columns: list[Column], widths: list[int], sep: str) -> str:
    out = [f"{v:{c.align}{w}}" for v, c, w in zip(values, columns, widths)]
    return sep.join(out).rstrip()


# ------------------------------------------------------------------- wrapped lines
_LABEL = re.compile(r"  [^ ].{17}  (?=\S)")  # analyze's "  object DOF          5": the value at column 22


def _hang(line: str) -> int:
    """Where a wrapped line's continuations start."""
    lead = len(line) - len(line.lstrip(" "))
    body = line[lead:]
    m = re.match(r"(\S+ )?= ", body)
    if m:  # a derivation step "S1 = {…}" or "   = {…}": under the expression
        return lead + m.end()
    if body.startswith("["):  # a step's justification: inside its bracket
        return lead + 1
    if body.startswith("note: "):
        return lead + len("note: ")
    if _LABEL.match(line) and lead == 2:  # analyze's summary: under the value
        return 22
    if lead == 22:  # the summary value's second line (its words): under it
        return lead
    return lead + 2


def _breaks(line: str, start: int) -> tuple[list[tuple[int, int]], list[tuple[int, int]]]:
    """(end of this line, start of the next) at each place ``line`` may break: outside
    parentheses and braces (at a space, and after a product's ``·``), and inside them."""
    depth, out, loose = 0, [], []
    for i in range(start, len(line)):
        ch = line[i]
        if ch in "({":
            depth += 1
        elif ch in ")}":
            depth = max(depth - 1, 0)
        if ch == " " and line[i - 1] != " ":
            (out if depth == 0 else loose).append((i, i + 1))
        elif ch == "·" and depth == 0 and i + 1 < len(line):
            out.append((i + 1, i + 1))
    return out, loose


def wrap(line: str, width: int | None = None) -> list[str]:
    """``line`` in lines of at most ``width`` characters (default :func:`terminal_width`), the
    continuations under a hanging indent (:func:`_hang`); a break falls outside brackets
    where it can, and no text is ever cut (a piece longer than the width overflows)."""
    width = terminal_width() if width is None else width
    if len(line) <= width:
        return [line]
    indent = _hang(line)
    if indent > width // 2:
        indent = min(len(line) - len(line.lstrip(" ")) + 2, width // 2)
    out, pad = [], ""
    text = line
    while len(pad) + len(text) > width:
        lead = len(text) - len(text.lstrip(" ")) if not pad else 0
        good, loose = _breaks(text, lead + 1)
        room = width - len(pad)
        cut = [b for b in good if b[0] <= room] or [b for b in loose if b[0] <= room]
        if not cut:  # nothing breaks within the width: the first break past it (never cut a piece)
            later = good or loose
            if not later:
                break
            cut = [min(later)]
        end, nxt = max(cut)
        out.append(pad + text[:end].rstrip())
        text = text[nxt:].lstrip(" ")
        pad = " " * indent
        if not text:
            break
    if text:
        out.append(pad + text)
    return out


def wrap_all(text: str, width: int | None = None) -> str:
    """Every line of ``text`` through :func:`wrap`."""
    width = terminal_width() if width is None else width
    return "\n".join(x for line in text.split("\n") for x in wrap(line, width))

