"""The product of a turn-based stochastic game and a DRA, reachable part only (DESIGN §6).

A non-silent game entry s -> s' with letter σ goes from (s, q) to (s', δ(q, σ)) and carries the
acceptance marks of the automaton edge δ(q, σ); a silent entry goes to (s', q) with no marks.
Acceptance therefore lives on product entries (transitions). Owners, choices and actions are the
game's: product row r copies game row ``base_row[r]`` and product entry e copies game entry
``base_entry[e]``.

Built fully vectorised: every (game entry, automaton state) pair of the complete product is
computed with one table lookup, the reachable part is found with one breadth-first search
(``scipy.sparse.csgraph.breadth_first_order``) and renumbered in that order.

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
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order

from secplan.models.game import SILENT, Game
from secplan.models.sparse import SparseLayout

from secplan.verify.automata.dra import DRA

__all__ = ["ProductIndex", "Product", "build_product"]


@dataclass(frozen=True, eq=False)
class ProductIndex:
    """Encodes and decodes product states; the only place that knows the layout.

    Product state ``n`` is the pair ``(game_state[n], aut_state[n])``; ``table[s, q]`` is the
    product state of the pair, or -1 when the pair is not reachable. States are numbered in
    breadth-first order from the initial pairs.

    Examples
    --------
    >>> idx = ProductIndex(np.array([0, 1]), np.array([0, 0]), np.array([[0, -1], [1, -1]]))
    >>> idx.encode(1, 0), idx.decode(1), idx.encode(1, 1)
    (1, (1, 0), -1)
    """

    game_state: NDArray[np.int64]
    aut_state: NDArray[np.int64]
    table: NDArray[np.int64]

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
    """The reachable product game, in the same sparse layout as :class:`models.game.Game`.

    Attributes
    ----------
    game, dra : the factors
    index : ProductIndex
    owner : int8 (N,)
    row_start : int64 (N+1,)   choices of product state n are rows row_start[n]:row_start[n+1]
    entry_start : int64 (R+1,)
    successor : int64 (E,)
    probability : float64 (E,)
    marks : int64 (E,)         acceptance marks of every entry (bit 2i: C_i, bit 2i+1: B_i)
    base_row : int64 (R,)      the game choice of every product row
    base_entry : int64 (E,)    the game entry of every product entry
    initial : int64            product states of (game initial state, automaton initial state)
    """

    game: Game
    dra: DRA
    index: ProductIndex
    owner: NDArray[np.int8]
    row_start: NDArray[np.int64]
    entry_start: NDArray[np.int64]
    successor: NDArray[np.int64]
    probability: NDArray[np.float64]
    marks: NDArray[np.int64]
    base_row: NDArray[np.int64]
    base_entry: NDArray[np.int64]
    initial: NDArray[np.int64]

    @property
    def num_pairs(self) -> int:
        return self.dra.num_pairs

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
        record it, so a strategy is never applied to a differently numbered product."""
        h = hashlib.sha256(self.game.digest().encode())
        for arr in (self.owner, self.row_start, self.entry_start, self.successor, self.probability, self.marks,
                    self.base_row, self.index.game_state, self.index.aut_state, self.initial):
            h.update(np.ascontiguousarray(arr).tobytes())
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


def build_product(game: Game, dra: DRA, initial: NDArray[np.int64] | None = None) -> Product:
    """The reachable product of ``game`` and ``dra`` from ``initial`` game states (default: the
    game's initial states) with the automaton in its initial state.

    Pass ``initial=np.arange(game.num_states)`` to reach every (state, q) pair the automaton can
    be in from anywhere, as learning from random starts needs.

    Examples
    --------
    >>> from secplan.models.game import GameBuilder, Owner
    >>> from secplan.verify.automata.dra import Edge, inf_bit
    >>> b = GameBuilder(ap=["p"]); s = b.add_state(Owner.NATURE)
    >>> b.add_choice(s, "go", {s: 1.0}, letter={"p"})
    >>> a = DRA(("p",), 0, 1, ((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
    >>> P = build_product(b.build(), a)
    >>> P.num_states, P.marks.tolist()
    (1, [2])
    """
    S, Q = game.num_states, dra.num_states
    dst_tab, mark_tab = dra.tabulate(game.letters)  # (Q, L)
    E = game.num_entries
    # complete product, entry-major: entry e from (s, q) is (e, q)
    letter = game.letter.astype(np.int64)
    silent = letter == SILENT
    lsafe = np.where(silent, 0, letter)
    qs = np.arange(Q, dtype=np.int64)
    if dst_tab.shape[1] == 0:
        dst_q = np.broadcast_to(qs, (E, Q)).copy()
        mark_q = np.zeros((E, Q), dtype=np.int64)
    else:
        dst_q = np.where(silent[:, None], qs[None, :], dst_tab.T[lsafe])  # (E, Q)
        mark_q = np.where(silent[:, None], 0, mark_tab.T[lsafe])
    src_state = game.choice_state[game.entry_choice]  # (E,)
    # reachability over the complete product graph of (s, q) pairs, node id s * Q + q
    src_node = (src_state[:, None] * Q + qs[None, :]).ravel()
    dst_node = (game.successor[:, None] * Q + dst_q).ravel()
    # every entry is an edge, probability-0 ones too: the product keeps all entries of a kept
    # row, so their targets must exist (the analyses ignore probability-0 entries)
    # one BFS from a virtual root (node 0) joined to every initial pair; real nodes shifted by 1
    init_states = game.initial if initial is None else np.atleast_1d(np.asarray(initial, dtype=np.int64))
    if init_states.size == 0:
        raise ValueError("build_product: no initial game state given")
    bad = (init_states < 0) | (init_states >= S)
    if bad.any():
        raise ValueError(f"build_product: initial game state {int(init_states[bad][0])} is out of range 0..{S - 1}")
    root = init_states * Q + dra.initial
    roots = np.unique(root)
    rows = np.concatenate([src_node + 1, np.zeros(roots.size, dtype=np.int64)])
    cols = np.concatenate([dst_node + 1, roots + 1])
    graph = csr_matrix((np.ones(rows.size, dtype=np.float32), (rows, cols)), shape=(S * Q + 1, S * Q + 1))
    order = breadth_first_order(graph, 0, directed=True, return_predecessors=False)[1:] - 1
    order = order.astype(np.int64)
    N = order.size
    table = np.full(S * Q, -1, dtype=np.int64)
    table[order] = np.arange(N, dtype=np.int64)
    gs, qa = order // Q, order % Q
    # rows of product state n are the rows of its game state, in order
    nrows = np.diff(game.row_start)[gs]
    row_start = np.concatenate([[0], np.cumsum(nrows)]).astype(np.int64)
    first = game.row_start[gs]
    base_row = (np.repeat(first - row_start[:-1], nrows) + np.arange(int(row_start[-1]))).astype(np.int64)
    row_q = np.repeat(qa, nrows)
    nent = np.diff(game.entry_start)[base_row]
    entry_start = np.concatenate([[0], np.cumsum(nent)]).astype(np.int64)
    efirst = game.entry_start[base_row]
    base_entry = (np.repeat(efirst - entry_start[:-1], nent) + np.arange(int(entry_start[-1]))).astype(np.int64)
    entry_q = np.repeat(row_q, nent)
    succ_node = game.successor[base_entry] * Q + dst_q[base_entry, entry_q]
    successor = table[succ_node]
    if np.any(successor < 0):  # pragma: no cover - cannot happen: every entry was explored
        raise AssertionError("product successor outside the reachable set")
    marks = mark_q[base_entry, entry_q].astype(np.int64)
    index = ProductIndex(gs, qa, table.reshape(S, Q))
    prod_init = table[root]
    arrays = dict(
        owner=game.owner[gs].astype(np.int8),
        row_start=row_start,
        entry_start=entry_start,
        successor=successor.astype(np.int64),
        probability=game.probability[base_entry].astype(np.float64),
        marks=marks,
        base_row=base_row,
        base_entry=base_entry,
        initial=prod_init.astype(np.int64),
    )
    for a in list(arrays.values()) + [gs, qa, index.table]:
        a.setflags(write=False)
    return Product(game=game, dra=dra, index=index, **arrays)
