"""Strategy evaluation and the certificate against brute force over all pure memoryless
strategies on random tiny product games (one Rabin pair), and hand-solved games."""

import itertools

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from secplan.models.game import GameBuilder, Owner
from secplan.verify.automata.dra import DRA, Edge, fin_bit, inf_bit
from secplan.verify.evaluation import certify, evaluate_attacker, evaluate_controller
from secplan.verify.problem.product import build_product
from secplan.verify.problem.strategies import StrategyError, lift_game_strategy, validate_strategy
from secplan_testkit.evaluation_oracle import all_strategies, induced_value, random_products


def _gfp():
    return DRA(("p",), 0, 1, ((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))


@given(random_products())
def test_evaluations_match_brute_force(P):
    attackers = list(all_strategies(P, Owner.ATTACKER))
    controllers = list(all_strategies(P, Owner.CONTROLLER))
    # too many strategy pairs for the brute force: let hypothesis draw another product (an
    # example filtered out is not counted as passed; too many filtered fail the health check)
    assume(len(attackers) * len(controllers) <= 96)
    table = np.array([[induced_value(P, s, t) for t in attackers] for s in controllers])  # (σ, τ, N)
    for i, sigma in enumerate(controllers):
        ev = evaluate_controller(P, sigma, method="iterative")
        assert ev.status == "optimal"
        assert np.allclose(ev.values, table[i].min(axis=0), atol=1e-9)
        # the returned best response attains it (one pair: memoryless suffices)
        assert ev.strategy_optimal
        assert np.allclose(induced_value(P, sigma, ev.strategy), ev.values, atol=1e-9)
        # restricted to what sigma reaches from the first product state: same numbers there
        start = np.zeros(P.num_states, dtype=bool)
        start[0] = True
        sub = evaluate_controller(P, sigma, method="lp", states=start)
        seen = np.isfinite(sub.values)
        assert seen[0] and np.allclose(sub.values[seen], ev.values[seen], atol=1e-9)
        assert np.all(sub.strategy[~seen] == -1) and sub.strategy.dtype == np.int64
        assert np.allclose(induced_value(P, sigma, np.where(sub.strategy < 0, ev.strategy, sub.strategy))[seen],
                           ev.values[seen], atol=1e-9)
    for j, tau in enumerate(attackers):
        ev = evaluate_attacker(P, tau, method="iterative")
        assert np.allclose(ev.values, table[:, j].max(axis=0), atol=1e-9)
        assert np.allclose(induced_value(P, ev.strategy, tau), ev.values, atol=1e-9)
    # game value (pure memoryless optimal for Rabin-1): a pair of optimal strategies is certified
    lower = table.min(axis=1)  # (σ, N)
    value = lower.max(axis=0)
    upper = table.max(axis=0)  # (τ, N)
    assert np.allclose(upper.min(axis=0), value, atol=1e-9)  # determinacy
    best_c = [i for i in range(len(controllers)) if np.allclose(lower[i], value, atol=1e-9)]
    best_a = [j for j in range(len(attackers)) if np.allclose(upper[j], value, atol=1e-9)]
    assert best_c and best_a, "uniformly optimal memoryless strategies exist"
    cert = certify(P, controllers[best_c[0]], attackers[best_a[0]], method="lp")
    assert cert.status == "certified"
    assert np.allclose(cert.lower, value, atol=1e-9)
    assert cert.max_gap <= 1e-9
    # with L's best response as the attacker the gap is still a sound bound on sub-optimality
    c2 = certify(P, controllers[best_c[0]])
    assert np.all(c2.upper >= value - 1e-9) and np.allclose(c2.lower, value, atol=1e-9)


def _two_player_game():
    """c: stay (B loop through nature n) or leave to attacker x; x: back to n or kill (sink z)
    or gamble g (1/2 back to c, 1/2 to z)."""
    b = GameBuilder(ap=["p"])
    c = b.add_state(Owner.CONTROLLER, "c")
    n = b.add_state(Owner.NATURE, "n")
    x = b.add_state(Owner.ATTACKER, "x")
    z = b.add_state(Owner.NATURE, "z")
    g = b.add_state(Owner.NATURE, "g")
    b.add_choice(c, "stay", {n: 1.0})
    b.add_choice(c, "leave", {x: 1.0})
    b.add_choice(n, "tick", {c: 1.0}, letter={"p"})
    b.add_choice(x, "back", {n: 1.0})
    b.add_choice(x, "kill", {z: 1.0})
    b.add_choice(x, "gamble", {g: 1.0})
    b.add_choice(z, "sink", {z: 1.0}, letter=())
    b.add_choice(g, "coin", {c: 0.5, z: 0.5}, letter={"p"})
    return build_product(b.build(initial=c), _gfp(), initial=np.arange(5))


def test_hand_solved_values():
    P = _two_player_game()
    s = P.index.game_state
    stay = np.where(P.owner == Owner.CONTROLLER, 0, -1)
    leave = np.where(P.owner == Owner.CONTROLLER, 1, -1)
    ev = evaluate_controller(P, stay)
    assert ev.values[s == 0][0] == 1.0 and ev.values[s == 3][0] == 0.0
    assert ev.values[s == 2][0] == 0.0  # attacker state: kill
    ev = evaluate_controller(P, leave)
    assert np.all(ev.values == 0)
    x = np.flatnonzero(s == 2)[0]
    assert ev.strategy[x] == 1  # kill
    # attacker fixed to gamble: controller leaving gets 1/2 each round... and loses eventually
    gamble = np.where(P.owner == Owner.ATTACKER, 2, -1)
    up = evaluate_attacker(P, gamble)
    assert up.values[s == 0][0] == 1.0  # controller stays
    assert up.values[s == 4][0] == pytest.approx(0.5, abs=1e-12)
    assert up.strategy[np.flatnonzero(s == 0)[0]] == 0
    cert = certify(P, stay, gamble)
    assert cert.status == "gap"  # gamble is not the attacker's best response at x (kill is)
    assert cert.certified[s == 0][0] and not cert.certified[s == 2][0]
    assert cert.max_gap == pytest.approx(0.5, abs=1e-12)  # x: U = 1/2 (gamble), L = 0 (kill)


def test_two_pairs_value_exact_strategy_flagged():
    # a nature loop whose letters carry B0 and B1 alternately, C on neither: Rabin holds, value 1
    b = GameBuilder(ap=["p"])
    a = b.add_state(Owner.ATTACKER)
    b.add_choice(a, "l", {a: 1.0}, letter={"p"})
    b.add_choice(a, "r", {a: 1.0}, letter=())
    dra = DRA(("p",), 0, 2, ((Edge(((1, 0),), 0, inf_bit(0) | fin_bit(1)), Edge(((0, 1),), 0, inf_bit(1) | fin_bit(0))),))
    P = build_product(b.build(), dra)
    ev = evaluate_controller(P, np.array([-1]))
    # attacker alternating l, r would satisfy the Streett complement (C0 and C1 infinitely
    # often), so the value is 0, but no memoryless attacker achieves it
    assert ev.values.tolist() == [0.0]
    assert not ev.strategy_optimal


def test_strategy_validation_messages():
    P = _two_player_game()
    with pytest.raises(StrategyError, match=r"shape \(3,\); expected \(5,\)"):
        evaluate_controller(P, np.zeros(3, dtype=int))
    bad = np.where(P.owner == Owner.CONTROLLER, 2, -1)
    with pytest.raises(StrategyError, match=r"product state \d+ \(game state 0: c, automaton state 0\): choice 2 is out of range 0..1"):
        evaluate_controller(P, bad)
    bad = np.where(P.owner == Owner.CONTROLLER, 0, 0)
    with pytest.raises(StrategyError, match="owned by the nature, so the entry must be -1"):
        validate_strategy(P, bad, Owner.CONTROLLER)
    with pytest.raises(StrategyError, match="integer array"):
        evaluate_attacker(P, np.full(5, 0.5))
    lifted = lift_game_strategy(P, np.array([0, -1, -1, -1, -1]), Owner.CONTROLLER)
    assert lifted[P.index.encode(0, 0)] == 0 and (lifted >= 0).sum() == 1


def test_restricted_evaluation_with_probability_zero_exit():
    # nature 0 -> {1: 1, 2: 0}; 2 is only reachable through the probability-0 entry
    b = GameBuilder(ap=["p"])
    n0 = b.add_state(Owner.NATURE)
    n1 = b.add_state(Owner.NATURE)
    n2 = b.add_state(Owner.NATURE)
    b.add_choice(n2, "a", {n2: 1.0}, letter=())
    b.add_choice(n0, "a", [(n1, 1.0, ("p",)), (n2, 0.0, ())])
    b.add_choice(n1, "a", {n1: 1.0}, letter={"p"})
    P = build_product(b.build(initial=[n2, n0]), _gfp())
    start = np.zeros(P.num_states, dtype=bool)
    start[P.index.encode(n0, 0)] = True
    ev = evaluate_controller(P, np.full(P.num_states, -1), states=start)
    assert ev.values[P.index.encode(n0, 0)] == 1.0
    assert np.isnan(ev.values[P.index.encode(n2, 0)])


@given(random_products(), st.data())
def test_a_warm_started_evaluation_gives_the_same_values(P, data):
    """evaluate_controller(warm=...) (strategy improvement's evaluation) starts the attacker's
    policy iteration from an earlier best response; the values must not depend on it."""
    controllers = list(itertools.islice(all_strategies(P, Owner.CONTROLLER), 8))
    first, second = (controllers[data.draw(st.integers(0, len(controllers) - 1))] for _ in range(2))
    earlier = evaluate_controller(P, first, method="iterative")
    warm = evaluate_controller(P, second, method="iterative", warm=earlier)
    fresh = evaluate_controller(P, second, method="iterative")
    assert warm.status == fresh.status == "optimal"
    assert np.max(np.abs(warm.values - fresh.values)) <= 1e-12
    assert np.allclose(induced_value(P, second, warm.strategy), warm.values, atol=1e-9)
    with pytest.raises(ValueError, match="whole product"):
        evaluate_controller(P, second, warm=earlier, states=np.ones(P.num_states, dtype=bool))
