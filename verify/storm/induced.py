"""The MDP a fixed strategy induces, over post-letter nodes, for Storm to check with the
ORIGINAL LTL formula (this module builds it with numpy; :mod:`secplan.verify.storm.bridge` hands it to Storm).

Letters live on game entries, not on states, and silent entries must not advance the formula's
time (DESIGN §3: LTL's X steps from round to round). So the Storm model is built over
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

from secplan.models.game import SILENT, Owner
from secplan.models.sparse import SparseLayout
from secplan.verify.problem.product import Product
from secplan.verify.problem.strategies import validate_strategy

__all__ = ["StormBridgeError", "InducedMDP", "induced_mdp"]


class StormBridgeError(ValueError):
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
    Raises :class:`_NotSimple` where it does not apply (the caller falls back to the loop)."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import breadth_first_order

    decider = Owner.ATTACKER if fixed == Owner.CONTROLLER else Owner.CONTROLLER
    N = product.num_states
    rs = np.asarray(product.row_start, dtype=np.int64)
    es = np.asarray(product.entry_start, dtype=np.int64)
    succ = np.asarray(product.successor, dtype=np.int64)
    prob = np.asarray(product.probability, dtype=np.float64)
    letter = np.asarray(product.letter, dtype=np.int64)
    owner = np.asarray(product.owner)
    is_dec = owner == decider
    rel_first = rs[:-1] + np.where(owner == fixed, strat, 0)
    rel_cnt = np.where(is_dec, np.diff(rs), 1)

    def entries_of(rows):  # entries (p > 0) of rows, and the position of their row
        cnt = es[rows + 1] - es[rows]
        e = _ranges(es[rows], cnt)
        pos = np.repeat(np.arange(rows.size, dtype=np.int64), cnt)
        keep = prob[e] > 0
        return e[keep], pos[keep]

    # the states the loop visits: reachable from the pre-states through the rows that count
    rows_all = _ranges(rel_first, rel_cnt)
    e_all, pos_all = entries_of(rows_all)
    src = np.repeat(np.arange(N, dtype=np.int64), rel_cnt)[pos_all]
    src = np.concatenate([src, np.full(pre.size, N, dtype=np.int64)])
    dst = np.concatenate([succ[e_all], pre])
    g = csr_matrix((np.ones(src.size, dtype=np.int8), (src, dst)), shape=(N + 1, N + 1))
    need = np.zeros(N + 1, dtype=bool)
    need[breadth_first_order(g, N, directed=True, return_predecessors=False)] = True
    need = need[:N]
    del g, src, dst
    # silent height of every needed state (the game has no silent cycle)
    sil = letter[e_all] == SILENT
    s_from = np.repeat(np.arange(N, dtype=np.int64), rel_cnt)[pos_all[sil]]
    s_to = succ[e_all[sil]]
    del rows_all, e_all, pos_all, sil
    height = np.zeros(N, dtype=np.int64)
    for _ in range(N + 1):
        h2 = np.zeros(N, dtype=np.int64)
        np.maximum.at(h2, s_from, height[s_to] + 1)
        if np.array_equal(h2, height):
            break
        height = h2
    else:  # pragma: no cover - a silent cycle
        raise _NotSimple("silent cycle")
    del s_from, s_to, h2

    mk = np.asarray(product.marks, dtype=np.int64) if mark_labels else None
    opt_first = np.full(N, -1, dtype=np.int64)
    nopt = np.zeros(N, dtype=np.int64)
    O_start = [np.zeros(1, dtype=np.int64)]
    O_key: list[NDArray[np.int64]] = []
    O_val: list[NDArray[np.float64]] = []
    n_opts = 0
    n_ents = 0
    o_start = O_start[0]
    o_key = np.zeros(0, dtype=np.int64)
    o_val = np.zeros(0, dtype=np.float64)
    for h in range(int(height[need].max(initial=0)) + 1):
        L = np.flatnonzero(need & (height == h))
        if L.size == 0:
            continue
        rows = _ranges(rel_first[L], rel_cnt[L])
        row_state = np.repeat(L, rel_cnt[L])
        e, pos = entries_of(rows)
        sil = letter[e] == SILENT
        le, lpos = e[~sil], pos[~sil]
        se, spos = e[sil], pos[sil]
        kid = succ[se]
        multi = nopt[kid] > 1
        per_row_multi = np.bincount(spos[multi], minlength=rows.size)
        if per_row_multi.max(initial=0) > 1:
            raise _NotSimple("a row reaches two decisions")
        combos = np.ones(rows.size, dtype=np.int64)
        combos[spos[multi]] = nopt[kid[multi]]
        C = int(combos.sum())
        cand_row = np.repeat(np.arange(rows.size, dtype=np.int64), combos)
        cand_first = np.cumsum(combos) - combos  # first candidate of every row
        cand_j = np.arange(C, dtype=np.int64) - cand_first[cand_row]
        # lettered terms: every candidate of a row gets the row's lettered entries
        lcnt = np.bincount(lpos, minlength=rows.size)
        lstart = np.cumsum(lcnt) - lcnt
        t_cand_l = np.repeat(np.arange(C, dtype=np.int64), lcnt[cand_row])
        li = _ranges(lstart[cand_row], lcnt[cand_row])
        le_c = le[li]
        key_l = (succ[le_c] * key.letters + letter[le_c]) * key.marks + (mk[le_c] if mk is not None else 0)
        val_l = prob[le_c]
        # silent terms: for every candidate and silent entry of its row, the kid's decision
        scnt = np.bincount(spos, minlength=rows.size)
        sstart = np.cumsum(scnt) - scnt
        sc_cand = np.repeat(np.arange(C, dtype=np.int64), scnt[cand_row])
        si = _ranges(sstart[cand_row], scnt[cand_row])
        opt = opt_first[kid[si]] + np.where(multi[si], cand_j[sc_cand], 0)
        olen = o_start[opt + 1] - o_start[opt]
        oi = _ranges(o_start[opt], olen)
        t_cand_s = np.repeat(sc_cand, olen)
        key_s = o_key[oi]
        val_s = np.repeat(prob[se[si]], olen) * o_val[oi]
        # in the loop's order: a candidate's lettered terms (entry order), then its silent kids
        # (entry order), each kid's decision in its (sorted) key order -- already so per block
        t_cand = np.concatenate([t_cand_l, t_cand_s])
        phase = np.concatenate([np.zeros(t_cand_l.size, dtype=np.int8), np.ones(t_cand_s.size, dtype=np.int8)])
        order = np.lexsort((phase, t_cand))  # stable: keeps the in-block order
        t_cand, t_key = t_cand[order], np.concatenate([key_l, key_s])[order]
        t_val = np.concatenate([val_l, val_s])[order]
        del key_l, val_l, key_s, val_s, phase, order, li, si, oi
        g_order = np.lexsort((t_key, t_cand))
        gc, gk = t_cand[g_order], t_key[g_order]
        new_group = np.ones(gc.size, dtype=bool)
        new_group[1:] = (gc[1:] != gc[:-1]) | (gk[1:] != gk[:-1])
        gid = np.cumsum(new_group) - 1
        inverse = np.empty_like(gid)
        inverse[g_order] = gid
        G = int(gid[-1]) + 1 if gid.size else 0
        # sequential, in term order (float64: numpy's stubs type every bincount as int)
        c_val: NDArray[np.float64] = np.bincount(inverse, weights=t_val, minlength=G)  # type: ignore[assignment]
        c_key = gk[new_group]
        c_cand = gc[new_group]
        c_len = np.bincount(c_cand, minlength=C)
        c_start = np.concatenate([[0], np.cumsum(c_len)])
        # exact deduplication of the candidates of every state (first occurrence kept)
        c_state = row_state[cand_row]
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
        keep = np.flatnonzero(~dup)
        k_state = c_state[keep]
        cnt = np.bincount(k_state, minlength=N)[L]
        if cnt.max(initial=0) > max_options:
            raise _NotSimple("too many decisions")  # the loop raises its own error
        nopt[L] = cnt
        opt_first[L] = n_opts + np.cumsum(cnt) - cnt
        ki = _ranges(c_start[keep], c_len[keep])
        O_key.append(c_key[ki])
        O_val.append(c_val[ki])
        O_start.append(n_ents + np.cumsum(c_len[keep]))
        n_opts += keep.size
        n_ents += ki.size
        o_start = np.concatenate(O_start)
        o_key = np.concatenate(O_key)
        o_val = np.concatenate(O_val)
        O_start, O_key, O_val = [o_start], [o_key], [o_val]

    # BFS over post-letter nodes, level by level (= the loop's FIFO order)
    o_len = np.diff(o_start)
    ukeys, o_c = np.unique(o_key, return_inverse=True)
    node_of = np.full(ukeys.size, -1, dtype=np.int64)
    per_state = key.letters * key.marks
    levels = []
    frontier = pre
    next_id = pre.size
    while frontier.size:
        oi = _ranges(opt_first[frontier], nopt[frontier])
        c = o_c[_ranges(o_start[oi], o_len[oi])]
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
    rest, node_marks = np.divmod(nodes, key.marks)
    n_state, n_letter = np.divmod(rest, key.letters)
    node_state = np.concatenate([pre, n_state])
    node_letter = np.concatenate([np.full(pre.size, -1, dtype=np.int64), n_letter])
    node_marks = np.concatenate([np.zeros(pre.size, dtype=np.int64), node_marks])
    k = nopt[node_state]
    rows_start = np.concatenate([[0], np.cumsum(k)])
    oi = _ranges(opt_first[node_state], k)
    ent_start = np.concatenate([[0], np.cumsum(o_len[oi])])
    ei = _ranges(o_start[oi], o_len[oi])
    cols = node_of[o_c[ei]]
    choice = np.repeat(np.arange(oi.size, dtype=np.int64), o_len[oi])
    srt = np.lexsort((cols, choice))
    return rows_start, ent_start, cols[srt], o_val[ei][srt], node_state, node_letter, node_marks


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
