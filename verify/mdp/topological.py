"""Topological decomposition of a sparse model: SCC levels and the sub-model of one level.

The strongly connected components (SCCs) of a model's graph (positive-probability entries of
all rows) form a DAG. The **level** of an SCC is the length of the longest path from it to a
bottom SCC in that DAG: bottom SCCs have level 0, and every entry that leaves an SCC goes to a
strictly lower level. So the states of one level never reach each other across SCCs, and once
the values of all lower levels are known, the states of a level can be solved on their own:
every exit entry ``s -> t`` (t on a lower level, with known value ``v(t)``) is replaced by a
move to one of two sinks, WIN with probability ``p * v(t)`` and LOSE with ``p * (1 - v(t))``.
WIN loops with the acceptance mark B_0 (accepting), LOSE with C_0 (rejecting), so the
probability of the objective from any state of the level is unchanged: a play leaves a level
at most once, and the marks of the exit entry itself are irrelevant to an infinite-run
condition. This holds for reachability, Rabin and Streett conditions of MDPs and for games
alike, so the exact solvers run level by level on models a few times to a few hundred times
smaller than the whole product (Storm's topological solvers use the same decomposition).

References
----------
Tarjan, "Depth-first search and linear graph algorithms", SIAM J. Comput. 1972 (SCCs);
Dai, Mausam, Weld, Goldsmith, "Topological value iteration algorithms", JAIR 2011;
Azeem, Evangelidis, Kretinsky, Slivinskiy, Weininger, "Optimistic and topological value
iteration for simple stochastic games", ATVA 2022.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from numba import njit

from secplan.models.sparse import SparseLayout, SparseModel
from secplan.verify.mdp._sparse import tarjan

__all__ = ["Levels", "scc_levels", "LevelModel", "level_model", "WIN_MARK", "LOSE_MARK"]

#: the marks of the sinks' self-loops: B_0 (accepting for pair 0) and C_0 (rejecting)
WIN_MARK = 2
LOSE_MARK = 1


@dataclass(frozen=True, eq=False)
class Levels:
    """SCC levels of a model (see the module docstring).

    Attributes
    ----------
    level : int32 (N,)
        The level of every state (0: bottom SCCs).
    order : int32 (N,) (int64 above 2**31 states)
        The states sorted by level (increasing state number within a level).
    bounds : int64 (count + 1,)
        ``order[bounds[l]:bounds[l + 1]]`` are the states of level ``l``.
    num_sccs : int
    """

    level: NDArray[np.int32]
    order: NDArray[np.signedinteger]
    bounds: NDArray[np.int64]
    num_sccs: int

    @property
    def count(self) -> int:
        return int(self.bounds.shape[0] - 1)

    def states(self, level: int) -> NDArray[np.signedinteger]:
        """The states of ``level``, sorted (a read-only view of ``order``)."""
        return self.order[self.bounds[level]:self.bounds[level + 1]]


def scc_levels(model: SparseModel) -> Levels:
    """The SCC levels of ``model``'s graph (positive-probability entries of all rows), by
    Tarjan's algorithm (:func:`secplan.verify.mdp._sparse.tarjan`): it completes every SCC after all
    SCCs it reaches, so one pass over the SCCs in that order gives every level from its
    successors' (compiled with numba).

    Examples
    --------
    A chain 0 -> 1 <-> 2 -> 3 with a self-loop at 3: {1, 2} is one SCC above the bottom {3}.

    >>> from secplan.models.sparse import SparseMDP
    >>> m = SparseMDP.from_rows([[{1: 1.0}], [{2: 1.0}], [{1: 0.5, 3: 0.5}], [{3: 1.0}]])
    >>> lv = scc_levels(m)
    >>> lv.level.tolist(), lv.count, lv.states(1).tolist()
    ([2, 1, 1, 0], 3, [1, 2])
    """
    rs = np.asarray(model.row_start)
    es = np.asarray(model.entry_start)
    N = int(rs.shape[0] - 1)
    if N == 0:
        return Levels(np.zeros(0, np.int32), np.zeros(0, np.int64), np.zeros(1, np.int64), 0)
    # the entries of state s are es[rs[s]]:es[rs[s + 1]] (rows are contiguous)
    ptr = es[rs]
    succ = np.asarray(model.successor)
    edge = np.asarray(model.probability) > 0
    comp, num_sccs, members, cbounds = tarjan(ptr, succ, edge, np.ones(N, dtype=np.bool_))
    level = _component_levels(ptr, succ, edge, comp, members, cbounds)[comp]
    del members, cbounds, edge
    count = int(level.max()) + 1
    bounds = np.concatenate([[0], np.cumsum(np.bincount(level, minlength=count))]).astype(np.int64)
    order = _by_level(level, bounds, np.empty(N, dtype=np.int32 if N < 2**31 else np.int64))
    for arr in (level, order, bounds):
        arr.setflags(write=False)
    return Levels(level, order, bounds, int(num_sccs))


@njit(cache=True)
def _by_level(level, bounds, out):
    """The states sorted by level, increasing state number within a level (a stable counting
    sort: no int64 argsort of the model's size)."""
    nxt = bounds[:-1].copy()
    for s in range(level.shape[0]):
        out[nxt[level[s]]] = s
        nxt[level[s]] += 1
    return out


@njit(cache=True)
def _component_levels(ptr, succ, edge, comp, order, bounds):
    """The level of every SCC, in Tarjan's completion order (every SCC after those it reaches):
    1 + the largest level its edges leave to, 0 if none."""
    count = bounds.shape[0] - 1
    level = np.zeros(count, dtype=np.int32)
    for k in range(count):
        lvl = 0
        for i in range(bounds[k], bounds[k + 1]):
            v = order[i]
            for e in range(ptr[v], ptr[v + 1]):
                if edge[e]:
                    c = comp[succ[e]]
                    if c != k and level[c] >= lvl:
                        lvl = level[c] + 1
        level[k] = lvl
    return level


@dataclass(frozen=True, eq=False)
class LevelModel(SparseLayout):
    """The states of one level with exits to the two sinks, in Storm's sparse layout.

    Local state ``i < n`` is global state ``states[i]`` with the same rows in the same order
    (so local choice indices are global ones); ``n`` is WIN and ``n + 1`` LOSE (owner nature,
    one self-loop each). The entries of a row are its internal entries in order, then (if the
    row has an exit) one entry to WIN and one to LOSE.

    Attributes
    ----------
    states : int32 (n,) (int64 above 2**31 states)
        A read-only view of :attr:`Levels.order`.
    owner : int8 (n + 2,)
    row_start, entry_start, successor, probability, marks : the layout
    num_pairs : int
    rows : int64 (R - 2,)
        The global row of every local row but the sinks'.
    trivial : bool
        No internal entry has positive probability: every play leaves in one step.
    """

    states: NDArray[np.integer]
    owner: NDArray[np.int8]
    row_start: NDArray[np.int64]
    entry_start: NDArray[np.int64]
    successor: NDArray[np.int64]
    probability: NDArray[np.float64]
    marks: NDArray[np.int64]
    num_pairs: int
    rows: NDArray[np.int64]
    trivial: bool
    _exit_row: NDArray[np.int64]
    _exit_prob: NDArray[np.float64]
    _exit_succ: NDArray[np.int64]
    _win_entry: NDArray[np.int64]
    _exit_rows: NDArray[np.int64]

    @property
    def size(self) -> int:
        """Level states (without the sinks)."""
        return int(self.states.shape[0])

    def exit_values(self, values: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per local row: the probability mass of leaving to WIN and to LOSE under the values
        ``values`` (global, read at the exits' targets)."""
        R = int(self.row_start[-1])
        v = np.asarray(values, dtype=np.float64)[self._exit_succ]
        win = np.bincount(self._exit_row, weights=self._exit_prob * v, minlength=R)
        lose = np.bincount(self._exit_row, weights=self._exit_prob * (1.0 - v), minlength=R)
        return win, lose  # type: ignore[return-value]  # numpy's stubs: bincount with weights is float64

    def set_exits(self, values: NDArray[np.float64]) -> LevelModel:
        """Read the exits' values from ``values`` (global) in place: the WIN and LOSE entries'
        probabilities are rewritten, nothing else changes (one level model serves both the
        controller's side, exits valued by L, and the attacker's, by U). Returns the model."""
        win, lose = self.exit_values(values)
        self.probability[self._win_entry] = win[self._exit_rows]
        self.probability[self._win_entry + 1] = lose[self._exit_rows]
        return self


def level_model(
    model: SparseModel, levels: Levels, level: int, values: NDArray[np.float64], owner: NDArray[np.int8], marks: NDArray[np.integer],
    num_pairs: int, nature: int,
) -> LevelModel:
    """The sub-model of ``level`` whose exits read their values from ``values`` (global; only
    lower levels are read). ``owner``, ``marks`` and ``num_pairs`` are the model's; ``nature``
    is the owner code given to the sinks.

    Examples
    --------
    >>> from secplan.models.sparse import SparseMDP
    >>> m = SparseMDP.from_rows([[{0: 0.5, 1: 0.5}], [{1: 1.0}]])
    >>> lv = scc_levels(m)
    >>> sub = level_model(m, lv, 1, np.array([0.0, 0.25]), np.zeros(2, np.int8), m.marks, 1, 2)
    >>> sub.successor.tolist(), sub.probability.tolist(), sub.marks.tolist()
    ([0, 1, 2, 1, 2], [0.5, 0.125, 0.375, 1.0, 1.0], [0, 0, 0, 2, 1])
    """
    # one compiled pass counts the level's rows, entries and exits, a second writes them: only
    # the level's part of the model is read, nothing of the model's size is allocated
    rs = np.asarray(model.row_start)
    es = np.asarray(model.entry_start)
    succ = np.asarray(model.successor)
    states = levels.states(level)
    n = states.shape[0]
    R, E, X, trivial = _level_sizes(rs, es, succ, np.asarray(model.probability), levels.level, states, level)
    # indices in int32 where the level's sizes and the model's state and row numbers fit (half the memory)
    idx = np.int32 if max(E, R + 2, int(rs.shape[0]), int(rs[-1])) < 2**31 - 1 else np.int64
    row_start = np.empty(n + 3, dtype=idx)
    entry_start = np.empty(R + 3, dtype=idx)
    successor = np.empty(E, dtype=idx)
    probability = np.empty(E, dtype=np.float64)
    out_marks = np.zeros(E, dtype=np.result_type(np.asarray(marks).dtype, np.uint8))
    rows = np.empty(R, dtype=idx)
    exit_row = np.empty(X, dtype=idx)
    exit_prob = np.empty(X, dtype=np.float64)
    exit_succ = np.empty(X, dtype=idx)
    num_exit_rows = _fill_level(rs, es, succ, np.asarray(model.probability), np.asarray(marks), levels.level, states,
                                level, row_start, entry_start, successor, probability, out_marks, rows, exit_row,
                                exit_prob, exit_succ)
    exit_rows = _rows_with_exits(exit_row, num_exit_rows).astype(idx)
    win_entry = (entry_start[exit_rows + 1] - 2).astype(idx)  # the WIN entry is a row's last but one
    successor[E - 2], successor[E - 1] = n, n + 1
    probability[E - 2:] = 1.0
    out_marks[E - 2], out_marks[E - 1] = WIN_MARK, LOSE_MARK
    own = np.empty(n + 2, dtype=np.int8)
    own[:n] = np.asarray(owner)[states]
    own[n:] = nature
    sub = LevelModel(states, own, row_start, entry_start, successor, probability, out_marks, max(1, int(num_pairs)),
                     rows, bool(trivial), exit_row, exit_prob, exit_succ, win_entry, exit_rows)
    return sub.set_exits(values)


@njit(cache=True)
def _level_sizes(rs, es, succ, prob, level_of, states, level):
    """Rows, entries (with the two sinks' loops), exit entries of a level, and whether no
    internal entry has positive probability."""
    R = 0
    E = 2
    X = 0
    trivial = True
    for i in range(states.shape[0]):
        s = states[i]
        for r in range(rs[s], rs[s + 1]):
            R += 1
            ex = 0
            for e in range(es[r], es[r + 1]):
                if level_of[succ[e]] == level:
                    E += 1
                    if prob[e] > 0:
                        trivial = False
                else:
                    ex += 1
            X += ex
            if ex > 0:
                E += 2
    return R, E, X, trivial


@njit(cache=True)
def _fill_level(rs, es, succ, prob, marks, level_of, states, level, row_start, entry_start, successor, probability,
                out_marks, rows, exit_row, exit_prob, exit_succ):
    """Write the level's layout (see :class:`LevelModel`; the WIN and LOSE entries get their
    probabilities later); returns the number of rows with an exit."""
    n = states.shape[0]
    R = 0
    E = 0
    X = 0
    with_exit = 0
    row_start[0] = 0
    for i in range(n):
        s = states[i]
        for r in range(rs[s], rs[s + 1]):
            rows[R] = r
            entry_start[R] = E
            ex = 0
            for e in range(es[r], es[r + 1]):
                t = succ[e]
                if level_of[t] == level:
                    successor[E] = np.searchsorted(states, t)
                    probability[E] = prob[e]
                    out_marks[E] = marks[e]
                    E += 1
                else:
                    exit_row[X] = R
                    exit_prob[X] = prob[e]
                    exit_succ[X] = t
                    X += 1
                    ex += 1
            if ex > 0:
                successor[E] = n
                successor[E + 1] = n + 1
                E += 2
                with_exit += 1
            R += 1
        row_start[i + 1] = R
    # the sinks' rows: one self-loop each
    row_start[n + 1] = R + 1
    row_start[n + 2] = R + 2
    entry_start[R] = E
    entry_start[R + 1] = E + 1
    entry_start[R + 2] = E + 2
    return with_exit


@njit(cache=True)
def _rows_with_exits(exit_row, count):
    """The distinct rows of ``exit_row`` (non-decreasing), in order."""
    out = np.empty(count, dtype=np.int64)
    k = 0
    last = -1
    for x in range(exit_row.shape[0]):
        r = exit_row[x]
        if r != last:
            out[k] = r
            k += 1
            last = r
    return out
