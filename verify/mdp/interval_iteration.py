"""Interval iteration for reachability in MDPs (for :mod:`secplan.verify.mdp.reachability`).

Bounds from below and above, improved by vectorised Jacobi sweeps, after collapsing the maximal
end components among the maybe states (Pmax); no linear solve, so it scales to models whose LU
factors would not fit.

References
----------
Baier, Klein, Leuschner, Parker, Wunderlich, "Ensuring the reliability of your model checker:
interval iteration for Markov decision processes", CAV 2017; Haddad and Monmege, "Interval
iteration algorithm for MDPs and IMDPs", TCS 2018.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix

from secplan.models.sparse import gather_ranges
from secplan.verify.mdp._sparse import Arrays, backward_reach, choice_toward, first_choice, per_choice
from secplan.verify.mdp.end_components import maximal_end_components
from secplan.verify.mdp.maybe_system import MaybeSystem, best_values

__all__ = ["interval_iteration"]


def interval_iteration(a: Arrays, maybe: NDArray[np.bool_], yes: NDArray[np.bool_], maximize: bool, epsilon: float,
                       max_iterations: int):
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
    sysf = MaybeSystem(a, maybe, yes)
    full = np.zeros(N)
    full[yes] = 1.0
    full[states] = lo
    q = sysf.q(full)
    best = best_values(sysf, q, maximize)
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
