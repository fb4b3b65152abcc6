"""Value heat maps on a grid (``imshow`` plus a colour bar), and their differences.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Fig. 2 (satisfaction probabilities per cell).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["draw_values", "draw_difference", "label_cells", "light_cmap", "PAGE_WIDTH_IN", "MIN_TEXT_PT",
           "readable_fontsize"]

PAGE_WIDTH_IN = 11.0
"""Width of the report's content (``secplan.reports.render``: 1100 px at 96 px per inch, less padding);
a wider figure is scaled down to it in the browser."""

MIN_TEXT_PT = 8.0
"""Smallest text size in a figure as the reader sees it at page width."""


def readable_fontsize(fig, minimum: float = MIN_TEXT_PT) -> float:
    """The font size (pt) that shows as at least ``minimum`` pt once ``fig`` is scaled to the
    report's page width (figures narrower than the page are shown at their own size).

    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig = plt.figure(figsize=(22, 4)); readable_fontsize(fig); plt.close(fig)
    16.0
    """
    return minimum * max(1.0, float(fig.get_figwidth()) / PAGE_WIDTH_IN)


def light_cmap(name: str = "PuBuGn", top: float = 0.75):
    """A colour map cut to its light part, so black and red arrows stay visible on it."""
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap

    return ListedColormap(colormaps[name](np.linspace(0.0, top, 256)), name=f"{name}_light")


def label_cells(ax, world, fontsize: float = 9.0, colour: str = "black", skip_regions: bool = True):
    """Write each labelled cell's label names in the cell (for heat maps, where colour is taken
    by the values), black on a white outline. Labels on more than a quarter of the cells
    (regions such as the surveillance safe region) are left out when ``skip_regions``.
    Returns ``ax``."""
    from matplotlib import patheffects

    free = world.cells()
    count = {l: sum(l in world.label(c) for c in free) for l in world.label_names}
    hide = {l for l, k in count.items() if skip_regions and k > 0.25 * max(len(free), 1)}
    for (r, c), names in sorted(world.labels.items()):
        shown = sorted(set(names) - hide)
        if shown:
            ax.text(c + 0.28, r - 0.28, ",".join(shown), ha="center", va="center", fontsize=fontsize,
                    color=colour, fontweight="bold", zorder=6,
                    path_effects=[patheffects.withStroke(linewidth=2.5, foreground="white")])
    return ax


def draw_values(
    ax,
    values: NDArray[np.float64],
    title: str | None = None,
    vmin: float = 0.0,
    vmax: float = 1.0,
    cmap="viridis",
    colorbar: bool = True,
    colorbar_label: str = "satisfaction probability",
    annotate: bool = False,
    world=None,
):
    """A heat map of a rows x columns array (NaN cells blank) with a colour bar. With
    ``annotate`` every cell shows its number; with a ``world`` the labelled cells show their
    labels. Returns ``ax``; the image is ``ax.images[0]``.

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots()
    >>> ax = draw_values(ax, np.array([[0.25, np.nan]]))
    >>> float(ax.images[0].get_array()[0, 0]), len(fig.axes)      # the colour bar is a second axes
    (0.25, 2)
    >>> plt.close(fig)
    """
    v = np.asarray(values, dtype=float)
    im = ax.imshow(np.ma.masked_invalid(v), cmap=cmap, vmin=vmin, vmax=vmax, origin="upper",
                   interpolation="nearest")
    if colorbar:
        ax.figure.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label=colorbar_label)
    rows, cols = v.shape
    ax.set_xticks(range(cols))
    ax.set_yticks(range(rows))
    if annotate:
        size = readable_fontsize(ax.figure)
        for r in range(rows):
            for c in range(cols):
                if np.isfinite(v[r, c]):
                    # black on light cells, white on dark ones, whatever the colour map
                    red, green, blue, _ = im.cmap(im.norm(v[r, c]))
                    light = 0.299 * red + 0.587 * green + 0.114 * blue > 0.5
                    ax.text(c, r, f"{v[r, c]:.2f}", ha="center", va="center", fontsize=size,
                            color="black" if light else "white", zorder=5)
    if world is not None:
        label_cells(ax, world, fontsize=readable_fontsize(ax.figure))
    if title:
        ax.set_title(title, fontsize=readable_fontsize(ax.figure, 9.0))
    return ax


def draw_difference(ax, a: NDArray[np.float64], b: NDArray[np.float64], title: str | None = None,
                    colorbar_label: str = "difference", annotate: bool = False):
    """Heat map of ``a - b`` on a symmetric diverging scale centred at 0. When every difference
    is 0 the scale is +-1 and the colour bar says so (not a +-1e-6 bar of noise). Returns ``ax``."""
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    m = float(np.nanmax(np.abs(d))) if np.any(np.isfinite(d)) else 0.0
    if m <= 1e-12:
        m, colorbar_label = 1.0, f"{colorbar_label} (every difference is 0)"
    return draw_values(ax, d, title=title, vmin=-m, vmax=m, cmap="RdBu_r", colorbar_label=colorbar_label,
                       annotate=annotate)
