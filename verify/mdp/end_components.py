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

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from ._sparse import any_per_choice, arrays

__all__ = ["EndComponents", "maximal_end_components"]


@dataclass(frozen=True, eq=False)
class EndComponents:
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

    >>> from verify.mdp import SparseMDP
    >>> m = SparseMDP.from_rows([[{1: 1.0}], [{0: 1.0}, {2: 1.0}], [{2: 1.0}]])
    >>> ec = maximal_end_components(m)
    >>> ec.count, ec.labels.tolist(), ec.choices.tolist()
    (2, [0, 0, 1], [True, True, False, True])
    """
    a = arrays(model, allowed)
    N, R = a.num_states, a.num_choices
    pos = a.positive
    alive_s = np.ones(N, dtype=bool) if states is None else np.asarray(states, dtype=bool).copy()
    if alive_s.shape != (N,):
        raise ValueError(f"states must be a boolean array over the {N} states, got shape {alive_s.shape}")
    alive_c = a.allowed & alive_s[a.choice_state]
    src, dst = a.entry_state, a.successor
    labels = np.full(N, -1, dtype=np.int64)
    it = 0
    while True:
        it += 1
        # choices with a positive entry leaving the live states cannot be in an EC
        alive_c &= ~any_per_choice(a, pos & ~alive_s[dst])
        alive_s &= np.bincount(a.choice_state[alive_c], minlength=N) > 0
        alive_c &= alive_s[a.choice_state]
        e = pos & alive_c[a.entry_choice] & alive_s[dst]
        g = csr_matrix((np.ones(int(e.sum()), dtype=np.int8), (src[e], dst[e])), shape=(N, N))
        _, lab = connected_components(g, directed=True, connection="strong")
        lab = np.where(alive_s, lab, -1)
        # a choice must keep every positive successor inside its state's SCC
        leave = any_per_choice(a, pos & alive_c[a.entry_choice] & (lab[dst] != lab[src]))
        new_c = alive_c & ~leave
        new_s = alive_s & (np.bincount(a.choice_state[new_c], minlength=N) > 0)
        if not leave.any() and np.array_equal(new_s, alive_s):
            labels = lab
            break
        alive_c, alive_s = new_c & new_s[a.choice_state], new_s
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
    return EndComponents(labels=out, choices=alive_c, count=int(uniq.size), iterations=it)
