"""Exact solvers on product games: qualitative parity, strategy improvement, reachability and
safety games, the discounted surrogate of the paper and discount annealing.

- :func:`solve_qualitative` (:mod:`.qualitative`): almost-sure regions and strategies of both
  players for parity priorities on product entries.
- :func:`solve_game` (:mod:`.game`, by :mod:`.strategy_improvement`): game values and optimal pure memoryless
  strategies of both players, certified by L = U.
- :func:`solve_reachability`, :func:`solve_safety` (:mod:`.reachability`).
- :func:`solve_surrogate` (:mod:`.surrogate`): the discounted game of the paper's Prop. 1.
- :func:`anneal` (:mod:`.annealing`): raise the discounts until the surrogate's greedy
  strategies are certified optimal.
- :func:`to_parity` (:mod:`.parity`): Rabin automata with several pairs to Rabin chains (index
  appearance record), used by :func:`solve_game` for several pairs.
"""

from secplan.verify.solvers.annealing import AnnealingResult, AnnealStep, anneal, default_schedule
from secplan.verify.solvers.game import solve_game
from secplan.verify.solvers.qualitative import QualitativeSolution, rabin_priorities, solve_qualitative
from secplan.verify.solvers.reachability import ReachabilitySolution, solve_reachability, solve_safety
from secplan.verify.solvers.strategy_improvement import GameSolution
from secplan.verify.solvers.surrogate import PAPER_DISCOUNTS, SurrogateSolution, solve_surrogate, surrogate_rewards

__all__ = [
    "AnnealStep",
    "AnnealingResult",
    "GameSolution",
    "PAPER_DISCOUNTS",
    "QualitativeSolution",
    "ReachabilitySolution",
    "SurrogateSolution",
    "anneal",
    "default_schedule",
    "rabin_priorities",
    "solve_game",
    "solve_qualitative",
    "solve_reachability",
    "solve_safety",
    "solve_surrogate",
    "surrogate_rewards",
]
