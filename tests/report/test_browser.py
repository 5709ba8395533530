"""``report.html`` as a user opens it: rendered by headless Chromium, no console error, every
image loaded, every 3-D view drawn.

A copy of the report gets a probe script at the start of its ``<head>``: it records uncaught
errors and ``console.error`` calls from then on, and at ``load`` writes what it found into the
page's title, which ``--dump-dom`` prints.  ``.ci/run`` installs Chromium (Debian's package).
"""

import re
import shutil
import subprocess

import pytest

from handsearch.cli import main

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="needs headless chromium (apt-get install chromium)")

PROBE = """<script>
window.hsErrors = [];
window.addEventListener('error', function (e) { window.hsErrors.push(String(e.message || e.type)); }, true);
(function () { var err = console.error; console.error = function () {
  window.hsErrors.push(Array.prototype.join.call(arguments, ' ')); return err.apply(console, arguments); }; })();
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var broken = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); })
                   .map(function (i) { return i.getAttribute('src'); });
  var views = document.querySelectorAll('figure.hs-view3d');
  var drawn = Array.prototype.filter.call(views, function (f) { return f.hsView; }).length;
  document.title = 'HS images=' + imgs.length + ' broken=[' + broken.join(',') + '] views=' + views.length
                   + ' drawn=' + drawn + ' errors=[' + window.hsErrors.join(' | ') + ']';
});
</script>"""


def _render(report):
    page = report.with_name("report-probed.html")
    text = report.read_text(encoding="utf-8")
    page.write_text(text.replace("<head>", "<head>" + PROBE, 1), encoding="utf-8")
    run = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--allow-file-access-from-files",
                          "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000", "--dump-dom",
                          page.as_uri()], capture_output=True, text=True, timeout=120, check=False)
    m = re.search(r"<title>(HS [^<]*)</title>", run.stdout)
    assert m, run.stderr[-2000:]
    console = [ln for ln in run.stderr.splitlines() if ":CONSOLE" in ln]
    return m.group(1), console


def _figures(title):
    return {k: v for k, v in re.findall(r"(\w+)=(\[[^\]]*\]|\d+)", title)}


@pytest.mark.slow
@pytest.mark.parametrize("command", ["enumerate", "search"])
def test_report_renders_with_every_image_and_no_console_error(tmp_path, command):
    out = tmp_path / command
    extra = ["--trials", "24"] if command == "search" else []
    assert main([command, "search_spaces/quickstart.yaml", "--out", str(out), "--top", "3", "--no-progress",
                 *extra]) == 0
    title, console = _render(out / "report.html")
    got = _figures(title)
    n_images = 3 + (2 if command == "search" else 0)  # the drawings of the top 3 (and the two plots)
    assert int(got["images"]) == n_images, title
    assert got["broken"] == "[]", title
    assert int(got["views"]) == 3 and int(got["drawn"]) == 3, title
    assert got["errors"] == "[]", title
    assert console == [], console
