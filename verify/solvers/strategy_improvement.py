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
from secplan.verify.evaluation import CERTIFICATE_TOL, evaluate_attacker, evaluate_controller
from secplan.verify.mdp import prob0_max, prob1_max, streett_targets
from secplan.verify.problem.strategies import allowed_choices, validate_strategy
from secplan.verify.solvers.qualitative import QualitativeSolution, rabin_priorities, solve_qualitative

__all__ = ["GameSolution", "solve_chain_game", "improve_once", "reach_warm_start"]


@dataclass(frozen=True, eq=False)
class GameSolution:
    """Values and optimal strategies of the product game.

    Attributes
    ----------
    status : str
        "certified" (L = U within ``tol`` at every product state), "gap" (somewhere not; see
        ``max_gap``), "not_converged" (iteration limit) or an evaluation status.
    values : float64 (N,)
        The game value (L of the final controller strategy) at every product state.
    controller, attacker : int64 (N,)
        Optimal pure memoryless strategies (local choice indices, -1 at other owners' states).
    lower, upper : float64 (N,)
        L of ``controller`` and U of ``attacker``.
    certified : bool (N,)
    max_gap : float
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

    status: str
    values: NDArray[np.float64]
    controller: NDArray[np.int64]
    attacker: NDArray[np.int64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    certified: NDArray[np.bool_]
    max_gap: float
    iterations: int
    escapes: int
    qualitative: QualitativeSolution
    seconds: float
    parity: Any = None


def _row_values(product, values: NDArray[np.float64]) -> NDArray[np.float64]:
    ec = np.repeat(np.arange(product.num_choices), np.diff(product.entry_start))
    return np.bincount(ec, weights=product.probability * values[product.successor], minlength=product.num_choices)


def improve_once(
    product, strategy: NDArray[np.int64], values: NDArray[np.float64], tol: float, player: int = Owner.CONTROLLER
) -> tuple[NDArray[np.int64], int]:
    """The local improvement step: at every state of ``player`` switch to its best row (highest
    ``Q(row) = sum_e p(e) values(succ(e))`` for the controller, lowest for the attacker) where
    that row beats ``values`` by more than ``tol``. Returns the new strategy and the number of
    switches."""
    sign = 1.0 if int(player) == Owner.CONTROLLER else -1.0
    q = sign * _row_values(product, values)
    v = sign * np.asarray(values)
    rs = product.row_start
    nrows = np.diff(rs)
    best = np.maximum.reduceat(q, rs[:-1])
    local = np.arange(product.num_choices) - np.repeat(rs[:-1], nrows)
    hit = q >= np.repeat(best, nrows)
    first = np.full(product.num_states, -1, dtype=np.int64)
    idx = np.flatnonzero(hit)[::-1]
    first[np.repeat(np.arange(product.num_states), nrows)[idx]] = local[idx]
    mine = product.owner == int(player)
    switch = mine & (best > v + tol)
    return np.where(switch, first, strategy).astype(np.int64), int(switch.sum())


def reach_warm_start(product, qual: QualitativeSolution, sweeps: int = 1000, tol: float = 1e-8) -> NDArray[np.int64]:
    """A starting controller strategy: the qualitative almost-sure strategy on the controller's
    region, elsewhere greedy for the value of reaching that region, approximated from below by
    at most ``sweeps`` rounds of value iteration (only a heuristic start: its values are never
    reported, strategy improvement and the certificate decide)."""
    rs = product.row_start
    nrows = np.diff(rs)
    N, R = product.num_states, product.num_choices
    ec = np.repeat(np.arange(R), np.diff(product.entry_start))
    from scipy.sparse import csr_matrix

    M = csr_matrix((product.probability, (ec, product.successor)), shape=(R, N))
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
    q = M @ v
    best = np.maximum.reduceat(q, rs[:-1])
    local = np.arange(R) - np.repeat(rs[:-1], nrows)
    hit = q >= np.repeat(best, nrows) - 1e-12
    first = np.full(N, -1, dtype=np.int64)
    idx = np.flatnonzero(hit)[::-1]
    first[np.repeat(np.arange(N), nrows)[idx]] = local[idx]
    ctrl = product.owner == Owner.CONTROLLER
    sigma = np.where(win & (qual.controller >= 0), qual.controller, first)
    return np.where(ctrl, sigma, -1).astype(np.int64)


def _neutral_rows(product, lower: NDArray[np.float64], tol: float) -> NDArray[np.bool_]:
    q = _row_values(product, lower)
    cs = np.repeat(np.arange(product.num_states), np.diff(product.row_start))
    own = product.owner[cs]
    return (own == Owner.NATURE) | (np.abs(q - lower[cs]) <= tol)


class _WarmEvaluator:
    """Exact L of controller strategies inside the improvement loop, faster than calling
    :func:`verify.evaluation.evaluate_controller` afresh: the same construction (the attacker
    MDP, the good end components of the complementary Streett condition from
    :func:`verify.mdp.streett_targets`, Prob0/Prob1 from :mod:`verify.mdp`), then the attacker's
    maximal reachability by policy iteration warm-started from the previous iteration's attacker
    choices (made proper first: every undecided state must reach the value-1 states in the
    chain, else it takes its attractor choice). Strict improvements keep a proper strategy proper,
    so every linear system is regular. Only the values are used; the certificate at the end is
    computed by :mod:`verify.evaluation` itself."""

    def __init__(self, product) -> None:
        from scipy.sparse import csr_matrix

        self.P = product
        self.N, self.R = product.num_states, product.num_choices
        self.rs = np.asarray(product.row_start)
        self.nrows = np.diff(self.rs)
        self.cs = np.repeat(np.arange(self.N), self.nrows)
        self.ec = np.repeat(np.arange(self.R), np.diff(product.entry_start))
        pos = product.probability > 0
        self.M = csr_matrix((product.probability, (self.ec, product.successor)), shape=(self.R, self.N))
        # reversed positive edges row -> successor, as (successor, row) CSR
        e = np.flatnonzero(pos)
        order = np.argsort(product.successor[e], kind="stable")
        self.pred_row = self.ec[e][order]
        self.pred_ptr = np.concatenate([[0], np.cumsum(np.bincount(product.successor[e], minlength=self.N))])
        self.att = product.owner == Owner.ATTACKER
        self.tau = np.zeros(self.N, dtype=np.int64)

    def _pred_rows(self, states: NDArray[np.int64]) -> NDArray[np.int64]:
        lo, hi = self.pred_ptr[states], self.pred_ptr[states + 1]
        ln = hi - lo
        if ln.sum() == 0:
            return np.empty(0, dtype=np.int64)
        off = np.repeat(lo - np.concatenate([[0], np.cumsum(ln)[:-1]]), ln)
        return self.pred_row[off + np.arange(int(ln.sum()))]

    def _attractor_rows(self, goal: NDArray[np.bool_], rows_ok: NDArray[np.bool_]) -> NDArray[np.int64]:
        """Per state, an allowed row one step closer to ``goal`` (-1 where none)."""
        inset = goal.copy()
        out = np.full(self.N, -1, dtype=np.int64)
        frontier = np.flatnonzero(goal)
        while frontier.size:
            r = self._pred_rows(frontier)
            r = r[rows_ok[r]]
            st = self.cs[r]
            keep = ~inset[st]
            r, st = r[keep], st[keep]
            u, i = np.unique(st, return_index=True)
            out[u] = r[i]
            inset[u] = True
            frontier = u
        return out

    def lower(self, sigma: NDArray[np.int64], tol: float = 1e-12) -> NDArray[np.float64]:
        from scipy.sparse import identity
        from scipy.sparse.linalg import splu

        P = self.P
        allowed = allowed_choices(P, sigma, Owner.CONTROLLER)
        target = streett_targets(P, P.marks, P.num_pairs, allowed).states
        zero = prob0_max(P, target, allowed)
        one = prob1_max(P, target, allowed)
        maybe = ~zero & ~one
        x = one.astype(np.float64)
        if not maybe.any():
            return 1.0 - x
        local = np.arange(self.R) - self.rs[self.cs]
        # the rows a state may take: its allowed rows (one for the controller and nature)
        fixed = np.full(self.N, -1, dtype=np.int64)
        ar = np.flatnonzero(allowed)
        fixed[self.cs[ar[::-1]]] = local[ar[::-1]]
        tau = np.where(self.att, np.minimum(self.tau, self.nrows - 1), fixed)
        attr = self._attractor_rows(one, allowed)
        # properness: undecided states must reach `one` in the chain of tau
        chosen = self.rs[:-1] + tau
        ok_row = np.zeros(self.R, dtype=bool)
        ok_row[chosen] = True
        reach = self._attractor_rows(one, ok_row) >= 0
        bad = maybe & ~reach & self.att
        tau = np.where(bad & (attr >= 0), attr - self.rs[:-1], tau)
        idx = np.flatnonzero(maybe)
        pos_of = np.full(self.N, -1, dtype=np.int64)
        pos_of[idx] = np.arange(idx.size)
        Mm = self.M[:, idx]
        b_all = self.M @ one.astype(np.float64)
        for _ in range(10_000):
            rows = self.rs[idx] + tau[idx]
            A = identity(idx.size, format="csc") - Mm[rows].tocsc()
            xm = splu(A).solve(b_all[rows])
            x = one.astype(np.float64)
            x[idx] = xm
            q = self.M @ x
            q = np.where(allowed, q, -np.inf)
            best = np.maximum.reduceat(q, self.rs[:-1])
            cur = q[self.rs[:-1] + tau]
            sw = maybe & self.att & (best > cur + tol)
            if not sw.any():
                break
            hit = q >= np.repeat(best, self.nrows)
            first = np.full(self.N, -1, dtype=np.int64)
            h = np.flatnonzero(hit)[::-1]
            first[self.cs[h]] = local[h]
            tau = np.where(sw, first, tau)
        self.tau = np.where(self.att, tau, 0)
        return 1.0 - x


def _improve(product, player: int, strategy: NDArray[np.int64], priority: NDArray[np.int64], tol: float,
             max_iterations: int, method: str, say: Callable[[str], None], fast: bool = True):
    """Strategy improvement for one player (the controller maximises L of its strategy, the
    attacker minimises U of its strategy). Returns (status, strategy, last evaluation,
    iterations, escapes)."""
    is_ctrl = int(player) == Owner.CONTROLLER
    evaluate = evaluate_controller if is_ctrl else evaluate_attacker
    warm = _WarmEvaluator(product) if is_ctrl and fast else None
    mine = product.owner == int(player)
    iterations = escapes = 0
    status = "optimal"
    while True:
        iterations += 1
        if warm is not None:
            ev = None
            v = warm.lower(strategy)
        else:
            ev = evaluate(product, strategy, method=method)
            if ev.status != "optimal":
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
            if ev is None:
                ev = evaluate(product, strategy, method=method)
                if ev.status != "optimal":
                    return ev.status, strategy, ev, iterations, escapes
            return (status if switched == 0 else "not_converged"), strategy, ev, iterations, escapes
        strategy = new


@dataclass(frozen=True, eq=False)
class _Cert:
    status: str
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    certified: NDArray[np.bool_]
    max_gap: float
    controller: NDArray[np.int64]
    attacker: NDArray[np.int64]


def _certificate(product, sigma, low, tau, tol: float, method: str) -> _Cert:
    """What :func:`verify.evaluation.certify` computes, reusing the final evaluation ``low`` of
    sigma (done by :func:`verify.evaluation.evaluate_controller`): U of tau by
    :func:`verify.evaluation.evaluate_attacker` and where |U - L| <= tol."""
    tau = validate_strategy(product, tau, Owner.ATTACKER)
    up = evaluate_attacker(product, tau, method=method)
    gap = np.abs(up.values - low.values)
    ok = gap <= tol
    if low.status != "optimal" or up.status != "optimal":
        status = low.status if low.status != "optimal" else up.status
    else:
        status = "certified" if ok.all() else "gap"
    for arr in (gap, ok):
        arr.setflags(write=False)
    return _Cert(status, low.values, up.values, ok, float(gap.max()) if gap.size else 0.0,
                 np.asarray(sigma, dtype=np.int64), tau)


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
    cert = _certificate(product, sigma, ev, tau, tol, method)
    it_a = esc_a = 0
    if status == "optimal" and cert.status == "gap":
        say(f"certificate gap {cert.max_gap:.3g}: improving the attacker")
        st_a, tau, _, it_a, esc_a = _improve(product, Owner.ATTACKER, tau, priority, tol, max_iterations, method,
                                              lambda m: say("attacker " + m))
        cert = _certificate(product, sigma, ev, tau, tol, method)
        if st_a != "optimal":
            status = st_a
    if status == "optimal":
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
