"""Maximal end-component decomposition of an MDP in sparse layout.

An end component (EC) is a set of states T with a non-empty set of choices A(s) for every
s in T such that every positive-probability successor of a choice in A(s) lies in T, and the
graph of T under these choices is strongly connected. The maximal ones (MECs) partition the
states that lie in some EC. Computed by iterating strongly connected components
(:func:`secplan.verify.mdp._sparse.tarjan`, compiled with numba), removing choices that leave their SCC and states
left without choices, until stable.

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
from numba import njit

from secplan.verify.mdp._sparse import arrays, per_choice, reverse_edges, row_states, tarjan
from secplan.verify.status import Result, Status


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
        An MDP in sparse layout (a Game, a Product or :class:`secplan.verify.mdp.SparseMDP`); owners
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
    alive_s = np.ones(N, dtype=bool) if states is None else np.asarray(states, dtype=bool).copy()
    if alive_s.shape != (N,):
        raise ValueError(f"states must be a boolean array over the {N} states, got shape {alive_s.shape}")
    alive_c = a.allowed & per_choice(a, alive_s)
    # the live choices of the positive entries, by successor (a dead choice never revives)
    ptr, rev = reverse_edges(a, alive_c, store_choice=True)
    labels, count, it = _mec_kernel(a.row_start, a.entry_start, a.successor, a.probability, ptr, rev, alive_c, alive_s)
    del ptr, rev
    labels.setflags(write=False)
    alive_c.setflags(write=False)
    return EndComponents(Status.OK, labels=labels, choices=alive_c, count=int(count), iterations=int(it),
                         seconds=time.perf_counter() - t0)


@njit(cache=True)
def _mec_kernel(rs, es, succ, prob, ptr, rev, alive_c, alive_s):
    """The iterated-SCC MEC decomposition (module docstring) on live choices ``alive_c`` and
    states ``alive_s`` (both updated in place); ``ptr``/``rev``: the choices of the positive
    entries grouped by successor. Returns labels renumbered in order of first state, their
    count and the SCC rounds."""
    N = rs.shape[0] - 1
    E = succ.shape[0]
    cs = row_states(rs, rev)
    remaining = np.zeros(N, dtype=rev.dtype)
    for c in range(cs.shape[0]):
        if alive_c[c]:
            remaining[cs[c]] += 1
    work = np.empty(N, dtype=rev.dtype)
    nw = 0
    for s in range(N):
        if alive_s[s] and remaining[s] == 0:
            alive_s[s] = False
        if not alive_s[s]:
            work[nw] = s
            nw += 1
    state_ptr = np.empty(N + 1, dtype=es.dtype)  # the entries of state s are contiguous
    for s in range(N + 1):
        state_ptr[s] = es[rs[s]]
    edge = np.zeros(E, dtype=np.bool_)
    lab = np.full(N, -1, dtype=np.int32)
    it = 0
    while True:
        # propagate: choices entering a dead state die; states without choices die
        while nw > 0:
            nw -= 1
            t = work[nw]
            for k in range(ptr[t], ptr[t + 1]):
                c = rev[k]
                if alive_c[c]:
                    alive_c[c] = False
                    s = cs[c]
                    remaining[s] -= 1
                    if remaining[s] == 0 and alive_s[s]:
                        alive_s[s] = False
                        work[nw] = s
                        nw += 1
        it += 1
        for c in range(cs.shape[0]):  # the live choices' positive entries
            for e in range(es[c], es[c + 1]):
                edge[e] = prob[e] > 0 and alive_c[c]
        lab = tarjan(state_ptr, succ, edge, alive_s)[0]
        # a choice must keep every positive successor inside its state's SCC
        left = 0
        for c in range(cs.shape[0]):
            if not alive_c[c]:
                continue
            s = cs[c]
            for e in range(es[c], es[c + 1]):
                if prob[e] > 0 and lab[succ[e]] != lab[s]:
                    alive_c[c] = False
                    left += 1
                    remaining[s] -= 1
                    if remaining[s] == 0 and alive_s[s]:
                        alive_s[s] = False
                        work[nw] = s
                        nw += 1
                    break
        if left == 0:
            break
    # renumber 0..count-1 in order of first state
    remap = np.full(N + 1, -1, dtype=rev.dtype)
    out = np.full(N, -1, dtype=np.int64)
    count = 0
    for s in range(N):
        if alive_s[s]:
            k = lab[s]
            if remap[k] < 0:
                remap[k] = count
                count += 1
            out[s] = remap[k]
    return out, count, it
