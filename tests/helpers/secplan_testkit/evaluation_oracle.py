"""The evaluation oracle shared by the strategy-evaluation tests: random tiny product games (one
or more Rabin pairs, :func:`random_products`), every pure memoryless strategy of a player
(:func:`all_strategies`) and the value of the Markov chain they induce (:func:`induced_value`,
:func:`chain_rabin`), written independently of ``verify.mdp``."""

import itertools

import numpy as np
from hypothesis import strategies as st

from secplan.models.game import GameBuilder, Owner
from secplan.verify.automata.dra import DRA
from secplan.verify.problem.product import build_product

AP = ("x", "y")
LETTERS = [frozenset(), frozenset({"x"}), frozenset({"y"}), frozenset({"x", "y"})]


# -- brute force, written independently of verify.mdp ------------------------------------------


def _closure(A: np.ndarray) -> np.ndarray:
    n = A.shape[0]
    R = np.eye(n, dtype=bool) | A
    for _ in range(n):
        R = R | ((R.astype(int) @ R.astype(int)) > 0)
    return R


def chain_rabin(P: np.ndarray, entries: list[tuple[int, int, float, int]], num_pairs: int) -> np.ndarray:
    """Probability of the Rabin condition in a Markov chain whose transitions are ``entries``
    (src, dst, p, marks): bottom SCCs accept iff some pair has no C_i and some B_i inside."""
    n = P.shape[0]
    A = P > 0
    R = _closure(A)
    same = R & R.T
    acc = np.zeros(n, dtype=bool)
    bottom = np.zeros(n, dtype=bool)
    for s in range(n):
        cls = same[s]
        if (A[cls] & ~cls[None, :]).any():
            continue  # not bottom
        bottom[s] = True
        inside = [mk for (u, v, p, mk) in entries if p > 0 and cls[u]]
        for i in range(num_pairs):
            if not any(mk >> (2 * i) & 1 for mk in inside) and any(mk >> (2 * i + 1) & 1 for mk in inside):
                acc[s] = True
    x = np.zeros(n)
    x[acc] = 1
    u = ~bottom
    if u.any():
        M = np.eye(u.sum()) - P[np.ix_(u, u)]
        x[u] = np.linalg.solve(M, P[np.ix_(u, acc)].sum(axis=1))
    return x


def induced_value(P, sigma, tau):
    n = P.num_states
    M = np.zeros((n, n))
    ents = []
    for s in range(n):
        k = 0
        if P.owner[s] == Owner.CONTROLLER:
            k = sigma[s]
        elif P.owner[s] == Owner.ATTACKER:
            k = tau[s]
        r = P.row_start[s] + k
        for e in range(P.entry_start[r], P.entry_start[r + 1]):
            M[s, P.successor[e]] += P.probability[e]
            ents.append((s, int(P.successor[e]), float(P.probability[e]), int(P.marks[e])))
    return chain_rabin(M, ents, P.num_pairs)


def all_strategies(P, owner):
    ks = np.diff(P.row_start)
    mine = np.flatnonzero(P.owner == owner)
    for combo in itertools.product(*[range(int(ks[s])) for s in mine]):
        out = np.full(P.num_states, -1, dtype=np.int64)
        out[mine] = combo
        yield out


# -- random tiny games ------------------------------------------------------------------------


@st.composite
def random_products(draw, max_states=6, num_pairs=1):
    n = draw(st.integers(3, max_states))
    b = GameBuilder(ap=AP)
    owners = [draw(st.sampled_from([Owner.CONTROLLER, Owner.ATTACKER, Owner.NATURE])) for _ in range(n)]
    for o in owners:
        b.add_state(o)
    for s, o in enumerate(owners):
        k = 1 if o == Owner.NATURE else 2
        for c in range(k):
            succ = draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=2, unique=True))
            w = draw(st.lists(st.integers(1, 3), min_size=len(succ), max_size=len(succ)))
            tot = sum(w)
            b.add_choice(s, f"a{c}", [(t, wi / tot, draw(st.sampled_from(LETTERS))) for t, wi in zip(succ, w)])
    game = b.build(initial=0)
    nq = draw(st.integers(1, 2))
    table = {
        (q, l): (draw(st.integers(0, nq - 1)), draw(st.integers(0, (1 << (2 * num_pairs)) - 1)))
        for q in range(nq)
        for l in LETTERS
    }
    dra = DRA.from_function(AP, nq, 0, num_pairs, lambda q, l: table[(q, l)])
    return build_product(game, dra, initial=np.arange(n))
