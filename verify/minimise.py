"""Minimisation of DRAs by bisimulation (partition refinement), plus language-preserving cleanups.

* :func:`trim` keeps the states reachable from the initial state.
* :func:`strip_transient_marks` removes the marks of edges that leave their strongly connected
  component: such an edge is taken at most once on a run, so its marks cannot influence a Rabin
  condition (which looks only at edges taken infinitely often).
* :func:`drop_useless_pairs` removes pairs whose B set is empty or contained in their C set.
* :func:`minimise` applies the three, then merges states by the coarsest bisimulation that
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

from .automaton import DRA, AutomatonError, Edge, fin_bit, inf_bit, mask_cubes

__all__ = ["trim", "strip_transient_marks", "drop_useless_pairs", "minimise"]


def _rebuild(dra: DRA, dst: np.ndarray, marks: np.ndarray, initial: int, num_pairs: int | None = None) -> DRA:
    k = len(dra.ap)
    states = []
    for q in range(dst.shape[0]):
        groups: dict[tuple[int, int], list[int]] = {}
        for code, (d, m) in enumerate(zip(dst[q].tolist(), marks[q].tolist())):
            groups.setdefault((d, m), []).append(code)
        es = []
        for (d, m), codes in groups.items():
            mask = np.zeros(1 << k, dtype=bool)
            mask[codes] = True
            es.append(Edge(mask_cubes(mask, k), d, m))
        states.append(tuple(es))
    return DRA(
        ap=dra.ap,
        initial=initial,
        num_pairs=dra.num_pairs if num_pairs is None else num_pairs,
        edges=tuple(states),
        name=dra.name,
    )


def _table(dra: DRA) -> tuple[np.ndarray, np.ndarray]:
    dst, marks = dra.code_table()
    if (dst < 0).any():
        raise AutomatonError("minimisation needs a complete automaton; call complete() first")
    return dst, marks


def _reachable(dst: np.ndarray, initial: int) -> np.ndarray:
    seen = np.zeros(dst.shape[0], dtype=bool)
    seen[initial] = True
    frontier = [initial]
    while frontier:
        nxt = np.unique(dst[frontier].ravel())
        nxt = nxt[~seen[nxt]]
        seen[nxt] = True
        frontier = nxt.tolist()
    return seen


def trim(dra: DRA) -> DRA:
    """The reachable part of ``dra``, states renumbered in increasing order of their old number.

    >>> from verify.automaton import Edge
    >>> a = DRA(ap=(), initial=1, num_pairs=0, edges=((Edge(((0, 0),), 0),), (Edge(((0, 0),), 1),)))
    >>> trim(a).num_states
    1
    """
    dst, marks = _table(dra)
    keep = _reachable(dst, dra.initial)
    if keep.all():
        return dra
    new = np.cumsum(keep) - 1
    return _rebuild(dra, new[dst[keep]], marks[keep], int(new[dra.initial]))


def _scc(dst: np.ndarray) -> np.ndarray:
    n = dst.shape[0]
    rows = np.repeat(np.arange(n), dst.shape[1])
    g = csr_matrix((np.ones(rows.shape[0], dtype=np.int8), (rows, dst.ravel())), shape=(n, n))
    return connected_components(g, directed=True, connection="strong")[1]


def strip_transient_marks(dra: DRA) -> DRA:
    """Remove the marks of edges between different strongly connected components."""
    dst, marks = _table(dra)
    comp = _scc(dst)
    transient = comp[:, None] != comp[dst]
    if not (transient & (marks != 0)).any():
        return dra
    marks = np.where(transient, 0, marks)
    return _rebuild(dra, dst, marks, dra.initial)


def drop_useless_pairs(dra: DRA) -> DRA:
    """Remove pairs that can never accept: no edge is in B_i without also being in C_i."""
    dst, marks = _table(dra)
    keep = []
    for i in range(dra.num_pairs):
        good = (marks & inf_bit(i) != 0) & (marks & fin_bit(i) == 0)
        if good.any():
            keep.append(i)
    if len(keep) == dra.num_pairs:
        return dra
    new = np.zeros_like(marks)
    for j, i in enumerate(keep):
        new |= np.where(marks & fin_bit(i) != 0, fin_bit(j), 0)
        new |= np.where(marks & inf_bit(i) != 0, inf_bit(j), 0)
    return _rebuild(dra, dst, new, dra.initial, num_pairs=len(keep))


def minimise(dra: DRA) -> DRA:
    """Trim, strip transient marks, drop useless pairs, then quotient by the coarsest
    mark-respecting bisimulation. The result accepts the same language.

    Examples
    --------
    Two copies of the ``GF p`` automaton collapse into one state:

    >>> from verify.automaton import Edge, inf_bit
    >>> e = lambda d: (Edge(((1, 0),), d, inf_bit(0)), Edge(((0, 1),), 1 - d, 0))
    >>> a = DRA(ap=("p",), initial=0, num_pairs=1, edges=(e(0), e(1)))
    >>> m = minimise(a)
    >>> m.num_states, m.step(0, {"p"})
    (1, (0, 2))
    """
    dra = drop_useless_pairs(strip_transient_marks(trim(dra)))
    dst, marks = _table(dra)
    n = dst.shape[0]
    # initial partition: by the marks row (Moore: by outputs)
    _, block = np.unique(marks, axis=0, return_inverse=True)
    block = block.ravel()
    count = int(block.max()) + 1
    while True:
        sig = np.concatenate([block[:, None], block[dst], marks], axis=1)
        _, nb = np.unique(sig, axis=0, return_inverse=True)
        nb = nb.ravel()
        c = int(nb.max()) + 1
        block = nb
        if c == count:
            break
        count = c
    if count == n:
        return dra
    # renumber blocks in order of first occurrence (keeps the initial state's block first-ish)
    order: dict[int, int] = {}
    for q in range(n):
        order.setdefault(int(block[q]), len(order))
    ren = np.array([order[int(b)] for b in block], dtype=np.int64)
    reps = np.zeros(count, dtype=np.int64)
    for q in range(n - 1, -1, -1):
        reps[ren[q]] = q
    return _rebuild(dra, ren[dst[reps]], marks[reps], int(ren[dra.initial]))
