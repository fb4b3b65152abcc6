"""Figures on grids and learning runs; every function takes a matplotlib ``ax`` and returns it."""

from secplan.reports.plots.grid import draw_grid
from secplan.reports.plots.curves import draw_learning_curve, draw_surrogate_vs_exact
from secplan.reports.plots.modes import follow_word, grid_attacker, grid_controller, grid_values, intended_path
from secplan.reports.plots.strategy import draw_arrows, draw_path, draw_strategy
from secplan.reports.plots.values import draw_difference, draw_values

__all__ = [
    "draw_grid",
    "draw_learning_curve", "draw_surrogate_vs_exact",
    "follow_word", "grid_attacker", "grid_controller", "grid_values", "intended_path",
    "draw_arrows", "draw_path", "draw_strategy",
    "draw_difference", "draw_values",
]
