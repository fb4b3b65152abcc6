"""What the model-based subcommands share: load MODEL, resolve the objective, build the product."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np

from models.io import write_atomic

__all__ = ["Problem", "load_problem", "initial_product_state", "cell_values", "print_json", "write_atomic"]


@dataclass(frozen=True, eq=False)
class Problem:
    """A model, its objective (formula text and DRA) and the product from every game state."""

    model: Any  # models.model.Model
    objective: Any  # verify.objective.Objective
    product: Any  # verify.product.Product


def load_problem(args: argparse.Namespace, backend: str = "own") -> Problem:
    """Load ``args.model`` (with ``--ids``, ``--controller``), resolve ``--formula`` or
    ``--automaton`` (default: the model's phi_win) and build the product from every game state
    with the automaton in its initial state (so values exist for every cell)."""
    from models.model import load_model
    from verify.objective import resolve_objective
    from verify.product import build_product

    model = load_model(args.model, ids=getattr(args, "ids", "paper"), controller=getattr(args, "controller", None))
    objective = resolve_objective(
        model,
        formula=getattr(args, "formula", None),
        automaton_path=getattr(args, "automaton", None),
        backend=backend,
    )
    game = model.game
    product = build_product(game, objective.dra, initial=np.arange(game.num_states, dtype=np.int64))
    return Problem(model, objective, product)


def initial_product_state(problem: Problem) -> int:
    """The product state of the model's (first) initial game state with the automaton initial."""
    game = problem.model.game
    return int(problem.product.index.encode(int(game.initial[0]), int(problem.objective.dra.initial)))


def cell_values(problem: Problem, values: np.ndarray) -> list[list[float | None]] | None:
    """rows x columns list of ``values`` at (controller state of the cell, initial automaton
    state); ``None`` for obstacles; ``None`` overall for non-grid models."""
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
            if s < 0:
                row.append(None)
            else:
                n = int(problem.product.index.encode(s, q0))
                row.append(None if n < 0 else float(values[n]))
        out.append(row)
    return out


def print_json(obj: Any) -> None:
    json.dump(obj, sys.stdout, indent=2, default=_json_default)
    sys.stdout.write("\n")


def _json_default(o: Any) -> Any:
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
