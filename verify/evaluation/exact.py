"""The L = U certificate of a strategy pair checked in exact rational arithmetic (small products).

:func:`secplan.verify.evaluation.certify` computes L and U in float64 and calls a state certified where
they agree within a tolerance. :func:`certify_exact` decides the same question exactly for a
pure memoryless pair (sigma, tau): with ``x`` the exact probability of phi_win in the Markov
chain of the pair (bottom SCCs and their Rabin acceptance by graph analysis, reachability by
Gaussian elimination over :class:`fractions.Fraction`; every float probability is an exact
dyadic rational, and each row's are divided by their exact sum, which is 1 only up to rounding),

- ``x = L_sigma`` iff ``x = 0`` on the attacker's target end components ``T`` of the MDP
  G[sigma] (graph analysis, :func:`secplan.verify.mdp.streett_targets`) and no attacker row outside ``T``
  has ``sum p x < x(s)``: then ``1 - x`` is the value of a strategy (tau) and a fixpoint of the
  attacker's Bellman operator, hence its least fixpoint, the optimum;
- ``x = U_tau`` iff ``x = 1`` on the controller's accepting end components of G[tau]
  (:func:`secplan.verify.mdp.rabin_targets`) and no controller row outside them has ``sum p x > x(s)``.

When both hold, ``L_sigma = U_tau = x`` at every state, exactly: both strategies are optimal
and ``x`` is the game value (as a rational). The cost is cubic in the number of transient
states, so it is meant for small products (``max_states``), e.g. to confirm that a float
certificate was not an artefact of rounding.

References
----------
Baier and Katoen, *Principles of Model Checking*, 2008, Thm. 10.19 (reachability in Markov
chains), Lemma 10.102 and Thm. 10.105 (the least fixpoint of the Bellman operator is the maximal
reachability probability); de Alfaro, PhD thesis, 1997 (accepting end components).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from secplan.models.game import Owner
from secplan.models.sparse import SparseGame
from secplan.verify.mdp import rabin_targets, streett_targets
from secplan.verify.problem.strategies import allowed_choices, validate_strategy
from secplan.verify.status import Result, Status

__all__ = ["ExactCertificate", "certify_exact", "DEFAULT_MAX_STATES"]

#: the largest product :func:`certify_exact` accepts unless told otherwise
DEFAULT_MAX_STATES = 3000


@dataclass(frozen=True, eq=False)
class ExactCertificate(Result):
    """The exact check of a strategy pair.

    Attributes
    ----------
    status : Status
        CERTIFIED (L = U = ``values`` exactly at every state) or GAP (see ``failures``).
    values : list of Fraction (N,)
        The exact probability of phi_win in the pair's Markov chain at every product state.
    failures : tuple of str
        What failed, with the product state (empty when certified).
    """

    values: list[Fraction]
    failures: tuple[str, ...]


def certify_exact(product: SparseGame, controller: ArrayLike, attacker: ArrayLike,
                  max_states: int = DEFAULT_MAX_STATES) -> ExactCertificate:
    """Check exactly that ``controller`` and ``attacker`` certify each other (module docstring).

    Raises
    ------
    ValueError
        A product with more than ``max_states`` states, or strategies that do not fit it.

    Examples
    --------
    The game of :func:`secplan.verify.evaluation.certify` (:func:`secplan.verify.problem.example.stay_or_leave`):
    staying on the B_0 loop wins surely.

    >>> from secplan.verify.problem.example import stay_or_leave
    >>> P = stay_or_leave()
    >>> sigma = np.where(P.owner == Owner.CONTROLLER, 0, -1)
    >>> tau = np.where(P.owner == Owner.ATTACKER, 1, -1)
    >>> ex = certify_exact(P, sigma, tau)
    >>> ex.status, [str(v) for v in ex.values]
    (<Status.CERTIFIED: 'certified'>, ['1', '1', '0', '0'])
    >>> certify_exact(P, np.where(P.owner == Owner.CONTROLLER, 1, -1), tau).status   # leaving is not optimal
    <Status.GAP: 'gap'>
    """
    t0 = time.perf_counter()
    N = int(product.num_states)
    if N > max_states:
        raise ValueError(f"certify_exact: {N} product states, more than max_states={max_states} "
                         "(rational elimination is cubic in the transient states)")
    sigma = validate_strategy(product, controller, Owner.CONTROLLER)
    tau = validate_strategy(product, attacker, Owner.ATTACKER)
    rs = np.asarray(product.row_start, dtype=np.int64)
    es = np.asarray(product.entry_start, dtype=np.int64)
    succ = np.asarray(product.successor, dtype=np.int64)
    prob = np.asarray(product.probability, dtype=np.float64)
    marks = np.asarray(product.marks, dtype=np.int64)
    owner = np.asarray(product.owner)
    local = np.where(owner == Owner.CONTROLLER, sigma, np.where(owner == Owner.ATTACKER, tau, 0))
    row = rs[:-1] + local
    frac = [_distribution(es, succ, prob, r) for r in range(int(rs[-1]))]
    x = _chain_values(N, row, es, succ, prob, marks, int(product.num_pairs), frac)
    failures: list[str] = []

    def q(r: int) -> Fraction:
        return sum((p * x[t] for t, p in frac[r]), Fraction(0))

    # L: the attacker's side in G[sigma]
    t_att = streett_targets(product, marks, product.num_pairs, allowed_choices(product, sigma, Owner.CONTROLLER)).states
    # U: the controller's side in G[tau]
    t_ctl = rabin_targets(product, marks, product.num_pairs, allowed_choices(product, tau, Owner.ATTACKER)).states
    for s in range(N):
        if t_att[s] and x[s] != 0:
            failures.append(f"state {s}: in an end component the attacker wins under sigma, but x = {x[s]}")
        if t_ctl[s] and x[s] != 1:
            failures.append(f"state {s}: in an accepting end component under tau, but x = {x[s]}")
        if owner[s] == Owner.ATTACKER and not t_att[s]:
            for r in range(rs[s], rs[s + 1]):
                if q(r) < x[s]:
                    failures.append(f"state {s}: attacker choice {r - rs[s]} lowers the value below L (not optimal)")
        if owner[s] == Owner.CONTROLLER and not t_ctl[s]:
            for r in range(rs[s], rs[s + 1]):
                if q(r) > x[s]:
                    failures.append(f"state {s}: controller choice {r - rs[s]} raises the value above U (not optimal)")
    return ExactCertificate(status=Status.CERTIFIED if not failures else Status.GAP, values=x,
                            failures=tuple(failures), seconds=time.perf_counter() - t0)


def _distribution(es, succ, prob, r: int) -> list[tuple[int, Fraction]]:
    """Row ``r``'s positive entries as an exact distribution: the float probabilities are exact
    dyadic rationals whose sum is 1 only up to rounding (0.1 + 0.2 + 0.7 exceeds 1 by 5.6e-17),
    so they are divided by their exact sum."""
    items = [(int(succ[e]), Fraction(float(prob[e]))) for e in range(es[r], es[r + 1]) if prob[e] > 0]
    total = sum((p for _, p in items), Fraction(0))
    return [(t, p / total) for t, p in items]


def _chain_values(N: int, row: NDArray[np.int64], es, succ, prob, marks, num_pairs: int,
                  frac: list[list[tuple[int, Fraction]]]) -> list[Fraction]:
    """Exact Pr(phi_win) in the Markov chain whose state s moves by product row ``row[s]``
    (``frac``: every row's exact distribution)."""
    lens = es[row + 1] - es[row]
    src = np.repeat(np.arange(N), lens)
    ent = np.concatenate([np.arange(es[r], es[r + 1]) for r in row]) if N else np.zeros(0, dtype=np.int64)
    pos = prob[ent] > 0
    src, ent = src[pos], ent[pos]
    dst = succ[ent]
    g = csr_matrix((np.ones(src.size), (src, dst)), shape=(N, N))
    k, lab = connected_components(g, directed=True, connection="strong")
    leaves = np.zeros(k, dtype=bool)
    leaves[lab[src][lab[src] != lab[dst]]] = True
    accepting = np.zeros(k, dtype=bool)
    for c in np.flatnonzero(~leaves):  # bottom SCCs: every transition inside is taken infinitely often
        m = np.bitwise_or.reduce(marks[ent[lab[src] == c]]) if np.any(lab[src] == c) else 0
        accepting[c] = any(not (m >> (2 * i)) & 1 and (m >> (2 * i + 1)) & 1 for i in range(num_pairs))
    good = accepting[lab] & ~leaves[lab]
    # states that reach a good bottom SCC at all (backwards over the chain's edges)
    reach = good.copy()
    back = csr_matrix((np.ones(src.size), (dst, src)), shape=(N, N)).tolil().rows
    stack = list(np.flatnonzero(good))
    while stack:
        t = stack.pop()
        for s in back[t]:
            if not reach[s]:
                reach[s] = True
                stack.append(s)
    x = [Fraction(1) if good[s] else Fraction(0) for s in range(N)]
    unknown = [s for s in range(N) if reach[s] and not good[s]]
    if not unknown:
        return x
    idx = {s: i for i, s in enumerate(unknown)}
    n = len(unknown)
    A = [[Fraction(0)] * n for _ in range(n)]
    b = [Fraction(0)] * n
    for s in unknown:
        i = idx[s]
        A[i][i] += 1
        for t, p in frac[row[s]]:
            if t in idx:
                A[i][idx[t]] -= p
            else:
                b[i] += p * x[t]
    for j in range(n):  # Gaussian elimination, exact (a pivot exists: every unknown state reaches good)
        piv = next(i for i in range(j, n) if A[i][j] != 0)
        A[j], A[piv], b[j], b[piv] = A[piv], A[j], b[piv], b[j]
        for i in range(n):
            if i != j and A[i][j] != 0:
                f = A[i][j] / A[j][j]
                A[i] = [a - f * c for a, c in zip(A[i], A[j])]
                b[i] -= f * b[j]
    for s in unknown:
        x[s] = b[idx[s]] / A[idx[s]][idx[s]]
    return x
