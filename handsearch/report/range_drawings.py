"""Drawings of a hand at the ends of its ranges (matplotlib, Agg backend): the reference pose
beside each end of each one-parameter range, every end drawn at its **witness** -- the joint
values the range engine found there (:func:`handsearch.engine.ranges.primitive_ranges`).

Each panel is the same oblique view as :func:`handsearch.report.drawings.hand_figure`'s 3-D
panel, at one scale for all panels: finger chains (palm side first), the contacts joined as
the held object's outline, O (the object reference point) and the end's reason.  A pose is
built by :func:`pose_at`: the witness's joint values carried through the fingers' screws
(:func:`handsearch.engine.repose.repose`), the object moved by ``exp(t·ξ)``.

Examples
--------
>>> from handsearch.model.handfile import load_hand
>>> hand = load_hand("search_spaces/hands/2F-2RR.yaml")
>>> moved = pose_at(hand, {"A1": 10.0, "B1": -20.0}, None)
>>> [round(x, 6) for x in moved.fingers[1].contact.point] == [round(float(x), 6) for x in
...  hand.fingers[1].contact.point]   # finger 2 stays at the reference
True
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from handsearch.core import screws
from handsearch.core.files import atomic_savefig
from handsearch.model.spec import HandSpec, JointType, as_float
from handsearch.report.drawings import _VIEW, DPI, finger_chain

__all__ = ["draw_range_ends", "end_poses", "pose_at", "range_figure"]


def _rotation(hand: HandSpec, coordinate: str) -> bool:
    """Whether a joint coordinate is a rotation (``P`` and a ``C`` joint's slide are not)."""
    for f in hand.fingers:
        for j in f.joints:
            if coordinate in j.coordinates:
                if j.type is JointType.P:
                    return False
                return not (j.type is JointType.C and coordinate.endswith(".2"))
    return True


def pose_at(hand: HandSpec, witness: dict[str, float], twist: np.ndarray | None, t: float = 0.0) -> HandSpec:
    """``hand`` reposed at a witness (joint coordinate -> degrees, or length units for
    slides; joints not named stay at the reference), the object moved by ``exp(t·twist)``
    (``twist``: palm units, a unit rotation with ``t`` in degrees or a unit translation with
    ``t`` in length units; ``None``: not moved)."""
    from handsearch.engine.numeric import Config, build
    from handsearch.engine.repose import repose

    model = build(hand)
    L = model.scale
    theta = np.zeros(model.n)
    for name, v in witness.items():
        if name in model.names:
            theta[model.index(name)] = math.radians(v) if _rotation(hand, name) else float(v) / L
    g = np.eye(4)
    if twist is not None and t:
        xi = np.asarray(twist, float).copy()
        rot = np.linalg.norm(xi[:3]) > 1e-12
        s = math.radians(t) if rot else float(t)
        g = screws.exp6(xi * s)
        g[:3, 3] /= L  # repose takes the object's displacement in scaled units
    return repose(hand, Config(theta, g), model)


def end_poses(hand: HandSpec, ranges: dict) -> list[tuple[str, str, HandSpec]]:
    """``(label, reason, hand)`` for each end of each one-parameter range in ``ranges`` (the
    JSON of :func:`handsearch.engine.ranges.to_json`) with a non-zero extent, ends at 0
    left out (multi-dimensional primitives are not drawn)."""
    from handsearch.engine.ranges import basic_generators

    gens = basic_generators(hand)
    out = []
    for name, r in ranges.items():
        if "witness" not in r:  # a multi-dimensional primitive: its generators are not drawn
            continue
        g = r
        twist = gens.get(str(g.get("generator", "")))
        unit = g.get("unit", "")
        for side in ("minus", "plus"):
            t = float(g.get(side) or 0.0)
            w = (g.get("witness") or {}).get(side)
            if t == 0 or w is None:
                continue
            end = (g.get("ends") or {}).get(side) or {}
            why = str(end.get("reason", ""))
            if why == "limit" and end.get("joint"):
                why = f"{end['joint']} {end.get('bound', '')} limit".strip()
            shown = f"{t:+.4g}°" if unit == "deg" else f"{t:+.4g} {unit}"
            out.append((f"{name} {shown}", why, pose_at(hand, w, twist, t)))
    return out


def _panel_ink(hand: HandSpec) -> tuple[list, np.ndarray, np.ndarray]:
    chains = [np.array(finger_chain(f)) @ _VIEW for f in hand.fingers]
    contacts = np.array([as_float(f.contact.point) for f in hand.fingers]) @ _VIEW
    return chains, contacts, as_float(hand.reference) @ _VIEW


def range_figure(hand: HandSpec, poses: list[tuple[str, str, HandSpec]], title: str = "", dpi: int = DPI):
    """The figure: the reference pose, then each pose of :func:`end_poses`, side by side at
    one scale (at most four panels a row)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    panels = [("reference", "", hand)] + list(poses)
    inks = [_panel_ink(h) for _, _, h in panels]
    pts = np.vstack([np.vstack(c + [k, o[None]]) for c, k, o in inks])
    lo, hi = pts.min(0), pts.max(0)
    span = np.maximum(hi - lo, 1e-9)
    lo, hi = lo - 0.08 * span, hi + 0.08 * span
    cols = min(4, len(panels))
    rows = -(-len(panels) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols, 2.8 * rows), dpi=dpi, squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax in axes.ravel():
        ax.set_axis_off()
    for ax, (label, why, _), (chains, contacts, O) in zip(axes.ravel(), panels, inks):
        ref_chains = inks[0][0]
        if label != "reference":
            for c in ref_chains:
                ax.plot(c[:, 0], c[:, 1], color="0.85", lw=1.6, zorder=1)
        for i, c in enumerate(chains):
            ax.plot(c[:, 0], c[:, 1], color=colours[i % len(colours)], lw=2.0, marker="o", ms=3.5, zorder=2)
        if len(contacts) > 2:  # the held object's outline
            ax.fill(contacts[:, 0], contacts[:, 1], color="0.6", alpha=0.35, zorder=1)
        elif len(contacts) == 2:
            ax.plot(contacts[:, 0], contacts[:, 1], color="0.45", lw=3, alpha=0.5, zorder=1)
        ax.plot(contacts[:, 0], contacts[:, 1], "X", color="k", ms=5, zorder=3)
        ax.plot([O[0]], [O[1]], "*", color="k", ms=8, zorder=4)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_title(label + (f"\nends: {why}" if why else "\n"), fontsize=8)
    fig.suptitle(title or hand.name, fontsize=9)
    fig.text(0.5, 0.005, "each end drawn at its witness (joint values); grey: the reference pose", fontsize=7,
             ha="center", va="bottom", color="0.3")
    fig.tight_layout(rect=(0, 0.03, 1, 0.95))
    return fig


def draw_range_ends(hand: HandSpec, ranges: dict, path: Path, title: str = "") -> bool:
    """The PNG of :func:`range_figure` at ``path``; False (nothing written) when no range
    has a non-zero end."""
    import matplotlib.pyplot as plt

    poses = end_poses(hand, ranges)
    if not poses:
        return False
    fig = range_figure(hand, poses, title)
    try:
        atomic_savefig(fig, path)
    finally:
        plt.close(fig)
    return True
