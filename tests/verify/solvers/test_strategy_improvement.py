"""Strategy improvement: the two pitfalls of docs/semantics.md §6 and brute force over all pure memoryless
strategies on random games (the brute force lives in secplan_testkit/qualitative_oracle.py and
does not use the solvers)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

from secplan.models.game import GameBuilder, Owner
from secplan.verify.evaluation import evaluate_controller
from secplan.verify.problem.product import build_product
from secplan.verify.solvers.game import solve_game
from secplan.verify.solvers.strategy_improvement import improve_once
from secplan_testkit.drawing import drawn_rng
from secplan_testkit.qualitative_oracle import (
    best_case,
    brute_force,
    mark_dra,
    pitfall_game,
    rabin_acceptor,
    random_games,
    random_product,
    strategies_of,
    worst_case,
)


def test_pitfall_reach_almost_sure_region_is_not_the_value():
    """The attacker state m may stay on a B loop forever or exit to a fair coin. Its value is 1/2,
    but m is outside the controller's almost-sure region {w} and the attacker can avoid that
    region forever (by staying), so "maximise the probability of reaching the almost-sure
    region" would give 0."""
    P = pitfall_game()
    sol = solve_game(P)
    assert sol.status == "certified"
    assert np.allclose(sol.values, [0.5, 0.5, 1.0, 0.0], atol=1e-12)
    assert sol.qualitative.controller_region.tolist() == [False, False, True, False]
    # the attacker's optimal choice at m is to exit (staying gives the controller B forever)
    assert sol.attacker[0] == 1
    # reaching the almost-sure region: the attacker stays at m, probability 0
    from secplan.verify.solvers.reachability import solve_reachability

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
    from secplan.verify.evaluation import evaluate_controller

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
@given(random_games(max_states=6), drawn_rng())
def test_any_warm_start_gives_the_value(P, rng):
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


# ---------------------------------------------------------------------------------------------
# several Rabin pairs: index appearance record


def _max_over_controllers(P):
    best = np.full(P.num_states, -np.inf)
    arg = None
    for sigma in strategies_of(P, Owner.CONTROLLER):
        v = evaluate_controller(P, sigma).values
        if arg is None or v.sum() > best.sum():
            arg = sigma
        best = np.maximum(best, v)
    return best


@settings(max_examples=60)
@given(random_games(max_states=6, num_pairs=2))
def test_two_pairs_value_is_the_best_memoryless_controller(P):
    """With two pairs the controller (Rabin) still has pure memoryless optimal strategies on the
    product, so the value is the max over them of the exact evaluation of the attacker's MDP."""
    from secplan.verify.evaluation import evaluate_controller

    sol = solve_game(P)
    ref = _max_over_controllers(P)
    assert np.max(np.abs(sol.values - ref)) <= 1e-9
    # the parity product is certified (L = U there); the memoryless projection of its
    # controller is optimal on the original product when the status says "certified"
    assert sol.parity[2].status == "certified"
    assert sol.status in ("certified", "memory"), (sol.status, sol.max_gap)
    low = evaluate_controller(P, sol.controller).values
    assert np.allclose(low, sol.lower, atol=1e-12)
    if sol.status == "certified":
        assert np.max(np.abs(low - ref)) <= 1e-9


def test_iar_priorities_decide_rabin_acceptance_on_lassos():
    """Every lasso over the marks of two pairs: the Rabin condition on the loop equals the
    max-even parity of the IAR priorities along the (eventually periodic) record run."""
    import itertools as it

    from secplan.verify.solvers.parity import iar_edge

    for loop_len in (1, 2, 3):
        for loop in it.product(range(16), repeat=loop_len):
            rabin = any(not any(m >> (2 * i) & 1 for m in loop) and any(m >> (2 * i + 1) & 1 for m in loop)
                        for i in range(2))
            pi = (0, 1)
            seen = {}
            pri = []
            k = 0
            while (pi, k % loop_len) not in seen:  # run until the record repeats at a loop start
                seen[(pi, k % loop_len)] = len(pri)
                pi, d = iar_edge(pi, loop[k % loop_len])
                pri.append(d)
                k += 1
            cycle = pri[seen[(pi, k % loop_len)]:]
            assert (max(cycle) % 2 == 0) == rabin, (loop, cycle)


@pytest.mark.requires_stormpy
def test_two_pairs_evaluation_agrees_with_storm():
    """The optimal controller's exact evaluation equals Storm's Pmin of the Rabin condition on
    the induced MDP (through the mark labels of secplan.verify.storm.bridge)."""
    from secplan.verify.evaluation import evaluate_controller
    from secplan.verify.storm import check_controller

    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(12):
        P = random_product(rng, 6, num_pairs=2)
        sol = solve_game(P)
        ours = evaluate_controller(P, sol.controller).values
        storm = check_controller(P, sol.controller, None)
        m = storm.checked
        assert np.max(np.abs(storm.values[m] - ours[m])) <= 1e-8
        checked += int(m.sum())
    assert checked > 0


def test_a_suboptimal_attacker_start_is_improved_by_the_dual_iteration():
    """Controller d1 may flip a fair coin (win/lose sinks) or hand over to attacker m through B;
    m may return through B or flip the coin. Against sigma = coin both attacker choices give
    1/2, but "return" lets a deviating controller loop through B forever (U = 1), so it is not an
    optimal attacker strategy; the dual iteration switches m to the coin."""
    b = GameBuilder(ap=["c0", "b0"])
    d1 = b.add_state(Owner.CONTROLLER); m = b.add_state(Owner.ATTACKER); coin = b.add_state(Owner.NATURE)
    w = b.add_state(Owner.NATURE); l = b.add_state(Owner.NATURE)
    b.add_choice(d1, "coin", {coin: 1.0}, letter=()); b.add_choice(d1, "to_m", {m: 1.0}, letter={"b0"})
    b.add_choice(m, "return", {d1: 1.0}, letter={"b0"}); b.add_choice(m, "coin", {coin: 1.0}, letter=())
    b.add_choice(coin, "flip", {w: 0.5, l: 0.5}, letter=())
    b.add_choice(w, "w", {w: 1.0}, letter={"b0"}); b.add_choice(l, "l", {l: 1.0}, letter={"c0"})
    P = build_product(b.build(initial=d1), mark_dra(1), initial=np.arange(5))
    msgs = []
    bad = np.array([-1, 0, -1, -1, -1])
    sol = solve_game(P, attacker=bad, progress=msgs.append)
    assert any("certificate gap 0.5" in m for m in msgs)
    assert sol.status == "certified"
    assert np.allclose(sol.values, [0.5, 0.5, 0.5, 1.0, 0.0])
    assert sol.attacker.tolist() == [-1, 1, -1, -1, -1] and sol.controller.tolist() == [0, -1, -1, -1, -1]


def test_sub_threshold_switches_that_add_up_to_a_gap_are_taken(monkeypatch):
    """With a poor warm start (100 sweeps instead of 1000) strategy improvement on the sequence
    case stops with both strategies stable at the 1e-9 threshold and |U - L| = 1.2e-9 at the top
    level (measured); the solver lowers the threshold and certifies every state, with the
    independently checked value 0.298917 (tests/verify/solvers/test_sequence_value.py)."""
    from secplan.verify.problem.problem import initial_product_state, load_problem
    from secplan.verify.solvers import strategy_improvement as si

    problem = load_problem("sequence", ids="paper")
    start = si.reach_warm_start
    monkeypatch.setattr(si, "reach_warm_start", lambda p, q: start(p, q, sweeps=100))
    sol = solve_game(problem.product)
    assert sol.status == "certified" and sol.certified.all() and sol.max_gap <= 1e-9
    assert "below the tolerance" in sol.certificate_method
    assert round(float(sol.values[initial_product_state(problem)]), 6) == 0.298917
    counts = [int(w) for w in sol.certificate_method.split(": ", 1)[1].replace(",", "").split() if w.isdigit()]
    assert sum(counts) == sol.levels == 25


@pytest.mark.parametrize("case", ["surveillance", "sequence"])
def test_every_level_of_the_case_studies_closes(case):
    from secplan.verify.problem.problem import load_problem

    sol = solve_game(load_problem(case, ids="paper").product)
    assert sol.status == "certified" and sol.max_gap <= 1e-9
    assert sol.certificate_method.startswith("float64 evaluations by block-triangular elimination")
    counts = [int(w) for w in sol.certificate_method.split(": ", 1)[1].replace(",", "").split() if w.isdigit()]
    assert sum(counts) == sol.levels
