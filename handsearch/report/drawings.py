"""Drawings of hands (matplotlib, Agg backend): palm, finger chains, joint axes and contacts,
and what the layout does -- an arrow for each primitive it meets, drawn at the object
reference point O, and the axis of its uncontrollable motion.

The geometry of the motions is read from their subgroup expressions (``{T(z)}``,
``{R(O, z)}``, ``{R(C1, c1c2)}`` …) by :func:`motion_marks`: one :class:`Mark` per
translation direction or rotation axis.  :mod:`handsearch.report.view3d` draws the same
marks in the report's rotatable view.

Examples
--------
>>> from handsearch.model.handfile import load_hand
>>> hand = load_hand("search_spaces/hands/2F-2RR.yaml")
>>> [(m.kind, m.point, m.axis) for m in motion_marks(hand, "{T(z)}")]
[('T', (0.0, 0.0, 60.0), (0.0, 0.0, 1.0))]
>>> [(m.kind, m.point, m.axis) for m in motion_marks(hand, "{R(O, z)}")]
[('R', (0.0, 0.0, 60.0), (0.0, 0.0, 1.0))]
>>> m, = motion_marks(hand, "{R(C1, c1c2)}")       # the line through the two contacts
>>> m.kind, [round(x, 3) for x in m.axis]
('R', [1.0, 0.0, 0.0])
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from handsearch.core.files import atomic_savefig
from handsearch.model.spec import HandSpec, JointType, as_float

__all__ = ["DPI", "KIND_LABEL", "KIND_MARKER", "Mark", "describe", "draw_hand", "finger_chain", "hand_figure",
           "hand_marks", "merge_marks", "motion_marks", "twist_marks", "uncontrollable_marks"]

DPI = 150  #: resolution of the PNG drawings
#: matplotlib marker of each joint kind (the 3-D view uses the same shapes)
KIND_MARKER = {JointType.R: "o", JointType.P: "s", JointType.H: "D", JointType.C: "^", JointType.U: "P",
               JointType.S: "h"}
KIND_LABEL = {JointType.R: "R revolute", JointType.P: "P prismatic", JointType.H: "H helical",
              JointType.C: "C cylindrical", JointType.U: "U universal (axes 1, 2: palm side first)",
              JointType.S: "S spherical"}
#: colours of the primitives' arrows (the fingers take matplotlib's default cycle)
PRIMITIVE_COLOURS = ("#6a3d9a", "#1b7837", "#e08214", "#2166ac", "#8c510a", "#c51b7d", "#35978f", "#762a83")
UNCONTROLLABLE_COLOUR = "#d7191c"
_EPS = 1e-7


class Mark(NamedTuple):
    """One drawable motion: ``kind`` ``T`` (a translation along ``axis``), ``R`` (a rotation
    about the line through ``point`` along ``axis``) or ``H`` (a screw of ``pitch``, length
    per radian).  ``point`` is O for translations and wherever the motion's group allows the
    axis through O, else the axis point nearest O; palm frame, the hand's units."""

    kind: str
    point: tuple[float, float, float]
    axis: tuple[float, float, float]
    pitch: float = 0.0
    label: str = ""


def _tup(v) -> tuple[float, float, float]:
    return tuple(round(float(x), 9) + 0.0 for x in v)


def _canonical(a: np.ndarray) -> np.ndarray:
    """``a`` or ``-a``: its largest component positive (a group's generator has no sense)."""
    return -a if a[int(np.argmax(np.abs(a)))] < 0 else a


def _in_span(block: np.ndarray, t: np.ndarray, scale: float) -> bool:
    """Whether twist ``t`` lies in the row space of ``block`` (lengths scaled by ``scale``)."""
    s = np.r_[np.ones(3), np.full(3, 1.0 / scale)]
    B, x = block * s, t * s
    c, *_ = np.linalg.lstsq(B.T, x, rcond=None)
    return bool(np.linalg.norm(B.T @ c - x) <= 1e-6 * max(1.0, np.linalg.norm(x)))


def twist_marks(blocks: Sequence[np.ndarray], origin, scale: float = 1.0, label: str = "") -> list[Mark]:
    """The :class:`Mark` of each twist (rows ``(ω, v)``, palm units) of ``blocks`` (one block: one
    group's generators); a rotation is put through ``origin`` when its block holds the
    rotation about the parallel axis through it (``{G(z)}``: any vertical axis)."""
    O = as_float(origin)
    out: list[Mark] = []
    for block in blocks:
        block = np.asarray(block, dtype=float).reshape(-1, 6)
        for w, v in zip(block[:, :3], block[:, 3:]):
            nw, nv = np.linalg.norm(w), np.linalg.norm(v)
            if nw < _EPS:
                if nv > _EPS * scale:
                    out.append(Mark("T", _tup(O), _tup(_canonical(v / nv)), 0.0, label))
                continue
            a = _canonical(w / nw)
            h = float(w @ v) / nw ** 2
            q = np.cross(w, v) / nw ** 2
            at_o = np.r_[w, np.cross(O, w) + h * w]
            p = O if _in_span(block, at_o, scale) else q + ((O - q) @ a) * a
            kind = "R" if abs(h) < _EPS * scale else "H"
            out.append(Mark(kind, _tup(p), _tup(a), 0.0 if kind == "R" else round(h, 9), label))
    return out


def _same(a: Mark, b: Mark, scale: float) -> bool:
    return (a.kind == b.kind and abs(a.pitch - b.pitch) < _EPS * scale and abs(abs(np.dot(a.axis, b.axis)) - 1) < 1e-9
            and np.linalg.norm(np.subtract(a.point, b.point)) < 1e-6 * scale)


def merge_marks(marks: Sequence[Mark], scale: float = 1.0) -> list[Mark]:
    """``marks`` with repeats (same kind, pitch, parallel axis, same point) merged into one
    whose label joins theirs."""
    out: list[Mark] = []
    for m in marks:
        for i, o in enumerate(out):
            if _same(o, m, scale):
                if m.label and m.label not in o.label.split(", "):
                    out[i] = o._replace(label=f"{o.label}, {m.label}" if o.label else m.label)
                break
        else:
            out.append(m)
    return out


def motion_marks(hand: HandSpec, expression: str, label: str = "") -> list[Mark]:
    """The marks of a motion expression (``check`` notation, ``O`` the hand's reference); none
    for ``{I}`` or an expression that does not parse for ``hand``."""
    from handsearch.algebra.expr import parse
    from handsearch.errors import HandsearchError

    if not expression or not expression.strip():
        return []
    try:
        p = parse(expression, hand)
    except (HandsearchError, ValueError):
        return []
    return merge_marks(twist_marks(p.generators(), hand.reference, hand.length_scale(), label),
                       hand.length_scale())


def uncontrollable_marks(hand: HandSpec, expression: str | None = None) -> list[Mark]:
    """The marks of the uncontrollable motion: of ``expression`` (an analysis' subgroup, e.g.
    ``{R(C1, c1c2)}``) when given, else of the uncontrollable twists at the reference pose
    (numeric engine; translations, and a rotation or screw when it is the only one)."""
    if expression is not None:
        return motion_marks(hand, expression, expression)
    from handsearch.engine import numeric

    try:
        model = numeric.build(hand)
        U = numeric.figures_at(model, numeric.reference_config(model)).uncontrollable_twists
    except Exception:  # noqa: BLE001 - a drawing never fails for want of an axis
        return []
    if not len(U):
        return []
    L = hand.length_scale()
    # translations in the span: the left null space of the rotation parts
    _, s, vt = np.linalg.svd(U[:, :3].T, full_matrices=True)
    rank = int((s > 1e-9 * max(1.0, s.max(initial=0.0))).sum())
    rows = [vt[rank:] @ U] if rank < len(U) else []
    if rank == 1:  # one rotation (up to the translations): its axis is defined
        rows.insert(0, vt[:1] @ U)
    if not rows:
        return []
    marks = twist_marks([np.vstack(rows)], hand.reference, L)
    return merge_marks([m._replace(label=describe(hand, m)) for m in marks], L)


def describe(hand: HandSpec, m: Mark) -> str:
    """Words for a mark: ``translation along (1, 0, 0)``, ``rotation about the line C1–C2``
    (the hand's named points on its axis) …

    >>> from handsearch.model.handfile import load_hand
    >>> hand = load_hand("search_spaces/hands/2F-2RR.yaml")
    >>> describe(hand, motion_marks(hand, "{R(C1, c1c2)}")[0])
    'rotation about the line C1–C2'
    """
    if m.kind == "T":
        return "translation along (" + ", ".join(f"{x:.3g}" for x in m.axis) + ")"
    P, a = np.array(m.point), np.array(m.axis)
    L = hand.length_scale()
    on = [n for n, q in hand.points().items()
          if np.linalg.norm(np.cross(as_float(q) - P, a)) < 1e-6 * L]
    what = "rotation" if m.kind == "R" else f"screw of pitch {m.pitch:.3g} {hand.units}/rad"
    if len(on) >= 2:
        return f"{what} about the line {on[0]}–{on[1]}"
    if on:
        return f"{what} about an axis through {on[0]}"
    return f"{what} about (" + ", ".join(f"{x:.3g}" for x in a) + ")"


def hand_marks(hand: HandSpec, primitives: Sequence[tuple[str, str]] = (),
               uncontrollable: str | None = None) -> tuple[list[Mark], list[Mark]]:
    """The marks of the primitives met (``(name, motion)`` pairs; a mark two primitives share
    is drawn once, labelled with both names, first first) and of the uncontrollable motion
    (:func:`uncontrollable_marks`; ``""``: none)."""
    L = hand.length_scale()
    prims = merge_marks([m for name, motion in primitives for m in motion_marks(hand, motion, name)], L)
    unc = uncontrollable_marks(hand, uncontrollable) if uncontrollable != "" else []
    return prims, unc


# ------------------------------------------------------------------------------ drawing
_AZ, _EL = np.radians(-60.0), np.radians(22.0)
#: the 3-D panel's orthographic view: screen right and up (palm frame)
_VIEW = np.array([[-np.sin(_AZ), np.cos(_AZ), 0.0],
                  [-np.sin(_EL) * np.cos(_AZ), -np.sin(_EL) * np.sin(_AZ), np.cos(_EL)]]).T


def _perp(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An orthonormal pair ``e1, e2`` with ``e1 × e2 = a``."""
    t = np.eye(3)[int(np.argmin(np.abs(a)))]
    e1 = np.cross(a, t)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(a, e1)


def _arc(c: np.ndarray, a: np.ndarray, rho: float, start: float = 0.3) -> np.ndarray:
    """Points of a 270° arc of radius ``rho`` about axis ``a`` through ``c`` (positive sense)."""
    e1, e2 = _perp(a)
    t = np.linspace(start, start + 1.5 * np.pi, 28)
    return c + rho * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)


def _nice(x: float) -> float:
    """A round length (1, 2, 5 × 10^k) near ``x``."""
    k = 10.0 ** np.floor(np.log10(x))
    return float(min((1, 2, 5, 10), key=lambda m: abs(m * k - x)) * k)


class _Ink:
    """What one panel draws, gathered to be drawn as few artists (an artist each is what
    costs): segments (one line collection), arrowheads (one polygon collection), markers
    (one line per style) and texts."""

    def __init__(self) -> None:
        self.segs: list = []  # (points (n, 2), colour, width, style)
        self.heads: list = []  # (tip, direction, colour)
        self.dots: dict = {}  # style -> points
        self.texts: list = []  # (x, y, text, kwargs)

    def line(self, P, colour, width=1.0, style="-") -> None:
        self.segs.append((np.asarray(P, float), colour, width, style))

    def arrow(self, p0, p1, colour, width=1.4, style="-") -> None:
        p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
        self.segs.append((np.array([p0, p1]), colour, width, style))
        self.heads.append((p1, p1 - p0, colour))

    def dot(self, P, **style) -> None:
        key = tuple(sorted(style.items()))
        self.dots.setdefault(key, []).extend(np.atleast_2d(np.asarray(P, float)))

    def text(self, x, y, s, **kw) -> None:
        self.texts.append((float(x), float(y), s, kw))

    def points(self) -> np.ndarray:
        pts = [P for P, *_ in self.segs] + [np.array(v) for v in self.dots.values()]
        return np.vstack(pts) if pts else np.zeros((0, 2))

    def draw(self, ax, head: float) -> None:
        """Onto ``ax`` (equal scales); ``head``: arrowheads' length in data units."""
        from matplotlib.collections import LineCollection, PolyCollection

        if self.segs:
            ax.add_collection(LineCollection([P for P, *_ in self.segs], colors=[c for _, c, _, _ in self.segs],
                                             linewidths=[w for *_, w, _ in self.segs],
                                             linestyles=[st for *_, st in self.segs], capstyle="round", zorder=2))
        tris = []
        for tip, d, _ in self.heads:
            d = d / max(np.linalg.norm(d), 1e-300) * head
            n = np.array([-d[1], d[0]]) * 0.38
            tris.append([tip, tip - d + n, tip - d - n])
        if tris:
            ax.add_collection(PolyCollection(tris, facecolors=[c for *_, c in self.heads], edgecolors="none",
                                             zorder=3))
        for key, P in self.dots.items():
            P = np.array(P)
            ax.plot(P[:, 0], P[:, 1], ls="", zorder=4, **dict(key))
        for x, y, s, kw in self.texts:
            ax.text(x, y, s, **{"fontsize": 7, "zorder": 6, **kw})


def _mark_ink(ink: _Ink, m: Mark, col, L: float, extent: float, unc: bool = False) -> tuple:
    """One mark in the 3-D panel: an arrow from its point (translation), a curved arrow about
    its axis line (rotation, screw; an uncontrollable one's axis line spans the hand).
    Returns where its label goes."""
    P, a = np.array(m.point), np.array(m.axis)
    style = "--" if unc else "-"
    if m.kind == "T":
        seg = np.array([P, P + 0.32 * L * a]) @ _VIEW
        ink.arrow(seg[0], seg[1], col, style=style)
        return seg[1]
    half = extent if unc else 0.22 * L
    ink.line(np.array([P - half * a, P + half * a]) @ _VIEW, col, 1.3 if unc else 0.8, "--" if unc else ":")
    arc = _arc(P + (0.12 * L * a if m.kind == "H" else 0), a, (0.06 if unc else 0.11) * L) @ _VIEW
    ink.line(arc[:-1], col, 1.2 if unc else 1.6)
    ink.arrow(arc[-2], arc[-1], col, 1.2 if unc else 1.6)
    return arc[int(np.argmax(np.linalg.norm(arc - P @ _VIEW, axis=1)))]  # the arc's point furthest out


def _fit(lo, hi, w: float, h: float, pad=(0.05, 0.05, 0.05, 0.05)) -> tuple[float, float, float, float]:
    """Limits holding the box ``lo``–``hi`` (padded: left, right, bottom, top fractions) at
    equal scales in a ``w`` × ``h`` panel; and the data units per inch."""
    span = np.maximum(np.subtract(hi, lo), 1e-9)
    x0, x1 = lo[0] - pad[0] * span[0], hi[0] + pad[1] * span[0]
    y0, y1 = lo[1] - pad[2] * span[1], hi[1] + pad[3] * span[1]
    s = max((x1 - x0) / w, (y1 - y0) / h)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    return (cx - s * w / 2, cx + s * w / 2, cy - s * h / 2, cy + s * h / 2), s


def _legend(fig, rect, entries, fontsize: float = 6.8, spacing: float = 1.6, width: int = 36) -> None:
    """A legend in its own axes: the labels as one text of many lines (wrapped at ``width``
    characters), the handles as one ink beside them (``entries``: label, handle:
    ``("line", colour, width, style)``, ``("arrow", colour)`` or ``("dot", style)``) -- a
    fraction of the cost of :meth:`matplotlib.figure.Figure.legend`, whose every entry is a
    text and a box."""
    import textwrap

    W, H = rect[2] * fig.get_figwidth() * fig.dpi, rect[3] * fig.get_figheight() * fig.dpi
    ax = fig.add_axes(rect)
    ax.set_axis_off()
    ax.set_xlim(0, W)
    ax.set_ylim(0, H)
    px = fig.dpi / 72
    lines, first = [], []
    for label, _ in entries:
        first.append(len(lines))
        lines += textwrap.wrap(label, width, subsequent_indent="   ", break_on_hyphens=False) or [""]
    txt = ax.text(30 * px, H, "\n".join(lines), fontsize=fontsize, va="top", linespacing=spacing)
    # the lines are evenly spaced: their middles split the text's box in equal parts
    box = txt.get_window_extent(fig.canvas.get_renderer()).transformed(ax.transData.inverted())
    pitch = box.height / len(lines)
    ink = _Ink()
    for k, (_, handle) in zip(first, entries):
        y = box.y1 - (k + 0.5) * pitch
        if handle[0] == "arrow":
            ink.arrow((0, y), (24 * px, y), handle[1])
        elif handle[0] == "dot":
            ink.dot((12 * px, y), **handle[1])
        else:
            ink.line([(0, y), (24 * px, y)], *handle[1:])
    ink.draw(ax, 6 * px)


def finger_chain(f) -> list[np.ndarray]:
    """The points a finger is drawn through: the palm under its first joint, its joints'
    points, its contact (the drawings and the 3-D view draw the same chain)."""
    chain = [as_float(j.point) for j in f.joints if j.point is not None] + [as_float(f.contact.point)]
    if f.joints and f.joints[0].point is not None:
        base = as_float(f.joints[0].point)
        chain = [np.array([base[0], base[1], 0.0])] + chain
    return chain


def draw_hand(hand: HandSpec, path: Path, title: str = "", primitives: Sequence[tuple[str, str]] = (),
              uncontrollable: str | None = None, note: str = "", dpi: int = DPI) -> None:
    """PNG drawing of a hand at its reference pose (:func:`hand_figure`) at ``dpi``."""
    import matplotlib.pyplot as plt

    fig = hand_figure(hand, title, primitives, uncontrollable, note, dpi)
    try:
        atomic_savefig(fig, path)
    finally:
        plt.close(fig)


def hand_figure(hand: HandSpec, title: str = "", primitives: Sequence[tuple[str, str]] = (),
                uncontrollable: str | None = None, note: str = "", dpi: int = DPI):
    """The drawing of a hand at its reference pose (a matplotlib figure, Agg backend): a 3-D
    view (with a scale bar and the axes' directions), the top view (axes in the hand's units)
    and a legend of every marker and line shown.

    ``primitives``: ``(name, motion)`` of the primitives the layout meets, each drawn at O (a
    straight arrow per translation, a curved one per rotation); ``uncontrollable``: the
    uncontrollable motion's expression, drawn dashed red (``None``: found at the reference
    pose with the numeric engine; ``""``: none drawn); ``note``: a line under the title.
    """
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    units = hand.units or "length units"
    L = hand.length_scale()
    prims, unc = hand_marks(hand, primitives, uncontrollable)
    FW, FH = 9.0, 4.3
    R3, R2 = (0.0, 0.0, 0.44, 0.86), (0.49, 0.12, 0.24, 0.70)
    fig = plt.figure(figsize=(FW, FH), dpi=dpi)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    O = as_float(hand.reference)
    i3, i2 = _Ink(), _Ink()
    pts_all, kinds_seen, entries = [O[None]], [], []
    for i, f in enumerate(hand.fingers):
        col = colors[i % len(colors)]
        chain = finger_chain(f)
        P = np.array(chain)
        pts_all.append(P)
        i3.line(P @ _VIEW, col, 2.2)
        i2.line(P[:, :2], col, 2.0)
        entries.append((f"finger {f.name}", ("line", col, 2.2, "-")))
        for j in f.joints:
            if j.point is None:
                continue
            q = as_float(j.point)
            style = {"color": col, "marker": KIND_MARKER[j.type], "mec": "k", "mew": 0.5}
            i3.dot(q @ _VIEW, ms=7, **style)
            i2.dot(q[:2], ms=6, **style)
            if j.type not in kinds_seen:
                kinds_seen.append(j.type)
            for n, a in enumerate(j.axes):
                u = as_float(a)
                u = u / np.linalg.norm(u) * 0.12 * L
                i3.line(np.array([q - u, q + u]) @ _VIEW, "k", 1.0)
                i2.line([q[:2] - u[:2], q[:2] + u[:2]], "k", 1.0)
                if j.type is JointType.U:  # the axis order: 1 on the palm side
                    t = (q + 1.3 * u) @ _VIEW
                    i3.text(t[0], t[1], str(n + 1), ha="center", va="center", fontweight="bold")
                    if np.linalg.norm(u[:2]) > 0.3 * np.linalg.norm(u):  # not seen end-on from above
                        i2.text(q[0] + 1.35 * u[0], q[1] + 1.35 * u[1], str(n + 1), fontsize=6.5, ha="center",
                                va="center", fontweight="bold")
            s = q @ _VIEW
            i3.text(s[0], s[1], f"  {j.name}", va="center")
        c = as_float(f.contact.point)
        style = {"color": col, "marker": "X", "mec": "k", "mew": 0.5}
        i3.dot(c @ _VIEW, ms=8, **style)
        i2.dot(c[:2], ms=7, **style)
        s = c @ _VIEW
        i3.text(s[0], s[1], f"  {f.contact.name}", va="bottom")
    allp = np.vstack(pts_all)
    r = max(np.abs(allp[:, :2]).max(), 1.0) * 1.3
    bases = [as_float(f.joints[0].point)[:2] for f in hand.fingers if f.joints and f.joints[0].point is not None]
    palm = max([float(np.linalg.norm(b)) for b in bases] + [0.25 * L]) * 1.2
    extent = float(np.linalg.norm(allp - O, axis=1).max()) * 1.1
    t = np.linspace(0, 2 * np.pi, 73)
    rim = palm * np.c_[np.cos(t), np.sin(t), 0 * t]
    i2.line(rim[:, :2], "0.7", 1.0)
    s = O @ _VIEW
    i3.dot(s, color="k", marker="*", ms=10)
    i3.text(s[0], s[1], "  O", fontsize=8, va="top")
    i2.dot(O[:2], color="k", marker="*", ms=9)
    # what the layout does: the primitives met (at O), the uncontrollable axis
    colour = {name: PRIMITIVE_COLOURS[k % len(PRIMITIVE_COLOURS)] for k, (name, _) in enumerate(primitives)}
    for m in prims:
        col = colour[m.label.split(", ")[0]]
        at = _mark_ink(i3, m, col, L, extent)
        left = at[0] < (O @ _VIEW)[0] - 1e-9 * L
        i3.text(at[0], at[1], f" {m.label} ", color=col, fontweight="bold", zorder=7, ha="right" if left else "left",
                va="center")
    drawn = {n for m in prims for n in m.label.split(", ")}
    for name, motion in primitives:
        entries.append((f"met: {name} = {motion}" + ("" if name in drawn else " (not drawn)"), ("arrow", colour[name])))
    for m in unc:
        _mark_ink(i3, m, UNCONTROLLABLE_COLOUR, L, extent, unc=True)
        P, a = np.array(m.point), np.array(m.axis)
        if m.kind == "T":
            i2.arrow(O[:2], O[:2] + 0.3 * L * a[:2], UNCONTROLLABLE_COLOUR, 1.2, "--")
        else:
            i2.line([P[:2] - extent * a[:2], P[:2] + extent * a[:2]], UNCONTROLLABLE_COLOUR, 1.2, "--")
    if unc:
        words = "; ".join(describe(hand, m) for m in unc)
        text = (f"uncontrollable: {uncontrollable} ({words})" if uncontrollable
                else f"uncontrollable (reference pose): {words}")
        entries.append((text, ("line", UNCONTROLLABLE_COLOUR, 1.4, "--")))
    for kind in sorted(kinds_seen, key=list(KIND_MARKER).index):
        entries.append((f"joint {KIND_LABEL[kind]}", ("dot", {"marker": KIND_MARKER[kind], "color": "0.75",
                                                              "mec": "k", "mew": 0.5, "ms": 7})))
    entries += [("joint axis", ("line", "k", 1.0, "-")),
                ("fingertip contact", ("dot", {"marker": "X", "color": "0.75", "mec": "k", "mew": 0.5, "ms": 7})),
                ("O  object reference point", ("dot", {"marker": "*", "color": "k", "ms": 9}))]
    # 3-D panel: the palm, a scale bar and the axes' directions instead of ticks
    S = rim @ _VIEW
    V = np.vstack([i3.points(), S])
    lo, hi = V.min(0), V.max(0)
    span = np.maximum(hi - lo, 1e-9)
    bar = _nice(0.25 * L)
    y0 = lo[1] - 0.1 * span[1]
    i3.line([(lo[0], y0), (lo[0] + bar, y0)], "k", 2.0)
    i3.text(lo[0] + bar / 2, y0 + 0.012 * span[1], f"{bar:g} {units}", ha="center", va="bottom")
    tri0 = np.array([hi[0] - 0.1 * L, y0])
    for e, name in zip(np.eye(3), "xyz"):
        d = (e @ _VIEW) * 0.1 * L
        i3.arrow(tri0, tri0 + d, "0.35", 1.0)
        i3.text(*(tri0 + 1.4 * d), name, ha="center", va="center", color="0.25")
    (x0, x1, y0, y1), per_inch = _fit(lo - [0, 0.14 * span[1]], hi, R3[2] * FW, R3[3] * FH)
    ax3 = fig.add_axes(R3)
    ax3.fill(S[:, 0], S[:, 1], color="0.93", ec="0.6", lw=1, zorder=0)
    i3.draw(ax3, 0.075 * per_inch)
    ax3.set_xlim(x0, x1)
    ax3.set_ylim(y0, y1)
    ax3.set_axis_off()
    ax2 = fig.add_axes(R2)
    i2.draw(ax2, 0.06 * 2 * r / (R2[2] * FW))
    ax2.set_xlim(-r, r)
    ax2.set_ylim(-r, r)
    ax2.set_aspect("equal")
    tick = _nice(r / 2)
    ticks = [-tick, 0.0, tick] if tick < 0.9 * r else [0.0]
    ax2.set_xticks(ticks)
    ax2.set_yticks(ticks)
    ax2.set_xlabel(f"x ({units})", fontsize=8, labelpad=2)
    ax2.set_ylabel(f"y ({units})", fontsize=8, labelpad=1)
    ax2.tick_params(labelsize=7, pad=2)
    ax2.set_title("top view (palm plane)", fontsize=8)
    _legend(fig, (0.765, 0.06, 0.235, 0.8), entries)
    fig.text(0.5, 0.975, title or hand.name, fontsize=10, ha="center", va="top")
    if note:
        fig.text(0.5, 0.925, note, fontsize=8, ha="center", va="top", color="0.25")
    return fig
