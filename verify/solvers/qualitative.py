"""Almost-sure winning regions and strategies of stochastic parity games on product games.

Priorities live on product *entries* (transitions): the controller wins a play iff the maximum
priority seen infinitely often is even ("max-even"); the attacker wins otherwise. For one Rabin
pair (Fin C & Inf B) :func:`rabin_priorities` maps an entry in C to 3, else in B to 2, else to 1
(so C seen infinitely often loses whatever B does, which is the pair's semantics; an entry in
both C and B counts as C). A Rabin *chain* (pairs nested as produced by
:func:`verify.solvers.parity.to_parity`) maps to 2k + 1 priorities the same way.

The game is turned into an arena whose nodes are the product states, one random node per row
with several positive entries, and one node per entry whose priority exceeds the minimum
(every other node gets the minimum entry priority, so a node without an entry priority never
changes the maximum seen infinitely often). Attractors are vectorised breadth-first sweeps over
the reversed edge arrays.

Algorithm (a McNaughton/Zielonka recursion for 2.5-player games in the spirit of Hahn, Schewe,
Turrini and Zhang, CAV 2016). ``AS(G, x)`` is the almost-sure region of player x in a
sub-arena G (closed for nature); p is the top priority of G and a = p mod 2 its owner.

* x = a ("easy" case): A = positive attractor of a to the top-priority nodes; solve
  G' = G \\ A recursively; if the opponent wins positively nowhere in G', x wins all of G;
  else remove the opponent's positive attractor of that region and start again.
* x != a ("hard" case): the opponent's positive region is the least fixpoint
  P = PosAttr_a(P ∪ AS(G \\ P, a)); x wins the rest almost surely. (If a wins almost surely
  nowhere in a sub-arena, a's value is 0 everywhere there, by the 0-1 law for prefix-independent
  objectives and the existence of optimal strategies.)

Strategies are built separately, on a region H that the player wins almost surely from every
node (:meth:`Arena.winning_strategy`): a first piece K with its strategy (all of H if its top
priority is the player's: attract to the top nodes, recurse below; else the player's region of
H minus the opponent's positive attractor of the top nodes), the positive attractor T of K, and
recursion on H \\ T, which the player cannot leave. Visiting T \\ K infinitely often reaches
K almost surely; staying in H \\ T is won by the recursive strategy.

Positive attractors of one player treat nature as that player (some successor suffices); their
complements are sub-arenas closed for nature.

The regions are checked against brute force over all pure memoryless strategies in the tests
(tests/verify/test_qualitative.py).

References
----------
Hahn, Schewe, Turrini, Zhang, "A simple algorithm for solving qualitative probabilistic parity
games", CAV 2016; Zielonka, "Infinite games on finitely coloured graphs with applications to
automata on infinite trees", TCS 200, 1998; de Alfaro, Henzinger, Kupferman, "Concurrent
reachability games", FOCS 1998; Chatterjee, Jurdzinski, Henzinger,
"Quantitative stochastic parity games", SODA 2004 (pure memoryless optimal strategies;
almost-sure = value 1).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from secplan.models.game import Owner
from secplan.models.sparse import gather_ranges
from secplan.verify.status import Result, Status

__all__ = [
    "QualitativeSolution",
    "rabin_priorities",
    "solve_qualitative",
    "Arena",
]

_RANDOM = 2


def rabin_priorities(marks: NDArray[np.int64], num_pairs: int) -> NDArray[np.int64]:
    """Max-even priorities of entries from Rabin-chain marks (bit 2i: C_i, bit 2i+1: B_i).

    Pair i is read as "max priority 2i + 2": an entry in C_i gets at least 2i + 3, an entry in
    B_i at least 2i + 2, everything else 1. For one pair: C -> 3, B \\ C -> 2, else 1. For
    several pairs this is exact only for a Rabin *chain* (C_0 ⊇ B_1 ∪ C_1 ⊇ ... as produced by
    :func:`verify.solvers.parity.to_parity`); use that conversion for general Rabin automata.

    Examples
    --------
    >>> rabin_priorities(np.array([0, 1, 2, 3]), 1).tolist()
    [1, 3, 2, 3]
    """
    marks = np.asarray(marks, dtype=np.int64)
    pri = np.ones(marks.shape, dtype=np.int64)
    for i in range(int(num_pairs)):
        pri = np.where((marks >> (2 * i + 1)) & 1, np.maximum(pri, 2 * i + 2), pri)
        pri = np.where((marks >> (2 * i)) & 1, np.maximum(pri, 2 * i + 3), pri)
    return pri


@dataclass(frozen=True, eq=False)
class QualitativeSolution(Result):
    """Almost-sure regions of both players, with strategies.

    Attributes
    ----------
    status : Status.SOLVED
    controller_region, attacker_region : bool (N,)
        Product states from which the controller (attacker) wins with probability 1.
    controller, attacker : int (N,)
        Local choices winning almost surely from the player's region at its own states in the
        region; -1 elsewhere (outside the region, and at states of other owners). int64, or a
        smaller signed type in the solution of :func:`verify.solvers.game.solve_game`.
    seconds : float
    """

    controller_region: NDArray[np.bool_]
    attacker_region: NDArray[np.bool_]
    controller: NDArray[np.int64]
    attacker: NDArray[np.int64]


@njit(cache=True)
def _positive_attractor(player, target, alive, owner, esrc, edst, pred_ptr, pred_edge):
    """:meth:`Arena.positive_attractor` layer by layer (compiled with numba): a node of the
    player or nature joins with the first edge (in frontier order, then predecessor order)
    into the previous layer, an opponent node when its last live edge leads into the set."""
    V = owner.shape[0]
    inset = target & alive
    strat = np.full(V, -1, dtype=np.int64)
    cnt = np.zeros(V, dtype=np.int64)
    for e in range(esrc.shape[0]):
        if alive[edst[e]]:
            cnt[esrc[e]] += 1
    touched = np.zeros(V, dtype=np.bool_)
    frontier = np.flatnonzero(inset)
    new = np.empty(V, dtype=np.int64)
    while frontier.shape[0] > 0:
        nn = 0
        for f in frontier:
            for k in range(pred_ptr[f], pred_ptr[f + 1]):
                e = pred_edge[k]
                u = esrc[e]
                if not alive[u] or inset[u]:
                    continue
                if owner[u] == player or owner[u] == _RANDOM:
                    if not touched[u]:
                        touched[u] = True
                        strat[u] = e
                        new[nn] = u
                        nn += 1
                else:
                    cnt[u] -= 1
                    if cnt[u] <= 0 and not touched[u]:
                        touched[u] = True
                        new[nn] = u
                        nn += 1
        layer = new[:nn]
        frontier = layer[np.argsort(layer, kind="mergesort")]  # numba's quicksort degrades on runs
        for u in frontier:
            inset[u] = True
    return inset, strat


class Arena:
    """The node/edge arena of a product game with entry priorities (see the module docstring).

    Nodes ``0..N-1`` are the product states; then row nodes, then entry nodes. ``edge_row[e]``
    is the product row an edge leaving a state node belongs to (-1 for other edges).
    """

    def __init__(self, product, priority: NDArray[np.int64], allowed: NDArray[np.bool_] | None = None) -> None:
        N = int(product.num_states)
        row_start = np.asarray(product.row_start, dtype=np.int64)
        entry_start = np.asarray(product.entry_start, dtype=np.int64)
        R = int(row_start[-1])
        E = int(entry_start[-1])
        # node and edge indices in int32 where they fit (half the memory of the arena and of its construction)
        idx = np.int32 if N + R + 2 * E < 2**31 - 1 else np.int64
        succ = np.asarray(product.successor).astype(idx, copy=False)
        prob = np.asarray(product.probability, dtype=np.float64)
        priority = np.asarray(priority)
        if priority.shape != succ.shape:
            raise ValueError(f"qualitative: {priority.shape[0]} priorities for {succ.shape[0]} product entries")
        if np.any(priority < 0):
            raise ValueError("qualitative: priorities must be non-negative")
        row_state = np.repeat(np.arange(N, dtype=idx), np.diff(row_start))
        if allowed is None:
            allowed = np.ones(R, dtype=bool)
        allowed = np.asarray(allowed, dtype=bool)
        if allowed.shape != (R,):
            raise ValueError(f"qualitative: allowed has shape {allowed.shape}, expected ({R},)")
        has = np.bincount(row_state[allowed], minlength=N) > 0
        if not np.all(has):
            n = int(np.flatnonzero(~has)[0])
            raise ValueError(f"qualitative: product state {n} has no allowed choice")
        entry_row = np.repeat(np.arange(R, dtype=idx), np.diff(entry_start))
        live = (prob > 0) & allowed[entry_row]
        pmin = int(priority[live].min()) if np.any(live) else 0
        ent = np.flatnonzero(live).astype(idx)
        del live
        erow = entry_row[ent]
        npos = np.bincount(erow, minlength=R)
        need_row = allowed & (npos > 1)
        row_node = np.full(R, -1, dtype=idx)
        row_node[need_row] = N + np.arange(int(need_row.sum()))
        base = N + int(need_row.sum())
        need_ent = priority[ent] > pmin
        ent_node = np.full(ent.size, -1, dtype=idx)
        ent_node[need_ent] = base + np.arange(int(need_ent.sum()))
        V = base + int(need_ent.sum())
        # the target of an entry as seen from its row: its entry node, or the successor state
        ent_target = np.where(need_ent, ent_node, succ[ent])
        src, dst, lab = [], [], []
        # state -> row node (several entries) or directly to the single entry's target
        single = allowed & (npos == 1)
        first_ent_of_row = np.full(R, -1, dtype=idx)
        first_ent_of_row[erow[::-1]] = np.arange(ent.size, dtype=idx)[::-1]
        r_multi = np.flatnonzero(need_row)
        r_single = np.flatnonzero(single)
        src += [row_state[r_multi], row_state[r_single]]
        dst += [row_node[r_multi], ent_target[first_ent_of_row[r_single]]]
        lab += [r_multi, r_single]
        # row node -> entry targets
        m = need_row[erow]
        src.append(row_node[erow[m]]); dst.append(ent_target[m]); lab.append(np.full(int(m.sum()), -1, dtype=idx))
        # entry node -> successor state
        src.append(ent_node[need_ent]); dst.append(succ[ent[need_ent]]); lab.append(np.full(int(need_ent.sum()), -1, dtype=idx))
        src_a = np.concatenate(src).astype(idx)
        dst_a = np.concatenate(dst).astype(idx)
        lab_a = np.concatenate(lab).astype(idx)
        del src, dst, lab
        order = np.argsort(src_a, kind="stable")
        self.esrc, self.edst, self.edge_row = src_a[order], dst_a[order], lab_a[order]
        del src_a, dst_a, lab_a, order
        self.succ_ptr = np.concatenate([[0], np.cumsum(np.bincount(self.esrc, minlength=V))]).astype(np.int64)
        self.pred_edge = np.argsort(self.edst, kind="stable").astype(idx)
        self.pred_ptr = np.concatenate([[0], np.cumsum(np.bincount(self.edst, minlength=V))]).astype(np.int64)
        owner = np.full(V, _RANDOM, dtype=np.int8)
        own = np.asarray(product.owner, dtype=np.int8)
        owner[:N] = np.where(own == Owner.NATURE, _RANDOM, own)
        self.owner = owner
        pri = np.full(V, pmin, dtype=np.int32)
        pri[ent_node[need_ent]] = priority[ent[need_ent]]
        self.priority = pri
        self.N, self.V = N, V
        self.row_start = row_start

    # -- attractors ------------------------------------------------------------
    def _gather_pred(self, nodes: NDArray[np.int64]) -> NDArray[np.int64]:
        return self.pred_edge[gather_ranges(self.pred_ptr, nodes)]

    def positive_attractor(
        self, player: int, target: NDArray[np.bool_], alive: NDArray[np.bool_]
    ) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
        """Nodes of ``alive`` from which ``player`` reaches ``target`` with positive probability
        inside ``alive``; nature counts as ``player``. Returns the set and, per player node that
        joined, the edge it uses to a node that joined earlier (-1 elsewhere)."""
        inset, strat = _positive_attractor(int(player), np.asarray(target, dtype=np.bool_),
                                           np.asarray(alive, dtype=np.bool_), self.owner, self.esrc, self.edst,
                                           self.pred_ptr, self.pred_edge)
        strat[~inset | (self.owner != player)] = -1
        return inset, strat

    def first_edge_into(self, nodes: NDArray[np.bool_], region: NDArray[np.bool_]) -> NDArray[np.int64]:
        """Per node: the first edge whose target lies in ``region`` (-1 if none)."""
        ok = region[self.edst] & nodes[self.esrc]
        e = np.flatnonzero(ok)
        out = np.full(self.V, -1, dtype=np.int64)
        out[self.esrc[e[::-1]]] = e[::-1]
        return out

    # -- the recursion -----------------------------------------------------------
    def almost_sure(self, player: int, alive: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """``AS(alive, player)``: the player's almost-sure region of the sub-arena ``alive``
        (which must be closed for nature and give every node a successor in it)."""
        G = alive.copy()
        while True:
            if not G.any():
                return G
            p = int(self.priority[G].max())
            a = p % 2
            if a != player:
                # hard case: the opponent's positive region is the least fixpoint of
                # "positive attractor of the opponent's almost-sure region of the rest"
                P = np.zeros_like(G)
                while True:
                    H = G & ~P
                    K = self.almost_sure(a, H)
                    if not K.any():
                        return H
                    P, _ = self.positive_attractor(a, P | K, G)
            # easy case: the top priority is the player's
            top = G & (self.priority == p)
            A, _ = self.positive_attractor(a, top, G)
            Gp = G & ~A
            opp = Gp & ~self.almost_sure(a, Gp)
            if not opp.any():
                return G
            B, _ = self.positive_attractor(1 - a, opp, G)
            G &= ~B

    def winning_strategy(self, player: int, H: NDArray[np.bool_]) -> NDArray[np.int64]:
        """An almost-sure winning strategy of ``player`` on a sub-arena ``H`` that the player
        wins almost surely from every node (edge per player node of H, -1 elsewhere).

        Take a first piece K won almost surely with a strategy that stays in K (the whole of H
        when its top priority is the player's; else the player's region of H minus the
        opponent's positive attractor of the top nodes), then the player's positive attractor T
        of K, and recurse on H \\ T (a sub-arena the player cannot leave, so still won almost
        surely). A play that visits T \\ K infinitely often reaches K almost surely; one that
        stays in H \\ T is won by the recursive strategy.
        """
        strat = np.full(self.V, -1, dtype=np.int64)
        H = H.copy()
        while H.any():
            K, sK = self._first_piece(player, H)
            if not K.any():
                raise RuntimeError("qualitative: internal error, no almost-sure piece in a region won almost surely")
            T, sT = self.positive_attractor(player, K, H)
            strat = np.where(K, sK, np.where(T, sT, strat))
            H &= ~T
        return strat

    def _first_piece(self, player: int, H: NDArray[np.bool_]) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
        p = int(self.priority[H].max())
        a = p % 2
        if a == player:
            return H, self._easy_strategy(player, H, p)
        top = H & (self.priority == p)
        A, _ = self.positive_attractor(a, top, H)
        Xp = H & ~A
        K = self.almost_sure(player, Xp)
        if not K.any():
            return K, np.full(self.V, -1, dtype=np.int64)
        return K, self.winning_strategy(player, K)

    def _easy_strategy(self, player: int, H: NDArray[np.bool_], p: int) -> NDArray[np.int64]:
        """Strategy on H, won almost surely, whose top priority p is the player's: attract to
        the top nodes, and play the recursive strategy on the rest (won almost surely too)."""
        top = H & (self.priority == p)
        A, sA = self.positive_attractor(player, top, H)
        Hp = H & ~A
        strat = self.winning_strategy(player, Hp) if Hp.any() else np.full(self.V, -1, dtype=np.int64)
        strat = np.where(A, sA, strat)
        # top nodes of the player: any successor inside H
        mine = top & (self.owner == player)
        if mine.any():
            fe = self.first_edge_into(mine, H)
            strat[mine] = fe[mine]
        return strat

    def local_strategy(self, strat: NDArray[np.int64], player: int, region: NDArray[np.bool_]) -> NDArray[np.int64]:
        """Edge choices at state nodes -> local choice indices over product states."""
        out = np.full(self.N, -1, dtype=np.int64)
        st = strat[: self.N]
        mine = (self.owner[: self.N] == player) & region[: self.N] & (st >= 0)
        rows = self.edge_row[st[mine]]
        n = np.flatnonzero(mine)
        out[n] = rows - self.row_start[n]
        return out


def solve_qualitative(
    product, priority: NDArray[np.int64] | None = None, allowed: NDArray[np.bool_] | None = None
) -> QualitativeSolution:
    """Almost-sure winning regions and strategies of controller (max-even) and attacker.

    Parameters
    ----------
    product : verify.product.Product (or any object with its sparse arrays and ``owner``)
    priority : int array (E,), optional
        Max-even priority of every product entry; default :func:`rabin_priorities` of the
        product's marks.
    allowed : bool array (R,), optional
        Only these rows may be used (every state needs one); the strategy-improvement escape
        step solves the game restricted to value-preserving rows this way.

    Returns
    -------
    QualitativeSolution

    Raises
    ------
    ValueError
        Bad priority or allowed arrays, a state without allowed choices.

    Examples
    --------
    The attacker state of DESIGN §7: it may stay on a B loop or leave to a fair coin between a
    winning and a losing sink. Neither player wins it almost surely (its value is 1/2).

    >>> from secplan.models.game import GameBuilder, Owner
    >>> from secplan.verify.automata.dra import DRA, Edge, inf_bit
    >>> from secplan.verify.problem.product import build_product
    >>> b = GameBuilder(ap=["p"])
    >>> m = b.add_state(Owner.ATTACKER); r = b.add_state(Owner.NATURE)
    >>> w = b.add_state(Owner.NATURE); l = b.add_state(Owner.NATURE)
    >>> b.add_choice(m, "stay", {m: 1.0}, letter={"p"}); b.add_choice(m, "exit", {r: 1.0}, letter=())
    >>> b.add_choice(r, "coin", {w: 0.5, l: 0.5}, letter=())
    >>> b.add_choice(w, "win", {w: 1.0}, letter={"p"}); b.add_choice(l, "lose", {l: 1.0}, letter=())
    >>> gfp = DRA(("p",), 0, 1, ((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
    >>> sol = solve_qualitative(build_product(b.build(initial=m), gfp))
    >>> sol.controller_region.tolist(), sol.attacker_region.tolist()
    ([False, False, True, False], [False, False, False, True])
    """
    t0 = time.perf_counter()
    if priority is None:
        priority = rabin_priorities(product.marks, product.num_pairs)
    arena = Arena(product, priority, allowed)
    alive = np.ones(arena.V, dtype=bool)
    regions, strats = [], []
    for player in (0, 1):
        W = arena.almost_sure(player, alive)
        st = arena.winning_strategy(player, W)
        regions.append(W[: arena.N].copy())
        strats.append(arena.local_strategy(st, player, W))
    for a in regions + strats:
        a.setflags(write=False)
    return QualitativeSolution(Status.SOLVED, regions[0], regions[1], strats[0], strats[1],
                               seconds=time.perf_counter() - t0)
