"""Minimisation of DRAs by bisimulation (partition refinement), plus language-preserving cleanups.

* :func:`trim` keeps the states reachable from the initial state.
* :func:`strip_transient_marks` removes the marks of edges that leave their strongly connected
  component: such an edge is taken at most once on a run, so its marks cannot influence a Rabin
  condition (which looks only at edges taken infinitely often).
* :func:`drop_useless_pairs` removes pairs whose B set is contained in their C set, and pairs
  subsumed by another pair (a smaller C and a larger B).
* :func:`normalise_scc_tables` rewrites the marks per strongly connected component S: if some
  pair accepts every cycle of S, every pair accepts S; a pair that accepts no cycle of S gets
  C ⊇ S; then pairs that are *alive* (accept some but not all cycles) in disjoint sets of SCCs
  are merged into one pair. This lets weak (obligation) disjuncts and disjuncts that exclude
  each other share one pair.
* :func:`clear_dead_marks_tables` (the last step of :func:`minimise`) removes the marks of pair
  i inside every SCC where pair i accepts no cycle.
* :func:`minimise` applies these, then merges states by the coarsest bisimulation that
  respects marks: states q, q' are equivalent iff for every letter their edges carry the same
  marks and lead to equivalent states (Moore's partition refinement on the letter table). Runs of
  equivalent states see the same marks, so the language is preserved.

References
----------
Moore, *Gedanken-experiments on sequential machines*, 1956 (partition refinement); Baier and
Katoen, *Principles of Model Checking*, Section 7.3 (bisimulation quotients); Tarjan, *Depth-first
search and linear graph algorithms*, SIAM J. Comput. 1972 (strongly connected components).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from secplan.verify.automata.dra import DRA, AutomatonError, fin_bit, inf_bit

__all__ = ["graph_scc", "trim", "strip_transient_marks", "drop_useless_pairs", "minimise", "minimise_tables", "normalise_scc_tables", "clear_dead_marks_tables"]


def _rebuild(dra: DRA, dst: np.ndarray, marks: np.ndarray, initial: int, num_pairs: int | None = None) -> DRA:
    return DRA.from_table(dra.ap, dst, marks, initial, dra.num_pairs if num_pairs is None else num_pairs, dra.name)


def _table(dra: DRA) -> tuple[np.ndarray, np.ndarray]:
    dst, marks = dra.code_table()
    if (dst < 0).any():
        raise AutomatonError("minimisation needs a complete automaton; call complete() first")
    return dst, marks


def _reachable(dst: np.ndarray, initial: int) -> np.ndarray:
    if dst.size <= 20_000:
        rows = dst.tolist()
        mark = [False] * dst.shape[0]
        mark[initial] = True
        todo = [initial]
        while todo:
            q = todo.pop()
            for x in rows[q]:
                if not mark[x]:
                    mark[x] = True
                    todo.append(x)
        return np.array(mark, dtype=bool)
    seen = np.zeros(dst.shape[0], dtype=bool)
    seen[initial] = True
    frontier = [initial]
    while frontier:
        nxt = np.unique(dst[frontier].ravel())
        nxt = nxt[~seen[nxt]]
        seen[nxt] = True
        frontier = nxt.tolist()
    return seen


def _tarjan(n: int, adj: list[list[int]]) -> np.ndarray:
    """Strong component label of every state (iterative Tarjan; labels in reverse topological
    order of discovery)."""
    index = [-1] * n
    low = [0] * n
    on = [False] * n
    comp = [-1] * n
    stack: list[int] = []
    counter = 0
    ncomp = 0
    for root in range(n):
        if index[root] >= 0:
            continue
        work = [(root, 0)]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on[root] = True
        while work:
            v, i = work[-1]
            nbrs = adj[v]
            if i < len(nbrs):
                work[-1] = (v, i + 1)
                w = nbrs[i]
                if index[w] < 0:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on[w] = True
                    work.append((w, 0))
                elif on[w] and index[w] < low[v]:
                    low[v] = index[w]
                continue
            work.pop()
            if work:
                u = work[-1][0]
                if low[v] < low[u]:
                    low[u] = low[v]
            if low[v] == index[v]:
                while True:
                    w = stack.pop()
                    on[w] = False
                    comp[w] = ncomp
                    if w == v:
                        break
                ncomp += 1
    return np.array(comp, dtype=np.int64)


def graph_scc(n: int, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Strongly connected component id of each of the ``n`` nodes of the graph with edges
    ``src[i] -> dst[i]`` (scipy's for large graphs, Tarjan's on adjacency sets for small ones)."""
    if n > 5000:
        g = csr_matrix((np.ones(src.shape[0], dtype=np.int8), (src, dst)), shape=(n, n))
        return connected_components(g, directed=True, connection="strong")[1]
    if src.shape[0] > 1000:
        keys = np.unique(src.astype(np.int64) * n + dst)
        src, dst = keys // n, keys % n
    adj_sets: list[set[int]] = [set() for _ in range(n)]
    for a, b in zip(src.tolist(), dst.tolist()):
        adj_sets[a].add(b)
    return _tarjan(n, [list(x) for x in adj_sets])


def _scc(dst: np.ndarray) -> np.ndarray:
    n = dst.shape[0]
    return graph_scc(n, np.repeat(np.arange(n), dst.shape[1]), dst.ravel())


# -- table-level operations: (dst, marks, initial, num_pairs) -> same ------------------------------
Tables = tuple[np.ndarray, np.ndarray, int, int]


def trim_tables(dst: np.ndarray, marks: np.ndarray, initial: int, num_pairs: int) -> Tables:
    keep = _reachable(dst, initial)
    if keep.all():
        return dst, marks, initial, num_pairs
    new = np.cumsum(keep) - 1
    return new[dst[keep]], marks[keep], int(new[initial]), num_pairs


def strip_tables(dst: np.ndarray, marks: np.ndarray, initial: int, num_pairs: int) -> Tables:
    comp = _scc(dst)
    transient = comp[:, None] != comp[dst]
    return dst, np.where(transient, 0, marks), initial, num_pairs


def drop_pairs_tables(dst: np.ndarray, marks: np.ndarray, initial: int, num_pairs: int) -> Tables:
    """Drop pairs with no edge in B_i outside C_i, and pairs identical to or subsumed by another
    (C_j ⊆ C_i and B_j ⊇ B_i edge-wise: pair i accepts nothing that pair j does not)."""
    fins = [(marks >> (2 * i)) & 1 != 0 for i in range(num_pairs)]
    infs = [(marks >> (2 * i + 1)) & 1 != 0 for i in range(num_pairs)]
    keep: list[int] = []
    for i in range(num_pairs):
        if not (infs[i] & ~fins[i]).any():
            continue
        subsumed = False
        for j in range(num_pairs):
            if j == i or not (infs[j] & ~fins[j]).any():
                continue
            if not (fins[j] & ~fins[i]).any() and not (infs[i] & ~infs[j]).any():
                same = not (fins[i] & ~fins[j]).any() and not (infs[j] & ~infs[i]).any()
                if not same or j < i:  # identical pairs: keep the first
                    subsumed = True
                    break
        if not subsumed:
            keep.append(i)
    if len(keep) == num_pairs:
        return dst, marks, initial, num_pairs
    new = np.zeros_like(marks)
    for j, i in enumerate(keep):
        new |= np.where(fins[i], fin_bit(j), 0)
        new |= np.where(infs[i], inf_bit(j), 0)
    return dst, new, initial, len(keep)


def _quotient_small(dst: np.ndarray, marks: np.ndarray, initial: int, num_pairs: int) -> Tables:
    """:func:`quotient_tables` with Python dictionaries (faster on small automata)."""
    n = dst.shape[0]
    d = dst.tolist()
    m = [tuple(r) for r in marks.tolist()]
    ids: dict[object, int] = {}
    block = [ids.setdefault(r, len(ids)) for r in m]
    count = len(ids)
    while True:
        ids = {}
        nb = [ids.setdefault((block[q], *[block[x] for x in d[q]]), len(ids)) for q in range(n)]
        block = nb
        if len(ids) == count:
            break
        count = len(ids)
    if count == n:
        return dst, marks, initial, num_pairs
    reps = [-1] * count
    for q in range(n):
        if reps[block[q]] < 0:
            reps[block[q]] = q
    bl = np.array(block, dtype=np.int64)
    rp = np.array(reps, dtype=np.int64)
    return bl[dst[rp]], marks[rp], int(bl[initial]), num_pairs


def quotient_tables(dst: np.ndarray, marks: np.ndarray, initial: int, num_pairs: int) -> Tables:
    """Quotient by the coarsest mark-respecting bisimulation (Moore's refinement)."""
    n = dst.shape[0]
    if n * dst.shape[1] <= 20_000:
        return _quotient_small(dst, marks, initial, num_pairs)
    _, block = np.unique(marks, axis=0, return_inverse=True)
    block = block.ravel()
    count = int(block.max()) + 1
    while True:
        sig = np.concatenate([block[:, None], block[dst]], axis=1)
        _, nb = np.unique(sig, axis=0, return_inverse=True)
        nb = nb.ravel()
        c = int(nb.max()) + 1
        block = nb
        if c == count:
            break
        count = c
    if count == n:
        return dst, marks, initial, num_pairs
    # renumber blocks in order of first occurrence from the initial state's BFS order
    order: dict[int, int] = {}
    for q in range(n):
        order.setdefault(int(block[q]), len(order))
    ren = np.array([order[int(b)] for b in block], dtype=np.int64)
    reps = np.zeros(count, dtype=np.int64)
    for q in range(n - 1, -1, -1):
        reps[ren[q]] = q
    return ren[dst[reps]], marks[reps], int(ren[initial]), num_pairs


def _components(n: int, src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Strong components of the graph with the given edges, and for each state whether it lies
    on a cycle (a component of two or more states, or a self-loop)."""
    comp = graph_scc(n, src, dst)
    size = np.bincount(comp, minlength=n)
    cyc = size[comp] > 1
    loops = src[src == dst]
    cyc[loops] = True
    return comp, cyc


def normalise_scc_tables(dst: np.ndarray, marks: np.ndarray, initial: int, num_pairs: int) -> Tables:
    """Per strongly connected component S: if some pair accepts every cycle of S, every pair
    accepts S (no C, all B); else pairs that accept no cycle of S are ignored there, and pairs
    alive in disjoint sets of SCCs are merged (in each SCC the merged pair copies its alive
    member's marks, or rejects). A run's acceptance depends only on the SCC it ends in and the
    marks inside it, which this keeps: the language is unchanged."""
    if num_pairs == 0:
        return dst, marks, initial, num_pairs
    n, L = dst.shape
    scc = _scc(dst)
    src_all = np.repeat(np.arange(n), L)
    dst_all = dst.ravel()
    m_all = marks.ravel()
    internal = scc[src_all] == scc[dst_all]
    n_scc = int(scc.max()) + 1
    all_acc = np.zeros(n_scc, dtype=bool)
    no_acc = np.zeros((num_pairs, n_scc), dtype=bool)
    for i in range(num_pairs):
        fin = (m_all >> (2 * i)) & 1 != 0
        inf = (m_all >> (2 * i + 1)) & 1 != 0
        # every cycle of S accepted: no internal C_i edge, and S without B_i edges is acyclic
        has_fin = np.zeros(n_scc, dtype=bool)
        has_fin[scc[src_all[internal & fin]]] = True
        sel = internal & ~inf
        _, cyc = _components(n, src_all[sel], dst_all[sel])
        cyc_no_b = np.zeros(n_scc, dtype=bool)
        cyc_no_b[scc[cyc]] = True
        all_acc |= ~has_fin & ~cyc_no_b
        # no cycle of S accepted: no B_i edge inside a component of S without C_i edges
        sel = internal & ~fin
        comp, _ = _components(n, src_all[sel], dst_all[sel])
        good = sel & inf & (comp[src_all] == comp[dst_all])
        some = np.zeros(n_scc, dtype=bool)
        some[scc[src_all[good]]] = True
        no_acc[i] = ~some
    # Pairs alive (accepting some but not every cycle) in disjoint sets of SCCs are merged into
    # one pair: in each SCC the merged pair copies the marks of its one alive member.
    alive = ~no_acc & ~all_acc[None, :]
    groups: list[list[int]] = []
    used: list[np.ndarray] = []
    for i in range(num_pairs):
        if not alive[i].any():
            continue
        for g, u in enumerate(used):
            if not (u & alive[i]).any():
                groups[g].append(i)
                used[g] = u | alive[i]
                break
        else:
            groups.append([i])
            used.append(alive[i].copy())
    if not groups:
        groups, used = [[]], [np.zeros(n_scc, dtype=bool)]
    s_of = scc[src_all]
    new = np.zeros_like(m_all)
    for g, members in enumerate(groups):
        bits = np.full(m_all.shape[0], fin_bit(g), dtype=np.int64)  # default: reject
        for i in members:
            here = alive[i][s_of]
            old = m_all[here]
            bits[here] = np.where(old & fin_bit(i), fin_bit(g), 0) | np.where(old & inf_bit(i), inf_bit(g), 0)
        bits[all_acc[s_of]] = inf_bit(g)
        new |= bits
    new = np.where(internal, new, 0)
    return dst, new.reshape(n, L), initial, len(groups)


def minimise_tables(dst: np.ndarray, marks: np.ndarray, initial: int, num_pairs: int) -> Tables:
    """:func:`minimise` on tables (shape ``(Q, 2^k)``); the translator's fast path."""
    t = trim_tables(dst, marks, initial, num_pairs)
    t = drop_pairs_tables(*normalise_scc_tables(*t))
    n0 = t[0].shape[0]
    t = _quotient_best(*t)
    if t[0].shape[0] < n0:
        # merging states can make more marks transient and more pairs redundant: once more
        t = _quotient_best(*drop_pairs_tables(*normalise_scc_tables(*t)))
    return clear_dead_marks_tables(*t)


def clear_dead_marks_tables(dst: np.ndarray, marks: np.ndarray, initial: int, num_pairs: int) -> Tables:
    """Remove the marks that cannot matter: those of edges between SCCs, and those of pair i on
    the edges of an SCC in which pair i accepts no cycle (no B_i edge inside a part of the SCC
    free of C_i). A run's verdict for pair i depends only on the marks inside the SCC it ends
    in, and in such an SCC pair i rejects with or without its marks, so the language is
    unchanged. Fewer C marks matter for the discounted surrogate of Prop. 1 (Bozkurt et al.),
    which discounts every C edge by gamma_C: on the task-sequence case study the bisimulation
    quotient's "reject" marks on a long-lived SCC drove the surrogate value to about 0."""
    if num_pairs == 0:
        return dst, np.zeros_like(marks), initial, num_pairs
    n, L = dst.shape
    scc = _scc(dst)
    src_all = np.repeat(np.arange(n), L)
    dst_all = dst.ravel()
    m_all = marks.ravel().copy()
    internal = scc[src_all] == scc[dst_all]
    m_all[~internal] = 0
    n_scc = int(scc.max()) + 1
    for i in range(num_pairs):
        fin = (m_all >> (2 * i)) & 1 != 0
        inf = (m_all >> (2 * i + 1)) & 1 != 0
        sel = internal & ~fin
        comp, _ = _components(n, src_all[sel], dst_all[sel])
        good = sel & inf & (comp[src_all] == comp[dst_all])
        alive = np.zeros(n_scc, dtype=bool)
        alive[scc[src_all[good]]] = True
        dead_edge = internal & ~alive[scc[src_all]]
        m_all[dead_edge] &= ~(fin_bit(i) | inf_bit(i))
    return dst, m_all.reshape(n, L), initial, num_pairs


def _quotient_best(dst: np.ndarray, marks: np.ndarray, initial: int, num_pairs: int) -> Tables:
    """The smaller of two quotients: marks of edges between SCCs (taken at most once, so any
    marks give the same language) set to none, or to every B set."""
    a = quotient_tables(dst, marks, initial, num_pairs)
    if num_pairs == 0 or a[0].shape[0] == 1:
        return a
    scc = _scc(dst)
    transient = scc[:, None] != scc[dst]
    if not transient.any():
        return a
    all_inf = sum(inf_bit(i) for i in range(num_pairs))
    b = quotient_tables(dst, np.where(transient, all_inf, marks), initial, num_pairs)
    return b if b[0].shape[0] < a[0].shape[0] else a


def trim(dra: DRA) -> DRA:
    """The reachable part of ``dra``, states renumbered in increasing order of their old number.

    >>> from secplan.verify.automata.dra import Edge
    >>> a = DRA(ap=(), initial=1, num_pairs=0, edges=((Edge(((0, 0),), 0),), (Edge(((0, 0),), 1),)))
    >>> trim(a).num_states
    1
    """
    dst, marks = _table(dra)
    d, m, i, p = trim_tables(dst, marks, dra.initial, dra.num_pairs)
    return dra if d.shape[0] == dst.shape[0] else _rebuild(dra, d, m, i, p)


def strip_transient_marks(dra: DRA) -> DRA:
    """Remove the marks of edges between different strongly connected components."""
    dst, marks = _table(dra)
    d, m, i, p = strip_tables(dst, marks, dra.initial, dra.num_pairs)
    return dra if (m == marks).all() else _rebuild(dra, d, m, i, p)


def drop_useless_pairs(dra: DRA) -> DRA:
    """Remove pairs that can never accept (no edge in B_i outside C_i) and pairs subsumed by
    another pair."""
    dst, marks = _table(dra)
    d, m, i, p = drop_pairs_tables(dst, marks, dra.initial, dra.num_pairs)
    return dra if p == dra.num_pairs else _rebuild(dra, d, m, i, p)


def minimise(dra: DRA) -> DRA:
    """Trim, strip transient marks, drop useless pairs, then quotient by the coarsest
    mark-respecting bisimulation (twice: merging can expose more). Same language.

    Examples
    --------
    Two copies of the ``GF p`` automaton collapse into one state:

    >>> from secplan.verify.automata.dra import Edge, inf_bit
    >>> e = lambda d: (Edge(((1, 0),), d, inf_bit(0)), Edge(((0, 1),), 1 - d, 0))
    >>> a = DRA(ap=("p",), initial=0, num_pairs=1, edges=(e(0), e(1)))
    >>> m = minimise(a)
    >>> m.num_states, m.step(0, {"p"})
    (1, (0, 2))
    """
    dst, marks = _table(dra)
    d, m, i, p = minimise_tables(dst, marks, dra.initial, dra.num_pairs)
    return _rebuild(dra, d, m, i, p)
