"""Exact solvers on product games: qualitative parity, strategy improvement, reachability and
safety games, the discounted surrogate of the paper and discount annealing."""

from .surrogate import PAPER_DISCOUNTS, SurrogateSolution, solve_surrogate, surrogate_rewards

__all__ = ["PAPER_DISCOUNTS", "SurrogateSolution", "solve_surrogate", "surrogate_rewards"]
