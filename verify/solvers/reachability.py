"""Reachability and safety games (simple stochastic games), solved soundly.

``solve_reachability(model, target)``: the controller maximises, the attacker minimises the
probability of reaching ``target``; ``solve_safety(model, safe)``: the controller maximises the
probability of staying in ``safe`` forever. ``model`` is a :class:`secplan.models.game.Game`, a
:class:`secplan.verify.problem.product.Product`, or anything with their sparse arrays and ``owner``.

Method: the objective is encoded as a one-pair Rabin condition on a copy of the model in which
the decisive states are absorbing (reachability: every target state gets a single self-loop in
B, so Fin(∅) & Inf(B) is "reach the target"; safety: every unsafe state gets a single self-loop
in C and every other entry is in B, so the condition is "never reach an unsafe state"). The copy
is solved by :func:`secplan.verify.solvers.game.solve_game`: strategy iteration with
exact evaluation of the attacker MDP (precomputation plus LP or policy iteration with sparse
LU), the qualitative escape step on value-preserving rows, which handles the end components
that make naive Hoffman-Karp iteration stall in non-stopping games, and the final L = U
certificate. Value iteration from below, PRISM-games' default, has no sound stopping rule
(notes: solver-algorithms §6); this method ends with a certificate instead.

References
----------
Condon, "The complexity of stochastic games", Information and Computation 96, 1992; Hoffman and
Karp, Management Science 1966 (strategy iteration); Kelmendi, Krämer, Křetínský, Weininger,
"Value iteration for simple stochastic games: stopping criterion and learning algorithm",
CAV 2018 (why end components need care); Chatterjee and Henzinger, CONCUR 2006.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from secplan.models.game import Owner
from secplan.models.sparse import SparseMDP
from secplan.verify.evaluation import CERTIFICATE_TOL
from secplan.verify.solvers.game import solve_game
from secplan.verify.solvers.results import CertifiedSolution

__all__ = ["ReachabilitySolution", "ArrayGame", "solve_reachability", "solve_safety"]


@dataclass(frozen=True, eq=False)
class ArrayGame(SparseMDP):
    """A bare game: a :class:`secplan.models.sparse.SparseMDP` (layout and entry marks) with an owner
    per state and the number of Rabin pairs of its marks (what the solver reads)."""

    owner: NDArray[np.int8] = field(kw_only=True)
    num_pairs: int = field(default=1, kw_only=True)


@dataclass(frozen=True, eq=False)
class ReachabilitySolution(CertifiedSolution):
    """Values and optimal strategies of a reachability or safety game: the fields of
    :class:`secplan.verify.solvers.results.CertifiedSolution` (at the absorbing states of the encoding
    the strategies take choice 0) and

    Attributes
    ----------
    objective : "reach" or "safety"
    """

    objective: str


def _mask(model: Any, states: ArrayLike, what: str) -> NDArray[np.bool_]:
    N = int(np.asarray(model.owner).shape[0])
    m = np.asarray(states)
    if m.dtype == bool:
        if m.shape != (N,):
            raise ValueError(f"{what} mask has shape {m.shape}, expected ({N},)")
        return m.copy()
    idx = np.asarray(m, dtype=np.int64).ravel()
    if np.any((idx < 0) | (idx >= N)):
        raise ValueError(f"{what} state {int(idx[(idx < 0) | (idx >= N)][0])} is out of range 0..{N - 1}")
    out = np.zeros(N, dtype=bool)
    out[idx] = True
    return out


def _absorbing(model: Any, absorb: NDArray[np.bool_], loop_marks: int, other_marks: int) -> ArrayGame:
    """Copy of ``model`` where ``absorb`` states have one self-loop row with ``loop_marks`` and
    every other entry has ``other_marks``."""
    rs = np.asarray(model.row_start, dtype=np.int64)
    es = np.asarray(model.entry_start, dtype=np.int64)
    succ = np.asarray(model.successor, dtype=np.int64)
    prob = np.asarray(model.probability, dtype=np.float64)
    N = rs.shape[0] - 1
    nrows = np.where(absorb, 1, np.diff(rs))
    new_rs = np.concatenate([[0], np.cumsum(nrows)]).astype(np.int64)
    keep_rows = ~absorb[np.repeat(np.arange(N), np.diff(rs))]
    kept = np.flatnonzero(keep_rows)
    # entry counts per new row, in new row order: absorbing states one entry, others their rows'
    state_of_new_row = np.repeat(np.arange(N), nrows)
    counts = np.ones(int(new_rs[-1]), dtype=np.int64)
    is_abs_row = absorb[state_of_new_row]
    counts[~is_abs_row] = np.diff(es)[kept]
    new_es = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    E = int(new_es[-1])
    new_succ = np.empty(E, dtype=np.int64)
    new_prob = np.empty(E, dtype=np.float64)
    new_marks = np.full(E, other_marks, dtype=np.int64)
    abs_rows = np.flatnonzero(is_abs_row)
    new_succ[new_es[abs_rows]] = state_of_new_row[abs_rows]
    new_prob[new_es[abs_rows]] = 1.0
    new_marks[new_es[abs_rows]] = loop_marks
    norm_rows = np.flatnonzero(~is_abs_row)
    src_entries = np.concatenate([np.arange(es[r], es[r + 1]) for r in kept]) if kept.size else np.empty(0, dtype=np.int64)
    dst_entries = np.concatenate([np.arange(new_es[r], new_es[r + 1]) for r in norm_rows]) if norm_rows.size else np.empty(0, dtype=np.int64)
    new_succ[dst_entries] = succ[src_entries]
    new_prob[dst_entries] = prob[src_entries]
    return ArrayGame(new_rs, new_es, new_succ, new_prob, new_marks, owner=np.asarray(model.owner, dtype=np.int8))


def _solve(model: Any, absorb: NDArray[np.bool_], loop_marks: int, other_marks: int, objective: str,
           controller, tol: float, method: str) -> ReachabilitySolution:
    t0 = time.perf_counter()
    g = _absorbing(model, absorb, loop_marks, other_marks)
    owner = g.owner
    if controller is not None:
        c = np.asarray(controller, dtype=np.int64)
        k = np.diff(np.asarray(model.row_start))
        mine = owner == Owner.CONTROLLER
        if c.shape != owner.shape:
            raise ValueError(f"{objective} game: controller strategy has shape {c.shape}, expected {owner.shape}")
        bad = mine & ~absorb & ((c < 0) | (c >= k))
        if bad.any():
            n = int(np.flatnonzero(bad)[0])
            raise ValueError(f"{objective} game: controller strategy picks choice {int(c[n])} at state {n}, "
                             f"which has {int(k[n])} choices")
        controller = np.where(mine, np.where(absorb, 0, c), -1)
    sol = solve_game(g, controller=controller, tol=tol, method=method)
    return ReachabilitySolution(
        status=sol.status,
        values=sol.values,
        controller=sol.controller,
        attacker=sol.attacker,
        lower=sol.lower,
        upper=sol.upper,
        certified=sol.certified,
        max_gap=sol.max_gap,
        iterations=sol.iterations,
        objective=objective,
        seconds=time.perf_counter() - t0,
    )


def solve_reachability(model: Any, target: ArrayLike, *, controller: ArrayLike | None = None, tol: float = CERTIFICATE_TOL,
                       method: str = "iterative") -> ReachabilitySolution:
    """Value of "reach ``target``" (controller maximises, attacker minimises) at every state.

    Parameters
    ----------
    model : Game, Product or any object with the sparse arrays and ``owner``
    target : bool mask (N,) or state indices
    controller : optional warm start (local choices)
    tol : improvement and certificate tolerance
    method : evaluation method (see :func:`secplan.verify.solvers.game.solve_game`)

    Examples
    --------
    Controller state 0 gambles (1/2 target, 1/2 sink) or hands over to attacker state 3, which
    picks between a 3/4 and a 1/4 coin:

    >>> from secplan.models.game import GameBuilder, Owner
    >>> b = GameBuilder()
    >>> s = [b.add_state(o) for o in (Owner.CONTROLLER, Owner.NATURE, Owner.NATURE, Owner.ATTACKER,
    ...                                 Owner.NATURE, Owner.NATURE)]
    >>> b.add_choice(0, "gamble", {1: 0.5, 2: 0.5}); b.add_choice(0, "pass", {3: 1.0})
    >>> b.add_choice(1, "t", {1: 1.0}, letter=()); b.add_choice(2, "z", {2: 1.0}, letter=())
    >>> b.add_choice(3, "a", {4: 1.0}); b.add_choice(3, "b", {5: 1.0})
    >>> b.add_choice(4, "c", {1: 0.75, 2: 0.25}, letter=()); b.add_choice(5, "d", {1: 0.25, 2: 0.75}, letter=())
    >>> sol = solve_reachability(b.build(), [1])
    >>> sol.status, sol.values.round(12).tolist(), int(sol.controller[0]), int(sol.attacker[3])
    (<Status.CERTIFIED: 'certified'>, [0.5, 1.0, 0.0, 0.25, 0.75, 0.25], 0, 1)
    """
    t = _mask(model, target, "target")
    return _solve(model, t, 2, 0, "reach", controller, tol, method)


def solve_safety(model: Any, safe: ArrayLike, *, controller: ArrayLike | None = None, tol: float = CERTIFICATE_TOL,
                 method: str = "iterative") -> ReachabilitySolution:
    """Value of "always stay in ``safe``" (controller maximises) at every state.

    Examples
    --------
    An attacker state may stay forever or step into a nature state that falls out of the
    safe set with probability 1/3 per round:

    >>> from secplan.models.game import GameBuilder, Owner
    >>> b = GameBuilder()
    >>> a = b.add_state(Owner.ATTACKER); n = b.add_state(Owner.NATURE); bad = b.add_state(Owner.NATURE)
    >>> b.add_choice(a, "stay", {a: 1.0}, letter=()); b.add_choice(a, "risk", {n: 1.0})
    >>> b.add_choice(n, "coin", {a: 2 / 3, bad: 1 / 3}, letter=()); b.add_choice(bad, "x", {bad: 1.0}, letter=())
    >>> solve_safety(b.build(), [0, 1]).values.round(12).tolist()
    [0.0, 0.0, 0.0]
    """
    s = _mask(model, safe, "safe")
    return _solve(model, ~s, 1, 2, "safety", controller, tol, method)
