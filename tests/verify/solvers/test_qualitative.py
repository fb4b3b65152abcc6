"""Qualitative parity solver: hand-solved games and brute force over all pure memoryless strategies.

The brute force (``secplan_testkit.qualitative_oracle``) is independent of the solvers: for every
pair of pure memoryless strategies it builds the induced Markov chain, finds its bottom SCCs
(scipy), decides each by its entries (max-even parity, or Rabin pairs) and solves one linear
system for the probability of reaching the accepting ones. Game values are max over controller
strategies of min over attacker strategies (pure memoryless strategies are optimal for both
players in stochastic parity games, Chatterjee, Jurdzinski, Henzinger, SODA 2004).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from secplan.models.game import GameBuilder, Owner
from secplan.verify.problem.product import build_product
from secplan.verify.solvers.qualitative import Arena, rabin_priorities, solve_qualitative
from secplan_testkit.qualitative_oracle import (
    best_case,
    brute_force,
    fill,
    mark_dra,
    parity_acceptor,
    pitfall_game,
    rabin_acceptor,
    random_games,
    worst_case,
)


# ---------------------------------------------------------------------------------------------
# hand-solved games


def test_pitfall_game_regions():
    P = pitfall_game()
    sol = solve_qualitative(P)
    assert sol.controller_region.tolist() == [False, False, True, False]
    assert sol.attacker_region.tolist() == [False, False, False, True]
    vals = brute_force(P, rabin_acceptor(P.marks, 1))
    assert np.allclose(vals, [0.5, 0.5, 1.0, 0.0])


def test_buchi_loop_through_controller_choice():
    """Controller s: self-loop without B, or go to t, and t -> s through B. Controller wins a.s.
    by always going to t; the attacker region is empty."""
    b = GameBuilder(ap=["c0", "b0"])
    s = b.add_state(Owner.CONTROLLER); t = b.add_state(Owner.NATURE)
    b.add_choice(s, "loop", {s: 1.0}, letter=()); b.add_choice(s, "go", {t: 1.0}, letter=())
    b.add_choice(t, "back", {s: 1.0}, letter={"b0"})
    P = build_product(b.build(initial=s), mark_dra(1), initial=np.arange(2))
    sol = solve_qualitative(P)
    assert sol.controller_region.all() and not sol.attacker_region.any()
    assert sol.controller.tolist() == [1, -1]


def test_nature_cannot_be_trusted_to_avoid_c():
    """A nature state with 0.9 to a B-loop and 0.1 back through C: C occurs infinitely often
    with probability 1, so the attacker wins a.s. without doing anything."""
    b = GameBuilder(ap=["c0", "b0"])
    n = b.add_state(Owner.NATURE)
    b.add_choice(n, "mix", [(n, 0.9, {"b0"}), (n, 0.1, {"c0"})])
    P = build_product(b.build(initial=n), mark_dra(1), initial=np.arange(1))
    sol = solve_qualitative(P)
    assert sol.attacker_region.tolist() == [True] and not sol.controller_region.any()


def test_allowed_rows_restrict_the_game():
    b = GameBuilder(ap=["c0", "b0"])
    s = b.add_state(Owner.CONTROLLER)
    b.add_choice(s, "good", {s: 1.0}, letter={"b0"}); b.add_choice(s, "bad", {s: 1.0}, letter={"c0"})
    P = build_product(b.build(initial=s), mark_dra(1), initial=np.arange(1))
    assert solve_qualitative(P).controller_region.tolist() == [True]
    assert solve_qualitative(P, allowed=np.array([False, True])).attacker_region.tolist() == [True]


def test_bad_input_names_the_problem():
    P = pitfall_game()
    import pytest

    with pytest.raises(ValueError, match="product state 0 has no allowed choice"):
        solve_qualitative(P, allowed=np.array([False, False, True, True, True]))
    with pytest.raises(ValueError, match="priorities"):
        solve_qualitative(P, priority=np.zeros(2, dtype=np.int64))


# ---------------------------------------------------------------------------------------------
# brute force on random games


def _check_regions(P, sol, accept):
    vals = brute_force(P, accept)
    assert np.array_equal(sol.controller_region, vals > 1 - 1e-9), (vals, sol.controller_region)
    assert np.array_equal(sol.attacker_region, vals < 1e-9), (vals, sol.attacker_region)
    if sol.controller_region.any():
        w = worst_case(P, fill(P, sol.controller, Owner.CONTROLLER), accept)
        assert np.all(w[sol.controller_region] > 1 - 1e-9)
    if sol.attacker_region.any():
        u = best_case(P, fill(P, sol.attacker, Owner.ATTACKER), accept)
        assert np.all(u[sol.attacker_region] < 1e-9)


@given(random_games())
def test_rabin1_regions_match_brute_force(P):
    sol = solve_qualitative(P)
    _check_regions(P, sol, rabin_acceptor(P.marks, 1))


@given(random_games(max_states=6), st.data())
def test_five_priorities_match_brute_force(P, data):
    pri = np.array(data.draw(st.lists(st.integers(0, 4), min_size=P.num_entries, max_size=P.num_entries)), dtype=np.int64)
    sol = solve_qualitative(P, priority=pri)
    _check_regions(P, sol, parity_acceptor(pri))


def test_rabin_priorities_one_pair():
    assert rabin_priorities(np.array([0, 1, 2, 3]), 1).tolist() == [1, 3, 2, 3]


def test_rabin_priorities_of_chains_in_one_byte():
    """The compiled priorities equal the definition (pair by pair, C over B) in int8."""
    rng = np.random.default_rng(5)
    for num_pairs in (1, 2, 3):
        marks = rng.integers(0, 4**num_pairs, size=500).astype(np.uint8)
        want = np.ones(marks.shape, dtype=np.int64)
        m = marks.astype(np.int64)
        for i in range(num_pairs):
            want = np.where((m >> (2 * i + 1)) & 1, np.maximum(want, 2 * i + 2), want)
            want = np.where((m >> (2 * i)) & 1, np.maximum(want, 2 * i + 3), want)
        got = rabin_priorities(marks, num_pairs)
        assert got.dtype == np.int8 and np.array_equal(got, want)


def _random_allowed(rng, P):
    """Random allowed rows, every state keeping at least one."""
    allowed = rng.random(P.num_choices) < 0.5
    allowed[P.row_start[:-1] + rng.integers(0, np.diff(P.row_start))] = True
    return allowed


@given(random_games(max_states=12, num_pairs=2, max_choices=3), st.integers(0, 2**32 - 1))
def test_int32_index_arrays_give_the_same_solution(P, seed):
    """row_start, entry_start and successor in int32 (no int64 copies inside) solve the same."""
    allowed = _random_allowed(np.random.default_rng(seed), P)
    Q = SimpleNamespace(num_states=P.num_states, owner=P.owner, probability=P.probability,
                        row_start=P.row_start.astype(np.int32), entry_start=P.entry_start.astype(np.int32),
                        successor=P.successor.astype(np.int32), marks=P.marks, num_pairs=P.num_pairs)
    for al in (None, allowed):
        a, b = solve_qualitative(P, allowed=al), solve_qualitative(Q, allowed=al)
        for k in ("controller_region", "attacker_region", "controller", "attacker"):
            assert np.array_equal(getattr(a, k), getattr(b, k)), k


@given(random_games(max_states=12, max_choices=3), st.integers(0, 2**32 - 1))
def test_arena_predecessors_reverse_the_successors_in_edge_order(P, seed):
    allowed = _random_allowed(np.random.default_rng(seed), P)
    arena = Arena(P, rabin_priorities(P.marks, P.num_pairs), allowed)
    src = np.repeat(np.arange(arena.V), np.diff(arena.succ_ptr))
    order = np.argsort(arena.edst, kind="stable")
    assert np.array_equal(arena.pred_src, src[order])
    assert np.array_equal(arena.pred_ptr, np.concatenate([[0], np.cumsum(np.bincount(arena.edst, minlength=arena.V))]))
    # one edge per allowed row (all rows have positive entries here) leaves a state
    per_state = np.add.reduceat(allowed, P.row_start[:-1])
    assert np.array_equal(np.diff(arena.succ_ptr[: arena.N + 1]), per_state)
