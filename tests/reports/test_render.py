"""Report rendering: HTML, Markdown, CSV and manifest from one Report, written atomically."""

import csv
import html.parser
import io
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pytest

from secplan.reports.render import Figure, Report, Section, Table, render_csv, render_markdown, save_figure, write_report


class _Collect(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.tables, self._cur, self.text = [], [], None, []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.imgs.append(a["src"])
        if tag == "table":
            self.tables.append(a.get("id"))

    def handle_data(self, data):
        self.text.append(data)


def _report(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    save_figure(fig, tmp_path / "figures" / "line.png")
    head = Table(("quantity", "value"), (("game value", 0.25), ("certified", True), ("time | s", 1.5)), ident="headline")
    results = Table(("cell", "exact", "learned"), (("(0, 0)", 1 / 3, None), ("(0, 1)", float("nan"), 0.5)))
    sec = Section("Figures", ("A <b> paragraph & more.",), (), (Figure("figures/line.png", "a line"),))
    return Report("Test <report>", head, (sec,), results, {"value": float("nan"), "arr": np.arange(3)})


def test_write_report_files_parse(tmp_path):
    paths = write_report(tmp_path, _report(tmp_path))
    assert set(paths) == {"html", "markdown", "csv", "manifest"}
    p = _Collect()
    p.feed((tmp_path / "index.html").read_text())
    assert p.imgs == ["figures/line.png"] and (tmp_path / p.imgs[0]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "headline" in p.tables
    assert "A <b> paragraph & more." in "".join(p.text)  # escaped, then read back as text
    rows = list(csv.reader(io.StringIO((tmp_path / "results.csv").read_text())))
    assert rows == [["cell", "exact", "learned"], ["(0, 0)", repr(1 / 3), ""], ["(0, 1)", "", "0.5"]]
    man = json.loads((tmp_path / "manifest.json").read_text())
    assert man["value"] is None and man["arr"] == [0, 1, 2] and man["schema"] == 1
    assert "figures/line.png" in man["files"] and "index.html" in man["files"]
    md = (tmp_path / "index.md").read_text()
    assert "| time \\| s | 1.5 |" in md and "![a line](figures/line.png)" in md
    assert not [f for f in tmp_path.rglob(".tmp-*")]  # atomic writes leave nothing behind


def test_missing_figure_is_bad_input(tmp_path):
    r = _report(tmp_path)
    (tmp_path / "figures" / "line.png").unlink()
    with pytest.raises(ValueError, match="figures/line.png"):
        write_report(tmp_path, r)


def test_table_rejects_ragged_rows():
    with pytest.raises(ValueError, match="row 1"):
        Table(("a", "b"), ((1, 2), (3,)))


def test_csv_booleans_and_markdown_none():
    t = Table(("k", "v"), (("x", True), ("y", None)))
    assert render_csv(t) == "k,v\nx,true\ny,\n"
    assert "| y | - |" in render_markdown(Report("t", t))
