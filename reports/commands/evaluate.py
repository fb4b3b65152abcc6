"""``secplan evaluate MODEL (--strategy DIR | --policy MODULE:CALLABLE) [--json]``: the certified
worst-case value of a controller strategy or of any policy callable (DESIGN §7, §9).

Loads the strategy directory (:mod:`verify.strategy_io`), checks that it was written for this
model's product, and evaluates the controller exactly: ``lower`` is its guaranteed satisfaction
probability L (the attacker's best response), ``upper`` the controller's best value U against
the file's attacker strategy (or, without one, against L's best response), ``certified`` whether
U = L at the model's initial state (then the controller is optimal there). ``value`` is L at the
initial state: exact, hence certified whatever U is. ``optimal`` is the game value from the exact
solver (:mod:`verify.solvers`) when it is available, else null. ``cell_values`` (grid models)
is L from every cell with the automaton in its initial state.

``optimal`` is null when the solver is missing or did not certify the value at the initial state.

With ``--policy MODULE:CALLABLE`` the controller is a Python callable from the controller's
observation (``[row, column, q]`` on grids, ``[s, q]`` otherwise: the observation of the
Gymnasium environment, :mod:`learning.envs`) to an action or a probability vector; it is asked
once per controller state of the product (:func:`learning.envs.policy.evaluate_policy`) and
evaluated exactly against the attacker's best response, randomised policies included. MODULE is
an importable module (the current directory is on the path) or a ``.py`` file; CALLABLE may be
dotted (``module:Class.method``). ``upper`` is then the best controller value against that best
response, ``attacker`` is ``"best response"``; the JSON adds ``policy``, ``randomised`` and
``queries``. A policy that raises or returns an illegal action is bad input (exit 2, the message
names the observation).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from secplan.learning.envs.policy import PolicyError, evaluate_policy
from secplan.reports.commands._common import print_json, problem_from_args
from secplan.verify.evaluation import CERTIFICATE_TOL, certify
from secplan.verify.problem.problem import cell_values, initial_product_state
from secplan.verify.problem.strategy_io import load_strategy
from secplan.verify.solvers import solve_game

__all__ = ["run", "evaluate_problem", "evaluate_policy_problem", "load_policy", "game_value"]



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


def load_policy(spec: str) -> Callable[..., Any]:
    """The callable ``MODULE:CALLABLE`` names (MODULE importable from the current directory or a
    ``.py`` file; CALLABLE possibly dotted).

    Raises
    ------
    PolicyError
        A malformed spec, a module that cannot be imported, a missing or non-callable attribute.

    Examples
    --------
    >>> load_policy("math:floor")(2.5)
    2
    >>> try:
    ...     load_policy("math")
    ... except PolicyError as exc:
    ...     print(exc)
    --policy math: expected MODULE:CALLABLE
    """
    module_name, sep, attr = spec.rpartition(":")
    if not sep or not module_name or not attr:
        raise PolicyError(f"--policy {spec}: expected MODULE:CALLABLE")
    try:
        if module_name.endswith(".py") or os.sep in module_name or "/" in module_name:
            path = Path(module_name)
            if not path.is_file():
                raise PolicyError(f"--policy {spec}: no such file {module_name}")
            name = f"_secplan_policy_{path.stem}"
            sp = importlib.util.spec_from_file_location(name, path)
            module = importlib.util.module_from_spec(sp)
            sys.modules[name] = module
            sp.loader.exec_module(module)
        else:
            if os.getcwd() not in sys.path:
                sys.path.insert(0, os.getcwd())
            module = importlib.import_module(module_name)
    except PolicyError:
        raise
    except Exception as exc:  # noqa: BLE001 - any import failure is bad input
        raise PolicyError(f"--policy {spec}: cannot import {module_name}: {type(exc).__name__}: {exc}") from exc
    obj: Any = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise PolicyError(f"--policy {spec}: {module_name} has no attribute {attr!r}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise PolicyError(f"--policy {spec}: {attr} is not callable")
    return obj


def evaluate_policy_problem(problem: Any, policy: Callable[..., Any], name: str = "",
                            with_optimal: bool = True) -> dict[str, Any]:
    """The JSON object of ``evaluate --policy --json`` for a loaded problem and a policy."""
    t0 = time.perf_counter()
    P = problem.product
    ev = evaluate_policy(problem, policy, tol=CERTIFICATE_TOL)
    n0 = initial_product_state(problem)
    optimal = None
    if with_optimal:
        sol = game_value(P)
        if bool(np.asarray(sol.certified)[n0]):
            optimal = float(np.asarray(sol.values)[n0])
    low, up = float(ev.values[n0]), float(ev.upper[n0])
    return {
        "model": problem.model.name,
        "formula": problem.objective.text,
        "policy": name,
        "randomised": ev.randomised,
        "queries": ev.queries,
        "value": low,
        "optimal": optimal,
        "lower": low,
        "upper": up,
        "certified": bool(ev.certified[n0]),
        "gap": abs(up - low),
        "max_gap": float(np.max(np.abs(ev.upper - ev.values))) if ev.values.size else 0.0,
        "certified_states": int(ev.certified.sum()),
        "status": ev.lower_eval.status if ev.lower_eval.status != "optimal" else
        ("certified" if bool(ev.certified.all()) else "gap"),
        "attacker": "best response",
        "cell_values": cell_values(problem, ev.values),
        "game_states": P.game.num_states,
        "product_states": P.num_states,
        "automaton_states": P.dra.num_states,
        "seconds": time.perf_counter() - t0,
    }


def run(args: argparse.Namespace) -> int:
    if getattr(args, "policy", None):
        policy = load_policy(args.policy)  # before the model: a bad spec fails fast
        problem = problem_from_args(args)
        out = evaluate_policy_problem(problem, policy, args.policy)
    else:
        problem = problem_from_args(args)
        out = evaluate_problem(problem, args.strategy)
    if args.json:
        print_json(out)
        return 0
    print(f"model: {out['model']}  ({out['product_states']} product states, {out['automaton_states']} automaton states)")
    if "policy" in out:
        kind = "randomised" if out["randomised"] else "deterministic"
        print(f"policy: {out['policy']} ({kind}, queried at {out['queries']} controller states)")
    else:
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
