"""``enumerate --plan`` on a sampled space (three_finger draws its layouts): it measures the screen
on its own chunks (it crashed timing a dedupe a sampled space does not have)."""

from handsearch.cli import main
from tests.paths import ROOT


def test_plan_of_a_sampled_space(tmp_path, capsys):
    space = tmp_path / "three_finger_small.yaml"
    space.write_text((ROOT / "search_spaces" / "three_finger.yaml").read_text(encoding="utf-8")
                     .replace("sample: 20000", "sample: 3000"), encoding="utf-8")
    assert main(["enumerate", str(space), "--plan", "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "unique layouts after symmetries: 3,000 (a sampled space: its samples)" in out
    assert "screen rate measured here:" in out and (tmp_path / "out" / "plan.json").exists()
