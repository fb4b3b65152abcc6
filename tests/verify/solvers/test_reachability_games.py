"""Reachability and safety games: hand-solved games with end components and brute force over all
pure memoryless strategies (chains solved here with numpy, independent of the solver)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from secplan.models.game import GameBuilder, Owner
from secplan.verify.solvers.reachability import solve_reachability, solve_safety
from secplan_testkit.drawing import drawn_rng


def random_game(rng, n, max_choices=2):
    owners = rng.choice([Owner.CONTROLLER, Owner.ATTACKER, Owner.NATURE], size=n, p=[0.35, 0.35, 0.3])
    b = GameBuilder()
    for o in owners:
        b.add_state(int(o))
    for s in range(n):
        k = 1 if owners[s] == Owner.NATURE else int(rng.integers(1, max_choices + 1))
        for a in range(k):
            m = int(rng.integers(1, min(3, n) + 1))
            succ = rng.choice(n, size=m, replace=False)
            w = rng.integers(1, 4, size=m).astype(float)
            b.add_choice(s, f"a{a}", {int(t): float(p) for t, p in zip(succ, w / w.sum())}, letter=())
    return b.build()


def reach_probability(game, sigma, tau, target):
    """P(reach target) in the chain of (sigma, tau): graph precomputation + linear solve."""
    N = game.num_states
    rows = game.row_start[:-1] + np.maximum(sigma, 0) + np.maximum(tau, 0)
    T = np.zeros((N, N))
    for n in range(N):
        for e in game.entries(int(rows[n])):
            T[n, game.successor[e]] += game.probability[e]
    # states that can reach the target in the chain
    can = target.copy()
    while True:
        new = can | (T[:, can].sum(axis=1) > 0)
        if np.array_equal(new, can):
            break
        can = new
    x = np.zeros(N)
    x[target] = 1.0
    maybe = can & ~target
    if maybe.any():
        A = np.eye(int(maybe.sum())) - T[np.ix_(maybe, maybe)]
        x[maybe] = np.linalg.solve(A, T[np.ix_(maybe, target)].sum(axis=1))
    return x


def strategies(game, owner):
    states = np.flatnonzero(game.owner == owner)
    for combo in itertools.product(*[range(int(k)) for k in game.num_choices_of[states]]):
        s = np.full(game.num_states, -1, dtype=np.int64)
        s[states] = combo
        yield s


def brute_reach(game, target):
    taus = list(strategies(game, Owner.ATTACKER))
    best = np.full(game.num_states, -np.inf)
    for sigma in strategies(game, Owner.CONTROLLER):
        best = np.maximum(best, np.min([reach_probability(game, sigma, t, target) for t in taus], axis=0))
    return best


def test_end_component_of_the_attacker_is_value_zero():
    """Attacker state 0 may loop forever or go to a coin (1/2 target). It loops: value 0.
    Controller state 3 may loop forever or go to that coin: it goes, value 1/2."""
    b = GameBuilder()
    for o in (Owner.ATTACKER, Owner.NATURE, Owner.NATURE, Owner.CONTROLLER, Owner.NATURE):
        b.add_state(o)
    b.add_choice(0, "loop", {0: 1.0}, letter=()); b.add_choice(0, "go", {1: 1.0})
    b.add_choice(1, "coin", {2: 0.5, 4: 0.5}, letter=())
    b.add_choice(2, "t", {2: 1.0}, letter=()); b.add_choice(4, "z", {4: 1.0}, letter=())
    b.add_choice(3, "loop", {3: 1.0}, letter=()); b.add_choice(3, "go", {1: 1.0})
    g = b.build()
    sol = solve_reachability(g, [2])
    assert sol.status == "certified"
    assert sol.values.tolist() == pytest.approx([0.0, 0.5, 1.0, 0.5, 0.0], abs=1e-12)
    assert sol.controller[3] == 1 and sol.attacker[0] == 0
    # safety of {0, 1, 3, 4} (avoid 2) is the complement for the roles swapped: the attacker
    # minimises staying safe, so at 0 it gambles (1/2), at 3 the controller loops (1)
    saf = solve_safety(g, [0, 1, 3, 4])
    assert saf.values.tolist() == pytest.approx([0.5, 0.5, 0.0, 1.0, 1.0], abs=1e-12)


def test_controller_cycle_with_a_leak_reaches_almost_surely():
    """Controller 0 -> nature 1 -> (0 with 0.9, target with 0.1): value 1, although a naive
    "stay" start has value 0 and iteration from below creeps up geometrically."""
    b = GameBuilder()
    for o in (Owner.CONTROLLER, Owner.NATURE, Owner.NATURE):
        b.add_state(o)
    b.add_choice(0, "stay", {0: 1.0}, letter=()); b.add_choice(0, "try", {1: 1.0})
    b.add_choice(1, "coin", {0: 0.9, 2: 0.1}, letter=()); b.add_choice(2, "t", {2: 1.0}, letter=())
    sol = solve_reachability(b.build(), [2], controller=np.array([0, -1, -1]))
    assert sol.values.tolist() == [1.0, 1.0, 1.0] and sol.controller[0] == 1


@given(st.integers(2, 7), drawn_rng())
def test_reachability_matches_brute_force(n, rng):
    g = random_game(rng, n)
    target = rng.random(n) < 0.3
    sol = solve_reachability(g, target)
    assert sol.status == "certified"
    assert np.max(np.abs(sol.values - brute_reach(g, target))) <= 1e-9


@given(st.integers(2, 6), drawn_rng())
def test_safety_is_one_minus_the_attackers_reachability(n, rng):
    """P_max,min(G safe) = 1 - P(reach unsafe) with the roles of the players swapped in the
    brute force (the attacker maximises reaching, the controller minimises)."""
    g = random_game(rng, n)
    safe = rng.random(n) < 0.7
    sol = solve_safety(g, safe)
    assert sol.status == "certified"
    taus = list(strategies(g, Owner.ATTACKER))
    sigmas = list(strategies(g, Owner.CONTROLLER))
    # the controller maximises safety = minimises reaching ~safe; the attacker maximises reaching
    ref = np.full(g.num_states, np.inf)
    for sigma in sigmas:
        worst = np.max([reach_probability(g, sigma, t, ~safe) for t in taus], axis=0)
        ref = np.minimum(ref, worst)
    assert np.max(np.abs(sol.values - (1.0 - ref))) <= 1e-9


def test_bad_target_is_a_value_error():
    g = random_game(np.random.default_rng(0), 3)
    with pytest.raises(ValueError, match="out of range"):
        solve_reachability(g, [7])
    with pytest.raises(ValueError, match="mask"):
        solve_reachability(g, np.array([True, False]))
    ctrl = int(np.flatnonzero(g.owner == Owner.CONTROLLER)[0]) if np.any(g.owner == Owner.CONTROLLER) else None
    if ctrl is not None:
        bad = np.where(g.owner == Owner.CONTROLLER, 0, -1)
        bad[ctrl] = 9
        with pytest.raises(ValueError, match=f"choice 9 at state {ctrl}"):
            solve_reachability(g, np.zeros(3, dtype=bool), controller=bad)
