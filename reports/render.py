"""Rendering a report: HTML, Markdown, CSV and a JSON manifest, every file written atomically.

A :class:`Report` is plain data (title, a headline table, sections of paragraphs, tables and
figures, the per-cell results table and a manifest); :func:`write_report` turns it into
``index.html``, ``index.md``, ``results.csv`` and ``manifest.json`` in one folder. Figures are
saved by :func:`save_figure` (PNG bytes written atomically) under ``figures/`` and referenced by
relative paths, so the folder can be moved or served as it is. The HTML is self-contained (no
script, no network).

References
----------
docs/style.md §14 (artifacts are data: CSV and JSON, no pickles).
"""

from __future__ import annotations

import csv
import html
import io
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from secplan.files import write_atomic

__all__ = [
    "Figure",
    "Table",
    "Section",
    "Report",
    "format_cell",
    "render_html",
    "render_markdown",
    "render_csv",
    "agg_figure",
    "save_figure",
    "write_report",
]

MANIFEST_SCHEMA = 1


@dataclass(frozen=True)
class Figure:
    """A figure file (path relative to the report folder) with its caption."""

    path: str
    caption: str


@dataclass(frozen=True)
class Table:
    """A table: column names and rows of values (numbers, strings, booleans or None)."""

    columns: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]
    title: str = ""
    ident: str = ""

    def __post_init__(self) -> None:
        for i, r in enumerate(self.rows):
            if len(r) != len(self.columns):
                raise ValueError(f"table {self.title or self.ident!r}: row {i} has {len(r)} values for "
                                 f"{len(self.columns)} columns")


@dataclass(frozen=True)
class Section:
    """A titled section: paragraphs (plain text), then tables, then figures."""

    title: str
    paragraphs: tuple[str, ...] = ()
    tables: tuple[Table, ...] = ()
    figures: tuple[Figure, ...] = ()


@dataclass(frozen=True)
class Report:
    """Everything one report folder holds."""

    title: str
    headline: Table
    sections: tuple[Section, ...] = ()
    results: Table | None = None
    manifest: dict[str, Any] = field(default_factory=dict)
    intro: tuple[str, ...] = ()


def format_cell(v: Any, digits: int = 4) -> str:
    """Text of one table value.

    Examples
    --------
    >>> format_cell(0.123456), format_cell(None), format_cell(True), format_cell(np.float64(1.0)), format_cell(12)
    ('0.1235', '-', 'yes', '1', '12')
    """
    if v is None:
        return "-"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isnan(f):
            return "-"
        if f == int(f) and abs(f) < 1e15:
            return str(int(f))
        if abs(f) >= 1e-3 or f == 0:
            return f"{f:.{digits}f}".rstrip("0").rstrip(".") if abs(f) < 1e6 else f"{f:.4g}"
        return f"{f:.3g}"
    return str(v)


# -- HTML ------------------------------------------------------------------------------------------
_CSS = """
body { font-family: sans-serif; max-width: 1100px; margin: 1.5em auto; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.6em 0 1.2em 0; font-size: 0.9em; max-width: 100%; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.6em; text-align: left; vertical-align: top;
         overflow-wrap: anywhere; }
th { background: #eee; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
td.yes { color: #060; font-weight: bold; } td.no { color: #a00; font-weight: bold; }
figure { display: inline-block; margin: 0.5em 0 1em 0; vertical-align: top; max-width: 100%; }
figure img { max-width: 100%; height: auto; box-sizing: border-box; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; max-width: 40em; }
""".strip()


def _html_table(t: Table) -> str:
    ident = f' id="{html.escape(t.ident)}"' if t.ident else ""
    out = []
    if t.title:
        out.append(f"<h3>{html.escape(t.title)}</h3>")
    out.append(f"<table{ident}>")
    out.append("<thead><tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in t.columns) + "</tr></thead>")
    out.append("<tbody>")
    for r in t.rows:
        cells = []
        for v in r:
            cls = ""
            if isinstance(v, (bool, np.bool_)):
                cls = ' class="yes"' if v else ' class="no"'
            elif isinstance(v, (int, float, np.integer, np.floating)):
                cls = ' class="num"'
            cells.append(f"<td{cls}>{html.escape(format_cell(v))}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def render_html(report: Report) -> str:
    """The report as one self-contained HTML page (images by relative path)."""
    h = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(report.title)}</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>{html.escape(report.title)}</h1>",
    ]
    h += [f"<p>{html.escape(p)}</p>" for p in report.intro]
    h.append("<h2>Headline</h2>")
    h.append(_html_table(report.headline))
    for s in report.sections:
        h.append(f"<h2>{html.escape(s.title)}</h2>")
        h += [f"<p>{html.escape(p)}</p>" for p in s.paragraphs]
        h += [_html_table(t) for t in s.tables]
        for f in s.figures:
            src = html.escape(f.path, quote=True)
            h.append(f'<figure><img src="{src}" alt="{html.escape(f.caption, quote=True)}">'
                     f"<figcaption>{html.escape(f.caption)}</figcaption></figure>")
    if report.results is not None:
        h.append('<h2>Per-cell results</h2><p>Also in <a href="results.csv">results.csv</a>.</p>')
        h.append(_html_table(report.results))
    h.append('<p>Run details: <a href="manifest.json">manifest.json</a>.</p>')
    h.append("</body></html>")
    return "\n".join(h) + "\n"


# -- Markdown --------------------------------------------------------------------------------------
def _md_escape(s: str) -> str:
    return s.replace("|", "\\|").replace("\n", " ")


def _md_table(t: Table) -> str:
    out = []
    if t.title:
        out.append(f"### {t.title}\n")
    out.append("| " + " | ".join(_md_escape(c) for c in t.columns) + " |")
    out.append("|" + "|".join("---" for _ in t.columns) + "|")
    for r in t.rows:
        out.append("| " + " | ".join(_md_escape(format_cell(v)) for v in r) + " |")
    return "\n".join(out) + "\n"


def render_markdown(report: Report) -> str:
    """The report as Markdown (GitHub tables, images by relative path)."""
    m = [f"# {report.title}\n"]
    m += [p + "\n" for p in report.intro]
    m.append("## Headline\n")
    m.append(_md_table(report.headline))
    for s in report.sections:
        m.append(f"## {s.title}\n")
        m += [p + "\n" for p in s.paragraphs]
        m += [_md_table(t) for t in s.tables]
        for f in s.figures:
            m.append(f"![{_md_escape(f.caption)}]({f.path})\n\n*{f.caption}*\n")
    if report.results is not None:
        m.append("## Per-cell results\n\nAlso in [results.csv](results.csv).\n")
        m.append(_md_table(report.results))
    return "\n".join(m)


# -- CSV / manifest / figures ----------------------------------------------------------------------
def render_csv(table: Table) -> str:
    """The table as CSV: full-precision numbers (``repr``), empty fields for None/NaN.

    Examples
    --------
    >>> print(render_csv(Table(("cell", "value"), (("(0, 0)", 0.5), ("(0, 1)", None)))), end="")
    cell,value
    "(0, 0)",0.5
    "(0, 1)",
    """
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(table.columns)
    for r in table.rows:
        row = []
        for v in r:
            if v is None or (isinstance(v, (float, np.floating)) and math.isnan(float(v))):
                row.append("")
            elif isinstance(v, (bool, np.bool_)):
                row.append("true" if v else "false")
            elif isinstance(v, (float, np.floating)):
                row.append(repr(float(v) + 0.0))  # + 0.0: no "-0.0"
            else:
                row.append(str(v))
        w.writerow(row)
    return buf.getvalue()


def _json_default(o: Any) -> Any:
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return None if math.isnan(float(o)) else float(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (set, frozenset, tuple)):
        return list(o)
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _clean(o: Any) -> Any:
    """Replace NaN and infinite floats by None, recursively (JSON has no NaN)."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, np.ndarray):
        return _clean(o.tolist())
    if isinstance(o, (float, np.floating)) and not math.isfinite(float(o)):
        return None
    return o


def agg_figure(nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float] | None = None,
               layout: Literal["constrained", "compressed", "tight"] | None = None, squeeze: bool = True):
    """``(fig, axes)`` like ``pyplot.subplots``, but a :class:`matplotlib.figure.Figure` on its
    own Agg canvas: pyplot is not involved, so the caller's backend (a notebook's) and pyplot's
    list of open figures are left alone."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure as MplFigure

    fig = MplFigure(figsize=figsize, layout=layout)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, squeeze=squeeze)


def save_figure(fig, path: str | os.PathLike[str], dpi: int = 110) -> Path:
    """Save a matplotlib figure as PNG atomically (and close it if pyplot holds it); returns the
    path."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    if fig.canvas.manager is not None:  # made by pyplot (only then is pyplot imported)
        import matplotlib.pyplot as plt

        plt.close(fig)
    write_atomic(path, buf.getvalue())
    return Path(path)


def write_report(out: str | os.PathLike[str], report: Report) -> dict[str, Path]:
    """Write ``index.html``, ``index.md``, ``results.csv`` (when the report has per-cell results)
    and ``manifest.json`` into ``out``; return their paths by name.

    Raises
    ------
    ValueError
        If a figure the report refers to does not exist in ``out``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for s in report.sections:
        for f in s.figures:
            if not (out / f.path).is_file():
                raise ValueError(f"report {out}: figure {f.path} does not exist")
    paths = {"html": out / "index.html", "markdown": out / "index.md", "manifest": out / "manifest.json"}
    write_atomic(paths["html"], render_html(report))
    write_atomic(paths["markdown"], render_markdown(report))
    if report.results is not None:
        paths["csv"] = out / "results.csv"
        write_atomic(paths["csv"], render_csv(report.results))
    manifest = {"schema": MANIFEST_SCHEMA, **report.manifest,
                "files": sorted({str(p.relative_to(out)) for p in paths.values()}
                                | {f.path for s in report.sections for f in s.figures})}
    write_atomic(paths["manifest"], json.dumps(_clean(manifest), indent=2, default=_json_default, allow_nan=False) + "\n")
    return paths
