"""Storm's sparse layout and the idioms every analysis of it uses, one implementation each.

A sparse model has states ``0..S-1``; state ``s`` owns the contiguous rows (choices)
``row_start[s]:row_start[s+1]``, and row ``r`` the entries ``entry_start[r]:entry_start[r+1]``
with ``successor`` and ``probability``. :class:`secplan.models.game.Game`, ``verify``'s ``Product``,
``InducedMDP`` and ``ArrayGame`` and :class:`SparseMDP` all have this layout
(:class:`SparseModel`); they share the sizes and index maps of :class:`SparseLayout`.

The idioms:

- :func:`gather_ranges`: the concatenated index ranges ``ptr[n]:ptr[n+1]`` of some nodes (the
  entries of some rows, the rows of some states, the predecessors of some states);
- :func:`row_values`: ``Q(r) = sum_e p(e) v(succ(e))`` of every row;
- :func:`row_matrix`: the same as a sparse (rows x states) matrix, for repeated products;
- :func:`best_per_state`: the best row value of every state and the first local choice that
  attains it (first on ties);
- :func:`restrict`: the sub-model on some states and rows, renumbered.

References
----------
Storm's sparse matrices with row groups (``SparseMatrixBuilder``, ``state_player_indications``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy.sparse import csr_matrix

__all__ = [
    "SparseModel",
    "SparseGame",
    "LayoutSizes",
    "SparseLayout",
    "SparseMDP",
    "gather_ranges",
    "choice_dtype",
    "index_dtype",
    "row_values",
    "row_sums",
    "row_matrix",
    "best_per_state",
    "restrict",
]


class SparseModel(Protocol):
    """What the analyses read: the four arrays of Storm's sparse layout."""

    # read-only, index arrays of any integer type: frozen int32 products and int64 level models
    @property
    def row_start(self) -> NDArray[np.integer]: ...
    @property
    def entry_start(self) -> NDArray[np.integer]: ...
    @property
    def successor(self) -> NDArray[np.integer]: ...
    @property
    def probability(self) -> NDArray[np.float64]: ...


class SparseGame(SparseModel, Protocol):
    """What the game solvers and evaluations read: a :class:`SparseModel` with the owner of every
    state and the Rabin marks of every entry (a product, one level of it, a bare game)."""

    @property
    def owner(self) -> NDArray[np.int8]: ...
    @property
    def marks(self) -> NDArray[np.integer]: ...
    @property
    def num_pairs(self) -> int: ...
    @property
    def num_states(self) -> int: ...
    @property
    def num_choices(self) -> int: ...


class LayoutSizes:
    """The sizes of Storm's sparse layout, from ``row_start`` (S+1,) and ``entry_start`` (R+1,)."""

    row_start: NDArray[np.integer]
    entry_start: NDArray[np.integer]

    @property
    def num_states(self) -> int:
        return int(self.row_start.shape[0] - 1)

    @property
    def num_choices(self) -> int:
        return int(self.row_start[-1])

    @property
    def num_entries(self) -> int:
        return int(self.entry_start[-1])


class SparseLayout(LayoutSizes):
    """Sizes and index maps of Storm's sparse layout, derived from ``row_start`` (S+1,) and
    ``entry_start`` (R+1,); shared by games, products and the MDPs built from them. (Classes
    that store the index maps themselves derive from :class:`LayoutSizes` only.)"""

    @property
    def choice_state(self) -> NDArray[np.int64]:
        """The state that owns every choice (R,)."""
        return np.repeat(np.arange(self.num_states, dtype=np.int64), np.diff(self.row_start))

    @property
    def entry_choice(self) -> NDArray[np.int64]:
        """The choice of every entry (E,)."""
        return np.repeat(np.arange(self.num_choices, dtype=np.int64), np.diff(self.entry_start))


@dataclass(frozen=True, eq=False)
class SparseMDP(SparseLayout):
    """An MDP: state ``s`` owns rows ``row_start[s]:row_start[s+1]``; row ``r`` owns entries
    ``entry_start[r]:entry_start[r+1]`` with ``successor``, ``probability`` and acceptance
    ``marks`` (bit 2i: C_i, bit 2i+1: B_i, as on product entries). The minimal
    :class:`SparseModel`, handy for tests, hand-made examples and sub-models.

    Examples
    --------
    >>> m = SparseMDP.from_rows([[{0: 0.5, 1: 0.5}, [(1, 1.0, 2)]], [{1: 1.0}]])
    >>> m.num_states, m.row_start.tolist(), m.marks.tolist()
    (2, [0, 2, 3], [0, 0, 2, 0])
    """

    row_start: NDArray[np.integer]
    entry_start: NDArray[np.integer]
    successor: NDArray[np.integer]
    probability: NDArray[np.float64]
    marks: NDArray[np.integer]

    @staticmethod
    def from_rows(
        states: Sequence[Sequence[Mapping[int, float] | Sequence[tuple[int, float] | tuple[int, float, int]]]],
    ) -> SparseMDP:
        """Build from, for every state, a list of choices; a choice is ``{successor: p}`` or a
        list of ``(successor, p)`` / ``(successor, p, marks)`` tuples."""
        rs, es, succ, prob, marks = [0], [0], [], [], []
        for choices in states:
            if not choices:
                raise ValueError(f"state {len(rs) - 1} has no choices")
            for ch in choices:
                items = list(ch.items()) if isinstance(ch, Mapping) else list(ch)
                for it in items:
                    succ.append(int(it[0]))
                    prob.append(float(it[1]))
                    marks.append(int(it[2]) if len(it) > 2 else 0)
                es.append(len(succ))
            rs.append(len(es) - 1)
        N = len(rs) - 1
        if any(not 0 <= t < N for t in succ):
            raise ValueError(f"a successor is out of range 0..{N - 1}")
        return SparseMDP(
            np.asarray(rs, dtype=np.int64),
            np.asarray(es, dtype=np.int64),
            np.asarray(succ, dtype=np.int64),
            np.asarray(prob, dtype=np.float64),
            np.asarray(marks, dtype=np.int64),
        )


def index_dtype(largest: int) -> type[np.signedinteger]:
    """int32 when every value (at most ``largest``, and -1) fits, else int64: the dtype of the
    index arrays of products and MDPs (for indices below a count ``n``, ``index_dtype(n)`` is safe).

    >>> index_dtype(2**31 - 1).__name__, index_dtype(2**31).__name__
    ('int32', 'int64')
    """
    return np.int32 if largest <= np.iinfo(np.int32).max else np.int64


def choice_dtype(model: SparseModel) -> np.dtype:
    """The smallest signed integer type that holds every local choice index of ``model`` and -1
    (1 byte per state on grid games): for strategies held while a solver works.

    >>> choice_dtype(SparseMDP.from_rows([[{0: 1.0}, {0: 1.0}]])).name
    'int8'
    """
    rs = np.asarray(model.row_start)
    most = int(np.diff(rs).max()) if rs.shape[0] > 1 else 1
    return np.min_scalar_type(-max(most, 1))


def gather_ranges(ptr: NDArray[np.integer], nodes: NDArray[np.integer]) -> NDArray[np.int64]:
    """The concatenation of the index ranges ``ptr[n]:ptr[n+1]`` for ``nodes``, in order (a
    ragged gather: the entries of some rows, the rows of some states, ...).

    >>> gather_ranges(np.array([0, 2, 2, 5]), np.array([2, 0, 1])).tolist()
    [2, 3, 4, 0, 1]
    """
    nodes = np.asarray(nodes, dtype=np.int64)
    lo = ptr[nodes]
    lens = ptr[nodes + 1] - lo
    total = int(lens.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    return np.repeat(lo - np.concatenate([[0], np.cumsum(lens)[:-1]]), lens) + np.arange(total, dtype=np.int64)


def row_values(model: SparseModel, values: NDArray[np.float64]) -> NDArray[np.float64]:
    """``Q(r) = sum_e p(e) values(succ(e))`` for every row (R,), each sum in entry order
    (compiled with numba: no entry-sized temporaries).

    >>> m = SparseMDP.from_rows([[{0: 0.5, 1: 0.5}, {1: 1.0}], [{1: 1.0}]])
    >>> row_values(m, np.array([0.0, 1.0])).tolist()
    [0.5, 1.0, 1.0]
    """
    return row_sums(np.asarray(model.entry_start), np.asarray(model.successor),
                    np.asarray(model.probability, dtype=np.float64), np.asarray(values, dtype=np.float64))


@njit(cache=True)
def row_sums(es, succ, prob, v):
    """The kernel of :func:`row_values` on raw CSR arrays (``es`` row pointers, ``succ``
    columns, ``prob`` data): ``P @ v``, each row summed in stored order (compiled with numba;
    callable from other kernels)."""
    R = es.shape[0] - 1
    q = np.zeros(R)
    for r in range(R):
        acc = 0.0
        for e in range(es[r], es[r + 1]):
            acc += prob[e] * v[succ[e]]
        q[r] = acc
    return q


def row_matrix(model: SparseModel, weights: NDArray[np.float64] | None = None) -> csr_matrix:
    """The (rows x states) matrix of entry probabilities (times ``weights`` (E,) when given),
    so that ``row_matrix(m) @ v`` is :func:`row_values` for many ``v`` (canonical: duplicate
    successors of a row summed, columns sorted; built from the layout without a COO copy)."""
    R = int(model.row_start[-1])
    N = int(model.row_start.shape[0] - 1)
    es = np.asarray(model.entry_start)
    succ = np.asarray(model.successor)
    idx = np.int32 if max(N, int(es[-1])) < 2**31 - 1 else np.int64
    p = np.array(model.probability, dtype=np.float64) if weights is None else model.probability * weights
    M = csr_matrix((p, succ.astype(idx), es.astype(idx)), shape=(R, N))  # its own copies: sorted in place
    M.sum_duplicates()
    return M


def best_per_state(
    q: NDArray[np.float64], row_start: NDArray[np.integer], maximise: bool = True, tol: float = 0.0
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Per state: the best of ``q`` over its rows (largest, or smallest with
    ``maximise=False``) and the first local choice index within ``tol`` of it (first on ties).
    Every state needs at least one row.

    >>> best, first = best_per_state(np.array([0.2, 0.7, 0.7, 0.1]), np.array([0, 3, 4]))
    >>> best.tolist(), first.tolist()
    ([0.7, 0.1], [1, 0])
    >>> best_per_state(np.array([0.2, 0.7, 0.7, 0.1]), np.array([0, 3, 4]), maximise=False)[1].tolist()
    [0, 0]
    """
    q = np.asarray(q, dtype=np.float64)
    best, first = _best_per_state(q, np.asarray(row_start), bool(maximise), float(tol))
    return best, first


@njit(cache=True)
def _best_per_state(q, rs, maximise, tol):
    """:func:`best_per_state` compiled: NaN propagates to the best as in ``np.maximum``, and a
    state whose best is NaN has no first choice (-1)."""
    S = rs.shape[0] - 1
    best = np.empty(S)
    first = np.full(S, -1, dtype=np.int64)
    for s in range(S):
        lo, hi = rs[s], rs[s + 1]
        b = q[lo] if maximise else -q[lo]
        for r in range(lo + 1, hi):
            k = q[r] if maximise else -q[r]
            if np.isnan(b):
                break
            if np.isnan(k) or k > b:
                b = k
        bound = b - tol
        for r in range(lo, hi):
            k = q[r] if maximise else -q[r]
            if k >= bound:
                first[s] = r - lo
                break
        best[s] = b if maximise else -b
    return best, first


def restrict(
    model: SparseModel, keep: NDArray[np.bool_], rows: NDArray[np.integer], marks: NDArray[np.integer]
) -> SparseMDP:
    """The sub-model on the states ``keep`` (N,) with the global ``rows`` (sorted, each of a kept
    state), renumbered in order; only probability-0 entries may leave the kept states (they
    are pointed at their own state).

    >>> m = SparseMDP.from_rows([[{1: 1.0}, {2: 1.0}], [{1: 1.0}], [{2: 1.0}]])
    >>> s = restrict(m, np.array([True, True, False]), np.array([0, 2]), m.marks)
    >>> s.row_start.tolist(), s.successor.tolist()
    ([0, 1, 2], [1, 1])
    """
    rs, es = np.asarray(model.row_start), np.asarray(model.entry_start)
    rows = np.asarray(rows)
    keep = np.asarray(keep, dtype=np.bool_)
    n = int(keep.sum())
    E = int(np.sum(es[rows + 1] - es[rows])) if rows.size else 0
    # int32 indices where they fit (the model's own type otherwise), built in one compiled pass
    idx: type[np.signedinteger] = np.int32 if max(E, rows.shape[0], n) < 2**31 - 1 else np.int64
    row_start = np.empty(n + 1, dtype=idx)
    entry_start = np.empty(rows.shape[0] + 1, dtype=idx)
    successor = np.empty(E, dtype=idx)
    ent = np.empty(E, dtype=idx if int(es[-1]) < 2**31 - 1 else np.int64)
    col = np.empty(keep.shape[0], dtype=np.int32 if keep.shape[0] < 2**31 - 1 else np.int64)
    _restrict(rs, es, np.asarray(model.successor), keep, rows, col, row_start, entry_start, successor, ent)
    return SparseMDP(row_start, entry_start, successor, np.asarray(model.probability)[ent], np.asarray(marks)[ent])


@njit(cache=True)
def _restrict(rs, es, succ, keep, rows, col, row_start, entry_start, successor, ent):
    """:func:`restrict`'s layout: kept states renumbered in order, the given rows' entries
    (their global indices in ``ent``), successors outside ``keep`` pointed at the row's state."""
    N = rs.shape[0] - 1
    c = 0
    for s in range(N):
        col[s] = c
        if keep[s]:
            c += 1
    k = 0
    E = 0
    row_start[0] = 0
    for s in range(N):
        if keep[s]:
            while k < rows.shape[0] and rows[k] < rs[s + 1]:
                r = rows[k]
                entry_start[k] = E
                for e in range(es[r], es[r + 1]):
                    t = succ[e]
                    successor[E] = col[t] if keep[t] else col[s]
                    ent[E] = e
                    E += 1
                k += 1
            row_start[col[s] + 1] = k
    entry_start[rows.shape[0]] = E
