"""Exact evaluation of fixed strategies on the product game, and the optimality certificate.

The controller maximises and the attacker minimises the probability of the transition-based
Rabin condition on the product's entry marks (docs/semantics.md §6).

- :func:`evaluate_controller` fixes a pure memoryless controller strategy sigma. What remains
  is an attacker MDP whose objective is the complementary Streett condition; its maximal
  probability is the probability of reaching the union of its good end components, so
  ``L = 1 - Pmax_attacker(reach good ECs)`` is the exact guaranteed satisfaction of sigma (a
  lower bound on the game value) and the maximiser is the attacker's best response. With one
  Rabin pair, ``Inf(C) | Fin(B)`` is itself a Rabin condition, for which pure memoryless
  strategies are optimal in MDPs, so the returned best response is optimal; with several pairs
  the value is still exact but an optimal attacker may need memory (``strategy_optimal`` is
  False).
- :func:`evaluate_attacker` fixes a pure memoryless attacker strategy tau: a controller MDP
  with the Rabin condition; ``U = Pmax_controller(reach accepting ECs)`` is an upper bound on
  the game value, and the maximiser (pure memoryless, optimal for Rabin) the controller's best
  response.
- :func:`certify` computes both; at a state where ``U = L`` the game value is certified and both
  strategies are optimal from there (determinacy and weak duality:
  ``inf_tau' Pr(sigma, tau') <= val <= sup_sigma' Pr(sigma', tau)``).

Strategies are int64 arrays over product states: the local choice index 0..k-1 at states the
player owns, -1 at every other state.

References
----------
de Alfaro, PhD thesis, Stanford 1997 (accepting end components); Chatterjee, Jurdzinski,
Henzinger, "Quantitative stochastic parity games", SODA 2004 (pure memoryless optimal
strategies); Chatterjee, de Alfaro, Henzinger, ICALP 2005 (Streett objectives need memory);
Bozkurt, Wang, Pajic, ICRA 2021 (the product game).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from secplan.models.game import Owner
from secplan.models.sparse import SparseGame, SparseMDP, choice_dtype, restrict
from secplan.verify.mdp import max_reachability, rabin_targets, reachable_from, streett_targets
from secplan.verify.mdp.topological import LevelModel, level_model, scc_levels
from secplan.verify.problem.product import Product
from secplan.verify.problem.strategies import allowed_choices, validate_strategy
from secplan.verify.status import Result, Status

__all__ = [
    "CERTIFICATE_TOL",
    "Evaluation",
    "Certificate",
    "evaluate_controller",
    "evaluate_attacker",
    "certify",
]

#: L and U closer than this at a state count as equal there (certified); also the improvement
#: threshold of the solvers. One constant for every command and report.
CERTIFICATE_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class Evaluation(Result):
    """The exact value of a fixed strategy and the opponent's best response.

    Attributes
    ----------
    status : Status
        OPTIMAL (exact up to the linear-solve precision), or the reachability solver's status.
    values : float64 (N,)
        Satisfaction probability of phi_win at every product state under the fixed strategy
        and the opponent's best response: L for a fixed controller, U for a fixed attacker.
    strategy : int64 (N,)
        The opponent's best response (local choice index at the opponent's states, -1 elsewhere).
    fixed : str
        "controller" or "attacker".
    strategy_optimal : bool
        Whether ``strategy`` attains ``values`` (False only for a fixed controller with several
        Rabin pairs, where the attacker's Streett objective may need memory).
    seconds : float
    iterations : int
        Policy-iteration rounds of the reachability step.
    """

    values: NDArray[np.float64]
    strategy: NDArray[np.int64]
    fixed: str
    strategy_optimal: bool
    iterations: int


@dataclass(frozen=True, eq=False)
class Certificate(Result):
    """Lower and upper bounds from a controller and an attacker strategy.

    Attributes
    ----------
    status : Status
        CERTIFIED (U = L within ``tol`` everywhere), GAP (somewhere not), or a solver status
        when an evaluation was not exact.
    lower, upper : float64 (N,)
        L of the controller, U of the attacker.
    certified : bool (N,)
        ``|U - L| <= tol``.
    max_gap : float
    controller, attacker : int64 (N,)
        The strategies that were evaluated (the attacker is L's best response by default).
    lower_eval, upper_eval : Evaluation
    tol : float
    seconds : float
    """

    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    certified: NDArray[np.bool_]
    max_gap: float
    controller: NDArray[np.int64]
    attacker: NDArray[np.int64]
    lower_eval: Evaluation
    upper_eval: Evaluation
    tol: float


def _opponent(product: SparseGame, rows_local: NDArray[np.int64], player: Owner) -> NDArray[np.int64]:
    out = np.asarray(rows_local, dtype=np.int64)  # the caller's fresh array: changed in place
    if not out.flags.writeable:
        out = out.copy()
    out[np.asarray(product.owner) != player] = -1
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class _Solved:
    """What the evaluations read from a reachability solve, summed over levels."""

    status: Status
    iterations: int
    memoryless_optimal: bool


def _solve(product: Product | LevelModel, allowed: NDArray[np.bool_], states, streett: bool, method: str,
           initial: NDArray[np.int64] | None = None, levels: bool = True):
    """Target ECs + max reachability on the part of the product that ``allowed`` reaches from
    ``states`` (everything when ``states`` is None); returns full-size values (NaN outside),
    local rows and a :class:`_Solved`. ``initial`` warm-starts the policy iteration (whole
    product only). A product (not a level of one) is solved level by level
    (:mod:`secplan.verify.mdp.topological`)."""
    N = product.num_states
    if initial is not None and states is not None:
        raise ValueError("a warm start needs the whole product (states=None)")
    by_levels = levels and initial is None and not isinstance(product, LevelModel)
    if states is None:
        if by_levels:
            return _solve_levels(product, product.owner, product.marks, product.num_pairs, allowed, streett, method)
        model: Product | LevelModel | SparseMDP = product
        marks: NDArray[np.integer] = product.marks
        keep, rows_of = None, None
        sub_allowed = allowed
    else:
        start = np.asarray(states, dtype=bool)
        if start.shape != (N,):
            raise ValueError(f"states must be a boolean array over the {N} product states, got shape {start.shape}")
        keep = reachable_from(product, start, allowed)
        rows_of = np.flatnonzero(allowed & np.repeat(keep, np.diff(product.row_start)))  # kept global rows
        model = restrict(product, keep, rows_of, product.marks)
        marks = model.marks
        sub_allowed = None
    if by_levels:  # the reachable part, level by level
        vals, local, solved = _solve_levels(model, np.asarray(product.owner)[keep], marks, product.num_pairs,
                                            np.ones(model.num_choices, dtype=bool), streett, method)
    else:
        if streett:
            region = streett_targets(model, marks, product.num_pairs, sub_allowed)
        else:
            region = rabin_targets(model, marks, product.num_pairs, sub_allowed)
        reach = max_reachability(model, region.states, sub_allowed, method=method, initial=initial)
        vals = reach.values
        local = np.where(region.states, region.strategy, reach.strategy)
        solved = _Solved(reach.status, reach.iterations, region.memoryless_optimal)
        del region, reach
    if keep is None or rows_of is None:  # (both None together)
        return vals, local, solved  # read-only: evaluate_controller subtracts into a new array
    # back to the whole product: the sub-model is released first, the local choices are written in
    # the smallest signed type that holds them (widened once by the caller's _opponent)
    ok = local >= 0
    grow = rows_of[np.asarray(model.row_start)[:-1][ok] + local[ok]]  # the chosen rows, global
    del model, marks, rows_of, local
    sel = np.flatnonzero(keep)[ok]
    del ok
    g = np.full(N, -1, dtype=choice_dtype(product))
    g[sel] = grow - np.asarray(product.row_start)[sel]
    del grow, sel
    values = np.full(N, np.nan)
    values[keep] = vals
    return values, g, solved


def _solve_levels(model: Product | LevelModel | SparseMDP, owner: NDArray[np.int8], marks: NDArray[np.integer],
                  num_pairs: int, allowed: NDArray[np.bool_], streett: bool, method: str):
    """:func:`_solve` on a whole model, one SCC level at a time: every level's exits read the
    probability of phi_win (the objective of the sinks' marks) already found below."""
    N = model.num_states
    phi = np.zeros(N)
    # local choices in the smallest signed type that holds them (widened once, by the caller's
    # _opponent, after the levels' work space is gone)
    local = np.full(N, -1, dtype=choice_dtype(model))
    levels = scc_levels(model)
    status, iterations, memoryless = Status.OPTIMAL, 0, True
    for lvl in range(levels.count):
        sub = level_model(model, levels, lvl, phi, owner, marks, num_pairs, Owner.NATURE)
        sub_allowed = np.concatenate([allowed[sub.rows], [True, True]])
        p, rows, solved = _solve(sub, sub_allowed, None, streett, method)
        n = sub.size
        phi[sub.states] = 1.0 - p[:n] if streett else p[:n]
        local[sub.states] = rows[:n]
        if status is Status.OPTIMAL and solved.status is not Status.OPTIMAL:
            status = solved.status
        iterations += solved.iterations
        memoryless &= solved.memoryless_optimal
        del sub, sub_allowed
    del levels
    values = np.subtract(1.0, phi, out=phi) if streett else phi  # in place
    return values, local, _Solved(status, iterations, memoryless)


def evaluate_controller(
    product: Product | LevelModel,
    controller: ArrayLike,
    method: str = "auto",
    states: NDArray[np.bool_] | None = None,
    warm: Evaluation | None = None,
    levels: bool = True,
) -> Evaluation:
    """Exact minimum satisfaction probability (L) of a fixed controller strategy at every product
    state, and the attacker's best response.

    Parameters
    ----------
    product : Product
    controller : int array (N,)
        Local choice index at controller states, -1 elsewhere.
    method : "auto", "lp", "iterative" or "interval"
        Reachability method (:func:`secplan.verify.mdp.max_reachability`); "interval" gives values
        within 1e-10 (sound bounds) without linear solves, the others exact values.
    states : bool (N,), optional
        Evaluate only the part of the product that the fixed strategy (and any opponent) can
        reach from these states; values are NaN and the strategy -1 elsewhere. Default: all.
    warm : Evaluation, optional
        An earlier evaluation of a controller strategy on the same product (whole product): its
        attacker best response warm-starts the attacker's policy iteration (made proper where it
        is not; see :func:`secplan.verify.mdp.max_reachability`). Same values, fewer rounds when the
        controller changed little (strategy improvement). Used by policy iteration only
        (``method="iterative"``, or "auto" above the LP limit).
    levels : bool
        Solve level by level in the topological order of the product's SCCs (the default; the
        same values, much smaller linear systems) or the whole part at once (a cross-check).

    Examples
    --------
    See :func:`certify`.
    """
    t0 = time.perf_counter()
    allowed = allowed_choices(product, controller, Owner.CONTROLLER)
    initial = None
    if warm is not None:
        if warm.fixed != "controller" or warm.strategy.shape != (product.num_states,):
            raise ValueError("warm must be an evaluation of a controller strategy on the same product")
        initial = warm.strategy
    # the attacker maximises the complement (Streett) of the Rabin condition
    p, rows, reach = _solve(product, allowed, states, True, method, initial, levels)
    values = np.subtract(1.0, p, out=p) if p.flags.writeable else 1.0 - p  # in place where p is ours
    values.setflags(write=False)
    return Evaluation(
        status=reach.status,
        values=values,
        strategy=_opponent(product, rows, Owner.ATTACKER),
        fixed="controller",
        strategy_optimal=reach.memoryless_optimal,
        seconds=time.perf_counter() - t0,
        iterations=reach.iterations,
    )


def evaluate_attacker(
    product: Product | LevelModel, attacker: ArrayLike, method: str = "auto", states: NDArray[np.bool_] | None = None,
    levels: bool = True,
) -> Evaluation:
    """Exact maximum satisfaction probability (U) against a fixed attacker strategy at every
    product state, and the controller's best response (pure memoryless, optimal). Parameters
    as in :func:`evaluate_controller`.

    Examples
    --------
    See :func:`certify`.
    """
    t0 = time.perf_counter()
    allowed = allowed_choices(product, attacker, Owner.ATTACKER)
    values, rows, reach = _solve(product, allowed, states, False, method, None, levels)
    values.setflags(write=False)
    return Evaluation(
        status=reach.status,
        values=values,
        strategy=_opponent(product, rows, Owner.CONTROLLER),
        fixed="attacker",
        strategy_optimal=True,
        seconds=time.perf_counter() - t0,
        iterations=reach.iterations,
    )


def certify(
    product: Product,
    controller: ArrayLike,
    attacker: ArrayLike | None = None,
    tol: float = CERTIFICATE_TOL,
    method: str = "auto",
    states: NDArray[np.bool_] | None = None,
    lower: Evaluation | None = None,
) -> Certificate:
    """Bounds L (fixed controller) and U (fixed attacker; default: L's best response) and
    where they meet. With ``states``, only the part reachable from them is evaluated (see
    :func:`evaluate_controller`; NaN elsewhere, not certified there). ``lower``: an evaluation
    of ``controller`` (with the same ``states``) that the caller already has; it is used as L
    instead of evaluating the controller again.

    Examples
    --------
    One controller state that may stay on a B_0 loop (win) or leave to an attacker state that
    may move to a losing sink or go back (:func:`secplan.verify.problem.example.stay_or_leave`):

    >>> from secplan.verify.problem.example import stay_or_leave
    >>> P = stay_or_leave()
    >>> stay = np.where(P.owner == Owner.CONTROLLER, 0, -1)
    >>> cert = certify(P, stay)
    >>> cert.status, float(cert.lower[P.initial[0]]), cert.max_gap
    (<Status.CERTIFIED: 'certified'>, 1.0, 0.0)
    >>> evaluate_controller(P, np.where(P.owner == Owner.CONTROLLER, 1, -1)).values.tolist()
    [0.0, 0.0, 0.0, 0.0]
    """
    t0 = time.perf_counter()
    sigma = validate_strategy(product, controller, Owner.CONTROLLER)
    if lower is None:
        low = evaluate_controller(product, sigma, method=method, states=states)
    elif lower.fixed != "controller" or lower.values.shape != (product.num_states,):
        raise ValueError("lower must be an evaluation of the controller strategy on the same product")
    else:
        low = lower
    if attacker is None:
        tau = low.strategy
        if states is not None:  # outside L's region any attacker choice will do
            tau = np.where((product.owner == Owner.ATTACKER) & (tau < 0), 0, tau)
    else:
        tau = validate_strategy(product, attacker, Owner.ATTACKER)
    up = evaluate_attacker(product, tau, method=method, states=states)
    gap = np.abs(up.values - low.values)
    ok = gap <= tol  # NaN (not evaluated) compares False
    if low.status is not Status.OPTIMAL:
        status = low.status
    elif up.status is not Status.OPTIMAL:
        status = up.status
    else:
        status = Status.CERTIFIED if ok[np.isfinite(gap)].all() else Status.GAP
    for arr in (gap, ok):
        arr.setflags(write=False)
    return Certificate(
        status=status,
        lower=low.values,
        upper=up.values,
        certified=ok,
        max_gap=float(np.nanmax(gap)) if np.isfinite(gap).any() else 0.0,
        controller=sigma,
        attacker=np.asarray(tau, dtype=np.int64),
        lower_eval=low,
        upper_eval=up,
        tol=tol,
        seconds=time.perf_counter() - t0,
    )
