"""Exact values and optimal strategies of the product game: strategy improvement for the controller.

The controller maximises and the attacker minimises the probability of the product's Rabin
condition (DESIGN §7). One iteration:

1. **Evaluate** the current pure memoryless controller strategy sigma exactly
   (:func:`verify.evaluation.evaluate_controller`: attacker MDP, end components, LP or policy
   iteration): L(n), the attacker's best response.
2. **Improve** locally: at a controller state switch to a row whose value
   ``Q_L(row) = sum_e p(e) L(succ(e))`` exceeds L(n) by more than ``tol``.
3. If no row improves, **escape**: solve the qualitative parity game restricted to the
   *value-preserving* rows (controller and attacker rows with Q_L = L, all nature rows). If the
   controller wins it almost surely from a state with L < 1, switch to the qualitative strategy
   there (the attacker can only leave the neutral rows towards higher L, and inside them the
   controller wins almost surely), and go to 1. Otherwise sigma is optimal: the local step
   alone stalls on parity objectives (a self-loop without B and a detour through B both have
   value 0 under the loop).

The result is finished by the certificate of :func:`verify.evaluation.certify` (computed with
the same two evaluations, the final L reused): an attacker strategy tau (the best response to
the final sigma, with the qualitative strategy on the attacker's almost-sure region) is
evaluated in turn (U = best controller response to tau); L = U at a state certifies the value
there and the optimality of both strategies. A best response to an optimal sigma need not be
an optimal attacker strategy, so on a gap the attacker is improved by the same iteration with
the roles swapped (evaluations by :func:`verify.evaluation.evaluate_attacker`) and the
certificate is computed again.

Priorities come from the marks (:func:`verify.solvers.qualitative.rabin_priorities`). A product
with several Rabin pairs is first turned into a parity (Rabin-chain) product with the index
appearance record (:mod:`verify.solvers.parity`), where pure memoryless strategies are optimal
for both players; values and strategies are mapped back to the original product states (the
value of (s, q) does not depend on the record, so any record reached with q is used).

References
----------
Chatterjee and Henzinger, "Strategy improvement for stochastic Rabin and Streett games",
CONCUR 2006; Hahn, Schewe, Turrini, Zhang, "Synthesising strategy improvement and recursive
algorithms for solving 2.5 player parity games", VMCAI 2017 (arXiv:1607.01474), the escape step
on value-preserving edges; Hoffman and Karp, Management Science 1966 (strategy iteration);
Chatterjee, Jurdzinski, Henzinger, SODA 2004 (pure memoryless optimal strategies).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from secplan.models.game import Owner
from secplan.models.sparse import best_per_state, row_matrix, row_values
from secplan.verify.evaluation import CERTIFICATE_TOL, Evaluation, certify, evaluate_attacker, evaluate_controller
from secplan.verify.problem.strategies import validate_strategy
from secplan.verify.solvers.qualitative import QualitativeSolution, rabin_priorities, solve_qualitative
from secplan.verify.solvers.results import CertifiedSolution
from secplan.verify.status import Status

__all__ = ["GameSolution", "solve_chain_game", "improve_once", "reach_warm_start"]


@dataclass(frozen=True, eq=False)
class GameSolution(CertifiedSolution):
    """Values and optimal strategies of the product game: the fields of
    :class:`verify.solvers.results.CertifiedSolution` and

    Attributes
    ----------
    status : Status
        CERTIFIED (L = U within ``tol`` at every product state), GAP (somewhere not; see
        ``max_gap``), NOT_CONVERGED (iteration limit), MEMORY (several pairs, see
        :func:`verify.solvers.parity.solve_rabin_game`) or an evaluation status.
    iterations : int
        Evaluations of controller strategies.
    escapes : int
        Improvements that came from the qualitative escape step.
    qualitative : QualitativeSolution
        Almost-sure regions of the full game.
    seconds : float
    parity : tuple or None
        For several Rabin pairs: (parity automaton, parity product, its solution); see
        :func:`verify.solvers.parity.solve_rabin_game`.
    """

    escapes: int
    qualitative: QualitativeSolution
    parity: Any = None


def improve_once(
    product, strategy: NDArray[np.int64], values: NDArray[np.float64], tol: float, player: int = Owner.CONTROLLER
) -> tuple[NDArray[np.int64], int]:
    """The local improvement step: at every state of ``player`` switch to its best row (highest
    ``Q(row) = sum_e p(e) values(succ(e))`` for the controller, lowest for the attacker) where
    that row beats ``values`` by more than ``tol``. Returns the new strategy and the number of
    switches."""
    sign = 1.0 if int(player) == Owner.CONTROLLER else -1.0
    best, first = best_per_state(row_values(product, values), product.row_start, maximise=sign > 0)
    mine = product.owner == int(player)
    switch = mine & (sign * best > sign * np.asarray(values) + tol)
    return np.where(switch, first, strategy).astype(np.int64), int(switch.sum())


def reach_warm_start(product, qual: QualitativeSolution, sweeps: int = 1000, tol: float = 1e-8) -> NDArray[np.int64]:
    """A starting controller strategy: the qualitative almost-sure strategy on the controller's
    region, elsewhere greedy for the value of reaching that region, approximated from below by
    at most ``sweeps`` rounds of value iteration (only a heuristic start: its values are never
    reported, strategy improvement and the certificate decide)."""
    rs = product.row_start
    N = product.num_states
    M = row_matrix(product)
    win, lose = qual.controller_region, qual.attacker_region
    att = product.owner == Owner.ATTACKER
    v = win.astype(np.float64)
    for _ in range(sweeps):
        q = M @ v
        hi = np.maximum.reduceat(q, rs[:-1])
        lo = np.minimum.reduceat(q, rs[:-1])
        vn = np.where(att, lo, hi)
        vn = np.where(win, 1.0, np.where(lose, 0.0, vn))
        done = float(np.max(np.abs(vn - v))) <= tol if N else True
        v = vn
        if done:
            break
    _, first = best_per_state(M @ v, rs, tol=1e-12)
    ctrl = product.owner == Owner.CONTROLLER
    sigma = np.where(win & (qual.controller >= 0), qual.controller, first)
    return np.where(ctrl, sigma, -1).astype(np.int64)


def _neutral_rows(product, lower: NDArray[np.float64], tol: float) -> NDArray[np.bool_]:
    q = row_values(product, lower)
    cs = product.choice_state
    own = product.owner[cs]
    return (own == Owner.NATURE) | (np.abs(q - lower[cs]) <= tol)


def _improve(product, player: int, strategy: NDArray[np.int64], priority: NDArray[np.int64], tol: float,
             max_iterations: int, method: str, say: Callable[[str], None]):
    """Strategy improvement for one player (the controller maximises L of its strategy, the
    attacker minimises U of its strategy). Returns (status, strategy, last evaluation,
    iterations, escapes). Inside the loop a controller strategy is evaluated warm-started from
    the previous evaluation (the attacker's best response changes little between iterations);
    the evaluation returned is a fresh one, so the result does not depend on the warm starts."""
    is_ctrl = int(player) == Owner.CONTROLLER
    mine = product.owner == int(player)
    iterations = escapes = 0
    ev: Evaluation | None = None
    while True:
        iterations += 1
        if is_ctrl:
            ev = evaluate_controller(product, strategy, method=method, warm=ev)
        else:
            ev = evaluate_attacker(product, strategy, method=method)
        if ev.status is not Status.OPTIMAL:
            return ev.status, strategy, ev, iterations, escapes
        v = ev.values
        new, switched = improve_once(product, strategy, v, tol, player)
        how = "improved"
        if switched == 0:
            # escape step on the value-preserving rows (Hahn et al. 2017; Chatterjee-Henzinger 2006)
            q = solve_qualitative(product, priority, allowed=_neutral_rows(product, v, tol))
            region = q.controller_region if is_ctrl else q.attacker_region
            qs = q.controller if is_ctrl else q.attacker
            open_ = (v < 1.0 - tol) if is_ctrl else (v > tol)
            if np.any(region & mine & open_):
                take = region & mine & (qs >= 0)
                new = np.where(take, qs, strategy).astype(np.int64)
                switched = int(np.sum(new != strategy))
                escapes += 1
                how = "escaped"
        say(f"iteration {iterations}: {how if switched else 'stable'}, {switched} switches, "
            f"mean value {float(v.mean()) if v.size else 0.0:.6f}")
        if switched == 0 or iterations >= max_iterations:
            if is_ctrl and iterations > 1:  # the last one was warm-started: evaluate afresh
                ev = evaluate_controller(product, strategy, method=method)
                if ev.status is not Status.OPTIMAL:
                    return ev.status, strategy, ev, iterations, escapes
            return (Status.OPTIMAL if switched == 0 else Status.NOT_CONVERGED), strategy, ev, iterations, escapes
        strategy = new


def solve_chain_game(
    product,
    controller: ArrayLike | None = None,
    *,
    attacker: ArrayLike | None = None,
    tol: float = CERTIFICATE_TOL,
    max_iterations: int = 500,
    method: str = "iterative",
    progress: Callable[[str], None] | None = None,
) -> GameSolution:
    """:func:`secplan.verify.solvers.game.solve_game` for a product whose marks form a Rabin *chain* (one pair, or the
    output of :func:`verify.solvers.parity.to_parity`): a parity game on the entries, where pure
    memoryless strategies are optimal for both players."""
    t0 = time.perf_counter()
    priority = rabin_priorities(product.marks, product.num_pairs)
    qual = solve_qualitative(product, priority)
    if controller is None:
        sigma = reach_warm_start(product, qual)
    else:
        sigma = validate_strategy(product, controller, Owner.CONTROLLER)
    say = progress or (lambda msg: None)
    status, sigma, ev, it_c, esc_c = _improve(product, Owner.CONTROLLER, sigma, priority, tol, max_iterations, method,
                                              lambda m: say("controller " + m))
    # The attacker's best response to an optimal sigma need not be an optimal attacker strategy
    # (against another controller strategy it may lose more). Start from it, with the
    # qualitative strategy on the attacker's almost-sure region, and certify; on a gap, improve
    # the attacker the same way (the dual iteration) and certify again.
    att = product.owner == Owner.ATTACKER
    if attacker is None:
        tau = np.where(att & qual.attacker_region & (qual.attacker >= 0), qual.attacker, ev.strategy).astype(np.int64)
    else:
        tau = validate_strategy(product, attacker, Owner.ATTACKER)
    cert = certify(product, sigma, tau, tol=tol, method=method, lower=ev)
    it_a = esc_a = 0
    if status is Status.OPTIMAL and cert.status is Status.GAP:
        say(f"certificate gap {cert.max_gap:.3g}: improving the attacker")
        st_a, tau, _, it_a, esc_a = _improve(product, Owner.ATTACKER, tau, priority, tol, max_iterations, method,
                                              lambda m: say("attacker " + m))
        cert = certify(product, sigma, tau, tol=tol, method=method, lower=ev)
        if st_a is not Status.OPTIMAL:
            status = st_a
    if status is Status.OPTIMAL:
        status = cert.status
    iterations, escapes = it_c + it_a, esc_c + esc_a
    return GameSolution(
        status=status,
        values=cert.lower,
        controller=cert.controller,
        attacker=cert.attacker,
        lower=cert.lower,
        upper=cert.upper,
        certified=cert.certified,
        max_gap=cert.max_gap,
        iterations=iterations,
        escapes=escapes,
        qualitative=qual,
        seconds=time.perf_counter() - t0,
    )
