"""The pipeline's entry point: a model, its objective and the product game, loaded in one call.

Every front end (the CLI commands, ``secplan reproduce``, the benchmarks, library users) calls
:func:`load_problem` with keyword arguments; nothing builds an ``argparse.Namespace`` to reach it.
:func:`initial_product_state` and :func:`cell_values` read values at the model's start and per
grid cell, so no caller repeats the product's index layout.

Examples
--------
>>> from secplan.verify.problem.problem import load_problem, initial_product_state
>>> problem = load_problem("sequence")
>>> problem.product.num_states, problem.objective.dra.num_states
(41013, 31)
>>> problem.product.index.decode(initial_product_state(problem)) == (int(problem.model.game.initial[0]), problem.objective.dra.initial)
True
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from secplan.errors import InputError
from secplan.models.model import Model, load_model
from secplan.verify.problem.objective import Objective, resolve_objective
from secplan.verify.problem.product import Product, build_product

__all__ = ["Problem", "load_problem", "initial_product_state", "cell_values", "ProductTooLarge",
           "DEFAULT_MAX_STATES", "BYTES_PER_PRODUCT_STATE", "check_product_size"]

DEFAULT_MAX_STATES = 10_000_000
"""Largest product (upper bound: game states x automaton states) built unless a caller raises it
(``--max-states``)."""

BYTES_PER_PRODUCT_STATE = 400
"""Memory to build and solve the product, per product state: peak RSS over product states,
measured at 100 x 100 with ``python benchmarks/solver.py --scale`` (171 B on the sequence-style
grid, 6.4M states, 206 B with two evaluations of the optimal controller; 328 B on the
surveillance-style grid, 335 B with the evaluations: its largest SCC level holds half of its 2.3M
states and dominates the solver's work space), rounded up."""


class ProductTooLarge(InputError):
    """The product would have more states than the limit; nothing was built."""


def check_product_size(game_states: int, automaton_states: int, max_states: int | None = None) -> int:
    """The upper bound ``game_states * automaton_states`` on the product's size, checked against
    ``max_states`` (default :data:`DEFAULT_MAX_STATES`) before anything is built.

    Raises
    ------
    ProductTooLarge
        With the estimate, the memory it would take and how to raise the limit.

    Examples
    --------
    >>> check_product_size(1323, 31)
    41013
    >>> check_product_size(1_000_000, 11)
    Traceback (most recent call last):
    ...
    secplan.verify.problem.problem.ProductTooLarge: --max-states: the product of 1,000,000 game states and 11 automaton states may have up to 11,000,000 states (about 4.4 GB to build and solve), more than the limit of 10,000,000 states; raise it with --max-states 11000000 if the machine has the memory
    """
    limit = DEFAULT_MAX_STATES if max_states is None else int(max_states)
    n = int(game_states) * int(automaton_states)
    if n > limit:
        gb = n * BYTES_PER_PRODUCT_STATE / 1e9
        raise ProductTooLarge(
            f"--max-states: the product of {game_states:,} game states and {automaton_states:,} automaton states "
            f"may have up to {n:,} states (about {gb:.1f} GB to build and solve), more than the limit of "
            f"{limit:,} states; raise it with --max-states {n} if the machine has the memory")
    return n


@dataclass(frozen=True, eq=False)
class Problem:
    """A model, its objective (formula text and DRA) and the product from every game state."""

    model: Model
    objective: Objective
    product: Product


def load_problem(model: str | os.PathLike[str], *, ids: str = "paper", controller: str | None = None, formula: str | None = None,
                 automaton: str | Path | None = None, backend: str = "own", max_states: int | None = None) -> Problem:
    """Load ``model``, resolve its objective and build the product from every game state.

    Parameters
    ----------
    model
        A case-study name (``surveillance``, ``sequence``), a grid spec (``.toml``) or a
        PRISM-games file (``.prism``, ``.smg``).
    ids
        The phi_ids variant of a case study (``paper`` or ``reference``).
    controller
        PRISM-games models: the player that is the controller (default: the first declared).
    formula, automaton
        The controller's objective as LTL text or as a HOA file (at most one; default: the
        model's phi_win).
    backend
        The LTL translator (``own`` or ``spot``).
    max_states
        Refuse (:class:`ProductTooLarge`) before building a product that may have more states
        than this (default :data:`DEFAULT_MAX_STATES`; see :func:`check_product_size`), and
        (:class:`~secplan.models.prism.ModelTooLarge`) a PRISM-games model with more states,
        during its build (see :func:`~secplan.models.prism.load_prism`).

    Returns
    -------
    Problem
        The product is built from every game state with the automaton in its initial state,
        so values exist for every cell.

    Raises
    ------
    ValueError
        An unknown model, a spec or parse error, a formula over unknown propositions.
    OSError
        A file that cannot be read.
    """
    limit = DEFAULT_MAX_STATES if max_states is None else max_states
    loaded = load_model(str(model), ids=ids, controller=controller, max_states=limit)
    objective = resolve_objective(loaded, formula=formula,
                                  automaton_path=None if automaton is None else str(automaton), backend=backend)
    game = loaded.game
    check_product_size(game.num_states, objective.dra.num_states, max_states)
    product = build_product(game, objective.dra, initial=np.arange(game.num_states, dtype=np.int64))
    return Problem(loaded, objective, product)


def initial_product_state(problem: Problem) -> int:
    """The product state of the model's (first) initial game state with the automaton initial."""
    game = problem.model.game
    return int(problem.product.index.encode(int(game.initial[0]), int(problem.objective.dra.initial)))


def cell_values(problem: Problem, values: NDArray[np.floating]) -> list[list[float | None]] | None:
    """A rows x columns list of ``values`` at (controller state of the cell, initial automaton
    state); ``None`` for obstacles; ``None`` overall for a model that is not a grid."""
    grid = problem.model.grid
    if grid is None:
        return None
    layout = grid.layout
    q0 = int(problem.objective.dra.initial)
    rows, cols = layout.shape
    out: list[list[float | None]] = []
    for r in range(rows):
        row: list[float | None] = []
        for c in range(cols):
            s = int(layout.cell_state[r, c])
            n = -1 if s < 0 else int(problem.product.index.encode(s, q0))
            row.append(None if n < 0 else float(values[n]))
        out.append(row)
    return out
