"""Strategy improvement: the two pitfalls of DESIGN §7 and brute force over all pure memoryless
strategies on random games (the brute force lives in test_qualitative.py and does not use the
solvers)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from models.game import GameBuilder, Owner
from tests.verify.test_qualitative import (
    _pitfall_game,
    best_case,
    brute_force,
    mark_dra,
    rabin_acceptor,
    random_games,
    random_product,
    worst_case,
)
from verify.product import build_product
from verify.solvers.strategy_improvement import improve_once, solve_game


def test_pitfall_reach_almost_sure_region_is_not_the_value():
    """The attacker state m may stay on a B loop forever or exit to a fair coin. Its value is 1/2,
    but m is outside the controller's almost-sure region {w} and the attacker can avoid that
    region forever (by staying), so "maximise the probability of reaching the almost-sure
    region" would give 0."""
    P = _pitfall_game()
    sol = solve_game(P)
    assert sol.status == "certified"
    assert np.allclose(sol.values, [0.5, 0.5, 1.0, 0.0], atol=1e-12)
    assert sol.qualitative.controller_region.tolist() == [False, False, True, False]
    # the attacker's optimal choice at m is to exit (staying gives the controller B forever)
    assert sol.attacker[0] == 1
    # reaching the almost-sure region: the attacker stays at m, probability 0
    from verify.solvers.reachability import solve_reachability

    reach = solve_reachability(P, sol.qualitative.controller_region)
    assert reach.values[0] == 0.0


def _stall_game():
    b = GameBuilder(ap=["c0", "b0"])
    s = b.add_state(Owner.CONTROLLER); t = b.add_state(Owner.NATURE)
    b.add_choice(s, "loop", {s: 1.0}, letter=()); b.add_choice(s, "go", {t: 1.0}, letter=())
    b.add_choice(t, "back", {s: 1.0}, letter={"b0"})
    return build_product(b.build(initial=s), mark_dra(1), initial=np.arange(2))


def test_pitfall_local_improvement_stalls():
    """Under sigma(s) = loop every value is 0 and no row is strictly better, so local strategy
    improvement stops at 0; the value is 1 (always go to t)."""
    from verify.evaluation import evaluate_controller

    P = _stall_game()
    loop = np.array([0, -1])
    L = evaluate_controller(P, loop).values
    assert L.tolist() == [0.0, 0.0]
    _, switches = improve_once(P, loop, L, 1e-9)
    assert switches == 0
    sol = solve_game(P, controller=loop)
    assert sol.status == "certified" and sol.values.tolist() == [1.0, 1.0]
    assert sol.controller.tolist() == [1, -1] and sol.escapes == 1


def _check_against_brute_force(P, sol):
    acc = rabin_acceptor(P.marks, P.num_pairs)
    vals = brute_force(P, acc)
    assert sol.status == "certified", (sol.status, sol.max_gap)
    assert np.max(np.abs(sol.values - vals)) <= 1e-9, (sol.values, vals)
    # both strategies are optimal: checked by enumerating the opponent's strategies
    assert np.max(np.abs(worst_case(P, sol.controller, acc) - vals)) <= 1e-9
    assert np.max(np.abs(best_case(P, sol.attacker, acc) - vals)) <= 1e-9


@given(random_games())
def test_values_match_brute_force(P):
    _check_against_brute_force(P, solve_game(P))


@settings(max_examples=30)
@given(random_games(max_states=6), st.integers(0, 2**32 - 1))
def test_any_warm_start_gives_the_value(P, seed):
    rng = np.random.default_rng(seed)
    k = np.diff(P.row_start)
    sigma = np.where(P.owner == Owner.CONTROLLER, rng.integers(0, 1 << 30, size=P.num_states) % k, -1)
    _check_against_brute_force(P, solve_game(P, controller=sigma))


def test_a_fixed_set_of_larger_random_games():
    """Seven states with up to three choices (a few hundred strategy pairs each)."""
    rng = np.random.default_rng(20260512)
    for _ in range(15):
        P = random_product(rng, 7, max_choices=3)
        _check_against_brute_force(P, solve_game(P))


def test_bad_warm_start_is_a_value_error():
    P = _stall_game()
    with pytest.raises(ValueError):
        solve_game(P, controller=np.array([5, -1]))
