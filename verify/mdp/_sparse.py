"""Shared sparse-array helpers of the MDP analyses (not public).

An MDP is any object with Storm-style sparse arrays ``row_start`` (N+1,), ``entry_start``
(R+1,), ``successor`` (E,) and ``probability`` (E,) -- a :class:`models.game.Game`, a
:class:`verify.product.Product`, or :class:`verify.mdp.SparseMDP`. Owners are ignored: every
choice is the one player's. ``allowed`` (R,) bool restricts the choices (e.g. the one choice a
fixed strategy picks); entries with probability 0 are not edges.

The index arrays are used in the model's own integer type (int32 or int64, never copied), and
the per-entry questions (which choices have a marked entry, the reverse graph, ...) are
answered by numba kernels that walk ``row_start``/``entry_start``, so that no array of one
int64 per entry is built: on models of millions of entries these were the peak memory.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from numba import njit

from secplan.models.sparse import LayoutSizes


def _index_array(x: Any) -> NDArray[np.integer]:
    """``x`` as an int32 or int64 array, without a copy when it already is one."""
    arr = np.asarray(x)
    return arr if arr.dtype in (np.int32, np.int64) else arr.astype(np.int64)


def index_dtype(n: int) -> type[np.signedinteger]:
    """The smallest of int32/int64 that holds indices below ``n``."""
    return np.int32 if n < 2**31 else np.int64


@dataclass(frozen=True, eq=False)
class Arrays(LayoutSizes):
    """Flat views of an MDP (the model's own arrays, int32 or int64) and the allowed choices.
    Nothing derived is stored: the kernels test ``probability > 0`` and find the state of a
    row where they need them."""

    row_start: NDArray[np.integer]
    entry_start: NDArray[np.integer]
    successor: NDArray[np.integer]
    probability: NDArray[np.float64]
    allowed: NDArray[np.bool_]  # (R,)

    @property
    def choice_state(self) -> NDArray[np.integer]:
        """(R,) the state of every row (int32 below 2**31 states; a new array)."""
        return choice_state(self.row_start)

    def with_allowed(self, allowed: NDArray[np.bool_] | None) -> Arrays:
        """The same model with other allowed choices."""
        return Arrays(self.row_start, self.entry_start, self.successor, self.probability, _allowed(self, allowed))


def _allowed(a: LayoutSizes, allowed: NDArray[np.bool_] | None) -> NDArray[np.bool_]:
    R = a.num_choices
    if allowed is None:
        return np.ones(R, dtype=bool)
    al = np.asarray(allowed, dtype=bool)
    if al.shape != (R,):
        raise ValueError(f"allowed must be a boolean array over the {R} choices, got shape {al.shape}")
    return al


def arrays(model: Any, allowed: NDArray[np.bool_] | None = None) -> Arrays:
    """Flat arrays of ``model`` with ``allowed`` checked (default: every choice). An
    :class:`Arrays` is reused, with ``allowed`` when given (default: its own)."""
    if isinstance(model, Arrays):
        return model if allowed is None else model.with_allowed(allowed)
    rs = _index_array(model.row_start)
    es = _index_array(model.entry_start)
    succ = _index_array(model.successor)
    prob = np.asarray(model.probability, dtype=np.float64)
    R = int(rs[-1])
    if es.shape != (R + 1,) or succ.shape != (int(es[-1]),) or prob.shape != succ.shape:
        raise ValueError("MDP arrays are inconsistent: entry_start must have R+1 entries and successor/probability E")
    a = Arrays(rs, es, succ, prob, np.zeros(0, dtype=bool))
    return a.with_allowed(allowed)


def choice_state(rs: NDArray[np.integer]) -> NDArray[np.integer]:
    """(R,) the state of every row of ``row_start`` ``rs`` (int32 below 2**31 states)."""
    return row_states(rs, np.zeros(0, dtype=index_dtype(rs.shape[0])))


@njit(cache=True)
def row_states(rs, like):
    """(R,) the state of every row, in the integer type of the array ``like`` (for kernels)."""
    out = np.empty(rs[-1], dtype=like.dtype)
    for s in range(rs.shape[0] - 1):
        for c in range(rs[s], rs[s + 1]):
            out[c] = s
    return out


@njit(cache=True)
def row_owner(rs, rows, col):
    """``col[state of row]`` for the sorted ``rows`` (a merge walk over ``rs``)."""
    out = np.empty(rows.shape[0], dtype=col.dtype)
    s = 0
    for i in range(rows.shape[0]):
        while rs[s + 1] <= rows[i]:
            s += 1
        out[i] = col[s]
    return out


def any_per_state(a: Arrays, choice_mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(N,) whether some choice of each state is in ``choice_mask``."""
    return _any_per_row(a.row_start, choice_mask)


def per_choice(a: Arrays, state_mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(R,) ``state_mask`` at the state of every choice (``state_mask[choice_state]``)."""
    return _spread(a.row_start, np.asarray(state_mask, dtype=np.bool_))


def marked_choices(a: Arrays, marks: NDArray[np.integer], bits: int | None) -> NDArray[np.bool_]:
    """(R,) whether some positive entry of each choice has one of ``bits`` in ``marks``
    (``bits=None``: any positive entry)."""
    if bits is None:
        return _marked(a.entry_start, a.probability, marks, np.int64(-1), True)
    return _marked(a.entry_start, a.probability, marks, np.int64(bits), False)


def leaving_choices(a: Arrays, inside: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(R,) whether some positive entry of each choice leads outside ``inside`` (N,)."""
    return _leaving(a.entry_start, a.successor, a.probability, np.asarray(inside, dtype=np.bool_))


@njit(cache=True)
def _any_per_row(ptr, mask):
    n = ptr.shape[0] - 1
    out = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        for k in range(ptr[i], ptr[i + 1]):
            if mask[k]:
                out[i] = True
                break
    return out


@njit(cache=True)
def _spread(ptr, mask):
    out = np.empty(ptr[-1], dtype=np.bool_)
    for i in range(ptr.shape[0] - 1):
        for k in range(ptr[i], ptr[i + 1]):
            out[k] = mask[i]
    return out


@njit(cache=True)
def _marked(es, prob, marks, bits, any_mark):
    R = es.shape[0] - 1
    out = np.zeros(R, dtype=np.bool_)
    for c in range(R):
        for e in range(es[c], es[c + 1]):
            if prob[e] > 0 and (any_mark or (np.int64(marks[e]) & bits) != 0):
                out[c] = True
                break
    return out


@njit(cache=True)
def _leaving(es, succ, prob, inside):
    R = es.shape[0] - 1
    out = np.zeros(R, dtype=np.bool_)
    for c in range(R):
        for e in range(es[c], es[c + 1]):
            if prob[e] > 0 and not inside[succ[e]]:
                out[c] = True
                break
    return out


def reverse_edges(a: Arrays, choices: NDArray[np.bool_], sources: NDArray[np.bool_] | None = None,
                  store_choice: bool = False):
    """The positive entries of ``choices`` (at ``sources`` states when given) grouped by
    successor: ``ptr`` (N+1,) and, for successor ``t``, ``src[ptr[t]:ptr[t+1]]`` the source
    states (or choices with ``store_choice``) in entry order; both int32 where that fits."""
    N = a.num_states
    use_src = sources is not None
    srcmask = np.asarray(sources, dtype=np.bool_) if use_src else np.zeros(0, dtype=np.bool_)
    ch = np.asarray(choices, dtype=np.bool_)
    ptr = np.zeros(N + 1, dtype=index_dtype(a.num_entries + 1))
    _reverse_count(a.row_start, a.entry_start, a.successor, a.probability, ch, srcmask, use_src, ptr)
    src = np.empty(int(ptr[N]), dtype=index_dtype(max(N, a.num_choices)))
    _reverse_fill(a.row_start, a.entry_start, a.successor, a.probability, ch, srcmask, use_src, store_choice, ptr, src)
    return ptr, src


@njit(cache=True)
def _reverse_count(rs, es, succ, prob, choices, sources, use_sources, ptr):
    """``ptr[t]``: the number of edges into the states before ``t``."""
    N = rs.shape[0] - 1
    for s in range(N):
        if use_sources and not sources[s]:
            continue
        for c in range(rs[s], rs[s + 1]):
            if choices[c]:
                for e in range(es[c], es[c + 1]):
                    if prob[e] > 0:
                        ptr[succ[e] + 1] += 1
    for i in range(N):
        ptr[i + 1] += ptr[i]


@njit(cache=True)
def _reverse_fill(rs, es, succ, prob, choices, sources, use_sources, store_choice, ptr, out):
    """Fill the buckets, using ``ptr[t + 1]`` as the cursor of bucket ``t`` (shifted back by one
    bucket first and restored by the filling: no second pointer array)."""
    N = rs.shape[0] - 1
    for t in range(N, 0, -1):
        ptr[t] = ptr[t - 1]
    for s in range(N):  # entries in source order: every bucket is sorted
        if use_sources and not sources[s]:
            continue
        for c in range(rs[s], rs[s + 1]):
            if choices[c]:
                for e in range(es[c], es[c + 1]):
                    if prob[e] > 0:
                        t = succ[e]
                        out[ptr[t + 1]] = c if store_choice else s
                        ptr[t + 1] += 1


def backward_reach(a: Arrays, goal: NDArray[np.bool_], choices: NDArray[np.bool_], sources: NDArray[np.bool_] | None = None):
    """States that reach ``goal`` along positive entries of ``choices`` (sources restricted to
    ``sources`` when given), and a BFS predecessor toward the goal for every reached non-goal state.

    Returns ``(reached (N,) bool, toward (N,) int32 or int64)``: ``toward[s]`` is a successor of ``s`` one
    BFS layer closer to the goal (-1 for goal and unreached states). The search starts from the
    goal states in increasing order and scans the predecessors of each state in increasing
    order (breadth-first search, compiled with numba).
    """
    ptr, pred = reverse_edges(a, choices, sources)
    return _bfs_backward(ptr, pred, np.asarray(goal, dtype=np.bool_))


def forward_reach(a: Arrays, start: NDArray[np.bool_], choices: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(N,) states reachable from ``start`` along positive entries of ``choices``."""
    return _bfs_forward(a.row_start, a.entry_start, a.successor, a.probability, np.asarray(choices, dtype=np.bool_),
                        np.asarray(start, dtype=np.bool_))


@njit(cache=True)
def _bfs_backward(ptr, pred, goal):
    N = goal.shape[0]
    reached = np.zeros(N, dtype=np.bool_)
    toward = np.full(N, -1, dtype=pred.dtype)
    queue = np.empty(N, dtype=pred.dtype)
    head = tail = 0
    for s in range(N):
        if goal[s]:
            reached[s] = True
            queue[tail] = s
            tail += 1
    while head < tail:
        u = queue[head]
        head += 1
        for k in range(ptr[u], ptr[u + 1]):
            v = pred[k]
            if not reached[v]:
                reached[v] = True
                toward[v] = u
                queue[tail] = v
                tail += 1
    return reached, toward


@njit(cache=True)
def _bfs_forward(rs, es, succ, prob, choices, start):
    N = start.shape[0]
    reached = np.zeros(N, dtype=np.bool_)
    queue = np.empty(N, dtype=succ.dtype)
    head = tail = 0
    for s in range(N):
        if start[s]:
            reached[s] = True
            queue[tail] = s
            tail += 1
    while head < tail:
        u = queue[head]
        head += 1
        for c in range(rs[u], rs[u + 1]):
            if not choices[c]:
                continue
            for e in range(es[c], es[c + 1]):
                t = succ[e]
                if prob[e] > 0 and not reached[t]:
                    reached[t] = True
                    queue[tail] = t
                    tail += 1
    return reached


def choice_toward(a: Arrays, choices: NDArray[np.bool_], toward: NDArray[np.int64]) -> NDArray[np.int64]:
    """(N,) a row in ``choices`` of every state ``s`` with ``toward[s] >= 0`` that has a positive
    entry to ``toward[s]`` (the first such entry's row; -1 elsewhere)."""
    return _choice_toward(a.row_start, a.entry_start, a.successor, a.probability, np.asarray(choices, dtype=np.bool_),
                          np.asarray(toward))


@njit(cache=True)
def _choice_toward(rs, es, succ, prob, choices, toward):
    N = rs.shape[0] - 1
    out = np.full(N, -1, dtype=np.int64)
    for s in range(N):
        t = toward[s]
        if t < 0:
            continue
        for c in range(rs[s], rs[s + 1]):
            if not choices[c]:
                continue
            for e in range(es[c], es[c + 1]):
                if prob[e] > 0 and succ[e] == t:
                    out[s] = c
                    break
            if out[s] >= 0:
                break
    return out


def first_choice(a: Arrays, choices: NDArray[np.bool_]) -> NDArray[np.int64]:
    """(N,) the first row in ``choices`` of every state (-1 if none)."""
    return _first_choice(a.row_start, np.asarray(choices, dtype=np.bool_))


@njit(cache=True)
def _first_choice(rs, choices):
    N = rs.shape[0] - 1
    out = np.full(N, -1, dtype=np.int64)
    for s in range(N):
        for c in range(rs[s], rs[s + 1]):
            if choices[c]:
                out[s] = c
                break
    return out


def to_local(a: Arrays, rows: NDArray[np.int64]) -> NDArray[np.int64]:
    """Global rows (-1 kept) -> local choice indices (a new int64 array)."""
    return _to_local(a.row_start, np.asarray(rows))


@njit(cache=True)
def _to_local(rs, rows):
    out = np.empty(rows.shape[0], dtype=np.int64)
    for s in range(rows.shape[0]):
        out[s] = rows[s] - rs[s] if rows[s] >= 0 else -1
    return out


def flat_true(mask: NDArray[np.bool_]) -> NDArray[np.integer]:
    """``np.flatnonzero(mask)`` in int32 where that fits (half the memory)."""
    return _flat_true(np.asarray(mask, dtype=np.bool_), np.zeros(0, dtype=index_dtype(mask.shape[0])))


@njit(cache=True)
def _flat_true(mask, like):
    n = 0
    for i in range(mask.shape[0]):
        if mask[i]:
            n += 1
    out = np.empty(n, dtype=like.dtype)
    n = 0
    for i in range(mask.shape[0]):
        if mask[i]:
            out[n] = i
            n += 1
    return out


@njit(cache=True)
def tarjan(ptr, succ, edge, alive):
    """Strongly connected components by Tarjan's algorithm (iterative, compiled with numba) of
    the graph on the nodes ``v`` with ``alive[v]`` whose edges are ``v -> succ[e]`` for the
    ``e`` in ``ptr[v]:ptr[v + 1]`` with ``edge[e]`` (edges into dead nodes are ignored).

    Returns ``comp`` (int32, -1 at dead nodes) numbering the SCCs in the order Tarjan completes
    them -- every SCC after all the SCCs it reaches --, their count, and ``order``, ``bounds``:
    ``order[bounds[k]:bounds[k + 1]]`` are the nodes of SCC ``k`` as they left the stack. The
    analyses that need that order (levels, block-triangular solves) and those that need only the
    partition (end components) all use this one kernel."""
    n = ptr.shape[0] - 1
    index = np.full(n, -1, dtype=np.int32)
    low = np.zeros(n, dtype=np.int32)
    stack = np.empty(n, dtype=np.int32)
    on_stack = np.zeros(n, dtype=np.bool_)
    cst = np.empty(n, dtype=np.int32)
    cpos = np.empty(n, dtype=ptr.dtype)
    comp = np.full(n, -1, dtype=np.int32)
    order = np.empty(n, dtype=np.int32)
    bounds = np.zeros(n + 1, dtype=np.int32)  # node numbers are int32 here, as index and low
    nout = 0
    sp = 0
    counter = 0
    count = 0
    for root in range(n):
        if not alive[root] or index[root] >= 0:
            continue
        top = 0
        cst[0] = root
        cpos[0] = ptr[root]
        index[root] = counter
        low[root] = counter
        counter += 1
        stack[sp] = root
        sp += 1
        on_stack[root] = True
        while top >= 0:
            v = cst[top]
            pushed = False
            while cpos[top] < ptr[v + 1]:
                e = cpos[top]
                cpos[top] += 1
                if not edge[e]:
                    continue
                w = succ[e]
                if not alive[w]:
                    continue
                if index[w] < 0:
                    index[w] = counter
                    low[w] = counter
                    counter += 1
                    stack[sp] = w
                    sp += 1
                    on_stack[w] = True
                    top += 1
                    cst[top] = w
                    cpos[top] = ptr[w]
                    pushed = True
                    break
                elif on_stack[w] and index[w] < low[v]:
                    low[v] = index[w]
            if pushed:
                continue
            if low[v] == index[v]:
                while True:
                    sp -= 1
                    w = stack[sp]
                    on_stack[w] = False
                    comp[w] = count
                    order[nout] = w
                    nout += 1
                    if w == v:
                        break
                count += 1
                bounds[count] = nout
            top -= 1
            if top >= 0:
                u = cst[top]
                if low[v] < low[u]:
                    low[u] = low[v]
    return comp, count, order[:nout], bounds[: count + 1]
