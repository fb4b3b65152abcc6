"""Exact values and optimal strategies of the product game: strategy improvement for the controller.

The controller maximises and the attacker minimises the probability of the product's Rabin
condition (docs/semantics.md §6). One iteration:

1. **Evaluate** the current pure memoryless controller strategy sigma exactly
   (:func:`secplan.verify.evaluation.evaluate_controller`: attacker MDP, end components, LP or policy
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

The result is finished by the certificate of :func:`secplan.verify.evaluation.certify` (computed with
the same two evaluations, the final L reused): an attacker strategy tau (the best response to
the final sigma, with the qualitative strategy on the attacker's almost-sure region) is
evaluated in turn (U = best controller response to tau); L = U at a state certifies the value
there and the optimality of both strategies. A best response to an optimal sigma need not be
an optimal attacker strategy, so on a gap the attacker is improved by the same iteration with
the roles swapped (evaluations by :func:`secplan.verify.evaluation.evaluate_attacker`) and the
certificate is computed again.

Priorities come from the marks (:func:`secplan.verify.solvers.qualitative.rabin_priorities`). A product
with several Rabin pairs is first turned into a parity (Rabin-chain) product with the index
appearance record (:mod:`secplan.verify.solvers.parity`), where pure memoryless strategies are optimal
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
from numba import njit
from numpy.typing import ArrayLike, NDArray

from secplan.models.game import Owner
from secplan.models.sparse import SparseGame, best_per_state, choice_dtype, row_matrix, row_values
from secplan.verify.evaluation import CERTIFICATE_TOL, Evaluation, evaluate_attacker, evaluate_controller
from secplan.verify.mdp.topological import LevelModel, level_model, scc_levels
from secplan.verify.problem.strategies import validate_strategy
from secplan.verify.solvers.qualitative import QualitativeSolution, rabin_priorities, solve_qualitative
from secplan.verify.solvers.results import CertifiedSolution
from secplan.verify.status import Status

__all__ = ["GameSolution", "solve_chain_game", "improve_once", "reach_warm_start"]


@dataclass(frozen=True, eq=False)
class GameSolution(CertifiedSolution):
    """Values and optimal strategies of the product game: the fields of
    :class:`secplan.verify.solvers.results.CertifiedSolution` and

    Attributes
    ----------
    status : Status
        CERTIFIED (L = U within ``tol`` at every product state), GAP (somewhere not; see
        ``max_gap``), NOT_CONVERGED (iteration limit), MEMORY (several pairs, see
        :func:`secplan.verify.solvers.parity.solve_rabin_game`) or an evaluation status.
    iterations : int
        Evaluations of controller strategies.
    escapes : int
        Improvements that came from the qualitative escape step.
    qualitative : QualitativeSolution
        Almost-sure regions of the full game (assembled from the levels; its strategies in the
        smallest signed integer type that holds the local choice indices, int8 on grid games).
    seconds : float
    parity : tuple or None
        For several Rabin pairs: (parity automaton, parity product, its solution); see
        :func:`secplan.verify.solvers.parity.solve_rabin_game`.
    levels : int
        SCC levels the product was solved by (:mod:`secplan.verify.mdp.topological`).
    certificate_method : str
        How L and U were computed and how many levels closed in which way: directly when
        strategy improvement stopped, after the escape step, after improving the attacker, or
        with an improvement threshold below the tolerance (switches that each gain less than
        ``tol`` but add up to more). ``status`` says whether every state closed.
    """

    escapes: int
    qualitative: QualitativeSolution
    parity: Any = None
    levels: int = 1
    certificate_method: str = ""


def improve_once(
    product: SparseGame, strategy: NDArray[np.integer], values: NDArray[np.float64], tol: float, player: int = Owner.CONTROLLER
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


def reach_warm_start(product: SparseGame, qual: QualitativeSolution, sweeps: int = 1000, tol: float = 1e-8) -> NDArray[np.int64]:
    """A starting controller strategy: the qualitative almost-sure strategy on the controller's
    region, elsewhere greedy for the value of reaching that region, approximated from below by
    at most ``sweeps`` rounds of value iteration (only a heuristic start: its values are never
    reported, strategy improvement and the certificate decide)."""
    rs = np.asarray(product.row_start)
    win, lose = qual.controller_region, qual.attacker_region
    att = product.owner == Owner.ATTACKER
    # the layout's own index types (int32 on products and levels): no widened copies
    v = _reach_sweeps(rs, np.asarray(product.entry_start), np.asarray(product.successor),
                      np.asarray(product.probability, dtype=np.float64), att, win, lose, int(sweeps), float(tol))
    _, first = best_per_state(row_matrix(product) @ v, rs, tol=1e-12)
    ctrl = product.owner == Owner.CONTROLLER
    sigma = np.where(win & (qual.controller >= 0), qual.controller, first)
    return np.where(ctrl, sigma, -1).astype(np.int64)


@njit(cache=True)
def _reach_sweeps(rs, es, succ, prob, att, win, lose, sweeps, tol):
    """At most ``sweeps`` Jacobi sweeps of value iteration for reaching ``win`` (the best row
    at controller and nature states, the worst at attacker states; 1 on ``win`` and 0 on
    ``lose`` fixed), from the indicator of ``win``; stops after the first sweep in which no
    value moves by more than ``tol`` (compiled with numba)."""
    N = rs.shape[0] - 1
    v = np.zeros(N)
    for s in range(N):
        if win[s]:
            v[s] = 1.0
    vn = v.copy()
    for _ in range(sweeps):
        delta = 0.0
        for s in range(N):
            if win[s] or lose[s]:
                continue
            best = 0.0
            for r in range(rs[s], rs[s + 1]):
                q = 0.0
                for e in range(es[r], es[r + 1]):
                    q += prob[e] * v[succ[e]]
                if r == rs[s] or (q < best if att[s] else q > best):
                    best = q
            d = abs(best - v[s])
            if d > delta:
                delta = d
            vn[s] = best
        v, vn = vn, v  # the fixed states are equal in both
        if delta <= tol:
            break
    return v


#: rows within this of a state's value always count as value-preserving (rounding noise; the
#: value of a strategy's own row is the state's value only up to it)
NOISE = 1e-12


def _neutral_rows(product: SparseGame, lower: NDArray[np.float64], tol: float) -> NDArray[np.bool_]:
    """The value-preserving rows: every nature row, and the rows whose value under ``lower``
    is within ``max(tol, NOISE)`` of their state's."""
    return _neutral_kernel(row_values(product, lower), np.asarray(product.row_start), np.asarray(product.owner),
                           np.asarray(lower, dtype=np.float64), max(tol, NOISE), int(Owner.NATURE))


@njit(cache=True)
def _neutral_kernel(q, rs, owner, lower, tol, nature):
    out = np.empty(q.shape[0], dtype=np.bool_)
    for s in range(rs.shape[0] - 1):
        for r in range(rs[s], rs[s + 1]):
            out[r] = owner[s] == nature or abs(q[r] - lower[s]) <= tol
    return out


def _improve(product: LevelModel, player: int, strategy: NDArray[np.int64], priority: NDArray[np.integer], tol: float,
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
    product: SparseGame,
    controller: ArrayLike | None = None,
    *,
    attacker: ArrayLike | None = None,
    tol: float = CERTIFICATE_TOL,
    max_iterations: int = 500,
    method: str = "iterative",
    progress: Callable[[str], None] | None = None,
) -> GameSolution:
    """:func:`secplan.verify.solvers.game.solve_game` for a product whose marks form a Rabin *chain* (one pair, or the
    output of :func:`secplan.verify.solvers.parity.to_parity`): a parity game on the entries, where pure
    memoryless strategies are optimal for both players.

    The product is solved level by level in the topological order of its SCCs
    (:mod:`secplan.verify.mdp.topological`): bottom levels first, each level with its exits' values
    (L for the controller's side, U for the attacker's) already known. A level with no internal
    entry is one Bellman backup; every other level is solved by strategy improvement and
    certified on its own. L and U assembled from the levels are exactly the evaluations of the
    assembled strategies on the whole product (an MDP's value decomposes along its SCC DAG).
    """
    t0 = time.perf_counter()
    N = product.num_states
    sigma_in = None if controller is None else validate_strategy(product, controller, Owner.CONTROLLER)
    tau_in = None if attacker is None else validate_strategy(product, attacker, Owner.ATTACKER)
    say = progress or (lambda msg: None)
    levels = scc_levels(product)
    acc = _Assembly(N, choice_dtype(product))
    for lvl in range(levels.count):
        sub = level_model(product, levels, lvl, acc.lower, product.owner, product.marks, product.num_pairs,
                          Owner.NATURE)
        tag = f"level {lvl + 1}/{levels.count} ({sub.size} states)"
        if sub.trivial:
            part = _backup_level(sub, acc, sigma_in, tau_in, tol)
        else:
            part = _solve_level(sub, acc, sigma_in, tau_in, tol, max_iterations, method,
                                lambda m, tag=tag: say(f"{tag}: {m}"))  # type: ignore[misc]  # a lambda with a default
        acc.add(sub, part)
        del sub, part  # before the next level is built
    num_levels = levels.count
    del levels  # the levels' work space is not needed for the results
    gap = np.subtract(acc.upper, acc.lower)
    np.abs(gap, out=gap)  # one temporary of the product's size, not two
    max_gap = float(gap.max()) if N else 0.0
    certified = gap <= tol
    del gap
    status = acc.status
    if status is Status.OPTIMAL:
        status = Status.CERTIFIED if bool(certified.all()) else Status.GAP
    wide = []
    for name in ("sigma", "tau"):  # the optimal strategies are int64, widened one at a time
        wide.append(getattr(acc, name).astype(np.int64))
        setattr(acc, name, None)
    for a in [acc.lower, acc.upper, certified, acc.c_region, acc.a_region, acc.c_strategy, acc.a_strategy, *wide]:
        a.setflags(write=False)
    # the almost-sure strategies stay in the small integer type (1 byte per state)
    qual = QualitativeSolution(status=Status.SOLVED, controller_region=acc.c_region, attacker_region=acc.a_region,
                               controller=acc.c_strategy, attacker=acc.a_strategy, seconds=acc.qual_seconds)
    return GameSolution(
        status=status,
        values=acc.lower,
        controller=wide[0],
        attacker=wide[1],
        lower=acc.lower,
        upper=acc.upper,
        certified=certified,
        max_gap=max_gap,
        iterations=acc.iterations,
        escapes=acc.escapes,
        qualitative=qual,
        seconds=time.perf_counter() - t0,
        levels=num_levels,
        certificate_method=acc.method(tol),
    )


@dataclass
class _Part:
    """The solution of one level (local arrays over its states, sinks excluded)."""

    status: Status
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    sigma: NDArray[np.int64]
    tau: NDArray[np.int64]
    c_region: NDArray[np.bool_]
    a_region: NDArray[np.bool_]
    c_strategy: NDArray[np.int64]
    a_strategy: NDArray[np.int64]
    iterations: int = 0
    escapes: int = 0
    qual_seconds: float = 0.0
    closed_by: str = "backup"


class _Assembly:
    """The whole product's arrays, filled level by level."""

    def __init__(self, n: int, small: np.dtype) -> None:
        # strategies in the smallest signed type that holds every local choice index (models.sparse.choice_dtype;
        # the results are int64, converted at the end; 1 byte per state instead of 8 while solving)
        self.lower = np.zeros(n)
        self.upper = np.zeros(n)
        self.sigma = np.full(n, -1, dtype=small)
        self.tau = np.full(n, -1, dtype=small)
        self.c_region = np.zeros(n, dtype=bool)
        self.a_region = np.zeros(n, dtype=bool)
        self.c_strategy = np.full(n, -1, dtype=small)
        self.a_strategy = np.full(n, -1, dtype=small)
        self.status = Status.OPTIMAL
        self.iterations = self.escapes = 0
        self.qual_seconds = 0.0
        self.closed_by: dict[str, int] = {}

    def add(self, sub: LevelModel, part: _Part) -> None:
        s = sub.states
        for name in ("lower", "upper", "sigma", "tau", "c_region", "a_region", "c_strategy", "a_strategy"):
            getattr(self, name)[s] = getattr(part, name)
        if self.status is Status.OPTIMAL and part.status is not Status.OPTIMAL:
            self.status = part.status
        self.iterations += part.iterations
        self.escapes += part.escapes
        self.qual_seconds += part.qual_seconds
        self.closed_by[part.closed_by] = self.closed_by.get(part.closed_by, 0) + 1

    def method(self, tol: float) -> str:
        """How the certificate was obtained, level by level (see :attr:`GameSolution.certificate_method`)."""
        parts = ", ".join(f"{self.closed_by[k]} {_CLOSED[k]}" for k in _CLOSED if self.closed_by.get(k))
        return (f"float64 evaluations by block-triangular elimination, one SCC level at a time; |U - L| <= {tol:g} "
                f"sought per level: {parts}")


#: how a level's certificate closed (a level that did not close is reported as a gap)
_CLOSED = {
    "backup": "levels without internal entries (one Bellman backup)",
    "direct": "levels certified when strategy improvement stopped",
    "escape": "levels that needed the escape step",
    "attacker": "levels that needed the attacker's improvement",
    "threshold": "levels that needed an improvement threshold below the tolerance",
}


def _level_start(sub: LevelModel, strategy: NDArray[np.int64] | None) -> NDArray[np.int64] | None:
    if strategy is None:
        return None
    return np.concatenate([strategy[sub.states], [-1, -1]]).astype(np.int64)


def _backup_level(sub: LevelModel, acc: _Assembly, sigma_in, tau_in, tol: float) -> _Part:
    """A level without internal entries: one Bellman backup of the exits' values (L and U),
    the controller keeping its warm start where that is within ``tol`` of the best."""
    n = sub.size
    rs = sub.row_start[:n + 1]
    R = int(rs[-1])
    own = sub.owner[:n]
    ctrl, att = own == Owner.CONTROLLER, own == Owner.ATTACKER
    qL = sub.exit_values(acc.lower)[0][:R]  # the LOSE mass adds nothing
    qU = sub.exit_values(acc.upper)[0][:R]
    local = np.arange(R, dtype=np.int64) - np.repeat(rs[:-1], np.diff(rs))

    def keep(start, q, best, maximise):
        if start is None:
            return None
        st = start[sub.states]
        ok = st >= 0
        v = np.where(ok, q[rs[:-1] + np.maximum(st, 0)], np.nan)
        good = ok & ((v >= best - tol) if maximise else (v <= best + tol))
        return st, good

    bestL_hi, firstL_hi = best_per_state(qL, rs, maximise=True)
    bestL_lo, firstL_lo = best_per_state(qL, rs, maximise=False)
    sigma = firstL_hi
    k = keep(sigma_in, qL, bestL_hi, True)
    if k is not None:
        sigma = np.where(k[1], k[0], sigma)
    tau = firstL_lo
    bestU_lo, firstU_lo = best_per_state(qU, rs, maximise=False)
    k = keep(tau_in, qU, bestU_lo, False)
    if k is not None:
        tau = np.where(k[1], k[0], firstU_lo)
    sigma = np.where(ctrl, sigma, -1)
    tau = np.where(att, tau, -1)
    lower = np.where(ctrl, qL[rs[:-1] + np.maximum(sigma, 0)], bestL_lo)
    lower = np.where(own == Owner.NATURE, qL[rs[:-1]], lower)
    bestU_hi, _ = best_per_state(qU, rs, maximise=True)
    upper = np.where(att, qU[rs[:-1] + np.maximum(tau, 0)], bestU_hi)
    upper = np.where(own == Owner.NATURE, qU[rs[:-1]], upper)
    # almost-sure regions: the rows whose positive exits all stay in a player's region
    ex_pos = sub._exit_prob > 0
    row_all = []
    for region in (acc.c_region, acc.a_region):
        bad = np.bincount(sub._exit_row[ex_pos & ~region[sub._exit_succ]], minlength=R) > 0
        row_all.append(~bad)
    regions, strategies = [], []
    for player, rows_in in ((Owner.CONTROLLER, row_all[0]), (Owner.ATTACKER, row_all[1])):
        mine = own == player
        some = np.logical_or.reduceat(rows_in, rs[:-1]) if R else np.zeros(n, bool)
        every = np.logical_and.reduceat(rows_in, rs[:-1]) if R else np.zeros(n, bool)
        regions.append(np.where(mine, some, every))
        first = np.full(n, -1, dtype=np.int64)
        idx = np.flatnonzero(rows_in)[::-1]
        first[np.repeat(np.arange(n), np.diff(rs))[idx]] = local[idx]
        strategies.append(np.where(mine & regions[-1], first, -1))
    return _Part(Status.OPTIMAL, lower, upper, sigma.astype(np.int64), tau.astype(np.int64), regions[0], regions[1],
                 strategies[0], strategies[1])


def _solve_level(sub: LevelModel, acc: _Assembly, sigma_in, tau_in, tol: float, max_iterations: int, method: str,
                 say: Callable[[str], None]) -> _Part:
    """Strategy improvement and the certificate on one level (exits valued by L for the
    controller's iteration, by U for the attacker's evaluation: one level model whose exit
    entries are rewritten in place, :meth:`LevelModel.set_exits`, before each side reads it).

    When the local step finds no improving switch, the certificate is tried first: U of the
    attacker (the best response to sigma, with the qualitative strategy on the attacker's
    almost-sure region) equal to L proves both strategies optimal, and the escape step (a
    qualitative solve) is only needed where it does not close. If the escape step finds
    nothing either, sigma is optimal and the gap is the attacker's: it is improved by the same
    iteration with the roles swapped (a best response to an optimal sigma need not be an
    optimal attacker strategy), and the certificate is computed again."""
    n = sub.size
    priority = rabin_priorities(sub.marks, sub.num_pairs)
    tq = time.perf_counter()
    qual = solve_qualitative(sub, priority)
    tq = time.perf_counter() - tq
    sigma = _level_start(sub, sigma_in)
    if sigma is None:
        sigma = reach_warm_start(sub, qual)
    tau_start = _level_start(sub, tau_in)
    att = sub.owner == Owner.ATTACKER
    ctrl = sub.owner == Owner.CONTROLLER
    iterations = escapes = 0
    ev: Evaluation | None = None
    status = Status.OPTIMAL
    threshold = tol  # improvement threshold; lowered when switches below tol add up to a gap
    closed = "direct"
    while True:
        iterations += 1
        ev = evaluate_controller(sub.set_exits(acc.lower), sigma, method=method, warm=ev)
        if ev.status is not Status.OPTIMAL:
            status = ev.status
            break
        v = ev.values
        new, switched = improve_once(sub, sigma, v, threshold, Owner.CONTROLLER)
        how = "improved"
        if switched == 0:
            tau = tau_start
            if tau is None:
                tau = np.where(att & qual.attacker_region & (qual.attacker >= 0), qual.attacker,
                               ev.strategy).astype(np.int64)
            up = evaluate_attacker(sub.set_exits(acc.upper), tau, method=method)
            gap = float(np.max(np.abs(up.values - v)[:n])) if n else 0.0
            if up.status is Status.OPTIMAL and gap <= tol:
                say(f"controller iteration {iterations}: stable, certified")
                break
            # escape step on the value-preserving rows (Hahn et al. 2017; Chatterjee-Henzinger 2006)
            sub.set_exits(acc.lower)  # the controller's side again (the attacker's evaluation read U)
            q = solve_qualitative(sub, priority, allowed=_neutral_rows(sub, v, tol))
            if np.any(q.controller_region & ctrl & (v < 1.0 - tol)):
                take = q.controller_region & ctrl & (q.controller >= 0)
                new = np.where(take, q.controller, sigma).astype(np.int64)
                switched = int(np.sum(new != sigma))
                escapes += 1
                how = "escaped"
                closed = "escape" if closed == "direct" else closed
            while switched == 0 and threshold > tol * 1e-4:
                # many switches that each gain less than the threshold can leave L below the
                # value by more than tol: take them too
                threshold /= 100.0
                new, switched = improve_once(sub, sigma, v, threshold, Owner.CONTROLLER)
                how = f"improved (threshold {threshold:.0e})"
                closed = "threshold"
            if switched == 0:
                say(f"controller iteration {iterations}: stable, certificate gap {gap:.3g}: improving the attacker")
                closed = "attacker" if closed in ("direct", "escape") else closed
                for thr in (tol, tol * 1e-4):  # the same lowering of the threshold as above
                    if thr < tol:
                        closed = "threshold"
                    st_a, tau, up, it_a, esc_a = _improve(sub.set_exits(acc.upper), Owner.ATTACKER, tau, priority, thr,
                                                          max_iterations, method, lambda m: say("attacker " + m))
                    iterations += it_a
                    escapes += esc_a
                    if st_a is not Status.OPTIMAL:
                        status = st_a
                        break
                    if up.status is Status.OPTIMAL and float(np.max(np.abs(up.values - v)[:n])) <= tol:
                        break
                break
        say(f"controller iteration {iterations}: {how}, {switched} switches, "
            f"mean value {float(v[:n].mean()) if n else 0.0:.6f}")
        if iterations >= max_iterations:
            status = Status.NOT_CONVERGED
            tau = ev.strategy
            up = evaluate_attacker(sub.set_exits(acc.upper), tau, method=method)
            break
        sigma = new
    if status is Status.OPTIMAL and up.status is not Status.OPTIMAL:
        status = up.status
    if ev.status is not Status.OPTIMAL:
        nan = np.full(n, np.nan)
        return _Part(status, nan, nan, sigma[:n], np.full(n, -1, dtype=np.int64), qual.controller_region[:n],
                     qual.attacker_region[:n], qual.controller[:n], qual.attacker[:n], iterations, escapes, tq)
    return _Part(status, ev.values[:n], up.values[:n], sigma[:n], np.asarray(tau)[:n], qual.controller_region[:n],
                 qual.attacker_region[:n], qual.controller[:n], qual.attacker[:n], iterations, escapes, tq, closed)
