"""Games and where they come from: turn-based stochastic games, grid worlds with an actuation
attacker, the paper's case studies, TOML grid specs and PRISM-games imports."""

from .game import SILENT, Game, GameBuilder, GameValidationError, Owner, step
from .grid import ACTIONS, ANOMALY, ATTACK, GridGame, GridLayout, GridWorld, compile_grid, expected_cell, move_distribution

__all__ = [
    "SILENT", "Game", "GameBuilder", "GameValidationError", "Owner", "step",
    "ACTIONS", "ANOMALY", "ATTACK", "GridGame", "GridLayout", "GridWorld", "compile_grid",
    "expected_cell", "move_distribution",
]
