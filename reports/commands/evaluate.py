"""``secplan evaluate MODEL (--strategy DIR | --policy MODULE:CALLABLE) [--json]``: the exact
worst-case value of a controller strategy or of any policy callable, and how far it is from
optimal (docs/semantics.md §6, docs/cli.md §3).

Loads the strategy directory (:mod:`secplan.verify.problem.strategy_io`), checks that it was written for this
model's product, and evaluates the controller exactly. The words are the README's ("Words"):

* ``value`` (= ``lower``, L) is the controller's worst case over every attacker at the model's
  initial state; ``exact`` says it was computed exactly (the attacker MDP left by the controller
  solved exactly: L is both attained by the attacker's best response and a lower bound for every
  attacker). A value is never called exact or certified otherwise.
* ``game_value`` is the exact game value from the solver (:mod:`secplan.verify.solvers`) where it
  certified it at the initial state, else null; ``optimality_gap`` = ``game_value - value`` (null
  when the game value is not known), ``is_optimal`` whether that gap is at most 1e-9.
* ``upper`` (U) is the best any controller reaches against the file's attacker (or, without one,
  against L's best response); ``equilibrium`` whether U = L (the controller and that attacker
  form an equilibrium at the initial state), ``equilibrium_gap`` = U - L. U says nothing about
  whether ``value`` is exact.
* ``evaluation`` is "exact" or, when the value is not exact, why (the status of the attacker
  MDP's solver, e.g. "not_converged"); ``equilibrium_states`` counts the states where U = L and
  ``equilibrium_status`` (``--strategy``) is "equilibrium" (U = L at every state), "gap" or the
  solver's status.
* ``cell_values`` (grid models) is L from every cell with the automaton in its initial state.

Deprecated keys (read for one release, see ``deprecated`` in the output): ``optimal`` (now
``game_value``), ``certified`` (now ``equilibrium``), ``gap`` (now ``equilibrium_gap``),
``max_gap`` (now ``max_equilibrium_gap``), ``status`` (now ``equilibrium_status``),
``evaluation_status`` (now ``evaluation``: its "optimal" meant exact, beside ``is_optimal``),
``certified_states`` (now ``equilibrium_states``).

With ``--policy MODULE:CALLABLE`` the controller is a Python callable from the controller's
observation (``[row, column, q]`` on grids, ``[s, q]`` otherwise: the observation of the
Gymnasium environment, :mod:`secplan.learning.envs`) to an action or a probability vector; it is asked
once per controller state of the product (:func:`secplan.learning.envs.policy.evaluate_policy`) and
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
from secplan.reports.commands._common import (
    NORMAL,
    VERBOSE,
    add_backend,
    add_max_states,
    add_model,
    add_objective,
    add_output,
    print_json,
    problem_from_args,
    verbosity,
)
from secplan.reports.progress import phase
from secplan.verify.evaluation import CERTIFICATE_TOL, certify
from secplan.verify.problem.problem import cell_values, initial_product_state
from secplan.verify.problem.strategy_io import load_strategy
from secplan.verify.solvers import solve_game
from secplan.verify.status import Status

__all__ = ["add_arguments", "run", "evaluate_problem", "evaluate_policy_problem", "load_policy"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_model(p)
    add_objective(p, "objective the strategy was learned for (default: the model's phi_win)")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--strategy", metavar="DIR", default=None,
                   help="a strategy directory (strategy.npz + manifest.json), e.g. the --out of secplan learn")
    g.add_argument("--policy", metavar="MODULE:CALLABLE", default=None,
                   help="a Python callable from an observation to an action or a probability vector "
                        "(MODULE is an importable module or a path to a .py file)")
    add_backend(p)
    add_output(p)
    add_max_states(p)




def _game_value_at(problem: Any, n0: int) -> float | None:
    """The game value at product state ``n0`` where the exact solver certified it, else None."""
    sol = solve_game(problem.product)
    return float(np.asarray(sol.values)[n0]) if bool(np.asarray(sol.certified)[n0]) else None


def _max_gap(lower: Any, upper: Any) -> float:
    """max |U - L| over the states where both are defined (0 when none is)."""
    d = np.abs(np.asarray(upper, dtype=float) - np.asarray(lower, dtype=float))
    return float(np.max(d[np.isfinite(d)])) if np.isfinite(d).any() else 0.0


def _words(problem: Any, n0: int, lower: Any, upper: Any, equilibrium: Any, status: str,
           optimal: float | None, attacker: str, t0: float) -> dict[str, Any]:
    """The fields ``--strategy`` and ``--policy`` share, in the README's words: ``value`` (L) is
    exact when the evaluation's status is optimal; the optimality gap is to the game value;
    ``equilibrium`` says U = L against ``attacker``."""
    P = problem.product
    low, up = float(lower[n0]), float(upper[n0])
    gap = None if optimal is None else optimal - low
    return {
        "value": low,
        "exact": status == Status.OPTIMAL,
        "evaluation": "exact" if status == Status.OPTIMAL else status,
        "game_value": optimal,
        "optimality_gap": gap,
        "is_optimal": None if gap is None else bool(abs(gap) <= CERTIFICATE_TOL),
        "lower": low,
        "upper": up,
        "equilibrium": bool(equilibrium[n0]),
        "equilibrium_gap": abs(up - low),
        "max_equilibrium_gap": _max_gap(lower, upper),
        "equilibrium_states": int(np.sum(equilibrium)),
        "attacker": attacker,
        "cell_values": cell_values(problem, lower),
        "game_states": P.game.num_states,
        "product_states": P.num_states,
        "automaton_states": P.dra.num_states,
        "seconds": time.perf_counter() - t0,
        # the keys of the previous release, with their old meaning (listed under "deprecated")
        "evaluation_status": status,
        "certified_states": int(np.sum(equilibrium)),
    }


DEPRECATED = {
    "evaluation_status": "renamed evaluation (\"exact\", or why not: the status of the attacker MDP's solver; its "
                         "old value \"optimal\" meant exact, not that the controller is optimal: see is_optimal); "
                         "removed in the next release",
    "certified_states": "renamed equilibrium_states (states where U = L, not where value is exact); removed in the "
                        "next release",
}
"""The deprecated keys both forms of ``evaluate --json`` write, with why they were renamed."""


def evaluate_problem(problem: Any, strategy_dir: str, with_optimal: bool = True) -> dict[str, Any]:
    """The JSON object of ``evaluate --json`` for a loaded problem."""
    t0 = time.perf_counter()
    P = problem.product
    sf = load_strategy(strategy_dir, P)
    cert = certify(P, sf.controller, sf.attacker, tol=CERTIFICATE_TOL)
    n0 = initial_product_state(problem)
    optimal = _game_value_at(problem, n0) if with_optimal else None
    words = _words(problem, n0, cert.lower, cert.upper, cert.certified, str(cert.lower_eval.status), optimal,
                   "file" if sf.attacker is not None else "best response", t0)
    return {
        "model": problem.model.name,
        "formula": problem.objective.text,
        "strategy": str(sf.path),
        **words,
        "equilibrium_status": "equilibrium" if cert.status == Status.CERTIFIED else str(cert.status),
        # the keys of the previous release, with their old meaning
        "status": str(cert.status),
        "optimal": optimal,
        "certified": words["equilibrium"],
        "gap": words["equilibrium_gap"],
        "max_gap": cert.max_gap,
        "deprecated": {
            "optimal": "renamed game_value; removed in the next release",
            "certified": "renamed equilibrium (U = L of this controller and that attacker, not whether value is "
                         "exact: see exact); removed in the next release",
            "gap": "renamed equilibrium_gap; removed in the next release",
            "max_gap": "renamed max_equilibrium_gap; removed in the next release",
            "status": "renamed equilibrium_status (\"equilibrium\": U = L at every state, was \"certified\"; "
                      "\"gap\"; or the solver's status); removed in the next release",
            **DEPRECATED,
        },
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
            if sp is None or sp.loader is None:
                raise ImportError(f"{path} is not a Python module")
            module = importlib.util.module_from_spec(sp)
            sys.modules[name] = module
            sp.loader.exec_module(module)
        else:
            # a module in the working directory, as `python -m` finds it; sys.path is restored after
            added = os.getcwd() not in sys.path
            if added:
                sys.path.insert(0, os.getcwd())
            try:
                module = importlib.import_module(module_name)
            finally:
                if added:
                    sys.path.remove(os.getcwd())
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
    ev = evaluate_policy(problem, policy, tol=CERTIFICATE_TOL)
    n0 = initial_product_state(problem)
    optimal = _game_value_at(problem, n0) if with_optimal else None
    return {
        "model": problem.model.name,
        "formula": problem.objective.text,
        "policy": name,
        "randomised": ev.randomised,
        "queries": ev.queries,
        **_words(problem, n0, ev.values, ev.upper, ev.certified, str(ev.lower_eval.status), optimal,
                 "best response", t0),
        "deprecated": dict(DEPRECATED),
    }


def run(args: argparse.Namespace) -> int:
    policy = load_policy(args.policy) if getattr(args, "policy", None) else None  # a bad spec fails fast
    level = verbosity(args)
    with phase("secplan evaluate: loading the model, translating, building the product", show=level >= NORMAL):
        problem = problem_from_args(args)
    if level >= VERBOSE:
        P = problem.product
        print(f"secplan evaluate: product: {P.num_states} states ({P.game.num_states} game states x "
              f"{P.dra.num_states} automaton states)", file=sys.stderr, flush=True)
    with phase("secplan evaluate: evaluating the controller and solving the game", show=level >= NORMAL):
        if policy is not None:
            out = evaluate_policy_problem(problem, policy, args.policy)
        else:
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
    if out["exact"]:
        print(f"worst-case value of the controller at the initial state: {out['value']:.6f} "
              "(exact: its worst case over every attacker)")
    else:
        print(f"worst-case value of the controller at the initial state: {out['value']:.6f} "
              f"(not exact: the evaluation ended with status {out['evaluation']})")
    if out["game_value"] is None:
        print("game value: not known (the exact solver did not certify it at the initial state), "
              "so the optimality gap is not known")
    elif out["is_optimal"]:
        print(f"game value: {out['game_value']:.6f}; optimality gap {out['optimality_gap']:.3g}: "
              "the controller is optimal at the initial state")
    else:
        print(f"game value: {out['game_value']:.6f}; optimality gap {out['optimality_gap']:.6f} "
              "(game value minus the controller's worst-case value)")
    who = "the file's attacker" if out["attacker"] == "file" else "the attacker's best response"
    rel = "they form an equilibrium" if out["equilibrium"] else "not an equilibrium"
    print(f"best controller value against {who}: {out['upper']:.6f} ({rel}; this does not change the "
          "worst-case value above)")
    return 0
