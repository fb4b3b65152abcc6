"""The product of a turn-based stochastic game and a DRA, reachable part only (docs/semantics.md §5).

A non-silent game entry s -> s' with letter σ goes from (s, q) to (s', δ(q, σ)) and carries the
acceptance marks of the automaton edge δ(q, σ); a silent entry goes to (s', q) with no marks.
Acceptance therefore lives on product entries (transitions). Owners, choices and actions are the
game's: product row r copies game row ``base_row[r]`` and product entry e copies game entry
``base_entry[e]``.

Built in two passes over chunks of product states, so that no array of the size of the complete
product (every game entry times every automaton state) is ever held: a breadth-first search over
the complete product graph of (s, q) pairs (node id ``s * Q + q``) from a virtual root joined to
every initial pair, which numbers the states in the order of
``scipy.sparse.csgraph.breadth_first_order`` (the successors of a dequeued node are visited in
increasing node id); then the rows and entries of the reachable states in that order, written
straight into arrays of the smallest dtype that fits (see :class:`Product`).

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Definition 3 (product game); Baier and Katoen, *Principles of
Model Checking*, Section 10.6.4 (product with a deterministic Rabin automaton).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from secplan.models.game import SILENT, Game
from secplan.models.sparse import SparseLayout, index_dtype

from secplan.verify.automata.dra import DRA

__all__ = ["ProductIndex", "Product", "build_product", "index_dtype", "marks_dtype"]

# entries handled per chunk of product states by build_product (bounds its transient memory)
CHUNK_ENTRIES = 1 << 18


def marks_dtype(num_pairs: int) -> type[np.integer]:
    """The smallest dtype that holds the ``2 * num_pairs`` mark bits (bit 2i: C_i, bit 2i+1: B_i).

    >>> [marks_dtype(k).__name__ for k in (1, 4, 5, 8, 9, 16, 17)]
    ['uint8', 'uint8', 'uint16', 'uint16', 'uint32', 'uint32', 'int64']
    """
    for dt in (np.uint8, np.uint16, np.uint32):
        if 2 * num_pairs <= np.iinfo(dt).bits:
            return dt
    return np.int64


def _aut_dtype(num_states: int) -> type[np.signedinteger]:
    return np.int16 if num_states <= np.iinfo(np.int16).max else index_dtype(num_states)


def _as_int64(arr: NDArray) -> bytes:
    return np.ascontiguousarray(arr, dtype=np.int64).tobytes()


@dataclass(frozen=True, eq=False)
class ProductIndex:
    """Encodes and decodes product states; the only place that knows the layout.

    Product state ``n`` is the pair ``(game_state[n], aut_state[n])``; ``table[s, q]`` is the
    product state of the pair, or -1 when the pair is not reachable. States are numbered in
    breadth-first order from the initial pairs. ``game_state`` and ``table`` are int32 (int64
    only above 2^31 - 1 states), ``aut_state`` int16 (int32 above 32767 automaton states).

    Examples
    --------
    >>> idx = ProductIndex(np.array([0, 1]), np.array([0, 0]), np.array([[0, -1], [1, -1]]))
    >>> idx.encode(1, 0), idx.decode(1), idx.encode(1, 1)
    (1, (1, 0), -1)
    """

    game_state: NDArray[np.int32]
    aut_state: NDArray[np.int16]
    table: NDArray[np.int32]

    @property
    def size(self) -> int:
        return int(self.game_state.shape[0])

    def encode(self, s: int | NDArray[np.int64], q: int | NDArray[np.int64]):
        """Product state(s) of game state(s) ``s`` and automaton state(s) ``q`` (-1: unreachable)."""
        r = self.table[s, q]
        return int(r) if np.ndim(r) == 0 else r

    def decode(self, n: int) -> tuple[int, int]:
        """The (game state, automaton state) of product state ``n``."""
        return int(self.game_state[n]), int(self.aut_state[n])


@dataclass(frozen=True, eq=False)
class Product(SparseLayout):
    """The reachable product game, in the same sparse layout as :class:`secplan.models.game.Game`.

    Every index array has the smallest dtype that fits (``build_product``; int32 below means
    int64 when the largest value exceeds 2^31 - 1); consumers must not assume int64 (convert
    at the boundary where a kernel needs a fixed dtype, and mind int32 overflow in arithmetic
    such as ``s * Q + q``).

    Attributes
    ----------
    game, dra : the factors
    index : ProductIndex
    owner : int8 (N,)
    row_start : int32 (N+1,)   choices of product state n are rows row_start[n]:row_start[n+1]
    entry_start : int32 (R+1,)
    successor : int32 (E,)
    probability : float64 (E,)
    marks : uint8 (E,)         acceptance marks of every entry (bit 2i: C_i, bit 2i+1: B_i);
                               uint16 above 4 pairs, uint32 above 8, int64 above 16
    base_row : int32 (R,)      the game choice of every product row
    initial : int64            product states of (game initial state, automaton initial state)
    explicit_base_entry : int64 (E,) or None
                               the game entry of every product entry where it is not the one
                               that ``base_row`` implies (a product with mixed choices,
                               ``secplan.verify.evaluation.randomised.mix_controller``); None for built products,
                               whose ``base_entry`` is derived on demand (not stored: it is
                               ``game.entry_start[base_row[r]] + (e - entry_start[r])``)
    """

    game: Game
    dra: DRA
    index: ProductIndex
    owner: NDArray[np.int8]
    row_start: NDArray[np.int32]
    entry_start: NDArray[np.int32]
    successor: NDArray[np.int32]
    probability: NDArray[np.float64]
    marks: NDArray[np.uint8]
    base_row: NDArray[np.int32]
    initial: NDArray[np.int64]
    explicit_base_entry: NDArray[np.int64] | None = None

    @property
    def num_pairs(self) -> int:
        return self.dra.num_pairs

    @property
    def base_entry(self) -> NDArray[np.integer]:
        """The game entry of every product entry (E,): int32 when the game's entries fit, computed
        on every call unless stored (``explicit_base_entry``); compute it once where it is needed
        repeatedly."""
        if self.explicit_base_entry is not None:
            return self.explicit_base_entry
        dt = index_dtype(self.game.num_entries)
        lens = np.diff(self.entry_start)
        off = (self.game.entry_start[self.base_row] - self.entry_start[:-1]).astype(dt)
        out = np.repeat(off, lens)
        out += np.arange(out.size, dtype=dt)
        out.setflags(write=False)
        return out

    @property
    def action(self) -> NDArray[np.int32]:
        """Action index (into ``game.action_names``) of every product row."""
        return self.game.action[self.base_row]

    @property
    def letter(self) -> NDArray[np.int32]:
        """Letter index (into ``game.letters``, or SILENT) of every product entry."""
        return self.game.letter[self.base_entry]

    def digest(self) -> str:
        """A SHA-256 of the product's structure and numbering (game digest, states, choices,
        entries, marks, the (game state, automaton state) of every product state): strategy files
        record it, so a strategy is never applied to a differently numbered product. Index arrays
        and marks are hashed as int64 whatever their dtype (the digests of the former all-int64
        products)."""
        h = hashlib.sha256(self.game.digest().encode())
        h.update(np.ascontiguousarray(self.owner, dtype=np.int8).tobytes())
        arr: NDArray[np.integer]
        for arr in (self.row_start, self.entry_start, self.successor):
            h.update(_as_int64(arr))
        h.update(np.ascontiguousarray(self.probability, dtype=np.float64).tobytes())
        for arr in (self.marks, self.base_row, self.index.game_state, self.index.aut_state, self.initial):
            h.update(_as_int64(arr))
        h.update(repr((self.dra.num_states, self.dra.num_pairs, self.dra.initial)).encode())
        return h.hexdigest()

    def sizes(self) -> dict[str, int]:
        return {
            "game_states": self.game.num_states,
            "automaton_states": self.dra.num_states,
            "product_states": self.num_states,
            "product_choices": self.num_choices,
            "product_entries": self.num_entries,
        }


def _ranges(lo: NDArray[np.int64], lens: NDArray[np.int64]) -> NDArray[np.int64]:
    """The concatenation of ``lo[i]:lo[i] + lens[i]`` (int64)."""
    total = int(lens.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    ends = np.cumsum(lens)
    out = np.repeat(lo - (ends - lens), lens)
    out += np.arange(total, dtype=np.int64)
    return out


def build_product(game: Game, dra: DRA, initial: NDArray[np.integer] | None = None) -> Product:
    """The reachable product of ``game`` and ``dra`` from ``initial`` game states (default: the
    game's initial states) with the automaton in its initial state.

    Pass ``initial=np.arange(game.num_states)`` to reach every (state, q) pair the automaton can
    be in from anywhere, as learning from random starts needs. Every entry is an edge of the
    search, probability-0 ones too: the product keeps all entries of a kept row, so their targets
    must exist (the analyses ignore probability-0 entries). Transient memory: the order of the
    search (one index per reachable pair) and chunks of about ``CHUNK_ENTRIES`` entries.

    Examples
    --------
    >>> from secplan.models.game import GameBuilder, Owner
    >>> from secplan.verify.automata.dra import Edge, inf_bit
    >>> b = GameBuilder(ap=["p"]); s = b.add_state(Owner.NATURE)
    >>> b.add_choice(s, "go", {s: 1.0}, letter={"p"})
    >>> a = DRA(("p",), 0, 1, ((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
    >>> P = build_product(b.build(), a)
    >>> P.num_states, P.marks.tolist(), P.successor.dtype.name, P.marks.dtype.name
    (1, [2], 'int32', 'uint8')
    """
    S, Q = game.num_states, dra.num_states
    SQ = S * Q
    init_states = game.initial if initial is None else np.atleast_1d(np.asarray(initial, dtype=np.int64))
    if init_states.size == 0:
        raise ValueError("build_product: no initial game state given")
    bad = (init_states < 0) | (init_states >= S)
    if bad.any():
        raise ValueError(f"build_product: initial game state {int(init_states[bad][0])} is out of range 0..{S - 1}")
    init_states = init_states.astype(np.int64)

    # automaton step of every (q, letter), silent as the extra letter L (stay, no marks); flat
    # index q * (L + 1) + letter
    dst_tab, mark_tab = dra.tabulate(game.letters)  # (Q, L)
    L = dst_tab.shape[1]
    mdt = marks_dtype(dra.num_pairs)
    qs = np.arange(Q, dtype=np.int64)
    step_dst = np.concatenate([dst_tab, qs[:, None]], axis=1).ravel()
    step_mark = np.concatenate([mark_tab, np.zeros((Q, 1), dtype=mark_tab.dtype)], axis=1).ravel().astype(mdt)
    letter = game.letter.astype(np.int64)
    col = np.where(letter == SILENT, L, letter)  # (E_game,)
    succ_node = game.successor.astype(np.int64) * Q  # node id of (successor, 0)
    # the entries of game state s are the contiguous range state_entry[s]:state_entry[s + 1]
    state_entry = game.entry_start[game.row_start].astype(np.int64)
    state_nent = np.diff(state_entry)
    state_nrow = np.diff(game.row_start).astype(np.int64)
    row_nent = np.diff(game.entry_start).astype(np.int64)
    per_chunk = max(1, CHUNK_ENTRIES // max(1, int(state_nent.max(initial=0))))

    # pass 1: breadth-first order over the complete product graph; table[node] is the number of a
    # discovered node, order[k] the node numbered k (the queue)
    ndt = index_dtype(SQ)
    table = np.full(SQ, -1, dtype=ndt)
    order = np.empty(SQ, dtype=ndt)
    roots = np.unique(init_states * Q + dra.initial)
    table[roots] = np.arange(roots.size, dtype=ndt)
    order[: roots.size] = roots
    head, tail = 0, int(roots.size)
    wide = per_chunk * SQ >= 2**62  # the (position, node) key would overflow int64
    while head < tail:
        stop = min(tail, head + per_chunk)
        nodes = order[head:stop].astype(np.int64)
        s, q = np.divmod(nodes, Q)
        cnt = state_nent[s]
        ents = _ranges(state_entry[s], cnt)
        dst = succ_node[ents]
        dst += step_dst[np.repeat(q * (L + 1), cnt) + col[ents]]
        where = np.flatnonzero(table[dst] < 0)
        if where.size:
            v = dst[where]
            # position in the queue chunk of each candidate's source; successors of a node are
            # discovered in increasing node id, nodes in queue order
            pos = np.searchsorted(np.cumsum(cnt), where, side="right")
            if wide:  # pragma: no cover - more than 2^62 / per_chunk (s, q) pairs
                o = np.lexsort((v, pos))
                v = v[o]
            else:
                key = pos * SQ + v
                key.sort()
                v = key % SQ
            _, first = np.unique(v, return_index=True)
            fresh = v[np.sort(first)]
            table[fresh] = np.arange(tail, tail + fresh.size, dtype=ndt)
            order[tail : tail + fresh.size] = fresh
            tail += int(fresh.size)
        head = stop
    N = tail
    order = order[:N]

    # pass 2: rows and entries of the product states in their order, chunk by chunk
    sdt = index_dtype(S)
    gs = np.empty(N, dtype=sdt)
    qa = np.empty(N, dtype=_aut_dtype(Q))
    for a in range(0, N, 1 << 20):
        s, q = np.divmod(order[a : a + (1 << 20)].astype(np.int64), Q)
        gs[a : a + s.size] = s
        qa[a : a + s.size] = q
    del order
    per_state = np.bincount(gs, minlength=S)
    R = int(per_state @ state_nrow)
    E = int(per_state @ state_nent)
    del per_state
    rdt, edt = index_dtype(R), index_dtype(E)
    row_start = np.zeros(N + 1, dtype=rdt)
    np.cumsum(state_nrow.astype(rdt)[gs], out=row_start[1:])
    base_row = np.empty(R, dtype=index_dtype(game.num_choices))
    entry_start = np.zeros(R + 1, dtype=edt)
    successor = np.empty(E, dtype=index_dtype(N))
    probability = np.empty(E, dtype=np.float64)
    marks = np.empty(E, dtype=mdt)
    r0 = e0 = 0
    for a in range(0, N, per_chunk):
        s = gs[a : a + per_chunk].astype(np.int64)
        q = qa[a : a + per_chunk].astype(np.int64)
        rows = _ranges(game.row_start[s].astype(np.int64), state_nrow[s])
        r1 = r0 + rows.size
        base_row[r0:r1] = rows
        np.cumsum(row_nent[rows], out=entry_start[r0 + 1 : r1 + 1])
        entry_start[r0 + 1 : r1 + 1] += e0
        cnt = state_nent[s]
        ents = _ranges(state_entry[s], cnt)
        e1 = e0 + ents.size
        step = np.repeat(q * (L + 1), cnt) + col[ents]
        successor[e0:e1] = table[succ_node[ents] + step_dst[step]]
        marks[e0:e1] = step_mark[step]
        probability[e0:e1] = game.probability[ents]
        r0, e0 = r1, e1
    if np.any(successor < 0):  # pragma: no cover - cannot happen: every entry was explored
        raise AssertionError("product successor outside the reachable set")
    table = table.astype(index_dtype(N), copy=False)
    index = ProductIndex(gs, qa, table.reshape(S, Q))
    prod_init = table[init_states * Q + dra.initial].astype(np.int64)
    arrays = dict(
        owner=game.owner[gs].astype(np.int8),
        row_start=row_start,
        entry_start=entry_start,
        successor=successor,
        probability=probability,
        marks=marks,
        base_row=base_row,
        initial=prod_init,
    )
    for arr in list(arrays.values()) + [gs, qa, index.table]:
        arr.setflags(write=False)
    return Product(game=game, dra=dra, index=index, **arrays)
