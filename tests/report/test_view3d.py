"""The report's rotatable 3-D views (handsearch.report.view3d): self-contained fragments, the
script once per page, data that parses and holds every joint and contact."""

import json
import re
import shutil
import subprocess

import pytest

from handsearch.model.handfile import load_hand
from handsearch.report import view3d

HANDS = ["search_spaces/hands/2F-2RR.yaml", "search_spaces/hands/3F-2UR1RR.yaml"]
EXTRAS = {"primitives": [("twist", "R(O,z)"), ("lift", "T(z)")], "uncontrollable": "{R(C1, c1c2)}",
          "note": "object DOF 4"}
DATA = re.compile(r'<script type="application/json" class="hs-scene">(.*?)</script>', re.DOTALL)


def _page(frags) -> str:
    return ("<!doctype html><html><head><meta charset='utf-8'><title>t</title></head><body>" + "".join(frags)
            + view3d.scene_script() + "</body></html>")


@pytest.mark.parametrize("path", HANDS)
def test_fragment_is_self_contained_and_holds_every_joint_and_contact(path):
    hand = load_hand(path)
    frag = view3d.scene_html(hand, hand.name, EXTRAS)
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", frag, re.IGNORECASE)
    assert "http://" not in frag and "https://" not in frag
    assert frag.count("<canvas") == 1 and "<script>" not in frag  # data only: the code is scene_script's
    (raw,) = DATA.findall(frag)
    data = json.loads(raw)
    assert sorted(j["name"] for j in data["joints"]) == sorted(j.name for j in hand.joints)
    assert [c["name"] for c in data["contacts"]] == [f.contact.name for f in hand.fingers]
    for j in data["joints"]:
        src = next(x for x in hand.joints if x.name == j["name"])
        assert j["type"] == src.type.value and len(j["axes"]) == len(src.axes)
    assert data["units"] == "mm" and data["radius"] > 0 and len(data["centre"]) == 3
    legend = " ".join(e["t"] for e in data["legend"])
    assert "met: twist" in legend and "met: lift" in legend
    assert any(line.get("a") for line in data["lines"])  # the primitives' arrows


def test_script_emitted_once_for_many_views():
    hands = [load_hand(p) for p in HANDS]
    page = _page([view3d.scene_html(h, f"#{k} {h.name}") for k in range(5) for h in hands])
    assert page.count("<script>") == 1 and page.count('class="hs-scene"') == 10
    assert len(set(re.findall(r'id="(hs3d-[0-9a-f]+)"', page))) == 10  # ids unique on the page
    assert view3d.scene_html(hands[0], "x") == view3d.scene_html(hands[0], "x")  # the same bytes each time
    assert "http://" not in page and "https://" not in page


def test_data_cannot_close_the_script_or_inject_markup():
    hand = load_hand(HANDS[0])
    frag = view3d.scene_html(hand, "</script><b>x</b>", {"note": "<!-- & -->"})
    (raw,) = DATA.findall(frag)
    assert json.loads(raw)["title"] == "</script><b>x</b>"
    assert "<b>x</b>" not in frag and "<!--" not in frag


@pytest.mark.skipif(shutil.which("chromium") is None, reason="needs headless chromium")
def test_views_draw_without_console_errors(tmp_path):
    hands = [load_hand(p) for p in HANDS]
    page = tmp_path / "views.html"
    probe = ("<script>window.addEventListener('load',function(){document.title="
             "document.querySelectorAll('figure.hs-view3d').length+' views, '+"
             "Array.prototype.filter.call(document.querySelectorAll('figure.hs-view3d'),"
             "function(f){return f.hsView;}).length+' drawn';});</script>")
    page.write_text(_page([view3d.scene_html(h, h.name, EXTRAS) for h in hands]).replace("</body>", probe + "</body>"),
                    encoding="utf-8")
    run = subprocess.run(["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr",
                          "--v=0", "--virtual-time-budget=2000", "--dump-dom", page.as_uri()],
                         capture_output=True, text=True, timeout=60, check=False)
    assert "<title>2 views, 2 drawn</title>" in run.stdout
    console = [ln for ln in run.stderr.splitlines() if ":CONSOLE" in ln]
    assert console == [], console
