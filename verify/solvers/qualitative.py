"""Almost-sure winning regions and strategies of stochastic parity games on product games.

Priorities live on product *entries* (transitions): the controller wins a play iff the maximum
priority seen infinitely often is even ("max-even"); the attacker wins otherwise. For one Rabin
pair (Fin C & Inf B) :func:`rabin_priorities` maps an entry in C to 3, else in B to 2, else to 1
(so C seen infinitely often loses whatever B does, which is the pair's semantics; an entry in
both C and B counts as C). A Rabin *chain* (pairs nested as produced by
:func:`secplan.verify.solvers.parity.to_parity`) maps to 2k + 1 priorities the same way.

The game is turned into an arena whose nodes are the product states, one random node per row
with several positive entries, and one node per entry whose priority exceeds the minimum
(every other node gets the minimum entry priority, so a node without an entry priority never
changes the maximum seen infinitely often). The arena is built in two compiled passes straight
into successor and predecessor CSR arrays (int32 where they fit, no sorting), and attractors are
compiled breadth-first sweeps over the predecessor CSR.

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
(tests/verify/solvers/test_qualitative.py).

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
from secplan.models.sparse import SparseGame
from secplan.verify.status import Result, Status

__all__ = [
    "QualitativeSolution",
    "rabin_priorities",
    "solve_qualitative",
    "Arena",
]

_RANDOM = 2


def _small_signed(limit: int):
    """The smallest signed integer type holding values in [-1, limit]."""
    for t in (np.int8, np.int16, np.int32):
        if limit <= np.iinfo(t).max:
            return t
    return np.int64


@njit(cache=True)
def _rabin_fill(marks, num_pairs, out):
    """:func:`rabin_priorities` entry by entry (no E-sized temporaries)."""
    for e in range(marks.shape[0]):
        x = np.int64(marks[e])
        p = 1
        for i in range(num_pairs):
            if 2 * i + 1 < 64 and (x >> (2 * i + 1)) & 1:
                p = max(p, 2 * i + 2)
            if 2 * i < 64 and (x >> (2 * i)) & 1:
                p = max(p, 2 * i + 3)
        out[e] = p


def rabin_priorities(marks: NDArray[np.integer], num_pairs: int) -> NDArray[np.integer]:
    """Max-even priorities of entries from Rabin-chain marks (bit 2i: C_i, bit 2i+1: B_i).

    Pair i is read as "max priority 2i + 2": an entry in C_i gets at least 2i + 3, an entry in
    B_i at least 2i + 2, everything else 1. For one pair: C -> 3, B \\ C -> 2, else 1. For
    several pairs this is exact only for a Rabin *chain* (C_0 ⊇ B_1 ∪ C_1 ⊇ ... as produced by
    :func:`secplan.verify.solvers.parity.to_parity`); use that conversion for general Rabin automata.
    The result has the smallest signed integer type that holds 2 * num_pairs + 1 (int8 for up to
    63 pairs), one byte per entry instead of eight.

    Examples
    --------
    >>> rabin_priorities(np.array([0, 1, 2, 3]), 1).tolist()
    [1, 3, 2, 3]
    """
    marks = np.asarray(marks)
    if marks.dtype.kind not in "iu":
        marks = marks.astype(np.int64)
    num_pairs = int(num_pairs)
    pri = np.empty(marks.shape, dtype=_small_signed(2 * max(num_pairs, 0) + 1))
    _rabin_fill(marks.reshape(-1), max(num_pairs, 0), pri.reshape(-1))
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
        smaller signed type in the solution of :func:`secplan.verify.solvers.game.solve_game`.
    seconds : float
    """

    controller_region: NDArray[np.bool_]
    attacker_region: NDArray[np.bool_]
    controller: NDArray[np.int64]
    attacker: NDArray[np.int64]


@njit(cache=True)
def _count_arena(row_start, entry_start, probability, priority, allowed):
    """First pass of the arena construction: the first state without an allowed row (-1 if
    none), the minimum priority of the live entries (positive, in allowed rows), the numbers
    of row nodes, entry nodes, state edges and row-node edges, and the most rows of a state."""
    N = row_start.shape[0] - 1
    bad = -1
    pmin = np.int64(0)
    seen = False
    most = 0
    for n in range(N):
        most = max(most, row_start[n + 1] - row_start[n])
        has = False
        for r in range(row_start[n], row_start[n + 1]):
            if allowed[r]:
                has = True
                for j in range(entry_start[r], entry_start[r + 1]):
                    if probability[j] > 0 and (not seen or priority[j] < pmin):
                        pmin = np.int64(priority[j])
                        seen = True
        if not has and bad < 0:
            bad = n
    n_rows = n_ents = n_state_edges = n_row_edges = 0
    for r in range(row_start[N]):
        if not allowed[r]:
            continue
        npos = 0
        for j in range(entry_start[r], entry_start[r + 1]):
            if probability[j] > 0:
                npos += 1
                if priority[j] > pmin:
                    n_ents += 1
        if npos > 0:
            n_state_edges += 1
        if npos > 1:
            n_rows += 1
            n_row_edges += npos
    return bad, pmin, n_rows, n_ents, n_state_edges, n_row_edges, most


@njit(cache=True)
def _positive_entries(entry_start, probability, r):
    """The number of positive-probability entries of row ``r``."""
    npos = 0
    for j in range(entry_start[r], entry_start[r + 1]):
        if probability[j] > 0:
            npos += 1
    return npos


@njit(cache=True)
def _fill_arena(row_start, entry_start, successor, probability, priority, allowed, pmin, base, n_state_edges,
                n_row_edges, succ_ptr, edst, edge_choice, node_priority):
    """Second pass: the successor CSR (``succ_ptr``, ``edst``) in its final order, written
    directly. Nodes: states, then row nodes in row order (``N..base-1``), then entry nodes in
    entry order; a state's edges are its rows with several live entries (to their row nodes),
    then its rows with one (to that entry's target), each in row order. ``edge_choice`` is the
    local choice index of each state edge; entry nodes get their entry's priority."""
    N = row_start.shape[0] - 1
    rn, en = N, base                      # next row node, next entry node
    cs, cr, ce = 0, n_state_edges, n_state_edges + n_row_edges  # edge cursors of the three kinds
    succ_ptr[0] = 0
    for n in range(N):
        multi = 0
        for r in range(row_start[n], row_start[n + 1]):
            if allowed[r] and _positive_entries(entry_start, probability, r) > 1:
                multi += 1
        cm, c1 = cs, cs + multi           # this state's edges to row nodes, then to single targets
        for r in range(row_start[n], row_start[n + 1]):
            if not allowed[r]:
                continue
            npos = _positive_entries(entry_start, probability, r)
            if npos == 0:
                continue
            if npos > 1:
                edst[cm] = rn
                edge_choice[cm] = r - row_start[n]
                cm += 1
            for j in range(entry_start[r], entry_start[r + 1]):
                if probability[j] <= 0:
                    continue
                if priority[j] > pmin:     # the entry's own node, then its successor
                    target = en
                    edst[ce] = successor[j]
                    node_priority[en] = priority[j]
                    ce += 1
                    en += 1
                    succ_ptr[en] = ce
                else:
                    target = successor[j]
                if npos > 1:
                    edst[cr] = target
                    cr += 1
                else:
                    edst[c1] = target
                    edge_choice[c1] = r - row_start[n]
                    c1 += 1
            if npos > 1:
                rn += 1
                succ_ptr[rn] = cr
        cs = c1
        succ_ptr[n + 1] = cs


@njit(cache=True)
def _fill_pred(succ_ptr, edst, pred_ptr, pred_src):
    """The reversed CSR by a stable counting sort: the predecessors of a node, one per edge into
    it, in edge order. Returns the largest out-degree."""
    V = succ_ptr.shape[0] - 1
    most = 0
    for e in range(edst.shape[0]):
        pred_ptr[edst[e] + 1] += 1
    for v in range(V):
        pred_ptr[v + 1] += pred_ptr[v]
    for u in range(V):
        most = max(most, succ_ptr[u + 1] - succ_ptr[u])
        for e in range(succ_ptr[u], succ_ptr[u + 1]):
            d = edst[e]
            pred_src[pred_ptr[d]] = u
            pred_ptr[d] += 1
    for v in range(V, 0, -1):             # pred_ptr[v] now holds the end of v: shift back
        pred_ptr[v] = pred_ptr[v - 1]
    pred_ptr[0] = 0
    return most


@njit(cache=True)
def _positive_attractor(player, target, alive, owner, succ_ptr, edst, pred_ptr, pred_src, cnt, queue, strat):
    """:meth:`Arena.attractor` layer by layer (compiled with numba): a node of the
    player or nature joins with the first edge (in frontier order, then predecessor order)
    into the previous layer, an opponent node when its last live edge leads into the set.
    Layers are consecutive segments of ``queue``, each sorted by node; ``cnt`` and ``queue``
    are scratch (V entries each). ``strat`` (-1 on entry; empty: no strategy) gets that edge at
    the player's nodes that join. Returns the set as uint8 (1 in the set)."""
    V = owner.shape[0]
    want = strat.shape[0] > 0
    inset = np.zeros(V, dtype=np.uint8)   # 2: joined in the layer being built
    tail = 0
    for u in range(V):
        if alive[u]:
            c = 0
            for e in range(succ_ptr[u], succ_ptr[u + 1]):
                if alive[edst[e]]:
                    c += 1
            cnt[u] = c
            if target[u]:
                inset[u] = 1
                queue[tail] = u
                tail += 1
    head = 0
    while head < tail:
        start = tail
        lo, hi = V, -1
        for i in range(head, start):
            f = queue[i]
            for k in range(pred_ptr[f], pred_ptr[f + 1]):
                u = pred_src[k]
                if not alive[u] or inset[u] != 0:
                    continue
                if owner[u] == player or owner[u] == _RANDOM:
                    if want and owner[u] == player:  # the first edge of u into f
                        e = succ_ptr[u]
                        while edst[e] != f:
                            e += 1
                        strat[u] = e
                elif cnt[u] > 1:
                    cnt[u] -= 1
                    continue
                inset[u] = 2
                queue[tail] = u
                tail += 1
                lo, hi = min(lo, u), max(hi, u)
        nn = tail - start
        if nn > 0 and hi - lo < 32 * nn:  # dense layer: read it off in node order
            m = start
            for u in range(lo, hi + 1):
                if inset[u] == 2:
                    queue[m] = u
                    m += 1
        elif nn > 1:
            layer = queue[start:tail]
            layer[:] = layer[np.argsort(layer, kind="mergesort")]  # numba's quicksort degrades on runs
        for i in range(start, tail):
            inset[queue[i]] = 1
        head = start
    return inset


@njit(cache=True)
def _first_edge_into(nodes, region, owner, player, succ_ptr, edst, out):
    """Per state node of ``nodes`` owned by ``player``: its first edge into ``region`` (-1 if
    none) into ``out``."""
    for u in range(out.shape[0]):
        if nodes[u] and owner[u] == player:
            out[u] = -1
            for e in range(succ_ptr[u], succ_ptr[u + 1]):
                if region[edst[e]]:
                    out[u] = e
                    break


@njit(cache=True)
def _masked_max(values, mask):
    """max(values[mask]) without the gathered copy (mask must not be empty)."""
    best = np.int64(-1)
    for i in range(values.shape[0]):
        if mask[i] and values[i] > best:
            best = np.int64(values[i])
    return best


class Arena:
    """The node/edge arena of a product game with entry priorities (see the module docstring).

    Nodes ``0..N-1`` are the product states; then row nodes, then entry nodes (all nature's).
    Edges are stored once, as a successor CSR (``succ_ptr``, ``edst``; edge ids are positions in
    it) and a predecessor CSR of source nodes (``pred_ptr``, ``pred_src``); indices are int32
    where they fit. The edges of state nodes come first: ``edge_choice[e]`` is the local choice
    index of state edge e. Only state nodes belong to a player, so strategies are arrays over
    the N state nodes (an edge id, -1 where none).
    """

    def __init__(self, product: SparseGame, priority: NDArray[np.integer], allowed: NDArray[np.bool_] | None = None) -> None:
        N = int(product.num_states)
        # the product's arrays as they are (int32 or int64: no E-sized int64 copies)
        row_start = np.asarray(product.row_start)
        entry_start = np.asarray(product.entry_start)
        succ = np.asarray(product.successor)
        prob = np.asarray(product.probability)
        R = int(row_start[-1])
        E = int(entry_start[-1])
        idx = np.int32 if N + R + 2 * E < 2**31 - 1 else np.int64
        priority = np.asarray(priority)
        if priority.shape != succ.shape:
            raise ValueError(f"qualitative: {priority.shape[0]} priorities for {succ.shape[0]} product entries")
        if priority.size and priority.min() < 0:
            raise ValueError("qualitative: priorities must be non-negative")
        if allowed is None:
            allowed = np.ones(R, dtype=bool)
        allowed = np.asarray(allowed, dtype=bool)
        if allowed.shape != (R,):
            raise ValueError(f"qualitative: allowed has shape {allowed.shape}, expected ({R},)")
        bad, pmin, n_rows, n_ents, n_state_edges, n_row_edges, most = _count_arena(row_start, entry_start, prob,
                                                                            priority, allowed)
        if bad >= 0:
            raise ValueError(f"qualitative: product state {bad} has no allowed choice")
        base = N + n_rows
        V = base + n_ents
        M = n_state_edges + n_row_edges + n_ents
        self.succ_ptr = np.empty(V + 1, dtype=idx)
        self.edst = np.empty(M, dtype=idx)
        self.edge_choice = np.empty(n_state_edges, dtype=_small_signed(int(most)))
        pmax = int(priority.max(initial=0))
        pri = np.full(V, pmin, dtype=_small_signed(pmax))
        _fill_arena(row_start, entry_start, succ, prob, priority, allowed, pmin, base, n_state_edges, n_row_edges,
                    self.succ_ptr, self.edst, self.edge_choice, pri)
        self.pred_ptr = np.zeros(V + 1, dtype=idx)
        self.pred_src = np.empty(M, dtype=idx)
        most = _fill_pred(self.succ_ptr, self.edst, self.pred_ptr, self.pred_src)
        owner = np.full(V, _RANDOM, dtype=np.int8)
        own = np.asarray(product.owner, dtype=np.int8)
        owner[:N] = np.where(own == Owner.NATURE, _RANDOM, own)
        self.owner = owner
        self.priority = pri
        self.N, self.V = N, V
        self.idx = idx
        self.degree_type = _small_signed(int(most))  # of the attractor's edge counters

    # -- attractors ------------------------------------------------------------
    def top_priority(self, G: NDArray[np.bool_]) -> int:
        """The largest node priority in the (non-empty) node set G."""
        return int(_masked_max(self.priority, G))

    def attractor(self, player: int, target: NDArray[np.bool_], alive: NDArray[np.bool_],
                  strategy: NDArray[np.integer] | None = None) -> NDArray[np.bool_]:
        """Nodes of ``alive`` from which ``player`` reaches ``target`` with positive probability
        inside ``alive``; nature counts as ``player``. With ``strategy``, each player node that
        joins gets in it the edge it uses to a node that joined earlier (other entries are left
        as they are)."""
        strat = np.empty(0, dtype=self.idx) if strategy is None else strategy
        cnt = np.empty(self.V, dtype=self.degree_type)
        queue = np.empty(self.V, dtype=self.idx)
        inset = _positive_attractor(int(player), np.asarray(target, dtype=np.bool_), np.asarray(alive, dtype=np.bool_),
                                    self.owner, self.succ_ptr, self.edst, self.pred_ptr, self.pred_src,
                                    cnt, queue, strat)
        return inset.view(np.bool_)

    # -- the recursion -----------------------------------------------------------
    # Node sets are V-sized bool arrays and the recursion holds a few per level: they are
    # dropped as soon as they are used up (``del``), never mutated in place once handed on
    # (a callee may return its argument), and differences are ``np.greater(x, y)``
    # (x & ~y in one pass, without the complement). Strategies are written into one array
    # over the state nodes: the pieces of a region are disjoint, and each piece writes only
    # its own nodes (all -1 before).
    def almost_sure(self, player: int, alive: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """``AS(alive, player)``: the player's almost-sure region of the sub-arena ``alive``
        (which must be closed for nature and give every node a successor in it). Does not
        modify ``alive``; may return it."""
        G = alive
        while True:
            if not G.any():
                return G
            p = self.top_priority(G)
            a = p % 2
            if a != player:
                # hard case: the opponent's positive region is the least fixpoint of
                # "positive attractor of the opponent's almost-sure region of the rest"
                P = np.zeros_like(G)
                while True:
                    H = np.greater(G, P)
                    K = self.almost_sure(a, H)
                    if not K.any():
                        return H
                    U = P | K
                    del P, K, H
                    P = self.attractor(a, U, G)
                    del U
            # easy case: the top priority is the player's
            top = G & (self.priority == p)
            A = self.attractor(a, top, G)
            del top
            Gp = np.greater(G, A)
            del A
            opp = np.greater(Gp, self.almost_sure(a, Gp))
            del Gp
            if not opp.any():
                return G
            B = self.attractor(1 - a, opp, G)
            del opp
            G = np.greater(G, B)
            del B

    def winning_strategy(self, player: int, H: NDArray[np.bool_],
                         out: NDArray[np.integer] | None = None) -> NDArray[np.integer]:
        """An almost-sure winning strategy of ``player`` on a sub-arena ``H`` that the player
        wins almost surely from every node: an edge per player state node of H, written into
        ``out`` (which must be -1 on H; a fresh array of -1 by default) and returned.

        Take a first piece K won almost surely with a strategy that stays in K (the whole of H
        when its top priority is the player's; else the player's region of H minus the
        opponent's positive attractor of the top nodes), then the player's positive attractor T
        of K, and recurse on H \\ T (a sub-arena the player cannot leave, so still won almost
        surely). A play that visits T \\ K infinitely often reaches K almost surely; one that
        stays in H \\ T is won by the recursive strategy.
        """
        out = np.full(self.N, -1, dtype=self.idx) if out is None else out
        while H.any():
            K = self._first_piece(player, H, out)
            if not K.any():
                raise RuntimeError("qualitative: internal error, no almost-sure piece in a region won almost surely")
            T = self.attractor(player, K, H, out)  # writes the nodes of T \ K
            del K
            H = np.greater(H, T)
            del T
        return out

    def _first_piece(self, player: int, H: NDArray[np.bool_], out: NDArray[np.integer]) -> NDArray[np.bool_]:
        """The first piece K of :meth:`winning_strategy`, its strategy written into ``out``."""
        p = self.top_priority(H)
        a = p % 2
        if a == player:
            self._easy_strategy(player, H, p, out)
            return H
        top = H & (self.priority == p)
        A = self.attractor(a, top, H)
        del top
        Xp = np.greater(H, A)
        del A
        K = self.almost_sure(player, Xp)
        del Xp
        if K.any():
            self.winning_strategy(player, K, out)
        return K

    def _easy_strategy(self, player: int, H: NDArray[np.bool_], p: int, out: NDArray[np.integer]) -> None:
        """Strategy on H, won almost surely, whose top priority p is the player's: attract to
        the top nodes, and play the recursive strategy on the rest (won almost surely too)."""
        top = H & (self.priority == p)
        A = self.attractor(player, top, H, out)  # writes the nodes of A \ top
        Hp = np.greater(H, A)
        del A
        if Hp.any():
            self.winning_strategy(player, Hp, out)
        del Hp
        # top nodes of the player: their first edge into H
        _first_edge_into(top, H, self.owner, player, self.succ_ptr, self.edst, out)

    def local_strategy(self, strat: NDArray[np.integer], player: int, region: NDArray[np.bool_]) -> NDArray[np.int64]:
        """Edge choices at state nodes -> local choice indices over product states (int64)."""
        out = np.full(self.N, -1, dtype=np.int64)
        mine = (self.owner[: self.N] == player) & region[: self.N] & (strat >= 0)
        out[mine] = self.edge_choice[strat[mine]]
        return out


def solve_qualitative(
    product: SparseGame, priority: NDArray[np.integer] | None = None, allowed: NDArray[np.bool_] | None = None
) -> QualitativeSolution:
    """Almost-sure winning regions and strategies of controller (max-even) and attacker.

    Parameters
    ----------
    product : secplan.verify.problem.product.Product (or any object with its sparse arrays and ``owner``)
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
    The attacker state of docs/semantics.md §6: it may stay on a B loop or leave to a fair coin between a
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
