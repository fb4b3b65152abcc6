"""Policy iteration for reachability in MDPs, with exact policy evaluation (for :mod:`secplan.verify.mdp.reachability`).

Each round evaluates the current policy exactly on the maybe states (``(I - P) v = b``, solved
block by block along its SCCs, :mod:`secplan.verify.mdp.linsolve`) and switches every state to its best
choice where that is better by more than ``tol``. Started from a proper policy (every maybe
state reaches the value-1 states with positive probability), strict improvement keeps it
proper, so every system is regular.

References
----------
Puterman, *Markov Decision Processes*, 1994, Section 6.4; Forejt, Kwiatkowska, Norman, Parker,
SFM 2011, Section 4.2.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from secplan.verify.mdp._sparse import Arrays, backward_reach
from secplan.verify.mdp.linsolve import SingularSystem, solve_csr
from secplan.verify.mdp.maybe_system import MaybeSystem

__all__ = ["SingularPolicy", "policy_iteration", "warm_policy"]


def warm_policy(a: Arrays, sys: MaybeSystem, yes, maybe, initial, attractor: NDArray[np.int64]) -> NDArray[np.int64]:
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


class SingularPolicy(ArithmeticError):
    """A policy evaluation system was singular (an improper policy): a bug, reported as a status."""


def policy_iteration(sys: MaybeSystem, policy: NDArray[np.int64], maximize: bool, tol: float, max_iterations: int):
    """Policy iteration from the proper ``policy`` (global rows of the maybe states).

    Returns the values of the maybe states, the final policy, the number of rounds and whether
    it converged (no choice better by more than ``tol``) within ``max_iterations`` rounds.
    Raises :class:`SingularPolicy` if an evaluated policy was not proper.
    """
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


def _evaluate(sys: MaybeSystem, policy_rows: NDArray[np.int64]) -> NDArray[np.float64]:
    """Exact value of a proper policy on the maybe states: (I - P_mm) v = b, solved block by
    block along the system's SCCs (:func:`secplan.verify.mdp.linsolve.solve_blocks`)."""
    pos = np.searchsorted(sys.rows, policy_rows)  # index into sys.rows
    if sys.m == 0:
        return np.zeros(0)
    try:
        indptr, indices, data = _take_rows(sys.indptr, sys.indices, sys.data, pos)
        return solve_csr(indptr, indices, data, sys.b[pos])
    except SingularSystem:
        raise SingularPolicy() from None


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
