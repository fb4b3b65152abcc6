"""Loop-safe extraction: a value-ordered attractor to the accepting edges (no tuning).

At discounts close to 1 the learned values of a transient mode are near-ties, and the greedy
controller can close a loop that never reaches an accepting (B) edge: certified 0 although every
value is right to within noise. The exact analogue is classical: in a reachability game a
value-preserving strategy need not be optimal, the optimal one also makes *progress* toward the
target inside its value class (Condon 1992; Chatterjee, de Alfaro, Henzinger 2006). Here the
target is the set of product entries whose automaton edge is in B_i and not C_i, and the
controller is built backward from it, like Dijkstra's algorithm with the learned values as the
priority:

1. An entry *hits* if it is a target or leads to a state already *done*. A nature state is done
   when some entry of its choice hits (positive probability of progress); an attacker state
   when every one of its *relevant* choices hits (whatever it plays; a choice is irrelevant if
   no target can be reached from it at all -- the values already count that as a loss); a
   controller state when it is assigned.
2. Every controller choice that hits waits in a priority queue keyed by its learned value; the
   best one is popped, and its state, if not yet done, takes that choice and is done.
3. Controller states never done (the attacker can stop all progress there) fall back to a second
   pass in which an attacker state is done as soon as one relevant choice hits, and finally to
   the greedy choice.

So each controller state takes the best-valued choice among those that make progress at the time
it is reached: with exact values that is an optimal choice (Condon's progress condition), with
learned ones a choice within the noise of the best, and no tolerance has to be tuned. Under the
resulting controller every play from a done state reaches a B edge or a hopeless state with
probability bounded away from 0 within a bounded number of steps against every attacker, so no
loop without B can absorb it: loop-safe by construction. The extraction reads the learned table
and the game *graph* the samples revealed (``seen``, one flag per game entry; the automaton is the
known specification), never a probability, so it stays model-free.

References
----------
Condon, "The complexity of stochastic games", Information and Computation 96, 1992 (optimal
strategies from values need a progress condition); Chatterjee, de Alfaro, Henzinger, "The
complexity of quantitative concurrent parity games", SODA 2006; de Alfaro, Henzinger, Kupferman,
"Concurrent reachability games", TCS 2007 (attractor ranks); Dijkstra, "A note on two problems in
connexion with graphs", Numer. Math. 1959; Xuan, Bozkurt, Pajic, Wang, L4DC 2024 (at discount 1
the surrogate's fixed points are not unique).
"""

from __future__ import annotations

import heapq

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from secplan.models.game import Owner
from secplan.verify.automata.dra import fin_bit, inf_bit
from secplan.verify.problem.product import Product

from secplan.learning.extraction.greedy import greedy_strategies

__all__ = ["progress_controller"]


def progress_controller(
    product: Product,
    values: NDArray[np.float64],
    seen: ArrayLike | None = None,
    pair: int = 0,
) -> NDArray[np.int64]:
    """The loop-safe controller of a learned table (see the module docstring).

    Parameters
    ----------
    product : the product built from every game state
    values : float64 (P, Q, R_game), the learned table
    seen : bool or uint8 (E_game,), the game entries the samples revealed (default: all)
    pair : the Rabin pair whose B edges are the target

    Returns
    -------
    controller : int64 (N,), local choice index at controller states, -1 elsewhere

    Examples
    --------
    Two controller states that can swap forever (the first choice of each) or try for the goal
    g (0.9) or a dead end; the values are exact ties, so greedy swaps forever, the progress
    extraction goes for g from both:

    >>> from secplan.models.game import GameBuilder
    >>> from secplan.verify.automata.dra import DRA
    >>> b = GameBuilder(ap=["g"]); c0, c1, g, d = (b.add_state(Owner.CONTROLLER) for _ in range(4))
    >>> b.add_choice(c0, "swap", {c1: 1.0}, letter=()); b.add_choice(c0, "try", {g: 0.9, d: 0.1}, letter=())
    >>> b.add_choice(c1, "swap", {c0: 1.0}, letter=()); b.add_choice(c1, "try", {g: 0.9, d: 0.1}, letter=())
    >>> b.add_choice(g, "stay", {g: 1.0}, letter={"g"}); b.add_choice(d, "stay", {d: 1.0}, letter=())
    >>> from secplan.verify.problem.product import build_product
    >>> dra = DRA.from_function(("g",), 1, 0, 1, lambda q, l: (0, inf_bit(0) if "g" in l else 0))
    >>> P = build_product(b.build(), dra, initial=np.arange(4))
    >>> table = np.array([[[0.9, 0.9, 0.9, 0.9, 1.0, 0.0]]])
    >>> greedy_strategies(P, table)[0].tolist(), progress_controller(P, table).tolist()
    ([0, 0, 0, 0], [1, 0, 0, 0])
    """
    owner = np.asarray(product.owner)
    N = product.num_states
    rs = np.asarray(product.row_start, dtype=np.int64)
    cs = np.asarray(product.choice_state, dtype=np.int64)
    ec = np.asarray(product.entry_choice, dtype=np.int64)
    succ = np.asarray(product.successor, dtype=np.int64)
    aut = product.index.aut_state
    table = np.asarray(values)[pair]
    if table.shape != (product.dra.num_states, product.game.num_choices):
        raise ValueError(f"value table of shape {np.asarray(values).shape} does not fit this product")
    qv = table[aut[cs], product.base_row]
    valid = np.ones(product.num_entries, dtype=bool)
    if seen is not None:
        seen = np.asarray(seen)
        if seen.shape != (product.game.num_entries,):
            raise ValueError(f"seen has shape {seen.shape}, expected ({product.game.num_entries},)")
        valid = seen[product.base_entry] != 0
    marks = np.asarray(product.marks)
    target = valid & ((marks & inf_bit(pair)) != 0) & ((marks & fin_bit(pair)) == 0) if product.dra.num_pairs else np.zeros_like(valid)

    # -- live: states from which some target entry can be reached at all (backward search) ------
    pred_order = np.argsort(succ, kind="stable").astype(np.int64)
    pred_start = np.searchsorted(succ[pred_order], np.arange(N + 1)).astype(np.int64)
    live = _live(cs, ec, valid, target, pred_order, pred_start, N)
    # a row is relevant if one of its valid entries is a target or leads to a live state
    ent_ok = valid & (target | live[succ])
    relevant = np.zeros(product.num_choices, dtype=bool)
    np.logical_or.at(relevant, ec[ent_ok], True)

    controller = np.full(N, -1, dtype=np.int64)
    owner8 = owner.astype(np.int64)
    target_rows = np.unique(ec[target]).astype(np.int64)
    for strict in (True, False):
        controller = _attract(owner8, rs, cs, ec, qv.astype(np.float64), valid, target_rows, relevant, pred_order,
                              pred_start, controller, strict)
    # -- fallback: greedy wherever no progress can be forced --------------------------------------
    greedy = greedy_strategies(product, values, pair)[0]
    ctl = owner == Owner.CONTROLLER
    return np.where(ctl & (controller < 0), greedy, controller).astype(np.int64)


@njit(cache=True)
def _live(cs, ec, valid, target, pred_order, pred_start, N):  # pragma: no cover - compiled
    # states with a path of valid entries to a target entry
    live = np.zeros(N, dtype=np.bool_)
    stack = np.empty(N, dtype=np.int64)
    top = 0
    for e in range(target.shape[0]):
        if target[e]:
            n = cs[ec[e]]
            if not live[n]:
                live[n] = True
                stack[top] = n
                top += 1
    while top > 0:
        top -= 1
        m = stack[top]
        for i in range(pred_start[m], pred_start[m + 1]):
            e = pred_order[i]
            if valid[e]:
                n = cs[ec[e]]
                if not live[n]:
                    live[n] = True
                    stack[top] = n
                    top += 1
    return live


@njit(cache=True)
def _attract(owner, rs, cs, ec, qv, valid, target_rows, relevant, pred_order, pred_start, controller, strict):
    # pragma: no cover - compiled
    # one value-ordered attractor pass; controller (kept where already set) is extended
    N = owner.shape[0]
    R = rs[N]
    done = np.zeros(N, dtype=np.bool_)
    hit = np.zeros(R, dtype=np.bool_)
    remaining = np.zeros(N, dtype=np.int64)  # attacker: relevant rows not yet hitting
    for r in range(R):
        if relevant[r]:
            remaining[cs[r]] += 1
    heap = [(0.0, np.int64(0))]  # (-value, row): a max-heap on the learned value
    heap.pop()
    queue = np.empty(N, dtype=np.int64)  # states that just became done
    top = 0
    out = controller.copy()
    for n in range(N):
        if out[n] >= 0:
            done[n] = True
            queue[top] = n
            top += 1
    pending = np.empty(pred_order.shape[0] + target_rows.shape[0], dtype=np.int64)  # rows that now hit
    np_ = 0
    for k in range(target_rows.shape[0]):
        pending[np_] = target_rows[k]
        np_ += 1
    while True:
        while np_ > 0 or top > 0:
            while np_ > 0:
                np_ -= 1
                r = pending[np_]
                if hit[r]:
                    continue
                hit[r] = True
                n = cs[r]
                if done[n]:
                    continue
                o = owner[n]
                if o == 0:  # controller: waits for its turn by value
                    heapq.heappush(heap, (-qv[r], r))
                elif o == 2:  # nature: some entry makes progress
                    done[n] = True
                    queue[top] = n
                    top += 1
                elif relevant[r]:  # attacker: every relevant choice (strict) or one
                    remaining[n] -= 1
                    if remaining[n] == 0 or not strict:
                        done[n] = True
                        queue[top] = n
                        top += 1
            if top > 0:
                top -= 1
                m = queue[top]
                for i in range(pred_start[m], pred_start[m + 1]):
                    e = pred_order[i]
                    if valid[e]:
                        r = ec[e]
                        if not hit[r]:
                            pending[np_] = r
                            np_ += 1
        if len(heap) == 0:
            break
        item = heapq.heappop(heap)
        r = item[1]  # type: ignore[assignment]  # an int64 row, as everywhere in this kernel
        n = cs[r]
        if not done[n]:
            done[n] = True
            out[n] = r - rs[n]
            queue[top] = n
            top += 1
    return out
