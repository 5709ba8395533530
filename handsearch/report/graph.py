"""Drawing the graph of kinematic constraints and its reduction (like the paper's Figs. 3–5).

Three panels: (a) the graph of the hand–object chain, nodes numbered as in the paper
(1 the palm), edges labelled with the pairs' subgroups; (b) after the serial reductions,
palm and object joined by one edge per finger (``S1``, ``S2``, …); (c) after the parallel
reductions, a single edge carrying the object's motion.

Examples
--------
>>> import tempfile, os
>>> from handsearch.model.handfile import load_hand
>>> from handsearch.analysis.analyze import analyze
>>> res = analyze(load_hand("search_spaces/hands/2F-2RR.yaml"))
>>> path = os.path.join(tempfile.mkdtemp(), "g.png")
>>> draw_graph(res, path) == path and os.path.getsize(path) > 0
True
"""

from __future__ import annotations

__all__ = ["draw_graph"]


def draw_graph(res, path: str) -> str:
    """Draw ``res.graph`` (an :class:`~handsearch.analysis.analyze.AnalysisResult`) to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = res.graph
    if g is None:
        raise ValueError("no graph to draw: the reduction engine did not run")
    fingers = []
    for _, _, d in g.edges(data=True):
        if d["finger"] not in fingers:
            fingers.append(d["finger"])
    fig, axes = plt.subplots(1, 3, figsize=(15, 2.2 + 1.4 * len(fingers)), gridspec_kw={"width_ratios": [3, 1.4, 1.4]})
    # (a) full graph: palm left, object right, one row per finger
    ax = axes[0]
    pos = {"palm": (0.0, 0.0), "object": (1.0, 0.0)}
    rows = len(fingers)
    for r, f in enumerate(fingers):
        links = [n for n in g.nodes if g.nodes[n]["finger"] == f]
        y = (rows - 1) / 2 - r
        for k, n in enumerate(links):
            pos[n] = ((k + 1) / (len(links) + 1), y)
    for u, v, d in g.edges(data=True):
        (x1, y1), (x2, y2) = pos[u], pos[v]
        ax.plot([x1, x2], [y1, y2], color="0.45", lw=1.2, zorder=1)
        ax.text((x1 + x2) / 2, (y1 + y2) / 2 + 0.08, d["label"].split(" = ")[-1], ha="center", fontsize=7.5,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85})
    for n, (x, y) in pos.items():
        kind = g.nodes[n]["kind"]
        color = {"palm": "#4c72b0", "object": "#dd8452", "link": "#cccccc"}[kind]
        ax.scatter([x], [y], s=380, color=color, zorder=2, edgecolor="k")
        ax.text(x, y, str(g.nodes[n]["index"]), ha="center", va="center", fontsize=9, zorder=3)
    ax.set_title(f"(a) {res.name}: graph of kinematic constraints", fontsize=10)
    ax.text(0.0, -rows / 2 - 0.1, "palm", ha="center", fontsize=8)
    ax.text(1.0, -rows / 2 - 0.1, "object", ha="center", fontsize=8)
    # (b) after serial reductions
    serial = [s for s in res.derivation if s.operation == "serial" and not s.locked]
    ax = axes[1]
    for k, s in enumerate(serial):
        y = (len(serial) - 1) / 2 - k
        ax.plot([0, 0.5, 1], [0, 0.35 * y, 0], color="0.45", lw=1.2, zorder=1)
        ax.text(0.5, 0.35 * y, f"{s.label} = {s.result}", ha="center", va="center", fontsize=7.5,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85})
    # (c) final
    axc = axes[2]
    axc.plot([0, 1], [0, 0], color="0.45", lw=1.2)
    axc.text(0.5, 0.1, res.motion, ha="center", fontsize=8, wrap=True)
    axc.text(0.5, -0.25, f"[{res.motion_verdict}]", ha="center", fontsize=8, color="0.3")
    for a, title in ((ax, "(b) serial reductions"), (axc, "(c) parallel reductions")):
        a.scatter([0, 1], [0, 0], s=380, color=["#4c72b0", "#dd8452"], edgecolor="k", zorder=3)
        a.set_title(title, fontsize=10)
        a.set_xlim(-0.3, 1.3)
        a.set_ylim(-1.0, 1.0)
    for a in axes:
        a.axis("off")
    axes[0].set_xlim(-0.15, 1.15)
    axes[0].set_ylim(-rows / 2 - 0.4, rows / 2)
    fig.tight_layout()
    try:
        from handsearch.core.files import atomic_savefig

        atomic_savefig(fig, path, dpi=110)
    finally:
        plt.close(fig)
    return path
