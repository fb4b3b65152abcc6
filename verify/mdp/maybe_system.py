"""The linear system of the "maybe" states of a reachability objective (for :mod:`secplan.verify.mdp.reachability`).

The maybe states are those whose value is neither 0 nor 1 after the graph precomputation. Their
allowed choices ("rows") give the equations ``x_s = sum_t P(s,a,t) x_t + P(s,a,yes)`` that the
LP, policy iteration and interval iteration work on. The system is built by numba kernels
straight from the model's arrays (no matrix over all states, no per-entry index arrays) in a
fixed, documented order of summation:

- ``Pm`` (rows x maybe states, CSR): each row's entries into maybe states, sorted by column
  with a stable sort, so that repeated successors are summed in entry order;
- ``b``: each row's probability of moving to a value-1 state in one step, summed in entry order;
- ``q(values)``: each row's value ``sum_e p(e) values(succ(e))``, summed in entry order.

References
----------
Forejt, Kwiatkowska, Norman, Parker, "Automated verification techniques for probabilistic
systems", SFM 2011, Section 4.2 (the equations of the maybe states).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy.sparse import csr_matrix

from secplan.models.sparse import row_sums
from secplan.verify.mdp._sparse import Arrays, flat_true, index_dtype, per_choice, row_owner

__all__ = ["MaybeSystem", "best_values"]


class MaybeSystem:
    """The maybe states' allowed choices: ``rows`` (global, sorted), their probabilities among
    the maybe states ``Pm`` (CSR arrays ``indptr``, ``indices``, ``data``; columns sorted,
    duplicates summed in entry order, explicit zeros kept) and of moving to a value-1 state in
    one step ``b``.

    Attributes
    ----------
    states : int (m,)
        The maybe states, sorted; ``col`` (N,) maps a state to its index among them (-1 if none).
    rows : int (R_m,)
        The allowed choices of the maybe states (global indices, sorted).
    row_owner : int (R_m,)
        The index (among the maybe states) of each row's state.
    group : int (m + 1,)
        ``rows[group[i]:group[i + 1]]`` are the rows of maybe state ``i``.

    Examples
    --------
    State 0 moves to state 1 by two entries of 1/4 (summed) and to the value-1 state 2 with 1/2:

    >>> from secplan.verify.mdp import SparseMDP
    >>> from secplan.verify.mdp._sparse import arrays
    >>> m = SparseMDP.from_rows([[[(1, 0.25), (2, 0.5), (1, 0.25)]], [{0: 0.5, 2: 0.5}], [{2: 1.0}]])
    >>> s = MaybeSystem(arrays(m), np.array([True, True, False]), np.array([False, False, True]))
    >>> s.Pm.toarray().tolist(), s.b.tolist()
    ([[0.0, 0.5], [0.5, 0.0]], [0.5, 0.5])
    >>> s.q(np.array([0.5, 0.5, 1.0])).tolist(), s.qm(np.array([0.5, 0.5])).tolist()
    ([0.75, 0.75], [0.75, 0.75])
    """

    def __init__(self, a: Arrays, maybe: NDArray[np.bool_], yes: NDArray[np.bool_]) -> None:
        self.a = a
        self.states = flat_true(maybe)
        self.m = self.states.size
        self.col = np.full(a.num_states, -1, dtype=index_dtype(self.m + 1))
        self.col[self.states] = np.arange(self.m)
        self.rows = flat_true(a.allowed & per_choice(a, maybe))  # global rows
        self.row_owner = row_owner(a.row_start, self.rows, self.col)  # local state of every row
        self.indptr, self.indices, self.data, self.b = _maybe_matrix(
            a.entry_start, a.successor, a.probability, self.rows, self.col, np.asarray(yes, dtype=np.bool_),
            np.zeros(0, dtype=index_dtype(a.num_entries + 1)), np.zeros(0, dtype=index_dtype(self.m)))
        # rows of each maybe state are contiguous (global order), group starts:
        self.group = np.searchsorted(self.row_owner, np.arange(self.m + 1)).astype(index_dtype(self.rows.size + 1))

    @property
    def Pm(self) -> csr_matrix:
        """``Pm`` as a scipy matrix (rows x maybe states)."""
        return csr_matrix((self.data, self.indices, self.indptr), shape=(self.rows.size, self.m))

    def q(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """Row values ``sum_e p(e) values(succ(e))`` from ``values`` over all states (N,), each
        row summed in entry order."""
        a = self.a
        return _row_values(a.entry_start, a.successor, a.probability, self.rows, np.asarray(values, dtype=np.float64))

    def qm(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        """``Pm @ v + b`` (the rows' values from the maybe states' values ``v``)."""
        return row_sums(self.indptr, self.indices, self.data, np.asarray(v, dtype=np.float64)) + self.b


def best_values(sys: MaybeSystem, q: NDArray[np.float64], maximize: bool) -> NDArray[np.float64]:
    """The best row value ``q`` (R_m,) of every maybe state (largest if ``maximize``)."""
    red = np.maximum if maximize else np.minimum
    return red.reduceat(q, sys.group[:-1]) if q.size else q


@njit(cache=True)
def _sorted_entries(es, succ, r, key, buf):
    """The entries of row ``r`` in ``buf``, stably sorted by ``key[succ]``: insertion sort for
    short rows, merge sort for long ones. Returns their number."""
    lo, n = es[r], es[r + 1] - es[r]
    if n > 32:
        keys = np.empty(n, dtype=np.int64)
        for k in range(n):
            keys[k] = key[succ[lo + k]]
        order = np.argsort(keys, kind="mergesort")
        for k in range(n):
            buf[k] = lo + order[k]
        return n
    for i in range(n):
        e = lo + i
        k = key[succ[e]]
        j = i
        while j > 0 and key[succ[buf[j - 1]]] > k:
            buf[j] = buf[j - 1]
            j -= 1
        buf[j] = e
    return n


@njit(cache=True)
def _maybe_matrix(es, succ, prob, rows, col, yes, ptr_like, index_like):
    """CSR of the rows' entries into maybe states (``col >= 0``; zeros kept, columns sorted,
    duplicates summed in entry order) and ``b``: each row's probability of value-1 states,
    summed in entry order."""
    nr = rows.shape[0]
    width = 1
    for i in range(nr):
        width = max(width, es[rows[i] + 1] - es[rows[i]])
    buf = np.empty(width, dtype=np.int64)
    indptr = np.zeros(nr + 1, dtype=ptr_like.dtype)
    for i in range(nr):  # count the distinct maybe columns of each row
        n = _sorted_entries(es, succ, rows[i], col, buf)
        cnt = 0
        last = -1
        for k in range(n):
            c = col[succ[buf[k]]]
            if c >= 0 and c != last:
                cnt += 1
                last = c
        indptr[i + 1] = indptr[i] + cnt
    indices = np.empty(indptr[nr], dtype=index_like.dtype)
    data = np.empty(indptr[nr])
    b = np.zeros(nr)
    for i in range(nr):
        r = rows[i]
        for e in range(es[r], es[r + 1]):
            if yes[succ[e]]:
                b[i] += prob[e]
        n = _sorted_entries(es, succ, r, col, buf)
        j = indptr[i] - 1
        last = -1
        for k in range(n):
            e = buf[k]
            c = col[succ[e]]
            if c < 0:
                continue
            if c != last:
                j += 1
                indices[j] = c
                data[j] = prob[e]
                last = c
            else:
                data[j] += prob[e]
    return indptr, indices, data, b


@njit(cache=True)
def _row_values(es, succ, prob, rows, values):
    """``sum_e p(e) values(succ(e))`` over the entries of each of ``rows``, in entry order."""
    out = np.empty(rows.shape[0])
    for i in range(rows.shape[0]):
        acc = 0.0
        for e in range(es[rows[i]], es[rows[i] + 1]):
            acc += prob[e] * values[succ[e]]
        out[i] = acc
    return out
