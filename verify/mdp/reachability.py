"""Maximum and minimum reachability probabilities in MDPs: LP or policy iteration.

Both methods start from the graph precomputation (:mod:`secplan.verify.mdp.precomputation`): the
states with value 0 and 1 are fixed, and only the remaining ("maybe") states are solved (their
equations: :mod:`secplan.verify.mdp.maybe_system`).

- ``method="lp"``: the linear program (min sum x s.t. x_s >= sum_t P(s,a,t) x_t + P(s,a,yes)
  for Pmax; max sum x with <= for Pmin) over the maybe states, solved by HiGHS through
  ``scipy.optimize.linprog`` (:mod:`secplan.verify.mdp.lp`); the solver status is checked. A strategy
  is extracted from the LP values (for Pmax, among the value-optimal choices the one that moves
  closer to the value-1 states, so that it is proper), evaluated exactly by a sparse linear
  solve and, if needed, improved by policy iteration (:mod:`secplan.verify.mdp.policy_iteration`).
- ``method="iterative"``: policy iteration with exact (sparse LU) policy evaluation. For Pmax it
  starts from the attractor strategy of the value-1 states; every maybe state reaches them with
  positive probability under it, so every linear system is regular, and strict improvement keeps
  that property (no end component can appear among the maybe states). For Pmin, removing the
  Prob0E states leaves no end component among the maybe states, so every strategy is proper.
  It stops when no choice improves a value by more than ``tol``; the values are then those of
  an actual strategy and a fixpoint of the Bellman operator, hence the optimum (up to ``tol``).
- ``method="interval"``: interval iteration (:mod:`secplan.verify.mdp.interval_iteration`; bounds from
  below and above, vectorised Jacobi sweeps) after collapsing the maximal end components among
  the maybe states (Pmax); no linear solve, so it scales to models whose LU factors would not
  fit. Stops when the bounds are ``epsilon`` apart; ``lower``/``upper`` of the result are sound
  bounds, the strategy is greedy up to that gap.
- ``method="auto"``: LP up to ``lp_limit`` maybe states, else policy iteration.

References
----------
Puterman, *Markov Decision Processes*, 1994, Sections 6.4 (policy iteration) and 6.9 (LP);
Baier and Katoen, *Principles of Model Checking*, 2008, Thm. 10.105 (the LP for Pmax);
Forejt, Kwiatkowska, Norman, Parker, SFM 2011, Section 4.2 (precomputation, LP, policy
iteration for reachability); Baier, Klein, Leuschner, Parker, Wunderlich, "Ensuring the
reliability of your model checker: interval iteration for Markov decision processes", CAV 2017;
Haddad and Monmege, "Interval iteration algorithm for MDPs and IMDPs", TCS 2018.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from secplan.verify.mdp._sparse import arrays, backward_reach, choice_toward, first_choice, to_local
from secplan.verify.mdp.interval_iteration import interval_iteration
from secplan.verify.mdp.lp import lp_policy, solve_lp
from secplan.verify.mdp.maybe_system import MaybeSystem, best_values
from secplan.verify.mdp.policy_iteration import SingularPolicy, policy_iteration, warm_policy
from secplan.verify.mdp.precomputation import prob0_min_with_strategy, prob1_max_with_strategy, target_mask
from secplan.verify.status import Result, Status

__all__ = ["ReachabilityResult", "max_reachability", "min_reachability"]

LP_LIMIT = 2_000


@dataclass(frozen=True, eq=False)
class ReachabilityResult(Result):
    """Values and an optimal strategy of a reachability objective.

    Attributes
    ----------
    status : Status
        OPTIMAL, NOT_CONVERGED (iteration limit) or SOLVER_ERROR (a singular policy
        evaluation; values NaN). A failed LP is replaced by policy iteration from scratch.
    values : float64 (N,)
    strategy : int64 (N,)
        Local choice index of an optimal pure memoryless strategy at every state with an
        allowed choice (-1 for dead ends); at target states it is the first allowed choice.
    iterations : int
        Policy-iteration rounds.
    residual : float
        Largest Bellman residual of ``values`` over the maybe states.
    seconds : float
    method : str
        "lp", "iterative" or "interval" (what actually produced the strategy).
    lower, upper : float64 (N,)
        Sound bounds on the values: from interval iteration (``method="interval"``; then
        ``values`` is their midpoint), else equal to ``values``.
    """

    values: NDArray[np.float64]
    strategy: NDArray[np.int64]
    iterations: int
    residual: float
    method: str
    lower: NDArray[np.float64] | None = None
    upper: NDArray[np.float64] | None = None


def max_reachability(
    model: Any,
    target: NDArray[np.bool_],
    allowed: NDArray[np.bool_] | None = None,
    method: str = "auto",
    tol: float = 1e-12,
    max_iterations: int = 10_000,
    lp_limit: int = LP_LIMIT,
    epsilon: float = 1e-10,
    initial: NDArray[np.int64] | None = None,
) -> ReachabilityResult:
    """Maximal probability of reaching ``target`` from every state, and a maximising strategy.

    Parameters
    ----------
    model : sparse MDP (``row_start``, ``entry_start``, ``successor``, ``probability``)
    target : bool (N,)
    allowed : bool (R,), optional
        The choices the player may use (default: all).
    method : "auto", "lp", "iterative" or "interval"
    tol : float
        Policy iteration switches only on improvements larger than this.
    max_iterations : int
        Policy-iteration rounds, or interval-iteration sweeps.
    lp_limit : int
        ``"auto"`` uses the LP up to this many maybe states, policy iteration above.
    epsilon : float
        Interval iteration stops when the bounds are at most this far apart (absolute).
    initial : int64 (N,), optional
        A warm start for policy iteration (local choice indices, -1 for none; e.g. the strategy
        of an earlier, similar solve). Where following it cannot reach the value-1 states a
        state takes its attractor choice instead, so the start is proper. Ignored by the LP
        and by interval iteration.

    Examples
    --------
    State 0 gambles (1/2 to the target 1, 1/2 to the sink 2) or moves to 3, which reaches the
    target with 3/4:

    >>> from secplan.verify.mdp import SparseMDP
    >>> m = SparseMDP.from_rows([[{1: 0.5, 2: 0.5}, {3: 1.0}], [{1: 1.0}], [{2: 1.0}], [{1: 0.75, 2: 0.25}]])
    >>> r = max_reachability(m, np.array([False, True, False, False]), method="lp")
    >>> r.status, r.values.round(12).tolist(), r.strategy.tolist()
    (<Status.OPTIMAL: 'optimal'>, [0.75, 1.0, 0.0, 0.75], [1, 0, 0, 0])
    >>> float(max_reachability(m, np.array([False, True, False, False]), method="iterative").values[0])
    0.75
    >>> max_reachability(m, np.array([False, True, False, False]), method="iterative", initial=np.array([0, 0, 0, 0])).strategy.tolist()
    [1, 0, 0, 0]
    """
    return _solve(model, target, allowed, True, method, tol, max_iterations, lp_limit, epsilon, initial)


def min_reachability(
    model: Any,
    target: NDArray[np.bool_],
    allowed: NDArray[np.bool_] | None = None,
    method: str = "auto",
    tol: float = 1e-12,
    max_iterations: int = 10_000,
    lp_limit: int = LP_LIMIT,
    epsilon: float = 1e-10,
) -> ReachabilityResult:
    """Minimal probability of reaching ``target`` from every state, and a minimising strategy.

    Examples
    --------
    >>> from secplan.verify.mdp import SparseMDP
    >>> m = SparseMDP.from_rows([[{1: 0.5, 2: 0.5}, {3: 1.0}], [{1: 1.0}], [{2: 1.0}], [{1: 0.75, 2: 0.25}]])
    >>> r = min_reachability(m, np.array([False, True, False, False]))
    >>> r.values.round(12).tolist(), r.strategy.tolist()
    ([0.5, 1.0, 0.0, 0.75], [0, 0, 0, 0])
    """
    return _solve(model, target, allowed, False, method, tol, max_iterations, lp_limit, epsilon)


# -- implementation ------------------------------------------------------------------------------


def _solve(model, target, allowed, maximize, method, tol, max_iterations, lp_limit, epsilon=1e-10,
           initial=None) -> ReachabilityResult:
    if method not in ("auto", "lp", "iterative", "interval"):
        raise ValueError(f"method must be 'auto', 'lp', 'iterative' or 'interval', not {method!r}")
    t0 = time.perf_counter()
    a = arrays(model, allowed)
    t = target_mask(a, target)
    N = a.num_states
    rows = first_choice(a, a.allowed)  # the first allowed row, replaced below where known
    if maximize:
        yes, yes_rows = prob1_max_with_strategy(a, t)
        reach, _ = backward_reach(a, t, a.allowed)
        no = ~reach
        np.copyto(rows, yes_rows, where=yes & ~t)
        del yes_rows
    else:
        no, no_rows = prob0_min_with_strategy(a, t)
        no &= ~t
        reach, _ = backward_reach(a, no, a.allowed, sources=~t)
        yes = ~reach | t
        np.copyto(rows, no_rows, where=no)
        del no_rows
    del reach
    maybe = ~yes & ~no
    del no
    values = np.zeros(N)
    values[yes] = 1.0
    status, iters, residual, used = Status.OPTIMAL, 0, 0.0, "iterative"
    lower = upper = None
    if maybe.any() and method == "interval":
        lo, hi, policy, iters, converged = interval_iteration(a, maybe, yes, maximize, epsilon, max_iterations)
        status, used = (Status.OPTIMAL if converged else Status.NOT_CONVERGED), "interval"
        v = 0.5 * (lo + hi)
        sysi = MaybeSystem(a, maybe, yes)
        values[maybe] = v
        rows[maybe] = policy
        residual = float(np.max(np.abs(best_values(sysi, sysi.q(values), maximize) - v)))
        lower, upper = values.copy(), values.copy()
        lower[maybe], upper[maybe] = lo, hi
        for arr in (lower, upper):
            arr.setflags(write=False)
    elif maybe.any():
        sys = MaybeSystem(a, maybe, yes)
        use_lp = method == "lp" or (method == "auto" and sys.m <= lp_limit)
        policy = None
        if use_lp:
            v_lp, _lp_message = solve_lp(sys, maximize)  # the LP values are polished below
            if v_lp is not None:
                used = "lp"
                policy = lp_policy(a, sys, v_lp, maximize, yes, tol=1e-9)
        if policy is None:  # policy iteration from scratch (also when the LP failed)
            if maximize:  # attractor of the value-1 states: proper on the maybe states
                _, toward = backward_reach(a, yes, a.allowed, sources=maybe)
                policy = choice_toward(a, a.allowed, toward)[sys.states]
                if initial is not None:
                    policy = warm_policy(a, sys, yes, maybe, initial, policy)
            else:
                policy = rows[sys.states]  # the first allowed row (maybe states are neither yes nor no)
        try:
            # exact evaluation of the (LP-extracted) strategy, improved until no choice is
            # better by more than tol
            v, policy, iters, converged = policy_iteration(sys, policy, maximize, tol, max_iterations)
            status = Status.OPTIMAL if converged else Status.NOT_CONVERGED
        except SingularPolicy:
            v, iters, status = np.full(sys.m, np.nan), 0, Status.SOLVER_ERROR
        values[sys.states] = v
        rows[sys.states] = policy
        q = sys.q(values)
        best = best_values(sys, q, maximize)
        residual = float(np.max(np.abs(best - v))) if v.size else 0.0
    np.clip(values, 0.0, 1.0, out=values)
    values.setflags(write=False)
    strategy = to_local(a, rows)
    strategy.setflags(write=False)
    if lower is None:
        lower = upper = values
    return ReachabilityResult(status, values, strategy, iters, residual, used, lower, upper,
                              seconds=time.perf_counter() - t0)
