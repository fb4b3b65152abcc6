"""``secplan solve MODEL [--formula LTL | --automaton FILE.hoa] [--ids ...] [--controller P] [--json]``:
the exact game value, optimal strategies of both players and the L = U certificate (docs/semantics.md §6, docs/cli.md §3).

The product is built from every game state with the automaton in its initial state
(:func:`secplan.verify.problem.problem.load_problem`), solved by strategy improvement
(:func:`secplan.verify.solvers.solve_game`) and certified at every product state. ``value``, ``lower``,
``upper`` and ``certified`` refer to the model's initial state; ``cell_values`` (grid models) is
the value from every cell with the automaton in its initial state (null for obstacles). Progress
goes to stderr, the result to stdout; the per-cell matrix is printed only for grids of at most
:data:`MAX_PRINTED_CELLS` cells (``--json`` always holds it).

``exact`` (and its older name ``certified``, same meaning) says the value at the initial state was
computed exactly: L = U for the optimal strategies, so it is the game value (README, "Words").
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from secplan.reports.commands._common import (
    NORMAL,
    VERBOSE,
    add_backend,
    add_max_states,
    add_model,
    add_output,
    print_json,
    problem_from_args,
    verbosity,
)
from secplan.reports.progress import phase
from secplan.verify.evaluation import CERTIFICATE_TOL
from secplan.verify.problem.problem import cell_values, initial_product_state
from secplan.verify.solvers import solve_game

__all__ = ["add_arguments", "run", "solve_problem", "MAX_PRINTED_CELLS"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_model(p)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--formula", metavar="LTL", default=None, help="objective of the controller (default: the model's phi_win)")
    g.add_argument("--automaton", metavar="FILE.hoa", default=None,
                   help="a deterministic automaton in HOA v1 instead of a formula (default: none, the formula is translated)")
    add_backend(p)
    add_output(p)
    add_max_states(p)


MAX_PRINTED_CELLS = 400
"""Larger per-cell matrices are not printed to the terminal (``--json`` has them)."""



def solve_problem(problem: Any, progress=None) -> tuple[dict[str, Any], Any]:
    """The JSON object of ``solve --json`` for a loaded problem, and the solution."""
    t0 = time.perf_counter()
    P = problem.product
    sol = solve_game(P, tol=CERTIFICATE_TOL, progress=progress)
    n0 = initial_product_state(problem)
    out = {
        "model": getattr(problem.model, "name", None),
        "formula": getattr(problem.objective, "text", None),
        "value": float(sol.values[n0]),
        "lower": float(sol.lower[n0]),
        "upper": float(sol.upper[n0]),
        "exact": bool(sol.certified[n0]),
        "certified": bool(sol.certified[n0]),
        "status": sol.status,
        "max_gap": float(sol.max_gap),
        "certificate_method": sol.certificate_method,
        "levels": int(sol.levels),
        "certified_states": int(sol.certified.sum()),
        "controller_almost_sure_states": int(sol.qualitative.controller_region.sum()),
        "attacker_almost_sure_states": int(sol.qualitative.attacker_region.sum()),
        "iterations": int(sol.iterations),
        "escapes": int(sol.escapes),
        "game_states": int(P.game.num_states),
        "product_states": int(P.num_states),
        "automaton_states": int(P.dra.num_states),
        "rabin_pairs": int(P.num_pairs),
        "cell_values": cell_values(problem, sol.values),
        "seconds": time.perf_counter() - t0,
    }
    return out, sol


def _progress(msg: str) -> None:
    print(f"secplan solve: {msg}", file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    """Solve and print; stderr: the product's size and a progress line while a step runs (none
    with ``--quiet``; ``--verbose`` adds the solver's per-level log)."""
    t0 = time.perf_counter()
    level = verbosity(args)
    with phase("secplan solve: loading the model, translating, building the product", show=level >= NORMAL):
        problem = problem_from_args(args)
    P = problem.product
    if level >= NORMAL:
        _progress(f"product: {P.num_states} states ({P.game.num_states} game states x {P.dra.num_states} automaton states)")
    with phase("secplan solve: solving the product game", show=level >= NORMAL):
        out, _ = solve_problem(problem, progress=_progress if level >= VERBOSE else None)
    out["seconds"] = time.perf_counter() - t0
    if args.json:
        print_json(out)
        return 0
    print(f"model: {out['model']}")
    if out["formula"]:
        print(f"objective: {out['formula']}")
    print(f"product: {out['product_states']} states = reachable part of {out['game_states']} game states "
          f"x {out['automaton_states']} automaton states ({out['rabin_pairs']} Rabin pair(s))")
    state = ("exact: L = U" if out["exact"]
             else f"NOT exact: lower {out['lower']:.6f}, upper {out['upper']:.6f}")
    print(f"game value at the initial state: {out['value']:.6f} ({state})")
    print(f"every state: {out['certified_states']}/{out['product_states']} exact (L = U), "
          f"max gap {out['max_gap']:.3g} ({out['status']})")
    print(f"almost-sure regions: controller {out['controller_almost_sure_states']}, "
          f"attacker {out['attacker_almost_sure_states']} product states")
    grid = out["cell_values"]
    if grid is not None and len(grid) * len(grid[0]) <= MAX_PRINTED_CELLS:
        print("value from every cell (automaton in its initial state):")
        for row in grid:
            print("  " + " ".join("   -  " if v is None else f"{v:6.4f}" for v in row))
    elif grid is not None:
        print(f"value from every cell: {len(grid)} x {len(grid[0])} values, not printed "
              f"(more than {MAX_PRINTED_CELLS} cells; --json has them as cell_values)")
    print(f"{out['iterations']} strategy evaluations, {out['escapes']} escape steps, {out['seconds']:.2f} s")
    return 0
