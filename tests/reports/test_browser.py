"""The HTML report in a real headless browser (Chromium): on every report page every image loads,
no text overflows its box or the page, the headline table is visible, and a screenshot of each
page is not blank. Skipped where Chromium is not installed (Debian: ``apt-get install -y
chromium``; ``.ci/run`` installs it)."""

import html
import json
import os
import re
import shutil
import subprocess

import numpy as np
import pytest

CHROMIUM = next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (apt-get install -y chromium)")]

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars",
         "--window-size=1280,1400"]

# After load: which images failed, and whether the headline table is laid out inside the window.
PROBE = """<script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var broken = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); })
                   .map(function (i) { return i.getAttribute('src'); });
  var t = document.getElementById('headline');
  var r = t ? t.getBoundingClientRect() : null;
  var s = t ? getComputedStyle(t) : null;
  var visible = !!(r && r.width > 0 && r.height > 0 && r.top >= 0 && r.top < window.innerHeight &&
                   s.visibility !== 'hidden' && s.display !== 'none');
  // text that does not fit: an element wider than its box, or a page wider than the window
  var overflow = [];
  document.querySelectorAll('h1, h2, h3, p, td, th, figcaption, figure, table, img').forEach(function (e) {
    if (e.scrollWidth > e.clientWidth + 1 && getComputedStyle(e).overflowX !== 'auto') {
      overflow.push(e.tagName + ': ' + (e.textContent || e.getAttribute('src') || '').slice(0, 60));
    }
    var b = e.getBoundingClientRect();
    if (b.right > document.documentElement.clientWidth + 1) {
      overflow.push(e.tagName + ' past the page edge: ' + (e.textContent || e.getAttribute('src') || '').slice(0, 60));
    }
  });
  var p = document.createElement('pre'); p.id = 'secplan-probe';
  p.textContent = JSON.stringify({images: imgs.length, broken: broken, headline_visible: visible,
                                  headline_rows: t ? t.rows.length : 0, overflow: overflow,
                                  page_width: document.documentElement.scrollWidth,
                                  window_width: window.innerWidth});
  document.body.appendChild(p);
});
</script>"""


def _chromium(profile, *args):
    cmd = [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=dict(os.environ, HOME=str(profile)))


def _probe(report_dir, profile, page="index.html", extra=""):
    src = (report_dir / page).read_text()
    probe = report_dir / "probe.html"
    probe.write_text(src.replace("</body>", extra + PROBE + "</body>"))
    r = _chromium(profile, "--virtual-time-budget=15000", "--dump-dom", probe.as_uri())
    m = re.search(r'<pre id="secplan-probe">(.*?)</pre>', r.stdout, re.S)
    assert m, f"no probe output; chromium stderr: {r.stderr[-2000:]}"
    return json.loads(html.unescape(m.group(1)))


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    from secplan.reports.reproduce import reproduce

    out = tmp_path_factory.mktemp("browser") / "surveillance"
    reproduce("surveillance", out, budget="quick", seeds=1)
    return out


def _pages(report):
    return sorted(p.name for p in report.glob("*.html") if p.name != "probe.html")


def test_every_image_loads_and_headline_is_visible(report, tmp_path):
    assert _pages(report) == ["index.html"]
    res = _probe(report, tmp_path / "profile")
    n_png = len(list((report / "figures").glob("*.png")))
    assert res["images"] == n_png >= 5
    assert res["broken"] == []
    assert res["headline_visible"] and res["headline_rows"] > 10


def test_no_text_overflows_on_any_page(report, tmp_path):
    for page in _pages(report):
        res = _probe(report, tmp_path / "profile", page=page)
        assert res["overflow"] == [], (page, res["overflow"][:10])
        assert res["page_width"] <= res["window_width"], page


def test_probe_detects_overflowing_text(report, tmp_path):
    wide = '<table><tr><td style="white-space: nowrap">' + "x" * 3000 + "</td></tr></table>"
    res = _probe(report, tmp_path / "profile", extra=wide)
    assert res["overflow"]


def test_probe_detects_a_broken_image(report, tmp_path):
    res = _probe(report, tmp_path / "profile", extra='<img src="figures/missing.png" alt="x">')
    assert res["broken"] == ["figures/missing.png"]


def test_screenshot_of_every_page_is_not_blank(report, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image as mpimg

    for page in _pages(report):
        shot = tmp_path / f"{page}.png"
        r = _chromium(tmp_path / "profile", f"--screenshot={shot}", "--virtual-time-budget=15000",
                      (report / page).as_uri())
        assert shot.is_file(), r.stderr[-2000:]
        img = mpimg.imread(shot)
        assert img.shape[:2] == (1400, 1280)
        grey = img[..., :3].mean(axis=2)
        assert np.std(grey) > 0.02  # text and tables, not an empty page
        assert (grey < 0.3).mean() > 0.001  # dark text pixels exist
