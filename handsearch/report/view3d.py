"""A rotatable 3-D view of a hand for the HTML report: a ``<canvas>`` and inline vanilla
JavaScript, no library and no network (the report is a file read offline).

:func:`scene_html` gives one view: a ``<figure>`` holding the canvas, the scene's data as
JSON (``<script type="application/json">``) and its legend; :func:`scene_script` gives the
code that draws every view of the page -- emit it once, anywhere in the page (it draws the
views present when it runs and those after it once the page has loaded;
``window.hsView3d.init(element)`` draws views added later).

The scene is the hand at its reference pose, in the palm frame and the hand's units: the
palm outline, each finger's chain from the palm through its joints to its contact, the joint
axes (a U joint's labelled 1 and 2, palm side first), the contacts, the object reference
point O, and (``extras``) an arrow for each primitive met at O and the uncontrollable
motion's axis -- the marks of :mod:`handsearch.report.drawings`.

Drag (mouse, pen or one finger) to rotate, wheel or pinch to zoom, double-click (or the
``0`` key) to reset; with the view focused the arrow keys rotate and ``+``/``-`` zoom.

Examples
--------
>>> from handsearch.model.handfile import load_hand
>>> hand = load_hand("search_spaces/hands/2F-2RR.yaml")
>>> frag = scene_html(hand, "2F-2RR", {"primitives": [("twist", "R(O,z)")], "uncontrollable": "{R(C1, c1c2)}"})
>>> frag.count("<canvas"), "http" in frag, "<script>" in frag
(1, False, False)
>>> data = scene_data(hand, "2F-2RR")
>>> sorted(j["name"] for j in data["joints"]), [c["name"] for c in data["contacts"]]
(['A1', 'A2', 'B1', 'B2'], ['C1', 'C2'])
>>> scene_script().count("<script>")
1
"""

from __future__ import annotations

import hashlib
import html
import json

import numpy as np

from handsearch.model.spec import HandSpec, JointType, as_float
from handsearch.report import drawings

__all__ = ["FINGER_COLOURS", "scene_data", "scene_html", "scene_script"]

#: the fingers' colours (matplotlib's default cycle, as in the drawings)
FINGER_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                  "#bcbd22", "#17becf")
#: legend symbols of the markers (the canvas draws the shapes)
_SYMBOL = {"o": "●", "s": "■", "D": "◆", "^": "▲", "P": "✚", "h": "⬢", "X": "✖", "*": "★"}


def _p(v) -> list[float]:
    return [round(float(x), 6) for x in v]


def scene_data(hand: HandSpec, title: str = "", extras: dict | None = None) -> dict:
    """The scene of :func:`scene_html` as JSON-ready data: ``lines`` (polylines: points ``p``,
    colour ``c``, width ``w``, dashed ``d``, arrowhead at the end ``a``), ``points`` (``p``,
    marker ``m``, colour ``c``, size ``s``, name ``n``), ``labels``, ``joints`` and
    ``contacts`` (every one of the hand's, with its finger and position), ``legend``,
    ``units``, ``centre`` and ``radius``.

    ``extras`` (optional): ``primitives`` (``(name, motion)`` of the primitives met, each drawn
    at O), ``uncontrollable`` (the uncontrollable motion's expression; ``None`` finds it at
    the reference pose, ``""`` or absent draws none) and ``note`` (a line under the title).
    """
    extras = extras or {}
    L = hand.length_scale()
    O = as_float(hand.reference)
    lines, points, labels, joints, contacts, legend = [], [], [], [], [], []
    kinds: list[JointType] = []
    pts = [O]
    for i, f in enumerate(hand.fingers):
        col = FINGER_COLOURS[i % len(FINGER_COLOURS)]
        chain = drawings.finger_chain(f)
        pts += chain
        lines.append({"p": [_p(q) for q in chain], "c": col, "w": 3.0})
        legend.append({"t": f"finger {f.name}", "c": col, "m": "line"})
        for j in f.joints:
            q = None if j.point is None else as_float(j.point)
            joints.append({"name": j.name, "type": j.type.value, "finger": f.name,
                           "point": None if q is None else _p(q), "axes": [_p(a) for a in j.axes]})
            if q is None:
                continue
            if j.type not in kinds:
                kinds.append(j.type)
            points.append({"p": _p(q), "m": drawings.KIND_MARKER[j.type], "c": col, "s": 7,
                           "n": f"{j.name} ({j.type.value}, finger {f.name})"})
            labels.append({"p": _p(q), "t": j.name, "c": "#222"})
            for n, a in enumerate(j.axes):
                u = as_float(a)
                u = u / np.linalg.norm(u) * 0.12 * L
                lines.append({"p": [_p(q - u), _p(q + u)], "c": "#000", "w": 1.2})
                if j.type is JointType.U:
                    labels.append({"p": _p(q + 1.3 * u), "t": str(n + 1), "c": "#000", "b": True})
        c = as_float(f.contact.point)
        contacts.append({"name": f.contact.name, "type": f.contact.type.value, "finger": f.name, "point": _p(c)})
        points.append({"p": _p(c), "m": "X", "c": col, "s": 8, "n": f"{f.contact.name} ({f.contact.type.value} "
                                                                      f"contact, finger {f.name})"})
        labels.append({"p": _p(c), "t": f.contact.name, "c": "#222"})
    P = np.array(pts)
    bases = [as_float(f.joints[0].point)[:2] for f in hand.fingers if f.joints and f.joints[0].point is not None]
    palm = max([float(np.linalg.norm(b)) for b in bases] + [0.25 * L]) * 1.2
    t = np.linspace(0, 2 * np.pi, 49)
    lines.insert(0, {"p": [_p((palm * np.cos(a), palm * np.sin(a), 0.0)) for a in t], "c": "#999", "w": 1.2,
                     "f": "rgba(0,0,0,0.06)"})
    points.append({"p": _p(O), "m": "*", "c": "#000", "s": 10, "n": "O (object reference point)"})
    labels.append({"p": _p(O), "t": "O", "c": "#000"})
    extent = float(np.linalg.norm(P - O, axis=1).max()) * 1.1
    # what the layout does
    prims = [tuple(p) for p in extras.get("primitives") or ()]
    unc_expr = extras.get("uncontrollable", "")
    marks, unc = drawings.hand_marks(hand, prims, unc_expr)
    colour = {n: drawings.PRIMITIVE_COLOURS[k % len(drawings.PRIMITIVE_COLOURS)] for k, (n, _) in enumerate(prims)}
    for m in marks:
        col = colour[m.label.split(", ")[0]]
        tip = _mark_lines(lines, m, col, L, extent, False)
        labels.append({"p": _p(tip), "t": m.label, "c": col, "b": True})
    drawn = {n for m in marks for n in m.label.split(", ")}
    for n, motion in prims:
        legend.append({"t": f"met: {n} = {motion}" + ("" if n in drawn else " (not drawn)"), "c": colour[n],
                       "m": "arrow"})
    for m in unc:
        _mark_lines(lines, m, drawings.UNCONTROLLABLE_COLOUR, L, extent, True)
    if unc:
        words = "; ".join(drawings.describe(hand, m) for m in unc)
        legend.append({"t": f"uncontrollable: {unc_expr} ({words})" if unc_expr else
                       f"uncontrollable (reference pose): {words}", "c": drawings.UNCONTROLLABLE_COLOUR,
                       "m": "dash"})
    for k in sorted(kinds, key=list(drawings.KIND_MARKER).index):
        legend.append({"t": f"joint {drawings.KIND_LABEL[k]}", "c": "#888", "m": drawings.KIND_MARKER[k]})
    legend += [{"t": "joint axis", "c": "#000", "m": "line"}, {"t": "fingertip contact", "c": "#888", "m": "X"},
               {"t": "O object reference point", "c": "#000", "m": "*"}]
    # the view's sphere: the hand, the palm and the primitives' marks (not an axis spanning the hand)
    B = np.vstack([P] + [np.array(ln["p"]) for ln in lines if not ln.get("x")])
    lo, hi = B.min(0), B.max(0)
    return {"title": title or hand.name, "note": str(extras.get("note") or ""), "units": hand.units or "",
            "centre": _p((lo + hi) / 2),
            "radius": round(float(max(np.linalg.norm(B - (lo + hi) / 2, axis=1).max(), 1e-9)), 6),
            "lines": lines, "points": points, "labels": labels, "joints": joints, "contacts": contacts,
            "legend": legend}


def _mark_lines(lines: list, m: drawings.Mark, col: str, L: float, extent: float, unc: bool):
    """A mark as polylines (an arrow, or an axis line and a curved arrow); where its label goes."""
    P, a = np.array(m.point), np.array(m.axis)
    if m.kind == "T":
        tip = P + 0.32 * L * a
        lines.append({"p": [_p(P), _p(tip)], "c": col, "w": 2.0, "a": True, "d": unc, "x": unc})
        return tip
    half = extent if unc else 0.22 * L
    lines.append({"p": [_p(P - half * a), _p(P + half * a)], "c": col, "w": 1.6 if unc else 1.0, "d": True, "x": unc})
    arc = drawings._arc(P + (0.12 * L * a if m.kind == "H" else 0), a, (0.06 if unc else 0.11) * L)
    lines.append({"p": [_p(q) for q in arc], "c": col, "w": 1.6 if unc else 2.0, "a": True})
    return arc[len(arc) // 2]


def _json(data: dict) -> str:
    """JSON safe inside ``<script>``: no ``<`` (so no ``</script>`` or ``<!--``)."""
    return json.dumps(data, ensure_ascii=False, separators=(",", ":")).replace("<", "\\u003c")


def scene_html(hand: HandSpec, title: str = "", extras: dict | None = None, width: int = 640,
               height: int = 420, anchor: str | None = None) -> str:
    """One rotatable view of ``hand`` (see :func:`scene_data` for ``extras``): a ``<figure>``
    with the canvas, its data and its legend -- drawn by :func:`scene_script`, which the page
    must hold once.  ``anchor``: the figure's ``id`` (default: one from its content, so the
    same view gives the same bytes)."""
    data = scene_data(hand, title, extras)
    blob = _json(data)
    n = anchor or "hs3d-" + hashlib.sha1(blob.encode()).hexdigest()[:10]
    esc = html.escape
    items = "".join(
        f'<li><span class="hs3d-key" style="color:{esc(e["c"])}">'
        f'{esc({"line": "━", "dash": "╍", "arrow": "➜"}.get(e["m"], _SYMBOL.get(e["m"], "•")))}</span> '
        f"{esc(e['t'])}</li>" for e in data["legend"])
    note = f'<div class="hs3d-note">{esc(data["note"])}</div>' if data["note"] else ""
    return (f'<figure class="hs-view3d" id="{esc(n)}">'
            f'<canvas width="{int(width)}" height="{int(height)}" tabindex="0" role="img" '
            f'aria-label="{esc("rotatable 3-D view of " + data["title"])}">{esc(data["title"])}: '
            f"a 3-D view (needs JavaScript)</canvas>"
            f'<script type="application/json" class="hs-scene">{blob}</script>'
            f'<figcaption><b>{esc(data["title"])}</b>{note}'
            f'<div class="hs3d-hint">drag to rotate · wheel or pinch to zoom · double-click to reset '
            f"(units: {esc(data['units'] or 'as the hand file')})</div>"
            f'<ul class="hs3d-legend">{items}</ul></figcaption></figure>')


_CSS = """
.hs-view3d{display:inline-block;margin:0.5em 1em 1em 0;vertical-align:top;max-width:100%}
.hs-view3d canvas{border:1px solid #ccc;border-radius:4px;background:#fff;touch-action:none;cursor:grab;
  max-width:100%;display:block}
.hs-view3d canvas:active{cursor:grabbing}
.hs-view3d canvas:focus{outline:2px solid #4a90d9}
.hs-view3d figcaption{font:12px sans-serif;max-width:640px}
.hs3d-note,.hs3d-hint{color:#555;margin:2px 0}
.hs3d-legend{list-style:none;padding:0;margin:4px 0;columns:2;column-gap:1.5em}
.hs3d-legend li{margin:1px 0;break-inside:avoid}
.hs3d-key{display:inline-block;width:1.3em;text-align:center}
"""

_JS = r"""
(function () {
  "use strict";
  if (window.hsView3d) { return; }
  function mul(R, v) {
    return [R[0] * v[0] + R[1] * v[1] + R[2] * v[2], R[3] * v[0] + R[4] * v[1] + R[5] * v[2],
            R[6] * v[0] + R[7] * v[1] + R[8] * v[2]];
  }
  function rot(az, el) {  // palm frame -> view (x right, y up, z towards the viewer)
    var ca = Math.cos(az), sa = Math.sin(az), ce = Math.cos(el), se = Math.sin(el);
    return [-sa, ca, 0, -se * ca, -se * sa, ce, ce * ca, ce * sa, se];
  }
  function nice(x) {
    var k = Math.pow(10, Math.floor(Math.log(x) / Math.LN10)), best = k;
    [1, 2, 5, 10].forEach(function (m) { if (Math.abs(m * k - x) < Math.abs(best - x)) { best = m * k; } });
    return best;
  }
  function marker(g, m, x, y, s) {
    g.beginPath();
    if (m === "s") { g.rect(x - s * 0.8, y - s * 0.8, s * 1.6, s * 1.6); }
    else if (m === "D") {
      g.moveTo(x, y - s); g.lineTo(x + s, y); g.lineTo(x, y + s); g.lineTo(x - s, y); g.closePath();
    } else if (m === "^") {
      g.moveTo(x, y - s); g.lineTo(x + s, y + s * 0.8); g.lineTo(x - s, y + s * 0.8); g.closePath();
    }
    else if (m === "P" || m === "X") {
      var w = s * 0.38, r = s, pts = [[-w, -r], [w, -r], [w, -w], [r, -w], [r, w], [w, w], [w, r], [-w, r], [-w, w],
                                      [-r, w], [-r, -w], [-w, -w]];
      var c = m === "X" ? Math.SQRT1_2 : 1, d = m === "X" ? Math.SQRT1_2 : 0;
      pts.forEach(function (p, i) {
        var px = x + c * p[0] - d * p[1], py = y + d * p[0] + c * p[1];
        if (i) { g.lineTo(px, py); } else { g.moveTo(px, py); }
      });
      g.closePath();
    } else if (m === "h" || m === "*") {
      var n = m === "h" ? 6 : 10;
      for (var i = 0; i < n; i++) {
        var a = -Math.PI / 2 + i * 2 * Math.PI / n, rr = (m === "*" && i % 2) ? s * 0.45 : s * 1.1;
        var px = x + rr * Math.cos(a), py = y + rr * Math.sin(a);
        if (i) { g.lineTo(px, py); } else { g.moveTo(px, py); }
      }
      g.closePath();
    } else { g.arc(x, y, s * 0.9, 0, 2 * Math.PI); }
    g.fill();
    g.stroke();
  }
  function View(fig) {
    var el = fig.querySelector("script.hs-scene"), canvas = fig.querySelector("canvas");
    this.data = JSON.parse(el.textContent);
    this.canvas = canvas;
    this.reset();
    this.bind();
    this.draw();
  }
  View.prototype.reset = function () { this.az = -60 * Math.PI / 180; this.el = 22 * Math.PI / 180; this.zoom = 1; };
  View.prototype.bind = function () {
    var self = this, c = this.canvas, ptrs = {}, pinch = null;
    c.addEventListener("pointerdown", function (e) {
      ptrs[e.pointerId] = [e.clientX, e.clientY];
      if (c.setPointerCapture) { c.setPointerCapture(e.pointerId); }
      e.preventDefault();
    });
    c.addEventListener("pointermove", function (e) {
      var p = ptrs[e.pointerId];
      if (!p) { return; }
      var ids = Object.keys(ptrs);
      if (ids.length >= 2) {
        ptrs[e.pointerId] = [e.clientX, e.clientY];
        var a = ptrs[ids[0]], b = ptrs[ids[1]], d = Math.hypot(a[0] - b[0], a[1] - b[1]);
        if (pinch) { self.setZoom(self.zoom * d / pinch); }
        pinch = d;
      } else {
        self.az -= (e.clientX - p[0]) * 0.01;
        self.el = Math.max(-Math.PI / 2, Math.min(Math.PI / 2, self.el + (e.clientY - p[1]) * 0.01));
        ptrs[e.pointerId] = [e.clientX, e.clientY];
      }
      self.draw();
    });
    function up(e) { delete ptrs[e.pointerId]; pinch = null; }
    c.addEventListener("pointerup", up);
    c.addEventListener("pointercancel", up);
    c.addEventListener("wheel", function (e) {
      e.preventDefault();
      self.setZoom(self.zoom * Math.exp(-e.deltaY * 0.0015));
      self.draw();
    }, {passive: false});
    c.addEventListener("dblclick", function () { self.reset(); self.draw(); });
    c.addEventListener("keydown", function (e) {
      var k = e.key, step = 0.08;
      if (k === "ArrowLeft") { self.az += step; } else if (k === "ArrowRight") { self.az -= step; }
      else if (k === "ArrowUp") { self.el = Math.min(Math.PI / 2, self.el + step); }
      else if (k === "ArrowDown") { self.el = Math.max(-Math.PI / 2, self.el - step); }
      else if (k === "+" || k === "=") { self.setZoom(self.zoom * 1.15); }
      else if (k === "-") { self.setZoom(self.zoom / 1.15); }
      else if (k === "0") { self.reset(); } else { return; }
      e.preventDefault();
      self.draw();
    });
    if (window.ResizeObserver) { new ResizeObserver(function () { self.draw(); }).observe(c); }
  };
  View.prototype.setZoom = function (z) { this.zoom = Math.max(0.2, Math.min(20, z)); };
  View.prototype.draw = function () {
    var c = this.canvas, d = this.data, dpr = window.devicePixelRatio || 1;
    var W = c.clientWidth || c.width, H = c.clientHeight || c.height;
    if (c.width !== Math.round(W * dpr) || c.height !== Math.round(H * dpr)) {
      c.width = Math.round(W * dpr); c.height = Math.round(H * dpr);
    }
    var g = c.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, W, H);
    var R = rot(this.az, this.el), k = 0.47 * Math.min(W, H) / d.radius * this.zoom, cx = W / 2, cy = H / 2;
    var ctr = mul(R, d.centre);
    function proj(p) { var v = mul(R, p); return [cx + (v[0] - ctr[0]) * k, cy - (v[1] - ctr[1]) * k, v[2]]; }
    var items = [];
    d.lines.forEach(function (l) {
      var s = l.p.map(proj), z = 0;
      s.forEach(function (q) { z += q[2]; });
      items.push({z: l.f ? -1e300 : z / s.length, line: l, s: s});
    });
    d.points.forEach(function (p) { var s = proj(p.p); items.push({z: s[2], pt: p, s: s}); });
    items.sort(function (a, b) { return a.z - b.z; });
    g.lineCap = "round";
    g.lineJoin = "round";
    items.forEach(function (it) {
      if (it.line) {
        var l = it.line, s = it.s;
        g.beginPath();
        s.forEach(function (q, i) { if (i) { g.lineTo(q[0], q[1]); } else { g.moveTo(q[0], q[1]); } });
        if (l.f) { g.fillStyle = l.f; g.fill(); }
        g.setLineDash(l.d ? [6, 4] : []);
        g.strokeStyle = l.c; g.lineWidth = l.w || 1;
        g.stroke();
        g.setLineDash([]);
        if (l.a && s.length > 1) {
          var a = s[s.length - 2], b = s[s.length - 1], ang = Math.atan2(b[1] - a[1], b[0] - a[0]), h = 9;
          g.beginPath();
          g.moveTo(b[0], b[1]);
          g.lineTo(b[0] - h * Math.cos(ang - 0.4), b[1] - h * Math.sin(ang - 0.4));
          g.lineTo(b[0] - h * Math.cos(ang + 0.4), b[1] - h * Math.sin(ang + 0.4));
          g.closePath();
          g.fillStyle = l.c;
          g.fill();
        }
      } else {
        g.fillStyle = it.pt.c; g.strokeStyle = "#000"; g.lineWidth = 0.8;
        marker(g, it.pt.m, it.s[0], it.s[1], it.pt.s || 6);
      }
    });
    g.textBaseline = "middle";
    d.labels.forEach(function (t) {
      var s = proj(t.p);
      g.font = (t.b ? "bold " : "") + "12px sans-serif";
      g.fillStyle = t.c || "#222";
      g.fillText(t.t, s[0] + (t.t.length > 1 || !t.b ? 8 : -3), s[1]);
    });
    // scale bar and axes triad
    var bar = nice(0.2 * W / k), x0 = 14, y0 = H - 14;
    g.strokeStyle = "#000"; g.lineWidth = 2;
    g.beginPath(); g.moveTo(x0, y0); g.lineTo(x0 + bar * k, y0); g.stroke();
    g.font = "11px sans-serif"; g.fillStyle = "#000"; g.textBaseline = "bottom";
    g.fillText(bar + " " + d.units, x0, y0 - 3);
    var tx = W - 40, ty = H - 34;
    [["x", [1, 0, 0]], ["y", [0, 1, 0]], ["z", [0, 0, 1]]].forEach(function (e) {
      var v = mul(R, e[1]);
      g.strokeStyle = "#555"; g.lineWidth = 1.2;
      g.beginPath(); g.moveTo(tx, ty); g.lineTo(tx + 22 * v[0], ty - 22 * v[1]); g.stroke();
      g.fillStyle = "#333"; g.textBaseline = "middle";
      g.fillText(e[0], tx + 28 * v[0] - 3, ty - 28 * v[1]);
    });
  };
  function init(root) {
    var figs = (root || document).querySelectorAll("figure.hs-view3d");
    Array.prototype.forEach.call(figs, function (f) {
      if (f.hsView) { return; }
      try { f.hsView = new View(f); } catch (err) { if (window.console) { console.error("hsView3d:", err); } }
    });
  }
  window.hsView3d = {init: init};
  init(document);
  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", function () { init(document); });
  }
})();
"""


def scene_script() -> str:
    """The style and the script that draw every :func:`scene_html` view of a page (once per
    page; no library, no network)."""
    return f"<style>{_CSS}</style><script>{_JS}</script>"
