"""Strategy arrows on a grid: the controller in black, the attacker in red where it deviates.

Both arrows start at the cell centre (``pivot="tail"``), and the attacker's is drawn only where
it differs from the controller's, so the two never lie on top of each other; every strategy
panel can carry a legend of the arrow colours (:func:`arrow_legend`).

One vectorised ``quiver`` per arrow layer (docs/style.md §13). Coordinates are data coordinates with x
the column and y the row (row 0 at the top, the y axis inverted as ``imshow`` does); an arrow
for action a at cell (r, c) sits at ``X = c, Y = r`` with ``U, V`` the column and row change
of the action (N is ``V = -1``), so ``quiver.U``/``quiver.V`` read back the strategy exactly.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Figs. 1-2 (black controller arrows, red attacker arrows).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from secplan.models.grid import DELTA
from secplan.reports.plots.grid import draw_grid

__all__ = ["arrow_field", "draw_arrows", "draw_strategy", "draw_path", "arrow_legend", "CONTROLLER_COLOUR",
           "ATTACKER_COLOUR", "INDIFFERENT_COLOUR"]

CONTROLLER_COLOUR = "black"
ATTACKER_COLOUR = "red"
INDIFFERENT_COLOUR = "#f2b8b8"


def arrow_field(actions: NDArray[np.int64]) -> tuple[NDArray[np.float64], ...]:
    """``(X, Y, U, V)`` of the arrows for a rows x columns array of action indices (-1: none).

    Examples
    --------
    >>> X, Y, U, V = arrow_field(np.array([[0, -1], [2, 3]]))
    >>> X.tolist(), Y.tolist(), U.tolist(), V.tolist()
    ([0.0, 0.0, 1.0], [0.0, 1.0, 1.0], [0.0, 1.0, -1.0], [-1.0, 0.0, 0.0])
    """
    a = np.asarray(actions)
    r, c = np.nonzero(a >= 0)
    k = a[r, c]
    return (c.astype(float), r.astype(float), DELTA[k, 1].astype(float), DELTA[k, 0].astype(float))


def draw_arrows(ax, actions: NDArray[np.int64], colour: str = CONTROLLER_COLOUR, length: float = 0.6,
                pivot: str = "mid", label: str | None = None, **kwargs):
    """One quiver for all arrows of ``actions`` (rows x columns, -1: no arrow); returns the
    ``Quiver`` (or ``None`` when there is no arrow).

    Arrows are ``length`` cells long; ``pivot`` ("mid" or "tail") puts their middle or their
    tail on the cell centre, so ``X, Y`` are always the cell's column and row.
    """
    X, Y, U, V = arrow_field(actions)
    if X.size == 0:
        return None
    q = ax.quiver(
        X, Y, U, V, pivot=pivot,
        color=colour, angles="xy", scale_units="xy", scale=1.0 / length,
        width=0.012, headwidth=3.5, headlength=4.0, headaxislength=3.5, zorder=4, label=label, **kwargs,
    )
    return q


def _frame(ax, shape: tuple[int, int]) -> None:
    rows, cols = shape
    ax.set_xlim(-0.5, cols - 0.5)
    ax.set_ylim(rows - 0.5, -0.5)
    ax.set_aspect("equal")
    ax.set_xticks(range(cols))
    ax.set_yticks(range(rows))
    ax.set_xticks(np.arange(-0.5, cols, 1.0), minor=True)
    ax.set_yticks(np.arange(-0.5, rows, 1.0), minor=True)
    ax.grid(which="minor", color="0.6", linewidth=0.5)
    ax.tick_params(which="minor", length=0)


def draw_strategy(
    ax,
    controller: NDArray[np.int64],
    attacker: NDArray[np.int64] | None = None,
    world=None,
    title: str | None = None,
    deviations_only: bool = True,
    legend: bool = True,
    indifferent: NDArray[np.bool_] | None = None,
):
    """Controller arrows (black) and, where the attacker's executed action differs from the
    controller's, attacker arrows (red, drawn from the cell centre, shorter). With a ``world``
    the cells and labels are drawn underneath (``secplan.reports.plots.grid.draw_grid``, with its legend
    when ``legend``).

    ``indifferent`` (rows x columns, bool) marks deviations that do not change the value; they
    are drawn pale (``INDIFFERENT_COLOUR``) in a layer of their own.

    Returns the quivers drawn, ``{"controller": Q, "attacker": Q, "indifferent": Q}`` (those
    present), so that the arrows can be read back.

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots()
    >>> quivers = draw_strategy(ax, np.array([[2, 1]]), np.array([[2, 3]]))
    >>> quivers["attacker"].U.tolist()      # only the deviating cell (0, 1): W
    [-1.0]
    >>> plt.close(fig)
    """
    controller = np.asarray(controller)
    if world is not None:
        draw_grid(ax, world, legend=legend)
    _frame(ax, controller.shape)
    quivers = {"controller": draw_arrows(ax, controller, CONTROLLER_COLOUR, length=0.45, pivot="tail",
                                         label="controller")}
    if attacker is not None:
        att = np.asarray(attacker).copy()
        if deviations_only:
            att[(att == controller) | (controller < 0)] = -1
        if indifferent is not None:
            pale = np.where(np.asarray(indifferent, dtype=bool), att, -1)
            att = np.where(np.asarray(indifferent, dtype=bool), -1, att)
            quivers["indifferent"] = draw_arrows(ax, pale, INDIFFERENT_COLOUR, length=0.45, pivot="tail",
                                                 label="attacker (no effect on the value)")
        quivers["attacker"] = draw_arrows(ax, att, ATTACKER_COLOUR, length=0.45, pivot="tail",
                                          label="attacker (where it deviates)")
    if title:
        ax.set_title(title, fontsize=9)
    return quivers


def arrow_legend(ax, indifferent: bool = False, path: bool = False, loc: str = "upper center"):
    """A legend of the arrow colours (and the intended path) below ``ax``; returns it.

    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots()
    >>> [t.get_text() for t in arrow_legend(ax).get_texts()]
    ['controller', 'attacker (where it deviates)']
    >>> plt.close(fig)
    """
    from matplotlib.lines import Line2D

    items = [(CONTROLLER_COLOUR, "controller"), (ATTACKER_COLOUR, "attacker (where it deviates)")]
    if indifferent:
        items.append((INDIFFERENT_COLOUR, "attacker (no effect on the value)"))
    handles = [Line2D([], [], color=c, marker=">", markersize=7, linewidth=2, label=t) for c, t in items]
    if path:
        handles.append(Line2D([], [], color="tab:orange", linewidth=6, alpha=0.6, label="intended path"))
    old = ax.get_legend()  # keep the grid's legend (labels, regions) beside this one
    leg = ax.legend(handles=handles, loc=loc, bbox_to_anchor=(0.5, -0.08), ncol=2, fontsize=8, frameon=False)
    if old is not None:
        ax.add_artist(old)
    return leg


def draw_path(ax, cells: Sequence[tuple[int, int]], colour: str = "tab:orange", label: str | None = "intended path"):
    """The cell sequence as a polyline through the cell centres (a dot at the start, a square at
    the end). Returns ``ax``."""
    if len(cells) >= 2:
        rc = np.asarray(cells, dtype=float)
        ax.plot(rc[:, 1], rc[:, 0], "-", color=colour, linewidth=6, alpha=0.6, zorder=3.5, label=label,
                solid_capstyle="round")
        ax.plot(rc[0, 1], rc[0, 0], "o", color=colour, markersize=10, zorder=3.5)
        ax.plot(rc[-1, 1], rc[-1, 0], "s", color=colour, markersize=10, zorder=3.5)
    return ax
