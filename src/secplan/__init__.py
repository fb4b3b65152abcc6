"""secplan: security-aware robot planning against stealthy actuation attacks.

The library lives in four layers that import only downward:
``secplan.models`` <- ``secplan.verify`` <- ``secplan.learning`` <- ``secplan.reports``.

The pipeline's entry points are importable from here (each is loaded on first use, so that
``import secplan.models`` does not load the solvers or the numba kernels)::

    from secplan import load_problem, solve_game, evaluate_controller, learn

- models: :func:`load_model`;
- the problem (model, objective, automaton, product): :func:`load_problem`,
  :func:`initial_product_state`, :func:`translate` (LTL to a deterministic Rabin automaton);
- exact side: :func:`solve_game`, :func:`evaluate_controller`, :func:`evaluate_attacker`,
  :func:`certify`, :func:`load_strategy`, :class:`Status`;
- learning: :func:`learn`, :func:`resolve_config`, :class:`MinimaxQConfig`.

Examples
--------
>>> from secplan import initial_product_state, load_problem, solve_game
>>> problem = load_problem("sequence")
>>> round(float(solve_game(problem.product).values[initial_product_state(problem)]), 6)
0.298917
"""

from __future__ import annotations

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING, Any

try:
    __version__ = version("secplan")
except PackageNotFoundError:  # pragma: no cover - running from a source tree that is not installed
    __version__ = "0+unknown"

# public name -> the module that defines it
_API = {
    "load_model": "secplan.models.model",
    "load_problem": "secplan.verify.problem.problem",
    "initial_product_state": "secplan.verify.problem.problem",
    "translate": "secplan.verify.automata.translate",
    "solve_game": "secplan.verify.solvers.game",
    "evaluate_controller": "secplan.verify.evaluation.evaluate",
    "evaluate_attacker": "secplan.verify.evaluation.evaluate",
    "certify": "secplan.verify.evaluation.evaluate",
    "load_strategy": "secplan.verify.problem.strategy_io",
    "Status": "secplan.verify.status",
    "learn": "secplan.learning.run",
    "resolve_config": "secplan.learning.config",
    "MinimaxQConfig": "secplan.learning.config",
}

__all__ = [
    "__version__", "load_model", "load_problem", "initial_product_state", "translate", "solve_game",
    "evaluate_controller", "evaluate_attacker", "certify", "load_strategy", "Status", "learn", "resolve_config",
    "MinimaxQConfig",
]

if TYPE_CHECKING:  # what type checkers and IDEs read; at run time __getattr__ loads them
    from secplan.learning.config import MinimaxQConfig, resolve_config
    from secplan.learning.run import learn
    from secplan.models.model import load_model
    from secplan.verify.automata.translate import translate
    from secplan.verify.evaluation.evaluate import certify, evaluate_attacker, evaluate_controller
    from secplan.verify.problem.problem import initial_product_state, load_problem
    from secplan.verify.problem.strategy_io import load_strategy
    from secplan.verify.solvers.game import solve_game
    from secplan.verify.status import Status


def __getattr__(name: str) -> Any:
    if name in _API:
        value = getattr(importlib.import_module(_API[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'secplan' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_API})
