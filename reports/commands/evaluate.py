"""``secplan evaluate MODEL --strategy DIR [--json]``: the certified worst-case value of a
controller strategy (DESIGN §7, §9).

Loads the strategy directory (:mod:`verify.strategy_io`), checks that it was written for this
model's product, and evaluates the controller exactly: ``lower`` is its guaranteed satisfaction
probability L (the attacker's best response), ``upper`` the controller's best value U against
the file's attacker strategy (or, without one, against L's best response), ``certified`` whether
U = L at the model's initial state (then the controller is optimal there). ``value`` is L at the
initial state: exact, hence certified whatever U is. ``optimal`` is the game value from the exact
solver (:mod:`verify.solvers`) when it is available, else null. ``cell_values`` (grid models)
is L from every cell with the automaton in its initial state.

``optimal`` is null when the solver is missing or did not certify the value at the initial state.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from secplan.reports.commands._common import print_json, problem_from_args
from secplan.verify.evaluation import CERTIFICATE_TOL, certify
from secplan.verify.problem.problem import cell_values, initial_product_state
from secplan.verify.problem.strategy_io import load_strategy
from secplan.verify.solvers import solve_game

__all__ = ["run", "evaluate_problem", "game_value"]



def game_value(product: Any) -> Any:
    """The exact game solution (:func:`secplan.verify.solvers.solve_game`)."""
    return solve_game(product)


def evaluate_problem(problem: Any, strategy_dir: str, with_optimal: bool = True) -> dict[str, Any]:
    """The JSON object of ``evaluate --json`` for a loaded problem."""
    t0 = time.perf_counter()
    P = problem.product
    sf = load_strategy(strategy_dir, P)
    cert = certify(P, sf.controller, sf.attacker, tol=CERTIFICATE_TOL)
    n0 = initial_product_state(problem)
    optimal = None
    if with_optimal:
        sol = game_value(P)
        # the game value only where the solver certified it (L = U of its own strategies)
        if bool(np.asarray(sol.certified)[n0]):
            optimal = float(np.asarray(sol.values)[n0])
    low, up = float(cert.lower[n0]), float(cert.upper[n0])
    return {
        "model": problem.model.name,
        "formula": problem.objective.text,
        "strategy": str(sf.path),
        "value": low,
        "optimal": optimal,
        "lower": low,
        "upper": up,
        "certified": bool(cert.certified[n0]),
        "gap": abs(up - low),
        "max_gap": cert.max_gap,
        "certified_states": int(cert.certified.sum()),
        "status": cert.status,
        "attacker": "file" if sf.attacker is not None else "best response",
        "cell_values": cell_values(problem, cert.lower),
        "game_states": P.game.num_states,
        "product_states": P.num_states,
        "automaton_states": P.dra.num_states,
        "seconds": time.perf_counter() - t0,
    }


def run(args: argparse.Namespace) -> int:
    problem = problem_from_args(args)
    out = evaluate_problem(problem, args.strategy)
    if args.json:
        print_json(out)
        return 0
    print(f"model: {out['model']}  ({out['product_states']} product states, {out['automaton_states']} automaton states)")
    print(f"strategy: {out['strategy']}")
    print(f"worst-case value of the controller at the initial state: {out['value']:.6f} (exact)")
    who = "the file's attacker" if out["attacker"] == "file" else "the attacker's best response"
    print(f"best controller value against {who}: {out['upper']:.6f}")
    if out["certified"]:
        print("certified: the controller is optimal at the initial state (lower = upper)")
    else:
        print(f"not certified: gap {out['gap']:.3g} at the initial state")
    if out["optimal"] is not None:
        print(f"game value: {out['optimal']:.6f}")
    return 0
