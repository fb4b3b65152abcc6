"""Maximum and minimum reachability probabilities in MDPs: LP or policy iteration.

Both methods start from the graph precomputation (:mod:`verify.mdp.precomputation`): the
states with value 0 and 1 are fixed, and only the remaining ("maybe") states are solved.

- ``method="lp"``: the linear program (min sum x s.t. x_s >= sum_t P(s,a,t) x_t + P(s,a,yes)
  for Pmax; max sum x with <= for Pmin) over the maybe states, solved by cvxpy with HiGHS; the
  solver status is checked. A strategy is extracted from the LP values (for Pmax, among the
  value-optimal choices the one that moves closer to the value-1 states, so that it is proper),
  evaluated exactly by a sparse linear solve and, if needed, improved by policy iteration.
- ``method="iterative"``: policy iteration with exact (sparse LU) policy evaluation. For Pmax it
  starts from the attractor strategy of the value-1 states; every maybe state reaches them with
  positive probability under it, so every linear system is regular, and strict improvement keeps
  that property (no end component can appear among the maybe states). For Pmin, removing the
  Prob0E states leaves no end component among the maybe states, so every strategy is proper.
  It stops when no choice improves a value by more than ``tol``; the values are then those of
  an actual strategy and a fixpoint of the Bellman operator, hence the optimum (up to ``tol``).
- ``method="interval"``: interval iteration (bounds from below and above, vectorised Jacobi
  sweeps) after collapsing the maximal end components among the maybe states (Pmax); no linear
  solve, so it scales to models whose LU factors would not fit. Stops when the bounds are
  ``epsilon`` apart; ``lower``/``upper`` of the result are sound bounds, the strategy is greedy
  up to that gap.
- ``method="auto"``: LP up to ``lp_limit`` maybe states, else policy iteration.

References
----------
Puterman, *Markov Decision Processes*, 1994, Sections 6.4 (policy iteration) and 6.9 (LP);
Baier and Katoen, *Principles of Model Checking*, 2008, Thm. 10.105 (the LP for Pmax);
Forejt, Kwiatkowska, Norman, Parker, SFM 2011, Section 4.2 (precomputation, LP, policy
iteration for reachability); Baier, Klein, Leuschner, Parker, Wunderlich, "Ensuring the
reliability of your model checker: interval iteration for Markov decision processes", CAV 2017;
Haddad and Monmege, "Interval iteration algorithm for MDPs and IMDPs", TCS 2018.
"""

from __future__ import annotations

import contextlib
import os
import sys as _sysmod
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from numba import njit
from scipy.sparse import csr_matrix

from secplan.models.sparse import gather_ranges, row_sums
from secplan.verify.mdp._sparse import (
    Arrays,
    arrays,
    backward_reach,
    choice_toward,
    first_choice,
    flat_true,
    index_dtype,
    per_choice,
    row_owner,
    to_local,
)
from secplan.verify.mdp.end_components import maximal_end_components
from secplan.verify.mdp.linsolve import SingularSystem, solve_csr
from secplan.verify.mdp.precomputation import prob0_min_with_strategy, prob1_max_with_strategy, target_mask
from secplan.verify.status import Result, Status

__all__ = ["ReachabilityResult", "max_reachability", "min_reachability"]

LP_LIMIT = 2_000


@dataclass(frozen=True, eq=False)
class ReachabilityResult(Result):
    """Values and an optimal strategy of a reachability objective.

    Attributes
    ----------
    status : Status
        OPTIMAL, NOT_CONVERGED (iteration limit) or SOLVER_ERROR (a singular policy
        evaluation; values NaN). An inaccurate or failed LP is repaired by policy iteration.
    values : float64 (N,)
    strategy : int64 (N,)
        Local choice index of an optimal pure memoryless strategy at every state with an
        allowed choice (-1 for dead ends); at target states it is the first allowed choice.
    iterations : int
        Policy-iteration rounds.
    residual : float
        Largest Bellman residual of ``values`` over the maybe states.
    seconds : float
    method : str
        "lp", "iterative" or "interval" (what actually produced the strategy).
    lower, upper : float64 (N,)
        Sound bounds on the values: from interval iteration (``method="interval"``; then
        ``values`` is their midpoint), else equal to ``values``.
    """

    values: NDArray[np.float64]
    strategy: NDArray[np.int64]
    iterations: int
    residual: float
    method: str
    lower: NDArray[np.float64] | None = None
    upper: NDArray[np.float64] | None = None


def max_reachability(
    model: Any,
    target: NDArray[np.bool_],
    allowed: NDArray[np.bool_] | None = None,
    method: str = "auto",
    tol: float = 1e-12,
    max_iterations: int = 10_000,
    lp_limit: int = LP_LIMIT,
    epsilon: float = 1e-10,
    initial: NDArray[np.int64] | None = None,
) -> ReachabilityResult:
    """Maximal probability of reaching ``target`` from every state, and a maximising strategy.

    Parameters
    ----------
    model : sparse MDP (``row_start``, ``entry_start``, ``successor``, ``probability``)
    target : bool (N,)
    allowed : bool (R,), optional
        The choices the player may use (default: all).
    method : "auto", "lp", "iterative" or "interval"
    tol : float
        Policy iteration switches only on improvements larger than this.
    max_iterations : int
        Policy-iteration rounds, or interval-iteration sweeps.
    lp_limit : int
        ``"auto"`` uses the LP up to this many maybe states, policy iteration above.
    epsilon : float
        Interval iteration stops when the bounds are at most this far apart (absolute).
    initial : int64 (N,), optional
        A warm start for policy iteration (local choice indices, -1 for none; e.g. the strategy
        of an earlier, similar solve). Where following it cannot reach the value-1 states a
        state takes its attractor choice instead, so the start is proper. Ignored by the LP
        and by interval iteration.

    Examples
    --------
    State 0 gambles (1/2 to the target 1, 1/2 to the sink 2) or moves to 3, which reaches the
    target with 3/4:

    >>> from secplan.verify.mdp import SparseMDP
    >>> m = SparseMDP.from_rows([[{1: 0.5, 2: 0.5}, {3: 1.0}], [{1: 1.0}], [{2: 1.0}], [{1: 0.75, 2: 0.25}]])
    >>> r = max_reachability(m, np.array([False, True, False, False]), method="lp")
    >>> r.status, r.values.round(12).tolist(), r.strategy.tolist()
    (<Status.OPTIMAL: 'optimal'>, [0.75, 1.0, 0.0, 0.75], [1, 0, 0, 0])
    >>> float(max_reachability(m, np.array([False, True, False, False]), method="iterative").values[0])
    0.75
    >>> max_reachability(m, np.array([False, True, False, False]), method="iterative", initial=np.array([0, 0, 0, 0])).strategy.tolist()
    [1, 0, 0, 0]
    """
    return _solve(model, target, allowed, True, method, tol, max_iterations, lp_limit, epsilon, initial)


def min_reachability(
    model: Any,
    target: NDArray[np.bool_],
    allowed: NDArray[np.bool_] | None = None,
    method: str = "auto",
    tol: float = 1e-12,
    max_iterations: int = 10_000,
    lp_limit: int = LP_LIMIT,
    epsilon: float = 1e-10,
) -> ReachabilityResult:
    """Minimal probability of reaching ``target`` from every state, and a minimising strategy.

    Examples
    --------
    >>> from secplan.verify.mdp import SparseMDP
    >>> m = SparseMDP.from_rows([[{1: 0.5, 2: 0.5}, {3: 1.0}], [{1: 1.0}], [{2: 1.0}], [{1: 0.75, 2: 0.25}]])
    >>> r = min_reachability(m, np.array([False, True, False, False]))
    >>> r.values.round(12).tolist(), r.strategy.tolist()
    ([0.5, 1.0, 0.0, 0.75], [0, 0, 0, 0])
    """
    return _solve(model, target, allowed, False, method, tol, max_iterations, lp_limit, epsilon)


# -- implementation ------------------------------------------------------------------------------


def _solve(model, target, allowed, maximize, method, tol, max_iterations, lp_limit, epsilon=1e-10,
           initial=None) -> ReachabilityResult:
    if method not in ("auto", "lp", "iterative", "interval"):
        raise ValueError(f"method must be 'auto', 'lp', 'iterative' or 'interval', not {method!r}")
    t0 = time.perf_counter()
    a = arrays(model, allowed)
    t = target_mask(a, target)
    N = a.num_states
    rows = first_choice(a, a.allowed)  # the first allowed row, replaced below where known
    if maximize:
        yes, yes_rows = prob1_max_with_strategy(a, t)
        reach, _ = backward_reach(a, t, a.allowed)
        no = ~reach
        np.copyto(rows, yes_rows, where=yes & ~t)
        del yes_rows
    else:
        no, no_rows = prob0_min_with_strategy(a, t)
        no &= ~t
        reach, _ = backward_reach(a, no, a.allowed, sources=~t)
        yes = ~reach | t
        np.copyto(rows, no_rows, where=no)
        del no_rows
    del reach
    maybe = ~yes & ~no
    del no
    values = np.zeros(N)
    values[yes] = 1.0
    status, iters, residual, used = Status.OPTIMAL, 0, 0.0, "iterative"
    lower = upper = None
    if maybe.any() and method == "interval":
        lo, hi, policy, iters, converged = _interval(a, maybe, yes, maximize, epsilon, max_iterations)
        status, used = (Status.OPTIMAL if converged else Status.NOT_CONVERGED), "interval"
        v = 0.5 * (lo + hi)
        sysi = _System(a, maybe, yes)
        values[maybe] = v
        rows[maybe] = policy
        residual = float(np.max(np.abs(_best(sysi, sysi.q(values), maximize) - v)))
        lower, upper = values.copy(), values.copy()
        lower[maybe], upper[maybe] = lo, hi
        for arr in (lower, upper):
            arr.setflags(write=False)
    elif maybe.any():
        sys = _System(a, maybe, yes)
        use_lp = method == "lp" or (method == "auto" and sys.m <= lp_limit)
        policy = None
        if use_lp:
            v_lp, _lp_status = _lp(sys, maximize)  # "inaccurate" LP values are polished below
            if v_lp is not None:
                used = "lp"
                policy = _extract(a, sys, v_lp, maximize, yes, tol=1e-9)
        if policy is None:  # policy iteration from scratch (also when the LP failed)
            if maximize:  # attractor of the value-1 states: proper on the maybe states
                _, toward = backward_reach(a, yes, a.allowed, sources=maybe)
                policy = choice_toward(a, a.allowed, toward)[sys.states]
                if initial is not None:
                    policy = _warm_policy(a, sys, yes, maybe, initial, policy)
            else:
                policy = rows[sys.states]  # the first allowed row (maybe states are neither yes nor no)
        try:
            # exact evaluation of the (LP-extracted) strategy, improved until no choice is
            # better by more than tol
            v, policy, iters, converged = _policy_iteration(sys, policy, maximize, tol, max_iterations)
            status = Status.OPTIMAL if converged else Status.NOT_CONVERGED
        except _Singular:
            v, iters, status = np.full(sys.m, np.nan), 0, Status.SOLVER_ERROR
        values[sys.states] = v
        rows[sys.states] = policy
        q = sys.q(values)
        best = _best(sys, q, maximize)
        residual = float(np.max(np.abs(best - v))) if v.size else 0.0
    np.clip(values, 0.0, 1.0, out=values)
    values.setflags(write=False)
    strategy = to_local(a, rows)
    strategy.setflags(write=False)
    if lower is None:
        lower = upper = values
    return ReachabilityResult(status, values, strategy, iters, residual, used, lower, upper,
                              seconds=time.perf_counter() - t0)


def _warm_policy(a: Arrays, sys: _System, yes, maybe, initial, attractor: NDArray[np.int64]) -> NDArray[np.int64]:
    """Global rows of the maybe states: ``initial`` where it is allowed and, followed, reaches
    the value-1 states; the ``attractor`` rows elsewhere. The mix is proper: a state that keeps
    its ``initial`` row reaches ``yes`` through states that keep theirs, and an attractor row
    leads one layer closer to ``yes``."""
    init = np.asarray(initial, dtype=np.int64)
    if init.shape != (a.num_states,):
        raise ValueError(f"initial must be a strategy over the {a.num_states} states, got shape {init.shape}")
    st = sys.states
    rs = a.row_start
    loc = init[st]
    fits = (loc >= 0) & (loc < rs[st + 1] - rs[st])
    rows = np.where(fits, rs[st] + np.where(fits, loc, 0), attractor)
    rows = np.where(a.allowed[rows], rows, attractor)
    chosen = np.zeros(a.num_choices, dtype=bool)
    chosen[rows] = True
    reached, _ = backward_reach(a, yes, chosen, sources=maybe)
    return np.where(reached[st], rows, attractor)


def _interval(a: Arrays, maybe, yes, maximize: bool, epsilon: float, max_iterations: int):
    """Interval iteration on the maybe states (Baier et al., CAV 2017; Haddad and Monmege, 2018).

    For Pmax the maximal end components inside the maybe states are collapsed first (each keeps
    only its exits), so that iterating from above converges to the least fixpoint too; for Pmin,
    removing the Prob0E states left no end component among the maybe states. Returns lower and
    upper bounds (gap at most ``epsilon`` when converged) and rows of an epsilon-greedy strategy
    (for Pmax, among the choices optimal up to the gap, one that moves toward the value-1 states).
    """
    N = a.num_states
    states = np.flatnonzero(maybe)
    node = np.full(N, -1, dtype=np.int64)
    node[states] = np.arange(states.size)
    inner = np.zeros(a.num_choices, dtype=bool)
    if maximize:
        ec = maximal_end_components(a, a.allowed & per_choice(a, maybe), states=maybe)
        if ec.count:
            inec = ec.labels >= 0
            # non-EC states keep their own node; each MEC is one node
            single = maybe & ~inec
            node[:] = -1
            node[single] = np.arange(int(single.sum()))
            node[inec] = int(single.sum()) + ec.labels[inec]
            inner = ec.choices
    K = int(node.max()) + 1
    qrows = np.flatnonzero(a.allowed & per_choice(a, maybe) & ~inner)
    owner = node[a.choice_state[qrows]]
    order = np.argsort(owner, kind="stable")
    qrows, owner = qrows[order], owner[order]
    lens = a.entry_start[qrows + 1] - a.entry_start[qrows]
    ent = gather_ranges(a.entry_start, qrows)
    erow = np.repeat(np.arange(qrows.size), lens)
    succ, p = a.successor[ent], a.probability[ent]
    inm = maybe[succ]
    Pq = csr_matrix((p[inm], (erow[inm], node[succ[inm]])), shape=(qrows.size, K))
    b = np.bincount(erow, weights=np.where(yes[succ], p, 0.0), minlength=qrows.size)
    group = np.searchsorted(owner, np.arange(K + 1))
    red = np.maximum if maximize else np.minimum
    x = np.zeros(K)
    y = np.ones(K)
    it, converged = 0, False
    while it < max_iterations:
        it += 1
        x = np.maximum(x, red.reduceat(Pq @ x + b, group[:-1]))  # monotone from below
        y = np.minimum(y, red.reduceat(Pq @ y + b, group[:-1]))  # monotone from above
        if float(np.max(y - x)) <= epsilon:
            converged = True
            break
    lo, hi = x[node[states]], y[node[states]]
    # strategy: choices optimal w.r.t. the lower bound up to the gap
    sysf = _System(a, maybe, yes)
    full = np.zeros(N)
    full[yes] = 1.0
    full[states] = lo
    q = sysf.q(full)
    best = _best(sysf, q, maximize)
    gap = float(np.max(hi - lo)) + 1e-15
    ok = np.abs(q - best[sysf.row_owner]) <= 2 * gap
    okc = np.zeros(a.num_choices, dtype=bool)
    okc[sysf.rows[ok]] = True
    if maximize:
        _, toward = backward_reach(a, yes, okc, sources=maybe)
        pol = choice_toward(a, okc, toward)[states]
        miss = pol < 0
        if miss.any():
            _, toward2 = backward_reach(a, yes, a.allowed, sources=maybe)
            pol[miss] = choice_toward(a, a.allowed, toward2)[states][miss]
    else:
        pol = first_choice(a, okc)[states]
    return lo, hi, pol, it, converged


class _System:
    """The maybe states' allowed choices: ``rows`` (global, sorted), their probabilities among
    the maybe states ``Pm`` (CSR arrays ``indptr``, ``indices``, ``data``; columns sorted and
    duplicates summed, as scipy builds them) and of moving to a value-1 state in one step
    ``b``. Built and applied by numba kernels straight from the model's arrays: no matrix over
    all states and no per-entry index arrays."""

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
        # scipy sums duplicates in entry order when every row of its matrix is sorted, else in
        # the order its (unstable) sort leaves them: the same as a stable sort on rows of at most
        # 16 entries, its own on longer ones. Rows of more than 16 entries with a column three
        # times or more (rare) are therefore summed by scipy itself, row by row
        self.irregular = _irregular_rows(a.entry_start, a.successor, self.rows)
        self.p_sorted, pm_sorted = _rows_sorted(a.entry_start, a.successor, self.rows, self.col)
        if not pm_sorted:
            for i in self.irregular:
                e = np.arange(a.entry_start[self.rows[i]], a.entry_start[self.rows[i] + 1])
                e = e[self.col[a.successor[e]] >= 0]
                row = _scipy_row(a.probability[e], self.col[a.successor[e]], self.m)
                lo, hi = self.indptr[i], self.indptr[i + 1]
                assert np.array_equal(row.indices, self.indices[lo:hi])
                self.data[lo:hi] = row.data

    @property
    def Pm(self) -> csr_matrix:
        """``Pm`` as a scipy matrix (rows x maybe states)."""
        return csr_matrix((self.data, self.indices, self.indptr), shape=(self.rows.size, self.m))

    def q(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """Row values ``sum_e p(e) values(succ(e))`` over all states (``P @ values`` of the
        rows' matrix over all states, summed in its column order)."""
        a = self.a
        values = np.asarray(values, dtype=np.float64)
        q = _row_values(a.entry_start, a.successor, a.probability, self.rows, values)
        for i in [] if self.p_sorted else self.irregular:  # see __init__
            e = slice(a.entry_start[self.rows[i]], a.entry_start[self.rows[i] + 1])
            q[i] = (_scipy_row(a.probability[e], a.successor[e], a.num_states) @ values)[0]
        return q

    def qm(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        """``Pm @ v + b`` (the rows' values from the maybe states' values ``v``)."""
        return row_sums(self.indptr, self.indices, self.data, np.asarray(v, dtype=np.float64)) + self.b


def _scipy_row(p: NDArray[np.float64], cols: NDArray[np.integer], width: int) -> csr_matrix:
    """One row of entries as scipy's CSR construction leaves it in a matrix that needed sorting:
    sorted by its (unstable) sort, then duplicates summed."""
    row = csr_matrix((p, cols, np.array([0, cols.size])), shape=(1, width))
    row.has_sorted_indices = False
    row.sort_indices()
    row.sum_duplicates()
    return row


@njit(cache=True)
def _sorted_entries(es, succ, r, key, use_key, buf):
    """The entries of row ``r`` in ``buf``, stably sorted by ``key[succ]`` (by ``succ`` without
    ``use_key``): insertion sort for short rows, merge sort for long ones. Returns their
    number."""
    lo, n = es[r], es[r + 1] - es[r]
    if n > 32:
        keys = np.empty(n, dtype=np.int64)
        for k in range(n):
            keys[k] = key[succ[lo + k]] if use_key else succ[lo + k]
        order = np.argsort(keys, kind="mergesort")
        for k in range(n):
            buf[k] = lo + order[k]
        return n
    for i in range(n):
        e = lo + i
        k = key[succ[e]] if use_key else succ[e]
        j = i
        while j > 0 and (key[succ[buf[j - 1]]] if use_key else succ[buf[j - 1]]) > k:
            buf[j] = buf[j - 1]
            j -= 1
        buf[j] = e
    return n


@njit(cache=True)
def _irregular_rows(es, succ, rows):
    """Indices ``i`` of the ``rows`` with more than 16 entries among which some successor
    appears three times or more."""
    out = []
    for i in range(rows.shape[0]):
        lo, hi = es[rows[i]], es[rows[i] + 1]
        if hi - lo <= 16:
            continue
        found = False
        for x in range(lo, hi):
            cnt = 0
            for y in range(lo, hi):
                if succ[y] == succ[x]:
                    cnt += 1
            if cnt >= 3:
                found = True
                break
        if found:
            out.append(i)
    res = np.empty(len(out), dtype=np.int64)
    for k in range(len(out)):
        res[k] = out[k]
    return res


@njit(cache=True)
def _rows_sorted(es, succ, rows, col):
    """Whether the successors of every row are non-decreasing (the matrix over all states is
    sorted), and whether their maybe columns are (the matrix over the maybe states is)."""
    p_sorted = pm_sorted = True
    for i in range(rows.shape[0]):
        last_s = last_c = -1
        for e in range(es[rows[i]], es[rows[i] + 1]):
            t = succ[e]
            if t < last_s:
                p_sorted = False
            last_s = t
            c = col[t]
            if c >= 0:
                if c < last_c:
                    pm_sorted = False
                last_c = c
    return p_sorted, pm_sorted


@njit(cache=True)
def _maybe_matrix(es, succ, prob, rows, col, yes, ptr_like, index_like):
    """CSR of the rows' entries into maybe states (``col >= 0``; zeros kept, columns sorted,
    duplicates summed in that order) and ``b``: each row's probability of value-1 states,
    summed in entry order."""
    nr = rows.shape[0]
    width = 1
    for i in range(nr):
        width = max(width, es[rows[i] + 1] - es[rows[i]])
    buf = np.empty(width, dtype=np.int64)
    indptr = np.zeros(nr + 1, dtype=ptr_like.dtype)
    for i in range(nr):  # count the distinct maybe columns of each row
        n = _sorted_entries(es, succ, rows[i], col, True, buf)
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
        n = _sorted_entries(es, succ, r, col, True, buf)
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
    """``P @ values`` for the matrix of ``rows`` over all states with columns sorted and
    duplicates summed (scipy's order of summation)."""
    nr = rows.shape[0]
    width = 1
    for i in range(nr):
        width = max(width, es[rows[i] + 1] - es[rows[i]])
    buf = np.empty(width, dtype=np.int64)
    out = np.empty(nr)
    for i in range(nr):
        n = _sorted_entries(es, succ, rows[i], succ, False, buf)
        acc = 0.0
        k = 0
        while k < n:
            t = succ[buf[k]]
            p = prob[buf[k]]
            k += 1
            while k < n and succ[buf[k]] == t:
                p += prob[buf[k]]
                k += 1
            acc += p * values[t]
        out[i] = acc
    return out


@njit(cache=True)
def _take_rows(indptr, indices, data, pos):
    """The CSR rows ``pos`` of a CSR matrix."""
    n = pos.shape[0]
    ptr = np.zeros(n + 1, dtype=indptr.dtype)
    for i in range(n):
        ptr[i + 1] = ptr[i] + indptr[pos[i] + 1] - indptr[pos[i]]
    ind = np.empty(ptr[n], dtype=indices.dtype)
    dat = np.empty(ptr[n])
    for i in range(n):
        k = ptr[i]
        for j in range(indptr[pos[i]], indptr[pos[i] + 1]):
            ind[k] = indices[j]
            dat[k] = data[j]
            k += 1
    return ptr, ind, dat


@njit(cache=True)
def _improve(q, pos, group, rows, policy, maximize, tol):
    """One policy-improvement step on the row values ``q``: at every maybe state, the first of
    its best rows among those better than the current row ``pos`` by more than ``tol``.
    Returns the new policy (global rows) and whether any row was better."""
    m = group.shape[0] - 1
    out = policy.copy()
    any_better = False
    for i in range(m):
        cur = q[pos[i]]
        thr = cur + tol if maximize else cur - tol
        best = -1
        for r in range(group[i], group[i + 1]):
            better = q[r] > thr if maximize else q[r] < thr
            if better and (best < 0 or (q[r] > q[best] if maximize else q[r] < q[best])):
                best = r
        if best >= 0:
            any_better = True
            out[i] = rows[best]
    return out, any_better


def _best(sys: _System, q: NDArray[np.float64], maximize: bool) -> NDArray[np.float64]:
    """Best choice value per maybe state."""
    red = np.maximum if maximize else np.minimum
    return red.reduceat(q, sys.group[:-1]) if q.size else q


def _lp(sys: _System, maximize: bool):
    import cvxpy as cp

    m = sys.m
    x = cp.Variable(m)
    sel = csr_matrix((np.ones(sys.rows.size), (np.arange(sys.rows.size), sys.row_owner)), shape=(sys.rows.size, m))
    A = (sel - sys.Pm).tocsr()
    if maximize:  # least x with x_s >= P x + b
        prob = cp.Problem(cp.Minimize(cp.sum(x)), [A @ x >= sys.b, x >= 0, x <= 1])
    else:  # greatest x with x_s <= P x + b
        prob = cp.Problem(cp.Maximize(cp.sum(x)), [A @ x <= sys.b, x >= 0, x <= 1])
    try:
        with _quiet_stdout():  # HiGHS prints a banner on fd 1 when first constructed
            prob.solve(solver=cp.HIGHS)
    except cp.error.SolverError:
        return None, "solver_error"
    if prob.status == cp.OPTIMAL:
        return np.asarray(x.value, dtype=float), "optimal"
    if prob.status == cp.OPTIMAL_INACCURATE and x.value is not None:
        return np.asarray(x.value, dtype=float), "inaccurate"
    return None, str(prob.status)


@contextlib.contextmanager
def _quiet_stdout():
    """Send file descriptor 1 to /dev/null for the duration (the core never prints)."""
    try:
        _sysmod.stdout.flush()
        fd = _sysmod.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # no real stdout (captured): nothing to guard
        yield
        return
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), fd)
            yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)


def _extract(a: Arrays, sys: _System, v: NDArray[np.float64], maximize: bool, yes, tol: float):
    """A proper value-optimal policy (global rows per maybe state) from LP values ``v``."""
    full = np.zeros(a.num_states)
    full[yes] = 1.0
    full[sys.states] = v
    q = sys.q(full)
    best = _best(sys, q, maximize)
    opt_local = np.abs(q - best[sys.row_owner]) <= tol
    if maximize:
        # among optimal choices, move toward the value-1 states (properness)
        opt = np.zeros(a.num_choices, dtype=bool)
        opt[sys.rows[opt_local]] = True
        maybe = np.zeros(a.num_states, dtype=bool)
        maybe[sys.states] = True
        _, toward = backward_reach(a, yes, opt, sources=maybe)
        pol = choice_toward(a, opt, toward)[sys.states]
        # states with value 0 in the LP (or not reached through optimal choices): attractor
        bad = pol < 0
        if bad.any():
            _, toward2 = backward_reach(a, yes, a.allowed, sources=maybe)
            pol[bad] = choice_toward(a, a.allowed, toward2)[sys.states][bad]
        return pol
    idx = np.flatnonzero(opt_local)
    pol = np.full(sys.m, -1, dtype=np.int64)
    pol[sys.row_owner[idx][::-1]] = sys.rows[idx][::-1]
    return pol


def _evaluate(sys: _System, policy_rows: NDArray[np.int64]) -> NDArray[np.float64]:
    """Exact value of a proper policy on the maybe states: (I - P_mm) v = b, solved block by
    block along the system's SCCs (:func:`verify.mdp.linsolve.solve_blocks`)."""
    pos = np.searchsorted(sys.rows, policy_rows)  # index into sys.rows
    if sys.m == 0:
        return np.zeros(0)
    try:
        indptr, indices, data = _take_rows(sys.indptr, sys.indices, sys.data, pos)
        return solve_csr(indptr, indices, data, sys.b[pos])
    except SingularSystem:
        raise _Singular() from None


class _Singular(ArithmeticError):
    """A policy evaluation system was singular (an improper policy): a bug, reported as a status."""


def _policy_iteration(sys: _System, policy: NDArray[np.int64], maximize: bool, tol: float, max_iterations: int):
    it = 0
    prev: tuple[NDArray[np.float64], NDArray[np.int64]] | None = None
    while True:
        it += 1
        v = _evaluate(sys, policy)
        if prev is not None:
            # a real improvement raises (lowers) the switched values by more than tol; if no
            # value moved by tol/10 the switch came from rounding noise: keep the previous policy
            gain = (v - prev[0]) if maximize else (prev[0] - v)
            if gain.max() <= tol / 10:
                return prev[0], prev[1], it, True
        prev = (v, policy)
        q = sys.qm(v)  # (rows,)
        policy, better = _improve(q, np.searchsorted(sys.rows, policy), sys.group, sys.rows, policy, maximize, tol)
        del q
        if not better or it >= max_iterations:
            return v, prev[1], it, not better
