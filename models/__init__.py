"""Games and where they come from: turn-based stochastic games, grid worlds with an actuation
attacker, the paper's case studies, TOML grid specs and PRISM-games imports."""

from secplan.models.casestudies import CASE_STUDIES, IDS_VARIANTS, CaseStudy, Hyperparameters, case_study
from secplan.models.game import SILENT, Game, GameBuilder, GameValidationError, Owner, step
from secplan.models.grid import ACTIONS, ANOMALY, ATTACK, GridGame, GridLayout, GridWorld, compile_grid, expected_cell, move_distribution
from secplan.models.model import Model, ModelError, load_model, model_from_case, win_formula
from secplan.models.prism import PrismError, PrismGame, load_prism
from secplan.models.spec import SpecError, dump_spec, load_spec

__all__ = [
    "SILENT", "Game", "GameBuilder", "GameValidationError", "Owner", "step",
    "ACTIONS", "ANOMALY", "ATTACK", "GridGame", "GridLayout", "GridWorld", "compile_grid",
    "expected_cell", "move_distribution",
    "CASE_STUDIES", "IDS_VARIANTS", "CaseStudy", "Hyperparameters", "case_study",
    "Model", "ModelError", "load_model", "model_from_case", "win_formula",
    "PrismError", "PrismGame", "load_prism",
    "SpecError", "dump_spec", "load_spec",
]
