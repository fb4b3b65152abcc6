"""Rabin automata with several pairs to parity (Rabin-chain) automata: the index appearance record.

A state of the result is a pair (q, pi) of a DRA state and a permutation pi of the pair indices
(position 0 on the left). On an edge of q with marks m, let F = {i : C_i in m} and
B = {i : B_i in m}; the edge gets the min-parity priority

    d = min({2 pos(i) + 1 : i in F} ∪ {2 pos(i) + 2 : i in B} ∪ {2k + 1})

(positions in the old pi; even accepts) and pi' moves the pairs of F to the right end. Pairs
whose C set occurs finitely often end up, in a fixed order, on the left of every pair moved
infinitely often; s, the number of them, is the smallest position moved infinitely often, so
the least odd priority seen infinitely often is 2s + 1, and an even priority below it means some
such pair has B infinitely often: the Rabin condition. The priorities are flipped to max-even
(d' = 2k + 2 - d) and written as the marks of a Rabin *chain* with k pairs (B_j iff d' = 2j + 2,
C_j iff d' >= 2j + 3), so the result is again a :class:`secplan.verify.automata.dra.DRA` whose Rabin and
parity readings agree, and :func:`secplan.verify.solvers.qualitative.rabin_priorities` recovers d'.

:func:`solve_rabin_game` solves a product with several pairs this way. In the parity product
pure memoryless strategies are optimal for both players. The value of (s, q) does not depend on
the record (the automaton from (q, pi) accepts what the DRA accepts from q, for every pi), so
values map back exactly. Strategies map back as memoryless projections (the choice at the first
record reached with q); the controller's projection is evaluated exactly on the original product
and improved locally until it attains the value (Rabin objectives have pure memoryless optimal
strategies for the controller), while the attacker's objective is a Streett condition, for
which an optimal attacker may need memory: the certificate's upper bound is the parity
product's (an attacker with the record as memory), mapped back.

References
----------
Löding, "Optimal bounds for transformations of omega-automata", FSTTCS 1999 (index appearance
records); Křetínský, Meggendorfer, Waldmann, Weininger, "Index appearance record for transforming
Rabin automata into parity automata", TACAS 2017; Chatterjee, de Alfaro, Henzinger, "The
complexity of stochastic Rabin and Streett games", ICALP 2005.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from secplan.models.game import Owner
from secplan.verify.automata.dra import DRA, Edge
from secplan.verify.evaluation import CERTIFICATE_TOL, evaluate_controller
from secplan.verify.problem.product import Product, build_product
from secplan.verify.problem.strategies import validate_strategy
from secplan.verify.solvers.qualitative import QualitativeSolution
from secplan.verify.solvers.strategy_improvement import GameSolution, improve_once, solve_chain_game
from secplan.verify.status import Status

__all__ = ["ParityAutomaton", "iar_edge", "to_parity", "solve_rabin_game"]


def iar_edge(pi: tuple[int, ...], marks: int) -> tuple[tuple[int, ...], int]:
    """Successor record and max-even priority of one edge with Rabin ``marks``.

    Examples
    --------
    Two pairs, record (0, 1): an edge in C_0 and B_1 moves pair 0 to the right; its min-parity
    priority is min(2*0+1, 2*1+2) = 1, i.e. max-even 2*2+2-1 = 5 (odd: C_0 dominates).

    >>> iar_edge((0, 1), 0b1001)
    ((1, 0), 5)
    >>> iar_edge((0, 1), 0b0010)   # B_0 at position 0: min-parity 2, max-even 4
    ((0, 1), 4)
    """
    k = len(pi)
    pos = {p: j for j, p in enumerate(pi)}
    fin = [i for i in range(k) if marks >> (2 * i) & 1]
    inf = [i for i in range(k) if marks >> (2 * i + 1) & 1]
    d = min([2 * pos[i] + 1 for i in fin] + [2 * pos[i] + 2 for i in inf] + [2 * k + 1])
    moved = set(fin)
    new = tuple(p for p in pi if p not in moved) + tuple(p for p in pi if p in moved)
    return new, 2 * k + 2 - d


def chain_marks(priority: int, k: int) -> int:
    """Rabin-chain marks of a max-even priority in 1..2k+1."""
    m = 0
    for j in range(k):
        if priority == 2 * j + 2:
            m |= 1 << (2 * j + 1)
        if priority >= 2 * j + 3:
            m |= 1 << (2 * j)
    return m


@dataclass(frozen=True, eq=False)
class ParityAutomaton:
    """The IAR automaton: ``dra`` (a Rabin chain with the same number of pairs), and for each of
    its states the original DRA state ``base[p]`` and record ``record[p]``."""

    dra: DRA
    base: tuple[int, ...]
    record: tuple[tuple[int, ...], ...]


def to_parity(dra: DRA) -> ParityAutomaton:
    """The index appearance record of ``dra`` (reachable part from (initial, identity)).

    Examples
    --------
    >>> from secplan.verify.automata.dra import fin_bit, inf_bit
    >>> # one state, letter p in B_0 and C_1, letter !p in B_1 and C_0: GF p & FG !p ... | ...
    >>> a = DRA(("p",), 0, 2, ((Edge(((1, 0),), 0, inf_bit(0) | fin_bit(1)), Edge(((0, 1),), 0, inf_bit(1) | fin_bit(0))),))
    >>> P = to_parity(a)
    >>> P.dra.num_states, P.dra.num_pairs, sorted(set(P.record))
    (2, 2, [(0, 1), (1, 0)])
    """
    k = dra.num_pairs
    start = (dra.initial, tuple(range(k)))
    index = {start: 0}
    order = [start]
    edges: list[tuple[Edge, ...]] = []
    i = 0
    while i < len(order):
        q, pi = order[i]
        out = []
        for e in dra.edges[q]:
            npi, pr = iar_edge(pi, e.marks)
            key = (e.dst, npi)
            if key not in index:
                index[key] = len(order)
                order.append(key)
            out.append(Edge(e.guard, index[key], chain_marks(pr, k)))
        edges.append(tuple(out))
        i += 1
    name = f"IAR({dra.name})" if dra.name else "IAR"
    par = DRA(ap=dra.ap, initial=0, num_pairs=k, edges=tuple(edges), name=name)
    return ParityAutomaton(par, tuple(q for q, _ in order), tuple(pi for _, pi in order))


def solve_rabin_game(
    product: Product,
    controller: ArrayLike | None = None,
    *,
    tol: float = CERTIFICATE_TOL,
    max_iterations: int = 500,
    method: str = "iterative",
    progress: Callable[[str], None] | None = None,
) -> GameSolution:
    """Solve a product whose DRA has several Rabin pairs (see the module docstring).

    Returns a :class:`secplan.verify.solvers.strategy_improvement.GameSolution` over the *original*
    product: ``values`` exact, ``controller`` a memoryless strategy (``lower`` its exact L on
    the original product), ``upper`` the parity product's certified upper bound mapped back,
    ``attacker`` the memoryless projection of the parity product's optimal attacker, and
    ``parity`` = (the :class:`ParityAutomaton`, its product, its certified solution), whose
    strategies use the record as memory.

    ``status`` is CERTIFIED when the parity product is certified and the memoryless
    controller attains the value everywhere (L = U), MEMORY when the values are certified on
    the parity product but the memoryless projection falls short somewhere (local improvement
    from the projection can stall, as on parity objectives; the optimal controller then uses
    the record), or the parity product's own status.
    """
    t0 = time.perf_counter()
    say = progress or (lambda m: None)
    par = to_parity(product.dra)
    game = product.game
    starts = np.unique(product.index.game_state[product.initial]) if product.initial.size else np.arange(0)
    # start the parity product from every original product state's game state: the product
    # from all (s, q) pairs reachable in the original is covered because every (s, q) is
    # reached with some record from the same game starts
    P2 = build_product(game, par.dra, initial=starts)
    say(f"index appearance record: {par.dra.num_states} automaton states, {P2.num_states} product states")
    base = np.asarray(par.base, dtype=np.int64)
    # representative parity state of every original product state: the first reached record
    orig = product.index.table[P2.index.game_state, base[P2.index.aut_state]]
    if np.any(orig < 0):  # pragma: no cover - the parity product reaches only original pairs
        raise RuntimeError("parity product reached a pair outside the original product")
    rep = np.full(product.num_states, -1, dtype=np.int64)
    rep[orig[::-1]] = np.arange(P2.num_states)[::-1]
    missing = rep < 0
    if missing.any():
        # states of the original product that the parity product from the game's starts does
        # not reach (the original was built from other starts): build it from all game states
        P2 = build_product(game, par.dra, initial=np.arange(game.num_states))
        orig = product.index.table[P2.index.game_state, base[P2.index.aut_state]]
        rep = np.full(product.num_states, -1, dtype=np.int64)
        ok = orig >= 0
        idx = np.flatnonzero(ok)
        rep[orig[idx[::-1]]] = idx[::-1]
        if np.any(rep < 0):
            raise ValueError("solve_rabin_game: the original product has states the parity product cannot reach")
    c2 = None
    if controller is not None:
        c = validate_strategy(product, controller, Owner.CONTROLLER)
        c2 = np.where(P2.owner == Owner.CONTROLLER, c[np.maximum(orig, 0)], -1)
    sol2 = solve_chain_game(P2, c2, tol=tol, max_iterations=max_iterations, method=method, progress=progress)
    values = sol2.values[rep]
    upper = sol2.upper[rep]
    sigma = sol2.controller[rep]
    tau = sol2.attacker[rep]
    # the memoryless projection of the controller, improved locally on the original product
    its = 0
    while True:
        ev = evaluate_controller(product, sigma, method=method)
        its += 1
        L = ev.values
        if ev.status is not Status.OPTIMAL or np.all(L >= values - tol) or its > max_iterations:
            break
        new, switched = improve_once(product, sigma, L, tol)
        say(f"projected controller: max shortfall {float(np.max(values - L)):.3g}, {switched} switches")
        if switched == 0:
            break
        sigma = new
    q2 = sol2.qualitative
    qual = QualitativeSolution(q2.status, q2.controller_region[rep].copy(), q2.attacker_region[rep].copy(),
                               q2.controller[rep].copy(), q2.attacker[rep].copy(), seconds=q2.seconds)
    gap = np.abs(upper - L)
    ok = gap <= tol
    status = sol2.status if ev.status is Status.OPTIMAL else ev.status
    if status is Status.CERTIFIED and not ok.all():
        # the values are exact and certified on the parity product (strategies with the record
        # as memory); the memoryless projection of the controller is not optimal everywhere
        status = Status.MEMORY
    for a in (values, upper, sigma, tau, gap, ok):
        a.setflags(write=False)
    return GameSolution(
        status=status,
        values=values,
        controller=sigma,
        attacker=tau,
        lower=L,
        upper=upper,
        certified=ok,
        max_gap=float(gap.max()) if gap.size else 0.0,
        iterations=sol2.iterations + its,
        escapes=sol2.escapes,
        qualitative=qual,
        seconds=time.perf_counter() - t0,
        parity=(par, P2, sol2),
        levels=sol2.levels,
        certificate_method=f"on the parity product: {sol2.certificate_method}",
    )
