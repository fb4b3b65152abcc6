"""The discounted surrogate of the paper's Prop. 1, solved model-based on the product game.

Per product entry e with acceptance marks m (pair 0: bit 0 = C, bit 1 = B) the surrogate has a
reward r(e) and a discount d(e):

* silent entries (game letter ``SILENT``) are not time steps: r = 0, d = 1;
* a lettered entry in C: r = 0, d = gamma_C;
* else a lettered entry in B: r = 1 - gamma_B, d = gamma_B;
* else: r = 0, d = gamma.

An entry in both C and B counts as C (removing it from B does not change the pair's language).
The Bellman equation is Q(row) = sum_e p(e) (r(e) + d(e) V(succ(e))) with V(n) the maximum of
Q over the rows of a controller state, the minimum at an attacker state and the single row's Q
at a nature state. Games have no silent cycles, so every cycle is discounted and the equation
has a unique solution for discounts below 1: what minimax-Q converges to.

Solved by strategy iteration (Hoffman-Karp: the controller improves, the attacker's best
response is computed by an inner policy iteration; each evaluation is one sparse LU solve) or
by value iteration.

References
----------
Bozkurt, Wang, Pajic, "Secure Planning Against Stealthy Attacks via Model-Free Reinforcement
Learning", ICRA 2021, Prop. 1 (R_gamma, Gamma_gamma). Bozkurt, Wang, Zavlanos, Pajic, "Control
Synthesis from Linear Temporal Logic Specifications using Model-Free Reinforcement Learning",
ICRA 2020 (the two-discount construction). Hoffman and Karp, "On nonterminating stochastic
games", Management Science 12(5), 1966 (strategy iteration). Puterman, *Markov Decision
Processes*, 1994, Section 6.4 (policy iteration).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import identity
from scipy.sparse.linalg import splu

from secplan.models.casestudies import PAPER_DISCOUNTS  # re-exported (verify.solvers.PAPER_DISCOUNTS)
from secplan.models.game import SILENT, Owner
from secplan.models.sparse import best_per_state, row_matrix
from secplan.verify.problem.product import Product
from secplan.verify.status import Result, Status

__all__ = ["SurrogateSolution", "surrogate_rewards", "solve_surrogate", "PAPER_DISCOUNTS"]


@dataclass(frozen=True, eq=False)
class SurrogateSolution(Result):
    """Solution of the discounted surrogate.

    Attributes
    ----------
    status : Status: OPTIMAL or NOT_CONVERGED (an iteration limit cut the solve off: the
        controller's or, inside it, the attacker's improvements, or the value-iteration sweeps)
    values : float64 (N,) surrogate value of every product state
    q : float64 (R,) surrogate Q-value of every product row
    controller, attacker : int64 (N,) greedy local choices (-1 at states of other owners)
    gamma, gamma_b, gamma_c : the discounts
    method : "policy" or "value"
    iterations : outer iterations (strategy improvements or value-iteration sweeps)
    evaluations : linear solves (policy iteration) or sweeps (value iteration)
    residual : max |V - Bellman(V)| at the end
    seconds : wall time
    """

    values: NDArray[np.float64]
    q: NDArray[np.float64]
    controller: NDArray[np.int64]
    attacker: NDArray[np.int64]
    gamma: float
    gamma_b: float
    gamma_c: float
    method: str
    iterations: int
    evaluations: int
    residual: float


def _check_discount(name: str, g: float) -> float:
    g = float(g)
    if not (0.0 <= g < 1.0) or not np.isfinite(g):
        raise ValueError(f"surrogate: {name} = {g!r} must lie in [0, 1)")
    return g


def surrogate_rewards(
    product: Product, gamma: float, gamma_b: float, gamma_c: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Reward and discount of every product entry (E,), per the module docstring.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> P = SimpleNamespace(marks=np.array([0, 1, 2, 3, 2]), letter=np.array([0, 0, 0, 0, -1]), num_pairs=1)
    >>> r, d = surrogate_rewards(P, 0.999, 0.99, 0.9)
    >>> r.round(3).tolist(), d.tolist()
    ([0.0, 0.0, 0.01, 0.0, 0.0], [0.999, 0.9, 0.99, 0.9, 1.0])
    """
    gamma, gamma_b, gamma_c = (_check_discount(n, g) for n, g in (("gamma", gamma), ("gamma_B", gamma_b), ("gamma_C", gamma_c)))
    if product.num_pairs != 1:
        raise ValueError(f"surrogate: the automaton has {product.num_pairs} Rabin pairs; Prop. 1 needs exactly one")
    marks = np.asarray(product.marks)
    silent = np.asarray(product.letter) == SILENT
    in_c = (marks & 1) != 0
    in_b = ((marks & 2) != 0) & ~in_c  # an entry in C and B counts as C
    # Prop. 1: R_gamma = 1 - gamma_B on B, Gamma_gamma = gamma_B on B, gamma_C on C, gamma otherwise
    r = np.where(in_b, 1.0 - gamma_b, 0.0)
    d = np.where(in_c, gamma_c, np.where(in_b, gamma_b, gamma))
    r = np.where(silent, 0.0, r)
    d = np.where(silent, 1.0, d)
    return r.astype(np.float64), d.astype(np.float64)


class _Model:
    """Row rewards and the discounted row-to-state matrix of a product."""

    def __init__(self, product: Product, gamma: float, gamma_b: float, gamma_c: float) -> None:
        r, d = surrogate_rewards(product, gamma, gamma_b, gamma_c)
        p = np.asarray(product.probability, dtype=np.float64)
        self.N = int(product.num_states)
        self.R = int(product.num_choices)
        self.row_start = np.asarray(product.row_start, dtype=np.int64)
        ec = product.entry_choice
        self.r_row = np.bincount(ec, weights=p * r, minlength=self.R)
        self.M = row_matrix(product, weights=d)
        self.owner = np.asarray(product.owner)
        self.nrows = np.diff(self.row_start)
        self.ctrl = self.owner == Owner.CONTROLLER
        self.att = self.owner == Owner.ATTACKER

    def q(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.r_row + self.M @ v

    def evaluate(self, rows: NDArray[np.int64]) -> NDArray[np.float64]:
        """Solve V = r[rows] + M[rows] V for one row per state."""
        A = identity(self.N, format="csc") - self.M[rows].tocsc()
        return splu(A).solve(self.r_row[rows])

    def best(self, q: NDArray[np.float64], maximise: bool) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """Per state: the best Q over its rows and the first local index reaching it."""
        return best_per_state(q, self.row_start, maximise)

    def bellman(self, v: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        q = self.q(v)
        vmax, _ = self.best(q, True)
        vmin, _ = self.best(q, False)
        return np.where(self.att, vmin, vmax), q  # nature: the single row (max = min)


def _greedy(m: _Model, q: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    _, cmax = m.best(q, True)
    _, amin = m.best(q, False)
    return np.where(m.ctrl, cmax, -1).astype(np.int64), np.where(m.att, amin, -1).astype(np.int64)


def _check_strategy(m: _Model, strat: NDArray[np.int64] | None, mask: NDArray[np.bool_], who: str) -> NDArray[np.int64]:
    if strat is None:
        return np.where(mask, 0, -1).astype(np.int64)
    s = np.asarray(strat, dtype=np.int64)
    if s.shape != (m.N,):
        raise ValueError(f"surrogate: {who} strategy has shape {s.shape}, expected ({m.N},)")
    bad = mask & ((s < 0) | (s >= m.nrows))
    if np.any(bad):
        n = int(np.flatnonzero(bad)[0])
        raise ValueError(f"surrogate: {who} strategy picks choice {int(s[n])} at product state {n}, which has {int(m.nrows[n])}")
    return np.where(mask, s, -1)


def solve_surrogate(
    product: Product,
    gamma: float = PAPER_DISCOUNTS[0],
    gamma_b: float = PAPER_DISCOUNTS[1],
    gamma_c: float = PAPER_DISCOUNTS[2],
    *,
    method: str = "policy",
    controller: NDArray[np.int64] | None = None,
    attacker: NDArray[np.int64] | None = None,
    tol: float = 1e-12,
    max_iterations: int = 10_000,
) -> SurrogateSolution:
    """Solve the discounted surrogate game of Prop. 1 on a product.

    Parameters
    ----------
    product : secplan.verify.problem.product.Product (one Rabin pair)
    gamma, gamma_b, gamma_c : discounts in [0, 1)
    method : "policy" (strategy iteration with sparse LU evaluations) or "value"
    controller, attacker : optional warm-start strategies (local choice indices)
    tol : policy iteration switches a choice only if it improves Q by more than ``tol``; value
        iteration stops when the sup-norm change is below ``tol * (1 - max discount)``
    max_iterations : cap on improvements (the controller's, and the linear solves of the attacker's
        best responses) / sweeps; exceeding it gives status NOT_CONVERGED

    Returns
    -------
    SurrogateSolution

    Raises
    ------
    ValueError
        A discount outside [0, 1), a product with more than one pair, a bad warm start.

    Examples
    --------
    A nature state looping on a B-letter: V = (1 - gamma_B) / (1 - gamma_B) = 1.

    >>> from secplan.models.game import GameBuilder, Owner
    >>> from secplan.verify.automata.dra import DRA, Edge, inf_bit
    >>> from secplan.verify.problem.product import build_product
    >>> b = GameBuilder(ap=["p"]); s = b.add_state(Owner.NATURE)
    >>> b.add_choice(s, "go", {s: 1.0}, letter={"p"})
    >>> a = DRA(("p",), 0, 1, ((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
    >>> sol = solve_surrogate(build_product(b.build(), a))
    >>> sol.status, round(float(sol.values[0]), 12)
    (<Status.OPTIMAL: 'optimal'>, 1.0)
    """
    t0 = time.perf_counter()
    if method not in ("policy", "value"):
        raise ValueError(f"surrogate: method {method!r} is not 'policy' or 'value'")
    m = _Model(product, gamma, gamma_b, gamma_c)
    sigma = _check_strategy(m, controller, m.ctrl, "controller")
    tau = _check_strategy(m, attacker, m.att, "attacker")
    if method == "value":
        return _value_iteration(m, gamma, gamma_b, gamma_c, tol, max_iterations, t0)

    base = m.row_start[:-1]
    iterations = evaluations = 0
    status = Status.OPTIMAL
    while True:
        # inner: the attacker's best response to sigma (policy iteration, minimising)
        while True:
            rows = base + np.where(m.ctrl, sigma, 0) + np.where(m.att, tau, 0)
            v = m.evaluate(rows)
            evaluations += 1
            q = m.q(v)
            qcur = q[rows]
            vmin, amin = m.best(q, False)
            switch = m.att & (vmin < qcur - tol)
            if not np.any(switch) or evaluations > max_iterations:
                break
            tau = np.where(switch, amin, tau)
        if np.any(switch):  # the attacker's best response was cut off: v is not its value
            status = Status.NOT_CONVERGED
            break
        # outer: the controller improves where some row beats its current one by more than tol
        vmax, cmax = m.best(q, True)
        switch = m.ctrl & (vmax > qcur + tol)
        iterations += 1
        if not np.any(switch):
            break
        if iterations > max_iterations or evaluations > max_iterations:
            status = Status.NOT_CONVERGED
            break
        sigma = np.where(switch, cmax, sigma)
    vb, q = m.bellman(v)
    residual = float(np.max(np.abs(vb - v))) if m.N else 0.0
    c, a = _greedy(m, q)
    return SurrogateSolution(status, v, q, c, a, float(gamma), float(gamma_b), float(gamma_c), "policy",
                             iterations, evaluations, residual, seconds=time.perf_counter() - t0)


def _value_iteration(m: _Model, gamma, gamma_b, gamma_c, tol, max_iterations, t0) -> SurrogateSolution:
    # sup-norm contraction per round; silent steps are undiscounted but bounded in length, so the
    # stopping rule uses the per-sweep change scaled by (1 - max discount)
    gmax = max(gamma, gamma_b, gamma_c)
    v = np.zeros(m.N)
    status = Status.NOT_CONVERGED
    sweeps = 0
    for sweeps in range(1, max_iterations + 1):
        vn, _ = m.bellman(v)
        delta = float(np.max(np.abs(vn - v))) if m.N else 0.0
        v = vn
        if delta <= tol * (1.0 - gmax):
            status = Status.OPTIMAL
            break
    vb, q = m.bellman(v)
    residual = float(np.max(np.abs(vb - v))) if m.N else 0.0
    c, a = _greedy(m, q)
    return SurrogateSolution(status, v, q, c, a, float(gamma), float(gamma_b), float(gamma_c), "value",
                             sweeps, sweeps, residual, seconds=time.perf_counter() - t0)
