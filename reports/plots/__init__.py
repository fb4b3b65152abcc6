"""Figures on grids and learning runs; every function takes a matplotlib ``ax`` and returns it."""

from .grid import draw_grid

__all__ = ["draw_grid"]
