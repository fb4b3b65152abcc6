"""The discounted surrogate (Prop. 1): policy iteration against a plain value-iteration reference
written here, hand-solved values, and the approach to the exact value as the discounts rise."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from secplan.models.game import SILENT, GameBuilder, Owner
from secplan.verify.problem.product import build_product
from secplan.verify.solvers.surrogate import solve_surrogate, surrogate_rewards
from secplan_testkit.drawing import drawn_rng
from secplan_testkit.qualitative_oracle import mark_dra


def round_game(rng: np.random.Generator, cells: int):
    """Rounds like the grid's: controller cell -> (silent) attacker -> (silent) nature -> lettered
    move to a cell. Letters carry random C/B marks through mark_dra."""
    b = GameBuilder(ap=["c0", "b0"])
    ctrl = [b.add_state(Owner.CONTROLLER) for _ in range(cells)]
    acts = int(rng.integers(1, 3))
    att = {(i, a): b.add_state(Owner.ATTACKER) for i in range(cells) for a in range(acts)}
    nat = {(i, a, x): b.add_state(Owner.NATURE) for i in range(cells) for a in range(acts) for x in range(2)}
    for i in range(cells):
        for a in range(acts):
            b.add_choice(ctrl[i], f"a{a}", {att[i, a]: 1.0})
            for x in range(2):
                b.add_choice(att[i, a], f"x{x}", {nat[i, a, x]: 1.0})
                m = int(rng.integers(1, min(3, cells) + 1))
                succ = rng.choice(cells, size=m, replace=False)
                w = rng.integers(1, 4, size=m).astype(float)
                items = []
                for t, p in zip(succ, w / w.sum()):
                    letter = set()
                    if rng.random() < 0.25:
                        letter.add("c0")
                    if rng.random() < 0.5:
                        letter.add("b0")
                    items.append((ctrl[int(t)], float(p), letter))
                b.add_choice(nat[i, a, x], "move", items)
    game = b.build(initial=0)
    return build_product(game, mark_dra(1), initial=np.arange(game.num_states))


def reference_value_iteration(P, gamma, gamma_b, gamma_c, sweeps=200_000, tol=1e-15):
    """Plain Bellman iteration with Python loops over the rows (independent of the solver)."""
    letter = P.letter
    marks = P.marks
    V = np.zeros(P.num_states)
    for _ in range(sweeps):
        Q = np.zeros(P.num_choices)
        for r in range(P.num_choices):
            acc = 0.0
            for e in range(P.entry_start[r], P.entry_start[r + 1]):
                if letter[e] == SILENT:
                    rew, disc = 0.0, 1.0
                elif marks[e] & 1:  # C (also when in B)
                    rew, disc = 0.0, gamma_c
                elif marks[e] & 2:  # B
                    rew, disc = 1.0 - gamma_b, gamma_b
                else:
                    rew, disc = 0.0, gamma
                acc += P.probability[e] * (rew + disc * V[P.successor[e]])
            Q[r] = acc
        W = np.empty_like(V)
        for n in range(P.num_states):
            qs = Q[P.row_start[n]:P.row_start[n + 1]]
            W[n] = qs.min() if P.owner[n] == Owner.ATTACKER else qs.max()
        done = np.max(np.abs(W - V)) < tol
        V = W
        if done:
            break
    return V, Q


@given(drawn_rng(), st.integers(2, 4),
       st.sampled_from([(0.9, 0.8, 0.7), (0.95, 0.9, 0.5), (0.8, 0.8, 0.8), (0.99, 0.9, 0.9)]))
def test_policy_iteration_matches_value_iteration_reference(rng, cells, discounts):
    P = round_game(rng, cells)
    sol = solve_surrogate(P, *discounts)
    assert sol.status == "optimal"
    V, Q = reference_value_iteration(P, *discounts)
    assert np.max(np.abs(sol.values - V)) <= 1e-9
    assert np.max(np.abs(sol.q - Q)) <= 1e-9
    # greedy strategies attain the values
    rows = P.row_start[:-1] + np.maximum(sol.controller, 0) + np.maximum(sol.attacker, 0)
    assert np.max(np.abs(sol.q[rows] - sol.values)) <= 1e-12


def test_value_iteration_option_agrees():
    P = round_game(np.random.default_rng(3), 4)
    a = solve_surrogate(P, 0.99, 0.95, 0.9)
    b = solve_surrogate(P, 0.99, 0.95, 0.9, method="value", tol=1e-13)
    assert a.status == b.status == "optimal"
    assert np.max(np.abs(a.values - b.values)) <= 1e-9
    # the greedy strategies of value iteration are optimal for policy iteration's Q (they may
    # break ties differently, so compare values at their rows, not the strategies themselves)
    rows = P.row_start[:-1] + np.maximum(b.controller, 0) + np.maximum(b.attacker, 0)
    assert np.max(np.abs(a.q[rows] - a.values)) <= 1e-9


def test_hand_solved_two_state_chain():
    """A nature state with a B self-loop of probability 1/2 and a C move to a C self-loop:
    V(0) = 1/2 (1 - gB + gB V(0)) + 1/2 gC V(1), V(1) = 0, so V(0) = (1 - gB) / (2 - gB)."""
    b = GameBuilder(ap=["c0", "b0"])
    s = b.add_state(Owner.NATURE); t = b.add_state(Owner.NATURE)
    b.add_choice(s, "mix", [(s, 0.5, {"b0"}), (t, 0.5, {"c0"})])
    b.add_choice(t, "stay", {t: 1.0}, letter={"c0", "b0"})
    P = build_product(b.build(initial=s), mark_dra(1), initial=np.arange(2))
    sol = solve_surrogate(P, 0.999, 0.99, 0.9)
    assert sol.values[1] == pytest.approx(0.0, abs=1e-15)  # C and B on the loop counts as C
    assert sol.values[0] == pytest.approx(0.01 / 1.01, abs=1e-14)


def test_rewards_and_discounts_per_entry():
    b = GameBuilder(ap=["c0", "b0"])
    s = b.add_state(Owner.CONTROLLER); n = b.add_state(Owner.NATURE)
    b.add_choice(s, "go", {n: 1.0})  # silent
    b.add_choice(n, "mix", [(s, 0.25, {"b0"}), (s, 0.25, {"c0"}), (s, 0.25, {"b0", "c0"}), (s, 0.25, set())])
    P = build_product(b.build(initial=s), mark_dra(1), initial=np.arange(2))
    r, d = surrogate_rewards(P, 0.999, 0.99, 0.9)
    assert r.tolist() == pytest.approx([0.0, 0.01, 0.0, 0.0, 0.0])
    assert d.tolist() == pytest.approx([1.0, 0.99, 0.9, 0.9, 0.999])


def test_bad_discounts_and_pairs_are_value_errors():
    P = round_game(np.random.default_rng(0), 2)
    with pytest.raises(ValueError, match="gamma_B"):
        solve_surrogate(P, 0.9, 1.0, 0.9)
    with pytest.raises(ValueError, match="method"):
        solve_surrogate(P, method="magic")
    with pytest.raises(ValueError, match="controller strategy"):
        solve_surrogate(P, controller=np.zeros(3, dtype=np.int64))


def test_surrogate_approaches_the_exact_value():
    """On a small round game the surrogate value at discounts close to 1 is close to the exact
    game value (Prop. 1 of the paper is a limit statement), and much closer than at the paper's
    discounts."""
    from secplan.verify.solvers.game import solve_game

    P = round_game(np.random.default_rng(11), 4)
    exact = solve_game(P)
    assert exact.status == "certified"
    far = solve_surrogate(P, 0.9, 0.9, 0.5)
    near = solve_surrogate(P, 1 - 1e-7, 1 - 1e-5, 1 - 1e-3)
    gap_near = np.max(np.abs(near.values - exact.values))
    assert gap_near < 1e-2
    assert gap_near <= np.max(np.abs(far.values - exact.values))


def test_annealing_certifies_and_agrees_with_the_exact_values():
    """On small round games the annealing stops at the first certified step; there the greedy
    controller's exact value L equals the game value from strategy improvement everywhere, and
    every earlier step was not certified."""
    from secplan.verify.evaluation import evaluate_controller
    from secplan.verify.solvers.annealing import anneal
    from secplan.verify.solvers.game import solve_game

    seen = 0
    for seed in range(6):
        P = round_game(np.random.default_rng(100 + seed), 4)
        exact = solve_game(P).values
        res = anneal(P, exact=exact)
        assert all(not s.certified for s in res.steps[:-1])
        if res.status == "certified":
            seen += 1
            assert res.steps[-1].certified and res.steps[-1].controller_optimal
            assert res.certified_at == (res.steps[-1].gamma, res.steps[-1].gamma_b, res.steps[-1].gamma_c)
            L = evaluate_controller(P, res.controller).values
            assert np.max(np.abs(L - exact)) <= 1e-9
        else:
            assert res.certified_at is None and len(res.steps) == 4
    assert seen >= 1


def test_a_solve_cut_off_inside_the_attackers_loop_is_not_converged():
    """max_iterations also caps the attacker's best-response loop; a solve cut off there must
    say so (before the fix: 50 of 300 random games "optimal" at max_iterations=1, errors up to
    0.098). Whatever is reported optimal must have the reference values."""
    discounts = (0.95, 0.9, 0.5)
    seen = {"optimal": 0, "not_converged": 0}
    for seed in range(40):
        P = round_game(np.random.default_rng(seed), 3)
        full = solve_surrogate(P, *discounts)
        assert full.status == "optimal"
        cut = solve_surrogate(P, *discounts, max_iterations=1)
        seen[str(cut.status)] += 1
        if cut.status == "optimal":
            assert np.max(np.abs(cut.values - full.values)) <= 1e-9
        else:
            assert cut.status == "not_converged"
    assert seen["not_converged"] > 0
