"""Drawings of hands (matplotlib, Agg backend): palm, finger chains, axes and contacts."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from handsearch.core.files import atomic_savefig
from handsearch.model.spec import HandSpec, JointType, as_float

__all__ = ["draw_hand"]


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
    marker = {JointType.R: "o", JointType.P: "s", JointType.H: "D", JointType.C: "^", JointType.U: "P",
              JointType.S: "*"}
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
        kinds: dict = {}  # one scatter per joint kind (an artist each is what costs)
        for j in f.joints:
            if j.point is not None:
                kinds.setdefault(j.type, []).append(as_float(j.point))
        for kind, qs in kinds.items():
            Q = np.array(qs)
            ax3.scatter(Q[:, 0], Q[:, 1], Q[:, 2], color=col, marker=marker[kind], s=40)
            ax2.scatter(Q[:, 0], Q[:, 1], color=col, marker=marker[kind], s=40)
        for j in f.joints:
            if j.point is None:
                continue
            q = as_float(j.point)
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
    # fixed margins: tight_layout would draw the whole figure once more to measure it
    fig.subplots_adjust(left=0.02, right=0.97, bottom=0.11, top=0.9, wspace=0.25)
    try:
        atomic_savefig(fig, path)
    finally:
        plt.close(fig)
