"""Learning curves over seeds and the surrogate-versus-exact scatter.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Section IV (minimax-Q; Prop. 1, the discounted surrogate).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["draw_learning_curve", "draw_preset_curves", "draw_surrogate_vs_exact"]


def draw_learning_curve(
    ax,
    episodes: NDArray[np.integer] | NDArray[np.float64],
    values: NDArray[np.float64],
    exact: float | None = None,
    estimate: NDArray[np.float64] | None = None,
    title: str | None = None,
    ylabel: str = "certified value of the greedy controller",
):
    """The certified value of the greedy controller against episodes, over seeds: the mean as a
    line and the min-max band; the exact game value as a dashed line; optionally the learner's
    own estimate (mean over seeds) dotted. ``values`` has shape (seeds, checkpoints). Returns ``ax``.

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots()
    >>> ax = draw_learning_curve(ax, np.array([1, 2]), np.array([[0.1, 0.5], [0.3, 0.7]]), exact=0.8)
    >>> ax.lines[0].get_ydata().tolist(), ax.lines[1].get_ydata().tolist()
    ([0.2, 0.6], [0.8, 0.8])
    >>> plt.close(fig)
    """
    x = np.asarray(episodes, dtype=float)
    v = np.atleast_2d(np.asarray(values, dtype=float))
    mean = np.nanmean(v, axis=0)
    ax.plot(x, mean, "-o", color="tab:blue", markersize=3, label=f"certified, mean of {v.shape[0]} seeds")
    if exact is not None:
        ax.plot([x[0], x[-1]], [exact, exact], "--", color="black", label="exact game value")
    if v.shape[0] > 1:
        ax.fill_between(x, np.nanmin(v, axis=0), np.nanmax(v, axis=0), color="tab:blue", alpha=0.2,
                        label="min-max over seeds")
    if estimate is not None:
        e = np.atleast_2d(np.asarray(estimate, dtype=float))
        ax.plot(x, np.nanmean(e, axis=0), ":", color="tab:orange", label="learned Q estimate (mean)")
    ax.set_xlabel("episodes")
    ax.set_ylabel(ylabel)
    ax.set_ylim(-0.03, 1.03)
    if x.size > 1 and x[0] > 0 and x[-1] / x[0] > 20:
        ax.set_xscale("log")
    ax.legend(fontsize=8, loc="best")
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def draw_surrogate_vs_exact(ax, surrogate: NDArray[np.float64], exact: NDArray[np.float64],
                            title: str | None = None, label: str = "controller states"):
    """Scatter of the discounted-surrogate value against the exact value, one point per state,
    with the diagonal. Returns ``ax``."""
    s = np.asarray(surrogate, dtype=float).ravel()
    e = np.asarray(exact, dtype=float).ravel()
    ok = np.isfinite(s) & np.isfinite(e)
    ax.plot([0, 1], [0, 1], "--", color="0.5", linewidth=1, label="equal")
    ax.scatter(e[ok], s[ok], s=8, alpha=0.6, color="tab:purple", label=label)
    ax.set_xlabel("exact value")
    ax.set_ylabel("surrogate value (Prop. 1)")
    ax.set_xlim(-0.03, 1.03)
    ax.set_ylim(-0.03, 1.03)
    ax.set_aspect("equal")
    ax.legend(fontsize=8, loc="upper left")
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def draw_preset_curves(ax, curves, exact: float | None = None, title: str | None = None,
                       ylabel: str = "exact worst-case value at the start"):
    """Learning curves of several presets on one axes: for each ``(label, episodes, values)``
    with ``values`` of shape (seeds, checkpoints), the median over seeds as a line and the
    min-max band; the exact game value as a dashed line. Returns ``ax``.

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots()
    >>> ax = draw_preset_curves(ax, [("a", np.array([1, 2]), np.array([[0.1, 0.5], [0.3, 0.9], [0.2, 0.6]])),
    ...                              ("b", np.array([1, 2]), np.array([[0.0, 0.0]]))], exact=0.8)
    >>> [line.get_ydata().tolist() for line in ax.lines]
    [[0.2, 0.6], [0.0, 0.0], [0.8, 0.8]]
    >>> [t.get_text() for t in ax.get_legend().get_texts()]
    ['a', 'b', 'exact game value']
    >>> plt.close(fig)
    """
    xs = []
    for label, episodes, values in curves:
        x = np.asarray(episodes, dtype=float)
        v = np.atleast_2d(np.asarray(values, dtype=float))
        if x.size == 0 or v.size == 0:
            continue
        line, = ax.plot(x, np.nanmedian(v, axis=0), marker="o", ms=3, label=label)
        ax.fill_between(x, np.nanmin(v, axis=0), np.nanmax(v, axis=0), color=line.get_color(), alpha=0.2, lw=0)
        xs.append(x)
    if exact is not None and xs:
        allx = np.concatenate(xs)
        ax.plot([allx.min(), allx.max()], [exact, exact], "k--", lw=1, label="exact game value")
    ax.set_xlabel("episodes")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    return ax
