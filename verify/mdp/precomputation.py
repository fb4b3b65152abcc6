"""Qualitative (graph) precomputation for reachability in MDPs: Prob0 and Prob1, max and min.

For a target set T and the choices ``allowed``:

- ``prob0_max``: Pmax(F T) = 0, no path to T (backward reachability);
- ``prob1_max``: Pmax(F T) = 1 (nested fixpoint nu X. mu Y. T | {s : some choice stays in X
  and moves to Y});
- ``prob0_min``: Pmin(F T) = 0, some strategy avoids T forever (complement of the forced
  attractor of T, computed with a frontier over a reverse index);
- ``prob1_min``: Pmin(F T) = 1, every strategy reaches T almost surely (no path outside T to
  the ``prob0_min`` states).

States without allowed choices (dead ends) outside T never reach T. Entries with probability 0
are not edges. ``*_with_strategy`` variants also return, per state, a witnessing row.

References
----------
Baier and Katoen, *Principles of Model Checking*, 2008, Alg. 45 and 46 and Section 10.6.1;
Forejt, Kwiatkowska, Norman, Parker, "Automated verification techniques for probabilistic
systems", SFM 2011, Section 4.1 (Prob0A, Prob0E, Prob1E, Prob1A).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from numba import njit

from secplan.verify.mdp._sparse import (
    Arrays,
    arrays,
    backward_reach,
    choice_toward,
    first_choice,
    forward_reach,
    leaving_choices,
    per_choice,
    reverse_edges,
    row_states,
)

__all__ = ["target_mask", "reachable_from", "prob0_max", "prob1_max", "prob0_min", "prob1_min"]


def reachable_from(model: Any, start: NDArray[np.bool_], allowed: NDArray[np.bool_] | None = None) -> NDArray[np.bool_]:
    """(N,) the states reachable from ``start`` along positive entries of the ``allowed`` choices.

    >>> from secplan.verify.mdp import SparseMDP
    >>> m = SparseMDP.from_rows([[{1: 1.0}], [{1: 1.0}], [{0: 1.0}]])
    >>> reachable_from(m, np.array([True, False, False])).tolist()
    [True, True, False]
    """
    a = arrays(model, allowed)
    return forward_reach(a, np.asarray(start, dtype=bool), a.allowed)


def target_mask(a: Arrays, target: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """``target`` as a boolean array over the states; a clear error when it does not fit."""
    t = np.asarray(target, dtype=bool)
    if t.shape != (a.num_states,):
        raise ValueError(f"target must be a boolean array over the {a.num_states} states, got shape {t.shape}")
    return t


def prob0_max(model: Any, target: NDArray[np.bool_], allowed: NDArray[np.bool_] | None = None) -> NDArray[np.bool_]:
    """States from which no strategy reaches ``target`` (Pmax = 0).

    Examples
    --------
    >>> from secplan.verify.mdp import SparseMDP
    >>> m = SparseMDP.from_rows([[{1: 1.0}, {2: 1.0}], [{1: 1.0}], [{2: 1.0}]])
    >>> prob0_max(m, np.array([False, True, False])).tolist()
    [False, False, True]
    """
    a = arrays(model, allowed)
    t = target_mask(a, target)
    reached, _ = backward_reach(a, t, a.allowed)
    return ~reached


def prob1_max_with_strategy(a: Arrays, t: NDArray[np.bool_]) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
    """Prob1E and, at its non-target states, rows that reach T almost surely."""
    X = np.ones(a.num_states, dtype=bool)
    while True:
        stay = a.allowed & per_choice(a, X) & ~leaving_choices(a, X)
        Y, toward = backward_reach(a, t, stay)
        Y |= t
        if np.array_equal(X, Y):
            rows = choice_toward(a, stay, toward)
            rows[~Y | t] = -1
            return Y, rows
        X = Y


def prob1_max(model: Any, target: NDArray[np.bool_], allowed: NDArray[np.bool_] | None = None) -> NDArray[np.bool_]:
    """States from which some strategy reaches ``target`` almost surely (Pmax = 1).

    Examples
    --------
    State 0 may loop, go to the target 1, or gamble half/half between 1 and the sink 2:

    >>> from secplan.verify.mdp import SparseMDP
    >>> m = SparseMDP.from_rows([[{0: 1.0}, {1: 0.5, 2: 0.5}], [{1: 1.0}], [{2: 1.0}], [{0: 0.5, 3: 0.5}]])
    >>> prob1_max(m, np.array([False, True, False, False])).tolist()
    [False, True, False, False]
    """
    a = arrays(model, allowed)
    return prob1_max_with_strategy(a, target_mask(a, target))[0]


def prob0_min_with_strategy(a: Arrays, t: NDArray[np.bool_]) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
    """Prob0E and, at its states, rows that avoid the forced attractor of T (stay in Prob0E)."""
    ptr, rev = reverse_edges(a, a.allowed, store_choice=True)  # allowed choices by successor
    attr, hit = _forced_attractor(a.row_start, ptr, rev, a.allowed, np.asarray(t, dtype=np.bool_))
    del ptr, rev
    zero = ~attr
    rows = np.where(zero, first_choice(a, a.allowed & ~hit), -1)
    return zero, rows


@njit(cache=True)
def _forced_attractor(rs, ptr, rev, allowed, t):
    """The states all of whose allowed choices may enter the attractor of ``t``, grown from
    ``t`` (a worklist over the reverse index ``ptr``/``rev`` of the allowed choices' positive
    entries), and the allowed choices with a positive entry into it."""
    N = t.shape[0]
    cs = row_states(rs, rev)
    attr = t.copy()
    hit = np.zeros(cs.shape[0], dtype=np.bool_)
    remaining = np.zeros(N, dtype=np.int64)
    for c in range(cs.shape[0]):
        if allowed[c]:
            remaining[cs[c]] += 1
    work = np.empty(N, dtype=np.int64)
    nw = 0
    for s in range(N):
        if t[s]:
            work[nw] = s
            nw += 1
    while nw > 0:
        nw -= 1
        u = work[nw]
        for k in range(ptr[u], ptr[u + 1]):
            c = rev[k]
            if hit[c]:
                continue
            hit[c] = True
            s = cs[c]
            remaining[s] -= 1
            if remaining[s] == 0 and not attr[s]:
                attr[s] = True
                work[nw] = s
                nw += 1
    return attr, hit


def prob0_min(model: Any, target: NDArray[np.bool_], allowed: NDArray[np.bool_] | None = None) -> NDArray[np.bool_]:
    """States from which some strategy avoids ``target`` forever (Pmin = 0).

    Examples
    --------
    >>> from secplan.verify.mdp import SparseMDP
    >>> m = SparseMDP.from_rows([[{0: 1.0}, {1: 1.0}], [{1: 1.0}], [{0: 0.5, 1: 0.5}]])
    >>> prob0_min(m, np.array([False, True, False])).tolist()
    [True, False, False]
    """
    a = arrays(model, allowed)
    return prob0_min_with_strategy(a, target_mask(a, target))[0]


def prob1_min(model: Any, target: NDArray[np.bool_], allowed: NDArray[np.bool_] | None = None) -> NDArray[np.bool_]:
    """States from which every strategy reaches ``target`` almost surely (Pmin = 1).

    Examples
    --------
    >>> from secplan.verify.mdp import SparseMDP
    >>> m = SparseMDP.from_rows([[{0: 1.0}, {1: 1.0}], [{1: 1.0}], [{0: 0.5, 1: 0.5}], [{1: 1.0}]])
    >>> prob1_min(m, np.array([False, True, False, False])).tolist()
    [False, True, False, True]
    """
    a = arrays(model, allowed)
    t = target_mask(a, target)
    zero, _ = prob0_min_with_strategy(a, t)
    reach, _ = backward_reach(a, zero, a.allowed, sources=~t)
    return ~reach
