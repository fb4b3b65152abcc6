"""The qualitative oracle shared by the solver tests: random games whose entries carry Rabin marks
through a one-state automaton (:func:`mark_dra`, :func:`random_product`, :func:`random_games`) and a
brute force over all pure memoryless strategies, independent of the solvers (induced Markov chain,
its bottom SCCs with scipy, one linear system). Game values are max over controller strategies of
min over attacker strategies (pure memoryless strategies are optimal for both players in stochastic
parity games, Chatterjee, Jurdzinski, Henzinger, SODA 2004)."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import strategies as st
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from secplan.models.game import GameBuilder, Owner
from secplan.verify.automata.dra import DRA, fin_bit, inf_bit
from secplan.verify.problem.product import build_product
from secplan_testkit.drawing import DrawnRng

# ---------------------------------------------------------------------------------------------
# random games whose entries carry Rabin marks through a one-state automaton


def mark_dra(num_pairs: int = 1) -> DRA:
    """One state; letter {c_i} puts the entry in C_i, {b_i} in B_i."""
    ap = tuple(x for i in range(num_pairs) for x in (f"c{i}", f"b{i}"))

    def delta(q, letter):
        m = 0
        for i in range(num_pairs):
            if f"c{i}" in letter:
                m |= fin_bit(i)
            if f"b{i}" in letter:
                m |= inf_bit(i)
        return 0, m

    return DRA.from_function(ap, 1, 0, num_pairs, delta)


def random_product(rng: np.random.Generator, n: int, num_pairs: int = 1, max_choices: int = 2,
                   max_pairs_of_strategies: int = 256, c_rate: float = 0.2, b_rate: float = 0.4):
    """A random game of ``n`` states (every entry with random marks) times :func:`mark_dra`,
    every state initial; the product has the same states."""
    owners = rng.choice([Owner.CONTROLLER, Owner.ATTACKER, Owner.NATURE], size=n, p=[0.35, 0.35, 0.3])
    # often a few absorbing nature states (distinct bottom components give values strictly
    # between 0 and 1)
    nsink = int(rng.integers(0, 3)) if n >= 4 else 0
    owners[n - nsink :] = Owner.NATURE
    nchoice = [1 if o == Owner.NATURE else int(rng.integers(1, max_choices + 1)) for o in owners]
    while np.prod(nchoice) > max_pairs_of_strategies:
        nchoice[int(np.argmax(nchoice))] -= 1
    b = GameBuilder(ap=[x for i in range(num_pairs) for x in (f"c{i}", f"b{i}")])
    for o in owners:
        b.add_state(int(o))
    for s in range(n - nsink, n):
        b.add_choice(s, "sink", {s: 1.0}, letter={"b0"} if rng.random() < 0.5 else {"c0"})
    for s in range(n - nsink):
        for k in range(nchoice[s]):
            m = int(rng.integers(2 if owners[s] == Owner.NATURE else 1, min(3, n) + 1))
            succ = rng.choice(n, size=m, replace=False)
            w = rng.integers(1, 4, size=m).astype(float)
            items = []
            for t, pt in zip(succ, w / w.sum()):
                letter = set()
                for i in range(num_pairs):
                    if rng.random() < c_rate:
                        letter.add(f"c{i}")
                    if rng.random() < b_rate:
                        letter.add(f"b{i}")
                items.append((int(t), float(pt), letter))
            b.add_choice(s, f"a{k}", items)
    game = b.build(initial=0)
    return build_product(game, mark_dra(num_pairs), initial=np.arange(n))


@st.composite
def random_games(draw, max_states: int = 7, num_pairs: int = 1, max_choices: int = 2):
    """Hypothesis wrapper of :func:`random_product`: every random choice of the game is a
    hypothesis draw (:class:`secplan_testkit.drawing.DrawnRng`), so failures shrink."""
    n = draw(st.integers(2, max_states))
    return random_product(DrawnRng(draw), n, num_pairs=num_pairs, max_choices=max_choices)


# ---------------------------------------------------------------------------------------------
# brute force


def strategies_of(P, owner):
    states = np.flatnonzero(P.owner == owner)
    k = np.diff(P.row_start)[states]
    for combo in itertools.product(*[range(int(x)) for x in k]):
        s = np.full(P.num_states, -1, dtype=np.int64)
        s[states] = combo
        yield s


def chain_value(P, sigma, tau, accept_bscc):
    """Probability of the objective from every state in the chain of (sigma, tau);
    ``accept_bscc(entry_indices) -> bool`` decides a bottom SCC from its internal entries."""
    N = P.num_states
    rows = P.row_start[:-1] + np.where(sigma >= 0, sigma, 0) + np.where(tau >= 0, tau, 0)
    src, dst, ents = [], [], []
    for n in range(N):
        for e in range(P.entry_start[rows[n]], P.entry_start[rows[n] + 1]):
            if P.probability[e] > 0:
                src.append(n); dst.append(int(P.successor[e])); ents.append(e)
    src, dst, ents = np.array(src), np.array(dst), np.array(ents)
    T = np.zeros((N, N))
    np.add.at(T, (src, dst), P.probability[ents])
    ncomp, lab = connected_components(csr_matrix((np.ones(src.size), (src, dst)), shape=(N, N)), connection="strong")
    good = np.zeros(N, bool)
    bottom = np.zeros(N, bool)
    for c in range(ncomp):
        members = lab == c
        inside = members[src]
        if np.all(members[dst[inside]]):
            bottom |= members
            if accept_bscc(ents[inside]):
                good |= members
    x = np.zeros(N)
    x[good] = 1.0
    tr = ~bottom
    if tr.any():
        A = np.eye(int(tr.sum())) - T[np.ix_(tr, tr)]
        x[tr] = np.linalg.solve(A, T[np.ix_(tr, good)].sum(axis=1))
    return x


def parity_acceptor(priority):
    return lambda ents: int(priority[ents].max()) % 2 == 0


def rabin_acceptor(marks, num_pairs):
    def acc(ents):
        m = marks[ents]
        return any(not np.any(m & fin_bit(i)) and np.any(m & inf_bit(i)) for i in range(num_pairs))

    return acc


def brute_force(P, accept_bscc):
    """(values, {sigma: min over tau}) by enumeration."""
    taus = list(strategies_of(P, Owner.ATTACKER))
    best = np.full(P.num_states, -np.inf)
    for sigma in strategies_of(P, Owner.CONTROLLER):
        worst = np.min([chain_value(P, sigma, tau, accept_bscc) for tau in taus], axis=0)
        best = np.maximum(best, worst)
    return best


def worst_case(P, sigma, accept_bscc):
    return np.min([chain_value(P, sigma, tau, accept_bscc) for tau in strategies_of(P, Owner.ATTACKER)], axis=0)


def best_case(P, tau, accept_bscc):
    return np.max([chain_value(P, sigma, tau, accept_bscc) for sigma in strategies_of(P, Owner.CONTROLLER)], axis=0)


def fill(P, strat, owner):
    """A complete strategy: the given choices where set, choice 0 at the owner's other states."""
    return np.where(P.owner == owner, np.where(strat >= 0, strat, 0), -1)

def pitfall_game():
    """docs/semantics.md §6: attacker state m with an accepting (B) self-loop and an exit to a fair coin
    between a winning and a losing sink. Value 1/2 at m."""
    b = GameBuilder(ap=["c0", "b0"])
    m = b.add_state(Owner.ATTACKER); r = b.add_state(Owner.NATURE)
    w = b.add_state(Owner.NATURE); l = b.add_state(Owner.NATURE)
    b.add_choice(m, "stay", {m: 1.0}, letter={"b0"}); b.add_choice(m, "exit", {r: 1.0}, letter=())
    b.add_choice(r, "coin", {w: 0.5, l: 0.5}, letter=())
    b.add_choice(w, "win", {w: 1.0}, letter={"b0"}); b.add_choice(l, "lose", {l: 1.0}, letter={"c0"})
    return build_product(b.build(initial=m), mark_dra(1), initial=np.arange(4))
