"""Figures of a sweep (``secplan sweep``): certified value against budget with a band over seeds,
the distribution of gaps, the time per run. Each helper draws on a matplotlib ``ax``."""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["draw_value_vs_budget", "draw_gap_distribution", "draw_time_per_run"]


def _log_x(ax, x: np.ndarray) -> None:
    x = x[np.isfinite(x) & (x > 0)]
    if x.size and x.max() / x.min() >= 4:
        ax.set_xscale("log", base=2)


def draw_value_vs_budget(ax, series: Mapping[str, tuple[ArrayLike, ArrayLike]], exact: float | None = None,
                         title: str | None = None, ylabel: str = "certified value at the start"):
    """For each label, ``(budgets (B,), values (seeds, B))`` (NaN where a seed failed): the mean
    over seeds as a line and the min-max band; ``exact`` as a dashed reference line. Returns ``ax``.

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots()
    >>> ax = draw_value_vs_budget(ax, {"paper": ([1, 4], [[0.1, 0.3], [0.3, 0.5]])}, exact=0.6)
    >>> ax.lines[0].get_ydata().tolist(), ax.lines[1].get_ydata().tolist()
    ([0.2, 0.4], [0.6, 0.6])
    >>> plt.close(fig)
    """
    xs_all = []
    for i, (label, (budgets, values)) in enumerate(series.items()):
        x = np.asarray(budgets, dtype=float)
        v = np.atleast_2d(np.asarray(values, dtype=float))
        color = f"C{i % 10}"
        with warnings.catch_warnings():  # a budget where every seed failed: NaN, no warning
            warnings.simplefilter("ignore", RuntimeWarning)
            mean, lo, hi = np.nanmean(v, axis=0), np.nanmin(v, axis=0), np.nanmax(v, axis=0)
        ax.plot(x, mean, "-o", color=color, markersize=3, label=f"{label} (mean of {v.shape[0]} seeds)")
        if v.shape[0] > 1:
            ax.fill_between(x, lo, hi, color=color, alpha=0.2)
        xs_all.append(x)
    if exact is not None and xs_all:
        x = np.concatenate(xs_all)
        ax.plot([x.min(), x.max()], [exact, exact], "--", color="black", label="exact game value")
    ax.set_xlabel("budget: episodes x steps")
    ax.set_ylabel(ylabel)
    ax.set_ylim(-0.03, 1.03)
    if xs_all:
        _log_x(ax, np.concatenate(xs_all))
    ax.legend(fontsize=7, loc="best")
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def draw_gap_distribution(ax, samples: Mapping[str, Sequence[float]], title: str | None = None,
                          ylabel: str = "mean gap over cells (exact - certified)"):
    """A box (with the points) per label of gap samples. Returns ``ax``."""
    labels = list(samples)
    data = [np.asarray([x for x in samples[k] if x is not None and np.isfinite(x)], dtype=float) for k in labels]
    keep = [i for i, d in enumerate(data) if d.size]
    if keep:
        ax.boxplot([data[i] for i in keep], positions=np.arange(len(keep)), widths=0.5)
        for j, i in enumerate(keep):
            ax.plot(np.full(data[i].size, j) + np.linspace(-0.12, 0.12, data[i].size), data[i], ".", color="C0",
                    markersize=4, alpha=0.7)
        ax.set_xticks(np.arange(len(keep)), [labels[i] for i in keep], rotation=30, ha="right", fontsize=7)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def draw_time_per_run(ax, series: Mapping[str, tuple[ArrayLike, ArrayLike]], title: str | None = None):
    """For each label, ``(budgets, wall seconds)`` of its runs as points. Returns ``ax``."""
    xs_all = []
    for i, (label, (budgets, seconds)) in enumerate(series.items()):
        x = np.asarray(budgets, dtype=float)
        ax.plot(x, np.asarray(seconds, dtype=float), "o", color=f"C{i % 10}", markersize=4, alpha=0.8, label=label)
        xs_all.append(x)
    ax.set_xlabel("budget: episodes x steps")
    ax.set_ylabel("wall seconds per run (learn + certify)")
    if xs_all:
        _log_x(ax, np.concatenate(xs_all))
    ax.legend(fontsize=7, loc="best")
    if title:
        ax.set_title(title, fontsize=9)
    return ax
