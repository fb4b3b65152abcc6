"""The cells of a grid world in the style of the paper's figures.

Grid lines, row 0 at the top, labelled cells as coloured squares carrying their label letters,
obstacles dark, absorbing cells hatched and the initial cell framed. A label that covers a large
part of the grid (the surveillance safe region ``d``) is drawn as a light tint with a legend entry
instead of a letter in every cell. Cell (r, c) has its centre at data coordinates (x=c, y=r),
the convention of the other plots in :mod:`secplan.reports.plots`.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Figs. 2 and 3 (the case-study grids).
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import to_rgb
from matplotlib.patches import Patch, Rectangle

from secplan.models.grid import GridWorld

__all__ = ["draw_grid", "LABEL_COLOURS", "OBSTACLE_COLOUR", "INITIAL_COLOUR"]

LABEL_COLOURS = ("#f4a582", "#92c5de", "#fddb7a", "#b2df8a", "#cab2d6", "#fb9a99", "#80cdc1", "#dfc27d")
"""Colours of spot labels, in the order of the label names."""
REGION_COLOURS = ("#e5f5e0", "#fee8c8", "#deebf7", "#f2f0f7")
"""Light tints of region labels."""
OBSTACLE_COLOUR = "#404040"
INITIAL_COLOUR = "#1f4e9c"


def draw_grid(ax, world: GridWorld, title: str | None = None, region_fraction: float = 0.25, legend: bool = True):
    """Draw the cells of ``world`` on ``ax`` and return ``ax``.

    Parameters
    ----------
    ax : matplotlib axes
    world : the grid
    title : optional axes title
    region_fraction : a label on more than this fraction of the free cells is a region (tint
        and legend entry, no letters)
    legend : draw a legend for regions, the initial cell, obstacles and absorbing cells

    Returns
    -------
    ax
        ``ax.secplan_grid`` holds what was drawn, for tests: ``"rgb"`` (rows x cols x 3 colours),
        ``"texts"`` (cell -> letters shown), ``"regions"`` (region label names).

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> w = GridWorld((2, 3), labels={(0, 2): {"g"}}, obstacles={(1, 1)}, initial=(1, 0))
    >>> fig, ax = plt.subplots()
    >>> ax = draw_grid(ax, w)
    >>> ax.secplan_grid["texts"], ax.images[0].get_array().shape
    ({(0, 2): 'g'}, (2, 3, 3))
    >>> plt.close(fig)
    """
    rows, cols = world.shape
    free = world.cells()
    names = world.label_names
    count = {l: sum(l in world.label(c) for c in free) for l in names}
    regions = [l for l in names if count[l] > region_fraction * max(len(free), 1)]
    spots = [l for l in names if l not in regions]
    spot_colour = {l: to_rgb(LABEL_COLOURS[k % len(LABEL_COLOURS)]) for k, l in enumerate(spots)}
    region_colour = {l: to_rgb(REGION_COLOURS[k % len(REGION_COLOURS)]) for k, l in enumerate(regions)}

    rgb = np.ones((rows, cols, 3))
    texts: dict[tuple[int, int], str] = {}
    for cell in free:
        labels = world.label(cell)
        here = [l for l in spots if l in labels]
        if here:
            rgb[cell] = spot_colour[here[0]]
            texts[cell] = ",".join(here)
        else:
            reg = [l for l in regions if l in labels]
            if reg:
                rgb[cell] = region_colour[reg[0]]
    for cell in world.obstacles:
        rgb[cell] = to_rgb(OBSTACLE_COLOUR)
    ax.imshow(rgb, origin="upper", interpolation="nearest", zorder=0)

    for (r, c), s in texts.items():
        ax.text(c, r, s, ha="center", va="center", fontsize=11 if len(s) <= 2 else 8, fontweight="bold", zorder=3)
    for r, c in sorted(world.absorbing):
        ax.add_patch(Rectangle((c - 0.5, r - 0.5), 1, 1, fill=False, hatch="///", edgecolor="0.35",
                               linewidth=0, zorder=1))
    r0, c0 = world.initial
    ax.add_patch(Rectangle((c0 - 0.45, r0 - 0.45), 0.9, 0.9, fill=False, edgecolor=INITIAL_COLOUR,
                           linewidth=2.5, zorder=2))

    ax.set_xlim(-0.5, cols - 0.5)
    ax.set_ylim(rows - 0.5, -0.5)
    ax.set_aspect("equal")
    ax.set_xticks(range(cols))
    ax.set_yticks(range(rows))
    ax.set_xticks(np.arange(-0.5, cols, 1.0), minor=True)
    ax.set_yticks(np.arange(-0.5, rows, 1.0), minor=True)
    ax.grid(which="minor", color="0.55", linewidth=0.6)
    ax.grid(which="major", visible=False)
    ax.tick_params(which="minor", length=0)
    ax.tick_params(which="major", labelsize=7, length=0)
    ax.xaxis.tick_top()

    if legend:
        handles = [Patch(facecolor=region_colour[l], edgecolor="0.55", label=f"{l} (region)") for l in regions]
        handles.append(Patch(facecolor="none", edgecolor=INITIAL_COLOUR, linewidth=2, label="initial cell"))
        if world.obstacles:
            handles.append(Patch(facecolor=OBSTACLE_COLOUR, label="obstacle"))
        if world.absorbing:
            handles.append(Patch(facecolor="white", edgecolor="0.35", hatch="///", label="absorbing"))
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    if title:
        ax.set_title(title, fontsize=9, pad=14)
    ax.secplan_grid = {"rgb": rgb, "texts": texts, "regions": regions}
    return ax
