"""Maximal end-component decomposition of an MDP in sparse layout.

An end component (EC) is a set of states T with a non-empty set of choices A(s) for every
s in T such that every positive-probability successor of a choice in A(s) lies in T, and the
graph of T under these choices is strongly connected. The maximal ones (MECs) partition the
states that lie in some EC. Computed by iterating strongly connected components
(``scipy.sparse.csgraph.connected_components``), removing choices that leave their SCC and
states left without choices, until stable.

References
----------
de Alfaro, *Formal Verification of Probabilistic Systems*, PhD thesis, Stanford 1997, Alg. 3.1;
Baier and Katoen, *Principles of Model Checking*, MIT Press 2008, Alg. 47 (MEC decomposition);
Chatterjee and Henzinger, "Faster and dynamic algorithms for maximal end-component
decomposition", SODA 2011 (the iterated-SCC scheme).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from secplan.verify.mdp._sparse import arrays
from secplan.verify.status import Result, Status


def _gather(ptr: NDArray[np.int64], nodes: NDArray[np.int64]) -> NDArray[np.int64]:
    """Concatenation of the ranges ptr[n]:ptr[n+1] for ``nodes``."""
    lo, hi = ptr[nodes], ptr[nodes + 1]
    lens = hi - lo
    total = int(lens.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    return np.repeat(lo - np.concatenate([[0], np.cumsum(lens)[:-1]]), lens) + np.arange(total, dtype=np.int64)

__all__ = ["EndComponents", "maximal_end_components"]


@dataclass(frozen=True, eq=False)
class EndComponents(Result):
    """The MECs of an MDP.

    Attributes
    ----------
    labels : int64 (N,)
        MEC number 0..count-1 of every state, -1 for states in no end component.
    choices : bool (R,)
        The choices of the MECs: allowed choices whose positive successors all lie in their
        state's MEC.
    count : int
        Number of MECs.
    iterations : int
        SCC rounds used.
    status : Status
        OK (the decomposition is exact; it has no failure mode).
    seconds : float
    """

    labels: NDArray[np.int64]
    choices: NDArray[np.bool_]
    count: int
    iterations: int

    @property
    def in_ec(self) -> NDArray[np.bool_]:
        """(N,) whether each state lies in some end component."""
        return self.labels >= 0

    def states_of(self, k: int) -> NDArray[np.int64]:
        """The states of MEC ``k``."""
        return np.flatnonzero(self.labels == k)

    def members(self) -> list[NDArray[np.int64]]:
        """The states of every MEC, in label order."""
        order = np.argsort(self.labels, kind="stable")
        lab = self.labels[order]
        cut = np.searchsorted(lab, np.arange(self.count + 1))
        return [order[cut[k] : cut[k + 1]] for k in range(self.count)]


def maximal_end_components(
    model: Any,
    allowed: NDArray[np.bool_] | None = None,
    states: NDArray[np.bool_] | None = None,
) -> EndComponents:
    """MEC decomposition of ``model`` restricted to ``allowed`` choices and ``states``.

    Parameters
    ----------
    model : object with ``row_start``, ``entry_start``, ``successor``, ``probability``
        An MDP in sparse layout (a Game, a Product or :class:`verify.mdp.SparseMDP`); owners
        are ignored.
    allowed : bool (R,), optional
        Only these choices may be used (default: all).
    states : bool (N,), optional
        Only these states may belong to an EC (default: all).

    Returns
    -------
    EndComponents

    Examples
    --------
    Two states with a loop between them and an exit from state 1 to the absorbing state 2:

    >>> from secplan.verify.mdp import SparseMDP
    >>> m = SparseMDP.from_rows([[{1: 1.0}], [{0: 1.0}, {2: 1.0}], [{2: 1.0}]])
    >>> ec = maximal_end_components(m)
    >>> ec.count, ec.labels.tolist(), ec.choices.tolist()
    (2, [0, 0, 1], [True, True, False, True])
    """
    t0 = time.perf_counter()
    a = arrays(model, allowed)
    N = a.num_states
    pos = a.positive
    alive_s = np.ones(N, dtype=bool) if states is None else np.asarray(states, dtype=bool).copy()
    if alive_s.shape != (N,):
        raise ValueError(f"states must be a boolean array over the {N} states, got shape {alive_s.shape}")
    alive_c = a.allowed & alive_s[a.choice_state]
    src, dst = a.entry_state, a.successor
    cs = a.choice_state
    # reverse index of the positive entries by successor, for local propagation of removals
    e_pos = np.flatnonzero(pos)
    e_pos = e_pos[np.argsort(dst[e_pos], kind="stable")]
    ptr = np.searchsorted(dst[e_pos], np.arange(N + 1))
    remaining = np.bincount(cs[alive_c], minlength=N).astype(np.int64)

    def drop_choices(ch: NDArray[np.int64]) -> NDArray[np.int64]:
        """Remove live choices ``ch``; return the states left without choices (now dead)."""
        ch = ch[alive_c[ch]]
        alive_c[ch] = False
        st, cnt = np.unique(cs[ch], return_counts=True)
        remaining[st] -= cnt
        dead = st[(remaining[st] == 0) & alive_s[st]]
        alive_s[dead] = False
        return dead

    def propagate(dead: NDArray[np.int64]) -> None:
        """Choices entering a dead state die; states without choices die; until stable."""
        while dead.size:
            ents = e_pos[_gather(ptr, dead)]
            dead = drop_choices(np.unique(a.entry_choice[ents]))

    first_dead = alive_s & (remaining == 0)
    alive_s &= ~first_dead
    propagate(np.flatnonzero(~alive_s))
    it = 0
    while True:
        it += 1
        e = pos & alive_c[a.entry_choice]
        g = csr_matrix((np.ones(int(e.sum()), dtype=np.int8), (src[e], dst[e])), shape=(N, N))
        _, lab = connected_components(g, directed=True, connection="strong")
        lab = np.where(alive_s, lab, -1)
        # a choice must keep every positive successor inside its state's SCC
        leave = np.unique(a.entry_choice[e & (lab[dst] != lab[src])])
        if leave.size == 0:
            labels = lab
            break
        propagate(drop_choices(leave))
    # renumber 0..count-1 in order of first state
    live = labels >= 0
    uniq, first = np.unique(labels[live], return_index=True)
    order = np.argsort(first)
    remap = np.full(int(uniq.max()) + 1 if uniq.size else 0, -1, dtype=np.int64)
    remap[uniq[order]] = np.arange(uniq.size, dtype=np.int64)
    out = np.full(N, -1, dtype=np.int64)
    out[live] = remap[labels[live]]
    out.setflags(write=False)
    alive_c.setflags(write=False)
    return EndComponents(Status.OK, labels=out, choices=alive_c, count=int(uniq.size), iterations=it,
                         seconds=time.perf_counter() - t0)
