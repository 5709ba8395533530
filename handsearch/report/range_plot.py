"""A figure of one range: the joint values along the path, the ends marked with their reasons,
and the independent forward-kinematics residual of every sample (``docs/ranges.md``).

``python -m handsearch.report.range_plot [PNG]`` draws the page's figure: the 2F-2RR hand
with a limit on ``B1``, lifting.
"""

from __future__ import annotations

import dataclasses
import sys

import numpy as np

from handsearch.engine.ranges import basic_generators, trace
from handsearch.model.spec import HandSpec

__all__ = ["example_hand", "plot_range"]

FIGURE = "docs/images/ranges-2F-2RR-lift.png"


def plot_range(hand: HandSpec, generator: str, path: str, points: int = 40) -> str:
    """Draw the range of ``generator`` (a :func:`~handsearch.engine.ranges.basic_generators`
    label, e.g. ``T(z)``) of ``hand`` to the PNG ``path``; returns ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tr = trace(hand, basic_generators(hand)[generator], points=points)
    r = tr["range"]
    unit = "°" if r.unit == "deg" else f" {r.unit}"
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.5, 5.6), sharex=True,
                                      gridspec_kw={"height_ratios": [3, 1.3]})
    for name, vals in tr["joints"].items():
        top.plot(tr["t"], vals, label=name)
    for j in hand.joints:
        for c, lim in zip(j.coordinates, j.coordinate_limits()):
            if lim is not None:
                for b in lim:
                    if b:
                        top.axhline(np.degrees(float(b)), color="0.6", lw=0.8, ls=":")
                        top.annotate(f"{c} limit", (tr["t"][0], np.degrees(float(b))), fontsize=7, color="0.4",
                                     va="bottom")
    for key, t in (("minus", r.minus), ("plus", r.plus)):
        for ax in (top, bottom):
            ax.axvline(t, color="crimson", lw=1.2)
        top.annotate(f"t{'₋' if key == 'minus' else '₊'} = {t:.3g}{unit}\n{r.ends[key]}", (t, 0.98),
                     xycoords=("data", "axes fraction"), ha="left" if key == "minus" else "right", va="top",
                     fontsize=8, color="crimson", xytext=(4 if key == "minus" else -4, 0),
                     textcoords="offset points")
    top.axvline(0.0, color="0.3", lw=0.8, ls="--")
    top.set_ylabel("joint value (°)")
    top.legend(fontsize=8, ncol=4, loc="lower center")
    top.set_title(f"{hand.name}: {generator} within the joint limits")
    bottom.semilogy(tr["t"], np.maximum(tr["residual"], 1e-16), ".", ms=3, color="k")
    bottom.set_ylabel("FK residual")
    bottom.set_xlabel(f"object motion along {generator} ({r.unit})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def example_hand() -> HandSpec:
    """The page's example: 2F-2RR with ``B1`` limited to ``[−20°, +12°]`` from the reference."""
    from handsearch.model.handfile import load_hand

    hand = load_hand("search_spaces/hands/2F-2RR.yaml")
    lim = (float(np.radians(-20)), float(np.radians(12)))
    fingers = tuple(dataclasses.replace(f, joints=tuple(dataclasses.replace(j, limits=lim) if j.name == "B1" else j
                                                        for j in f.joints)) for f in hand.fingers)
    return dataclasses.replace(hand, fingers=fingers, name="2F-2RR, B1 limited to [−20°, +12°]")


if __name__ == "__main__":  # pragma: no cover
    print(plot_range(example_hand(), "T(z)", sys.argv[1] if len(sys.argv) > 1 else FIGURE))
