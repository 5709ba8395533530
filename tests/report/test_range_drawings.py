"""The report's ranges: each top hand drawn at the ends of its ranges, at the witnesses."""

from __future__ import annotations

import numpy as np
import pytest

from handsearch.core import screws
from handsearch.engine.ranges import basic_generators, primitive_ranges, to_json
from handsearch.model.handfile import load_hand
from handsearch.report.html import range_lines
from handsearch.report.range_drawings import draw_range_ends, end_poses, pose_at


@pytest.fixture(scope="module")
def planar():
    hand = load_hand("search_spaces/hands/2F-2RR.yaml")
    return hand, to_json(primitive_ranges(hand, ["lift", "slide_x"], workspace=False))["ranges"]


def test_each_end_is_drawn_at_its_witness_and_the_contacts_close(planar):
    """At every drawn end, the fingertips (forward kinematics of the witness) sit where the
    object's contact points are carried by exp(t·ξ): the closure holds at the witness."""
    hand, ranges = planar
    poses = end_poses(hand, ranges)
    assert len(poses) == sum((r["minus"] != 0) + (r["plus"] != 0) for r in ranges.values()) >= 3
    gens = basic_generators(hand)
    for label, why, moved in poses:
        name, t = label.split()[0], float(label.split()[1].rstrip("°m"))
        xi = gens[ranges[name]["generator"]]
        g = screws.exp6(xi * (np.radians(t) if ranges[name]["unit"] == "deg" else t))
        for f0, f1 in zip(hand.fingers, moved.fingers):
            want = screws.act(g, [float(x) for x in f0.contact.point])
            assert np.allclose(f1.contact.point, want, atol=1e-3 * hand.length_scale()), (label, f0.name)
        assert why  # every end says why it ends


def test_pose_at_the_reference_is_the_reference(planar):
    hand, _ = planar
    moved = pose_at(hand, {}, None)
    for f0, f1 in zip(hand.fingers, moved.fingers):
        assert np.allclose(f1.contact.point, [float(x) for x in f0.contact.point])
        assert all(np.allclose(a.point, [float(x) for x in b.point]) for a, b in zip(f1.joints, f0.joints))


def test_range_figure_is_written_and_lines_name_the_ends(planar, tmp_path):
    hand, ranges = planar
    assert draw_range_ends(hand, ranges, tmp_path / "r.png", "planar")
    assert (tmp_path / "r.png").stat().st_size > 10_000
    lines = range_lines(ranges)
    assert lines[0].startswith("lift  ") and "mm" in lines[0] and "(ends: " in lines[0]
    assert not draw_range_ends(hand, {"twist": {**ranges["lift"], "minus": 0.0, "plus": 0.0}}, tmp_path / "n.png")


def test_search_report_shows_the_ranges_and_their_drawings(tmp_path):
    from handsearch.design.search import search

    search("search_spaces/two_finger_continuous.yaml", trials=8, seed=1, out=tmp_path, top=2)
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    md = (tmp_path / "ranked.md").read_text(encoding="utf-8")
    assert "lift range" in md and "range columns:" in md
    assert "lift range" in page and "how far it goes" in page
    # rank 1 of this run lifts by less than the space's min_range (5 mm): lift is not met, and says why
    assert "not as far as the space requires" in page
    drawn = sorted(p.name for p in (tmp_path / "figures").glob("ranges-rank-*.png"))
    assert drawn  # rank 1 of this run moves: it is drawn at the ends of its ranges
    for name in drawn:
        assert f"figures/{name}" in page
