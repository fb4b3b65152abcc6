"""The MDP a fixed strategy induces, over post-letter nodes, for Storm to check with the
ORIGINAL LTL formula (this module builds it with numpy; :mod:`secplan.verify.storm.bridge` hands it to Storm).

Letters live on game entries, not on states, and silent entries must not advance the formula's
time (docs/semantics.md §2: LTL's X steps from round to round). So the Storm model is built over
**post-letter** nodes ``(n, l)``: product state ``n`` entered by a lettered entry with letter
``l``, labelled with the propositions of ``l``. A Storm choice at ``(n, l)`` is one *composite
decision* of the deciding player along the silent fragment that starts at ``n``: the fixed
player's moves follow its strategy, nature's silent branches are composed, and every
combination of the deciding player's choices at the fragment's decision nodes (one per node of
the fragment's tree unfolding, so a choice may depend on the silent outcomes before it) is one
Storm choice leading to the distribution over the next lettered entries. For the grid games
(controller silent -> attacker silent -> nature lettered) a fragment has one decision, so the
Storm choices are exactly the attacker's actions. Silent fragments are finite trees because the
game has no silent cycle; more than ``max_options`` composite decisions in one fragment raise
:class:`StormBridgeError` instead of building a huge model.

Equivalence: a run of the product under the fixed strategy emits the word l1 l2 ... of its
lettered entries, and the product's automaton reads exactly those letters; the Storm run from
the pre-state of ``n0`` visits ``(n1, l1) (n2, l2) ...`` whose labels are that word. Schedulers
of the two models correspond (a composite decision is a scheduler on one fragment), so
``P_opt[X phi]`` at the unlabelled pre-state of ``n0`` equals the optimum of ``phi`` from
``n0`` -- comparable with our value at product states whose automaton state is the initial one.

References
----------
Hensel, Junges, Katoen, Quatmann, Volk, "The probabilistic model checker Storm", STTT 2022;
stormpy 2.0 (``SparseMatrixBuilder``, ``SparseMdp``, ``model_checking``).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from secplan.errors import InputError
from secplan.models.game import SILENT, Owner
from secplan.models.sparse import SparseLayout
from secplan.verify.problem.product import Product
from secplan.verify.problem.strategies import validate_strategy

__all__ = ["StormBridgeError", "InducedMDP", "induced_mdp"]


class StormBridgeError(InputError):
    """The induced MDP cannot be handed to Storm faithfully (or Storm refused it)."""


@dataclass(frozen=True, eq=False)
class InducedMDP(SparseLayout):
    """The post-letter MDP of a fixed strategy, as plain arrays (Storm's layout).

    Attributes
    ----------
    row_start, entry_start, successor, probability : the sparse MDP (columns sorted per row)
    node_state : int64 (M,)
        Product state of every Storm state.
    node_letter : int64 (M,)
        Letter index (into ``game.letters``) of every Storm state; -1 for the pre-states.
    pre_state : int64 (N,)
        The Storm pre-state of every checked product state, -1 elsewhere.
    labels : dict str -> bool (M,)
    """

    row_start: NDArray[np.int64]
    entry_start: NDArray[np.int64]
    successor: NDArray[np.int64]
    probability: NDArray[np.float64]
    node_state: NDArray[np.int64]
    node_letter: NDArray[np.int64]
    pre_state: NDArray[np.int64]
    labels: dict[str, NDArray[np.bool_]]


def _default_states(product: Product) -> NDArray[np.bool_]:
    return product.index.aut_state == product.dra.initial


@dataclass(frozen=True)
class _NodeKey:
    """A post-letter node of the induced MDP as one int: the product state entered, the letter
    of the entry (of ``letters`` many) and, with mark labels, its marks (of ``marks`` many)."""

    letters: int
    marks: int

    def pack(self, state: int, letter: int, marks: int = 0) -> int:
        return (state * self.letters + letter) * self.marks + marks

    def unpack(self, key: int) -> tuple[int, int, int]:
        """(state, letter, marks) of a key."""
        rest, marks = divmod(key, self.marks)
        state, letter = divmod(rest, self.letters)
        return state, letter, marks


_Options = list[tuple[tuple[int, ...], tuple[float, ...]]]  # per decision: (node keys, probabilities)


class _Decisions:
    """The decisions of the deciding player from every product state, through silent fragments:
    per state a list of distributions over post-letter node keys (deduplicated, memoised)."""

    def __init__(self, product: Product, strat: NDArray[np.int64], fixed: Owner, key: _NodeKey,
                 mark_labels: bool, max_options: int) -> None:
        self.fixed = fixed
        self.decider = Owner.ATTACKER if fixed == Owner.CONTROLLER else Owner.CONTROLLER
        self.strat, self.key, self.mark_labels, self.max_options = strat, key, mark_labels, max_options
        self.letter = product.letter.astype(np.int64)
        self.mk = product.marks.astype(np.int64)
        self.owner = product.owner
        self.rs, self.es = product.row_start, product.entry_start
        self.succ, self.prob = product.successor, product.probability
        self.memo: dict[int, _Options] = {}

    def row_options(self, r: int) -> list[dict[int, float]]:
        """The distributions over node keys that row ``r`` can lead to (one per combination of
        decisions in the silent fragments it enters)."""
        base: dict[int, float] = {}
        kids: list[tuple[float, _Options]] = []
        for e in range(int(self.es[r]), int(self.es[r + 1])):
            p = float(self.prob[e])
            if p <= 0:
                continue
            t = int(self.succ[e])
            if self.letter[e] == SILENT:
                kids.append((p, self.options(t)))
            else:
                key = self.key.pack(t, int(self.letter[e]), int(self.mk[e]) if self.mark_labels else 0)
                base[key] = base.get(key, 0.0) + p
        if not kids:
            return [base]
        count = 1
        for _, opts in kids:
            count *= len(opts)
        if count > self.max_options:
            raise StormBridgeError(f"a silent fragment at product state {int(np.searchsorted(self.rs, r, side='right') - 1)} "
                                   f"has more than {self.max_options} composite decisions")
        out = []
        for combo in itertools.product(*[opts for _, opts in kids]):
            d = dict(base)
            for (p, _), (keys, ps) in zip(kids, combo):
                for k, q in zip(keys, ps):
                    d[k] = d.get(k, 0.0) + p * q
            out.append(d)
        return out

    def options(self, m: int) -> _Options:
        """The distinct decisions at product state ``m``: all rows of the decider, the fixed
        player's chosen row, nature's row."""
        got = self.memo.get(m)
        if got is not None:
            return got
        lo = int(self.rs[m])
        rows: Sequence[int]
        if self.owner[m] == self.decider:
            rows = range(lo, int(self.rs[m + 1]))
        elif self.owner[m] == self.fixed:
            rows = [lo + int(self.strat[m])]
        else:
            rows = [lo]
        res: _Options = []
        seen = set()
        for r in rows:
            for d in self.row_options(r):
                keys = tuple(sorted(d))
                item = (keys, tuple(d[k] for k in keys))
                if item not in seen:
                    seen.add(item)
                    res.append(item)
        if len(res) > self.max_options:
            raise StormBridgeError(f"product state {m} has more than {self.max_options} composite decisions")
        self.memo[m] = res
        return res


def _explore(pre: NDArray[np.int64], decisions: _Decisions, key: _NodeKey):
    """Storm's states in order: the pre-states of the checked states, then the post-letter nodes
    in BFS order; returns the sparse arrays and (state, letter, marks) of every node."""
    node_id: dict[int, int] = {}
    node_state = [int(n) for n in pre]
    node_letter = [-1] * pre.size
    node_marks = [0] * pre.size
    queue: list[int] = []  # product state of every post-letter node, in order
    rows_start = [0]
    ent_start = [0]
    cols: list[int] = []
    vals: list[float] = []

    def node(k: int) -> int:
        i = node_id.get(k)
        if i is None:
            i = len(node_state)
            node_id[k] = i
            state, letter, marks = key.unpack(k)
            node_state.append(state)
            node_letter.append(letter)
            node_marks.append(marks)
            queue.append(state)
        return i

    def emit(m: int) -> None:
        for keys, ps in decisions.options(m):
            ids = [node(k) for k in keys]
            order = np.argsort(ids, kind="stable")
            acc: dict[int, float] = {}
            for j in order:
                acc[ids[j]] = acc.get(ids[j], 0.0) + ps[j]
            for c, v in acc.items():
                cols.append(c)
                vals.append(v)
            ent_start.append(len(cols))
        rows_start.append(len(ent_start) - 1)

    for n in pre:
        emit(int(n))
    qi = 0
    while qi < len(queue):
        emit(queue[qi])
        qi += 1
    return rows_start, ent_start, cols, vals, node_state, node_letter, node_marks


class _NotSimple(Exception):
    """The vectorised exploration does not apply here (:func:`_explore_vectorised`)."""


def _ranges(starts: NDArray[np.int64], counts: NDArray[np.int64]) -> NDArray[np.int64]:
    """The concatenated index ranges ``starts[i] : starts[i] + counts[i]``."""
    counts = np.asarray(counts, dtype=np.int64)
    total = int(counts.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    ends = np.cumsum(counts)
    return np.arange(total, dtype=np.int64) + np.repeat(np.asarray(starts, dtype=np.int64) - (ends - counts), counts)


_H1, _H2, _H3 = np.uint64(0x9E3779B97F4A7C15), np.uint64(0xC2B2AE3D27D4EB4F), np.uint64(0x165667B19E3779F9)


def _explore_vectorised(product: Product, strat: NDArray[np.int64], fixed: Owner, pre: NDArray[np.int64],
                        key: _NodeKey, mark_labels: bool, max_options: int):
    """:func:`_explore` with numpy, for games where every row of the explored part has at most
    one silent entry leading to a state with several decisions (e.g. the grid games:
    controller silent -> attacker silent -> nature lettered). Same arrays as the loop, bit for
    bit: every distribution is summed in the loop's order (``np.bincount`` adds in input order),
    decisions are deduplicated exactly, node ids follow the loop's BFS order level by level.
    Raises :class:`_NotSimple` where it does not apply (the caller falls back to the loop).

    Four phases, each a function: the states the loop visits and their silent heights
    (:func:`_needed_states_and_heights`), their decisions height by height
    (:func:`_options_by_height`), the BFS numbering of the post-letter nodes
    (:func:`_bfs_numbering`) and the sparse arrays (:func:`_assemble`)."""
    flat = _Flat.of(product, strat, fixed)
    need, height = _needed_states_and_heights(flat, pre)
    marks = np.asarray(product.marks, dtype=np.int64) if mark_labels else None
    table = _options_by_height(flat, need, height, key, marks, max_options)
    nodes, entry_node = _bfs_numbering(table, pre, key)
    return _assemble(table, pre, key, nodes, entry_node)


@dataclass(frozen=True, eq=False)
class _Flat:
    """The product's arrays as int64/float64, and the rows the exploration follows: per state
    ``rel_cnt`` rows from ``rel_first`` (all rows of the deciding player, the fixed player's
    chosen row, nature's one row)."""

    es: NDArray[np.int64]
    succ: NDArray[np.int64]
    prob: NDArray[np.float64]
    letter: NDArray[np.int64]
    rel_first: NDArray[np.int64]
    rel_cnt: NDArray[np.int64]

    @classmethod
    def of(cls, product: Product, strat: NDArray[np.int64], fixed: Owner) -> _Flat:
        decider = Owner.ATTACKER if fixed == Owner.CONTROLLER else Owner.CONTROLLER
        rs = np.asarray(product.row_start, dtype=np.int64)
        owner = np.asarray(product.owner)
        return cls(
            es=np.asarray(product.entry_start, dtype=np.int64),
            succ=np.asarray(product.successor, dtype=np.int64),
            prob=np.asarray(product.probability, dtype=np.float64),
            letter=np.asarray(product.letter, dtype=np.int64),
            rel_first=rs[:-1] + np.where(owner == fixed, strat, 0),
            rel_cnt=np.where(owner == decider, np.diff(rs), 1),
        )

    @property
    def num_states(self) -> int:
        return self.rel_first.size

    def entries_of(self, rows: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """The entries with p > 0 of ``rows``, and the position (in ``rows``) of their row."""
        cnt = self.es[rows + 1] - self.es[rows]
        e = _ranges(self.es[rows], cnt)
        pos = np.repeat(np.arange(rows.size, dtype=np.int64), cnt)
        keep = self.prob[e] > 0
        return e[keep], pos[keep]


def _needed_states_and_heights(flat: _Flat, pre: NDArray[np.int64]) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
    """The states the loop visits (reachable from the pre-states ``pre`` through the rows that
    count), and the silent height of every state: 0 without silent entries, else one more than
    its highest silent successor. Raises :class:`_NotSimple` on a silent cycle."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import breadth_first_order

    N = flat.num_states
    rows_all = _ranges(flat.rel_first, flat.rel_cnt)
    e_all, pos_all = flat.entries_of(rows_all)
    row_state = np.repeat(np.arange(N, dtype=np.int64), flat.rel_cnt)[pos_all]
    src = np.concatenate([row_state, np.full(pre.size, N, dtype=np.int64)])
    dst = np.concatenate([flat.succ[e_all], pre])
    g = csr_matrix((np.ones(src.size, dtype=np.int8), (src, dst)), shape=(N + 1, N + 1))
    need = np.zeros(N + 1, dtype=bool)
    need[breadth_first_order(g, N, directed=True, return_predecessors=False)] = True
    sil = flat.letter[e_all] == SILENT
    s_from = row_state[sil]
    s_to = flat.succ[e_all[sil]]
    height = np.zeros(N, dtype=np.int64)
    for _ in range(N + 1):
        h2 = np.zeros(N, dtype=np.int64)
        np.maximum.at(h2, s_from, height[s_to] + 1)
        if np.array_equal(h2, height):
            break
        height = h2
    else:  # pragma: no cover - a silent cycle
        raise _NotSimple("silent cycle")
    return need[:N], height


@dataclass(eq=False)
class _OptionTable:
    """The distinct decisions of the explored states, flat: state ``n`` has the options
    ``first[n] : first[n] + count[n]`` (``first`` is -1 where not explored yet); option ``o``
    is the distribution ``key[start[o]:start[o + 1]]`` (node keys, sorted) with probabilities
    ``val[start[o]:start[o + 1]]``."""

    first: NDArray[np.int64]
    count: NDArray[np.int64]
    start: NDArray[np.int64]
    key: NDArray[np.int64]
    val: NDArray[np.float64]

    @classmethod
    def empty(cls, num_states: int) -> _OptionTable:
        return cls(np.full(num_states, -1, dtype=np.int64), np.zeros(num_states, dtype=np.int64),
                   np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.float64))

    def add(self, states: NDArray[np.int64], count: NDArray[np.int64], lengths: NDArray[np.int64],
            key: NDArray[np.int64], val: NDArray[np.float64]) -> None:
        """Append the options of ``states`` (``count`` each, in state order; ``lengths`` entries
        each, concatenated in ``key``/``val``)."""
        self.count[states] = count
        self.first[states] = (self.start.size - 1) + np.cumsum(count) - count
        self.start = np.concatenate([self.start, self.start[-1] + np.cumsum(lengths)])
        self.key = np.concatenate([self.key, key])
        self.val = np.concatenate([self.val, val])


def _options_by_height(flat: _Flat, need: NDArray[np.bool_], height: NDArray[np.int64], key: _NodeKey,
                       marks: NDArray[np.int64] | None, max_options: int) -> _OptionTable:
    """The distinct decisions of every needed state, in order of silent height (a state's
    silent successors are lower, so their decisions are known when it comes). Raises
    :class:`_NotSimple` where a row reaches two states with several decisions, on a hash clash
    and beyond ``max_options`` decisions (the loop then raises its own error)."""
    table = _OptionTable.empty(flat.num_states)
    for h in range(int(height[need].max(initial=0)) + 1):
        L = np.flatnonzero(need & (height == h))
        if L.size == 0:
            continue
        c_state, c_start, c_key, c_val = _level_candidates(flat, L, table, key, marks)
        keep = _first_distinct(c_state, c_start, c_key, c_val)
        c_len = np.diff(c_start)
        cnt = np.bincount(c_state[keep], minlength=flat.num_states)[L]
        if cnt.max(initial=0) > max_options:
            raise _NotSimple("too many decisions")  # the loop raises its own error
        ki = _ranges(c_start[keep], c_len[keep])
        table.add(L, cnt, c_len[keep], c_key[ki], c_val[ki])
    return table


def _level_candidates(flat: _Flat, L: NDArray[np.int64], table: _OptionTable, key: _NodeKey,
                      marks: NDArray[np.int64] | None):
    """The candidate decisions of the states ``L`` (of one silent height; the decisions of their
    silent successors are in ``table``): one per row, times the decisions of the row's silent
    successor with several. Returns the state of every candidate and the candidates'
    distributions, CSR (``start``, node ``key`` sorted per candidate, ``val``), each summed in
    the loop's order."""
    rows = _ranges(flat.rel_first[L], flat.rel_cnt[L])
    row_state = np.repeat(L, flat.rel_cnt[L])
    e, pos = flat.entries_of(rows)
    sil = flat.letter[e] == SILENT
    le, lpos = e[~sil], pos[~sil]
    se, spos = e[sil], pos[sil]
    kid = flat.succ[se]
    multi = table.count[kid] > 1
    per_row_multi = np.bincount(spos[multi], minlength=rows.size)
    if per_row_multi.max(initial=0) > 1:
        raise _NotSimple("a row reaches two decisions")
    combos = np.ones(rows.size, dtype=np.int64)
    combos[spos[multi]] = table.count[kid[multi]]
    C = int(combos.sum())
    cand_row = np.repeat(np.arange(rows.size, dtype=np.int64), combos)
    cand_first = np.cumsum(combos) - combos  # first candidate of every row
    cand_j = np.arange(C, dtype=np.int64) - cand_first[cand_row]
    # lettered terms: every candidate of a row gets the row's lettered entries
    lcnt = np.bincount(lpos, minlength=rows.size)
    lstart = np.cumsum(lcnt) - lcnt
    t_cand_l = np.repeat(np.arange(C, dtype=np.int64), lcnt[cand_row])
    le_c = le[_ranges(lstart[cand_row], lcnt[cand_row])]
    key_l = (flat.succ[le_c] * key.letters + flat.letter[le_c]) * key.marks + (marks[le_c] if marks is not None else 0)
    val_l = flat.prob[le_c]
    # silent terms: for every candidate and silent entry of its row, the kid's decision
    scnt = np.bincount(spos, minlength=rows.size)
    sstart = np.cumsum(scnt) - scnt
    sc_cand = np.repeat(np.arange(C, dtype=np.int64), scnt[cand_row])
    si = _ranges(sstart[cand_row], scnt[cand_row])
    opt = table.first[kid[si]] + np.where(multi[si], cand_j[sc_cand], 0)
    olen = table.start[opt + 1] - table.start[opt]
    oi = _ranges(table.start[opt], olen)
    t_cand_s = np.repeat(sc_cand, olen)
    key_s = table.key[oi]
    val_s = np.repeat(flat.prob[se[si]], olen) * table.val[oi]
    # in the loop's order: a candidate's lettered terms (entry order), then its silent kids
    # (entry order), each kid's decision in its (sorted) key order -- already so per block
    t_cand = np.concatenate([t_cand_l, t_cand_s])
    phase = np.concatenate([np.zeros(t_cand_l.size, dtype=np.int8), np.ones(t_cand_s.size, dtype=np.int8)])
    order = np.lexsort((phase, t_cand))  # stable: keeps the in-block order
    t_cand, t_key = t_cand[order], np.concatenate([key_l, key_s])[order]
    t_val = np.concatenate([val_l, val_s])[order]
    # sum the terms of equal (candidate, key), in term order
    g_order = np.lexsort((t_key, t_cand))
    gc, gk = t_cand[g_order], t_key[g_order]
    new_group = np.ones(gc.size, dtype=bool)
    new_group[1:] = (gc[1:] != gc[:-1]) | (gk[1:] != gk[:-1])
    gid = np.cumsum(new_group) - 1
    inverse = np.empty_like(gid)
    inverse[g_order] = gid
    G = int(gid[-1]) + 1 if gid.size else 0
    c_val = np.bincount(inverse, weights=t_val, minlength=G)  # sequential, in term order
    c_key = gk[new_group]
    c_len = np.bincount(gc[new_group], minlength=C)
    c_start = np.concatenate([[0], np.cumsum(c_len)])
    return row_state[cand_row], c_start, c_key, c_val


def _first_distinct(c_state: NDArray[np.int64], c_start: NDArray[np.int64], c_key: NDArray[np.int64],
                    c_val: NDArray[np.float64]) -> NDArray[np.int64]:
    """The candidates (CSR ``c_start``, ``c_key``, ``c_val``) that are not an exact repeat of an
    earlier candidate of the same state ``c_state``, in order. Candidates are grouped by a hash
    of their keys and values; equal hashes are then compared exactly, and a clash raises
    :class:`_NotSimple`."""
    C = c_state.size
    c_len = np.diff(c_start)
    G = c_key.size
    mix = (c_key.astype(np.uint64) * _H1) ^ (c_val.view(np.uint64) * _H2)
    with np.errstate(over="ignore"):
        mix = mix * (np.arange(G, dtype=np.uint64) - np.repeat(c_start[:-1], c_len).astype(np.uint64) + _H3)
    cs = np.concatenate([np.zeros(1, dtype=np.uint64), np.cumsum(mix, dtype=np.uint64)])
    c_hash = cs[c_start[1:]] - cs[c_start[:-1]]
    so = np.lexsort((np.arange(C), c_hash, c_len, c_state))
    same = np.zeros(C, dtype=bool)
    same[1:] = (c_state[so][1:] == c_state[so][:-1]) & (c_len[so][1:] == c_len[so][:-1]) & (c_hash[so][1:] == c_hash[so][:-1])
    run_first = so[np.maximum.accumulate(np.where(~same, np.arange(C), 0))]
    dup = np.zeros(C, dtype=bool)
    dup[so[same]] = True
    d_idx = np.flatnonzero(dup)
    if d_idx.size:
        a = _ranges(c_start[d_idx], c_len[d_idx])
        inv_so = np.empty(C, dtype=np.int64)
        inv_so[so] = np.arange(C)
        f = run_first[inv_so[d_idx]]
        b = _ranges(c_start[f], c_len[f])
        if not (np.array_equal(c_key[a], c_key[b]) and np.array_equal(c_val[a], c_val[b])):
            raise _NotSimple("hash clash")
    return np.flatnonzero(~dup)


def _bfs_numbering(table: _OptionTable, pre: NDArray[np.int64], key: _NodeKey) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The loop's BFS over post-letter nodes, level by level (= its FIFO order): the nodes'
    keys in id order (ids ``pre.size, pre.size + 1, ...``), and the node id of every entry of
    ``table`` (-1 for entries of states the BFS does not reach)."""
    o_len = np.diff(table.start)
    ukeys, o_c = np.unique(table.key, return_inverse=True)
    node_of = np.full(ukeys.size, -1, dtype=np.int64)
    per_state = key.letters * key.marks
    levels = []
    frontier = pre
    next_id = pre.size
    while frontier.size:
        oi = _ranges(table.first[frontier], table.count[frontier])
        c = o_c[_ranges(table.start[oi], o_len[oi])]
        c = c[node_of[c] < 0]
        if c.size == 0:
            break
        u, first = np.unique(c, return_index=True)
        new = u[np.argsort(first, kind="stable")]
        node_of[new] = np.arange(next_id, next_id + new.size)
        next_id += new.size
        levels.append(new)
        frontier = ukeys[new] // per_state
    nodes = ukeys[np.concatenate(levels)] if levels else np.zeros(0, dtype=np.int64)
    return nodes, node_of[o_c]


def _assemble(table: _OptionTable, pre: NDArray[np.int64], key: _NodeKey, nodes: NDArray[np.int64],
              entry_node: NDArray[np.int64]):
    """:func:`_explore`'s arrays: one Storm state per pre-state and per node (``nodes``' keys, in
    id order), with their decisions as rows and the entries' columns from ``entry_node``,
    sorted per row."""
    o_len = np.diff(table.start)
    rest, node_marks = np.divmod(nodes, key.marks)
    n_state, n_letter = np.divmod(rest, key.letters)
    node_state = np.concatenate([pre, n_state])
    node_letter = np.concatenate([np.full(pre.size, -1, dtype=np.int64), n_letter])
    node_marks = np.concatenate([np.zeros(pre.size, dtype=np.int64), node_marks])
    k = table.count[node_state]
    rows_start = np.concatenate([[0], np.cumsum(k)])
    oi = _ranges(table.first[node_state], k)
    ent_start = np.concatenate([[0], np.cumsum(o_len[oi])])
    ei = _ranges(table.start[oi], o_len[oi])
    cols = entry_node[ei]
    choice = np.repeat(np.arange(oi.size, dtype=np.int64), o_len[oi])
    srt = np.lexsort((cols, choice))
    return rows_start, ent_start, cols[srt], table.val[ei][srt], node_state, node_letter, node_marks


def _node_labels(product: Product, nl: NDArray[np.int64], nm: NDArray[np.int64] | None) -> dict[str, NDArray[np.bool_]]:
    """The propositions of every node's letter, and with marks ``nm`` the labels C0, B0, ..."""
    labels: dict[str, NDArray[np.bool_]] = {}
    letters = product.game.letters
    for a in dict.fromkeys(tuple(product.game.ap) + tuple(product.dra.ap)):
        has = np.array([a in l for l in letters] + [False], dtype=bool)  # index -1 -> False
        labels[a] = has[nl]
    if nm is not None:
        for i in range(product.num_pairs):
            for name, bit in ((f"C{i}", 2 * i), (f"B{i}", 2 * i + 1)):
                if name in labels:
                    raise StormBridgeError(f"proposition {name!r} clashes with the mark labels")
                labels[name] = ((nm >> bit) & 1).astype(bool) & (nl >= 0)
    return labels


def induced_mdp(
    product: Product,
    strategy: ArrayLike,
    fixed: Owner | int,
    states: NDArray[np.bool_] | None = None,
    max_options: int = 256,
    mark_labels: bool = False,
    method: str = "auto",
) -> InducedMDP:
    """The post-letter MDP of ``product`` with ``fixed``'s strategy applied; the other player
    decides. ``states`` (N,) bool: the product states to check (default: those with the
    automaton in its initial state); each gets an unlabelled pre-state.

    With ``mark_labels`` the nodes are also keyed by the acceptance marks of the entering
    product entry and labelled ``C0, B0, C1, ...``, so that the product's own Rabin condition can
    be checked by Storm as the LTL formula :func:`secplan.verify.storm.bridge.rabin_formula` (used for several pairs, where
    no original formula is at hand).

    ``method``: "loop" (the general exploration in Python), "vector" (numpy, for games where
    every explored row leads to at most one silent state with several decisions, as in the grid
    games; raises :class:`StormBridgeError` elsewhere) or "auto" (vector where it applies, else
    the loop). Both give the same arrays."""
    fixed = Owner(int(fixed))
    if fixed == Owner.NATURE:
        raise ValueError("fixed must be the controller or the attacker")
    strat = validate_strategy(product, strategy, fixed)
    N = product.num_states
    if states is None:
        chk = np.ones(N, dtype=bool) if mark_labels else _default_states(product)
    else:
        chk = np.asarray(states, dtype=bool)
    if chk.shape != (N,):
        raise ValueError(f"states must be a boolean array over the {N} product states")
    key = _NodeKey(len(product.game.letters), (1 << (2 * product.num_pairs)) if mark_labels else 1)
    if method not in ("auto", "loop", "vector"):
        raise ValueError(f"method must be 'auto', 'loop' or 'vector', not {method!r}")
    pre = np.flatnonzero(chk).astype(np.int64)
    out = None
    if method != "loop":
        try:
            out = _explore_vectorised(product, strat, fixed, pre, key, mark_labels, max_options)
        except _NotSimple as exc:
            if method == "vector":
                raise StormBridgeError(f"the vectorised exploration does not apply: {exc}") from None
    if out is None:
        decisions = _Decisions(product, strat, fixed, key, mark_labels, max_options)
        out = _explore(pre, decisions, key)
    rows_start, ent_start, cols, vals, node_state, node_letter, node_marks = out
    nl = np.asarray(node_letter, dtype=np.int64)
    labels = _node_labels(product, nl, np.asarray(node_marks, dtype=np.int64) if mark_labels else None)
    pre_state = np.full(N, -1, dtype=np.int64)
    pre_state[pre] = np.arange(pre.size, dtype=np.int64)
    return InducedMDP(
        np.asarray(rows_start, dtype=np.int64),
        np.asarray(ent_start, dtype=np.int64),
        np.asarray(cols, dtype=np.int64),
        np.asarray(vals, dtype=np.float64),
        np.asarray(node_state, dtype=np.int64),
        nl,
        pre_state,
        labels,
    )
