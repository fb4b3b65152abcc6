"""Shared sparse-array helpers of the MDP analyses (not public).

An MDP is any object with Storm-style sparse arrays ``row_start`` (N+1,), ``entry_start``
(R+1,), ``successor`` (E,) and ``probability`` (E,) -- a :class:`models.game.Game`, a
:class:`verify.product.Product`, or :class:`verify.mdp.SparseMDP`. Owners are ignored: every
choice is the one player's. ``allowed`` (R,) bool restricts the choices (e.g. the one choice a
fixed strategy picks); entries with probability 0 are not edges.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from numba import njit

from secplan.models.sparse import LayoutSizes


@dataclass(frozen=True, eq=False)
class Arrays(LayoutSizes):
    """Flat views of an MDP plus derived index arrays (stored, not recomputed on every use)."""

    row_start: NDArray[np.int64]
    entry_start: NDArray[np.int64]
    successor: NDArray[np.int64]
    probability: NDArray[np.float64]
    choice_state: NDArray[np.int64]  # (R,)
    entry_choice: NDArray[np.int64]  # (E,)
    entry_state: NDArray[np.int64]  # (E,) source state of every entry
    allowed: NDArray[np.bool_]  # (R,)

    @property
    def positive(self) -> NDArray[np.bool_]:
        return self.probability > 0


def arrays(model: Any, allowed: NDArray[np.bool_] | None = None) -> Arrays:
    """Flat arrays of ``model`` with ``allowed`` checked (default: every choice)."""
    rs = np.asarray(model.row_start, dtype=np.int64)
    es = np.asarray(model.entry_start, dtype=np.int64)
    succ = np.asarray(model.successor, dtype=np.int64)
    prob = np.asarray(model.probability, dtype=np.float64)
    N = rs.shape[0] - 1
    R = int(rs[-1])
    if es.shape != (R + 1,) or succ.shape != (int(es[-1]),) or prob.shape != succ.shape:
        raise ValueError("MDP arrays are inconsistent: entry_start must have R+1 entries and successor/probability E")
    cs = np.repeat(np.arange(N, dtype=np.int64), np.diff(rs))
    ec = np.repeat(np.arange(R, dtype=np.int64), np.diff(es))
    if allowed is None:
        al = np.ones(R, dtype=bool)
    else:
        al = np.asarray(allowed, dtype=bool)
        if al.shape != (R,):
            raise ValueError(f"allowed must be a boolean array over the {R} choices, got shape {al.shape}")
    return Arrays(rs, es, succ, prob, cs, ec, cs[ec], al)


def any_per_choice(a: Arrays, entry_mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(R,) whether some entry of each choice is in ``entry_mask``."""
    out = np.zeros(a.num_choices, dtype=bool)
    out[a.entry_choice[entry_mask]] = True
    return out


def any_per_state(a: Arrays, choice_mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(N,) whether some choice of each state is in ``choice_mask``."""
    out = np.zeros(a.num_states, dtype=bool)
    out[a.choice_state[choice_mask]] = True
    return out


def backward_reach(a: Arrays, goal: NDArray[np.bool_], choices: NDArray[np.bool_], sources: NDArray[np.bool_] | None = None):
    """States that reach ``goal`` along positive entries of ``choices`` (sources restricted to
    ``sources`` when given), and a BFS predecessor toward the goal for every reached non-goal state.

    Returns ``(reached (N,) bool, toward (N,) int64)``: ``toward[s]`` is a successor of ``s`` one
    BFS layer closer to the goal (-1 for goal and unreached states). The search starts from the
    goal states in increasing order and scans the predecessors of each state in increasing
    order (breadth-first search, compiled with numba).
    """
    e = a.positive & choices[a.entry_choice]
    if sources is not None:
        e &= sources[a.entry_state]
    return _bfs_backward(a.entry_state, a.successor, e, np.asarray(goal, dtype=np.bool_))


def forward_reach(a: Arrays, start: NDArray[np.bool_], choices: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(N,) states reachable from ``start`` along positive entries of ``choices``."""
    e = a.positive & choices[a.entry_choice]
    return _bfs_forward(a.row_start, a.entry_start, a.successor, e, np.asarray(start, dtype=np.bool_))


@njit(cache=True)
def _bfs_backward(src, dst, edge, goal):
    N = goal.shape[0]
    ptr = np.zeros(N + 1, dtype=np.int64)
    for e in range(src.shape[0]):
        if edge[e]:
            ptr[dst[e] + 1] += 1
    for i in range(N):
        ptr[i + 1] += ptr[i]
    fill = ptr[:-1].copy()
    pred = np.empty(ptr[N], dtype=np.int64)
    for e in range(src.shape[0]):  # entries are in source order, so each bucket is sorted
        if edge[e]:
            pred[fill[dst[e]]] = src[e]
            fill[dst[e]] += 1
    reached = np.zeros(N, dtype=np.bool_)
    toward = np.full(N, -1, dtype=np.int64)
    queue = np.empty(N, dtype=np.int64)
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
def _bfs_forward(rs, es, succ, edge, start):
    N = start.shape[0]
    reached = np.zeros(N, dtype=np.bool_)
    queue = np.empty(N, dtype=np.int64)
    head = tail = 0
    for s in range(N):
        if start[s]:
            reached[s] = True
            queue[tail] = s
            tail += 1
    while head < tail:
        u = queue[head]
        head += 1
        for e in range(es[rs[u]], es[rs[u + 1]]):
            if edge[e] and not reached[succ[e]]:
                reached[succ[e]] = True
                queue[tail] = succ[e]
                tail += 1
    return reached


def choice_toward(a: Arrays, choices: NDArray[np.bool_], toward: NDArray[np.int64]) -> NDArray[np.int64]:
    """(N,) a row in ``choices`` of every state ``s`` with ``toward[s] >= 0`` that has a positive
    entry to ``toward[s]`` (-1 elsewhere)."""
    N = a.num_states
    e = np.flatnonzero(a.positive & choices[a.entry_choice])
    tw = toward[a.entry_state[e]]
    hit = e[(tw >= 0) & (a.successor[e] == tw)]
    out = np.full(N, -1, dtype=np.int64)
    # the last assignment wins: reverse so the first matching entry is kept
    out[a.entry_state[hit][::-1]] = a.entry_choice[hit][::-1]
    return out


def first_choice(a: Arrays, choices: NDArray[np.bool_]) -> NDArray[np.int64]:
    """(N,) the first row in ``choices`` of every state (-1 if none)."""
    out = np.full(a.num_states, -1, dtype=np.int64)
    r = np.flatnonzero(choices)
    out[a.choice_state[r][::-1]] = r[::-1]
    return out


def to_local(a: Arrays, rows: NDArray[np.int64]) -> NDArray[np.int64]:
    """Global rows (-1 kept) -> local choice indices."""
    return np.where(rows >= 0, rows - a.row_start[:-1], -1).astype(np.int64)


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
    cpos = np.empty(n, dtype=np.int64)
    comp = np.full(n, -1, dtype=np.int32)
    order = np.empty(n, dtype=np.int32)
    bounds = np.zeros(n + 1, dtype=np.int64)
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
