"""Randomised controllers: exact worst-case values against brute force over every pure attacker
on random tiny products, against Storm on the induced MDP of a case study, and Dirac
distributions against the pure evaluation."""


import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from secplan.models.game import Owner
from secplan.verify.evaluation import evaluate_controller
from secplan.verify.problem.problem import load_problem
from secplan.verify.problem.strategies import StrategyError
from secplan.verify.evaluation.randomised import evaluate_randomised_controller, mix_controller, validate_distribution
from secplan.verify.solvers import solve_game
from secplan.verify.storm import check_controller
from secplan_testkit.data import data_file
from secplan_testkit.evaluation_oracle import all_strategies, chain_rabin, random_products


def _dirichlet(P, rng, alpha=1.0):
    """A random distribution at every controller state (Dirichlet), 0 elsewhere."""
    pi = np.zeros(P.num_choices)
    for n in np.flatnonzero(P.owner == Owner.CONTROLLER):
        lo, hi = P.row_start[n], P.row_start[n + 1]
        pi[lo:hi] = rng.dirichlet(np.full(hi - lo, alpha))
    return pi


def _mixed_chain_value(P, pi, tau):
    """Rabin probability of the Markov chain of randomised controller ``pi`` and pure attacker
    ``tau``, built from the product directly (independent of mix_controller and verify.mdp)."""
    n = P.num_states
    M = np.zeros((n, n))
    ents = []
    for s in range(n):
        rows = range(P.row_start[s], P.row_start[s + 1])
        if P.owner[s] == Owner.CONTROLLER:
            weights = {r: pi[r] for r in rows}
        elif P.owner[s] == Owner.ATTACKER:
            weights = {P.row_start[s] + tau[s]: 1.0}
        else:
            weights = {P.row_start[s]: 1.0}
        for r, w in weights.items():
            for e in range(P.entry_start[r], P.entry_start[r + 1]):
                p = w * P.probability[e]
                M[s, P.successor[e]] += p
                ents.append((s, int(P.successor[e]), float(p), int(P.marks[e])))
    return chain_rabin(M, ents, P.num_pairs)


@given(random_products(), st.integers(0, 2**31 - 1))
def test_randomised_controller_matches_brute_force(P, seed):
    attackers = list(all_strategies(P, Owner.ATTACKER))
    if len(attackers) > 64:
        return
    pi = _dirichlet(P, np.random.default_rng(seed))
    table = np.array([_mixed_chain_value(P, pi, tau) for tau in attackers])  # (τ, N)
    ev = evaluate_randomised_controller(P, pi, method="iterative")
    assert ev.status == "optimal"
    assert np.allclose(ev.values, table.min(axis=0), atol=1e-8)
    # the returned best response attains it (one pair: a memoryless attacker suffices)
    assert np.allclose(_mixed_chain_value(P, pi, ev.strategy), ev.values, atol=1e-8)


def test_dirac_distribution_is_the_pure_evaluation():
    P = load_problem("surveillance").product
    sigma = solve_game(P).controller
    pi = np.zeros(P.num_choices)
    ctrl = np.flatnonzero(P.owner == Owner.CONTROLLER)
    pi[P.row_start[ctrl] + sigma[ctrl]] = 1.0
    a = evaluate_randomised_controller(P, pi)
    b = evaluate_controller(P, sigma)
    assert np.array_equal(a.values, b.values) and np.array_equal(a.strategy, b.strategy)


def test_mixing_keeps_states_and_distributions():
    P = load_problem("sequence").product
    pi = _dirichlet(P, np.random.default_rng(0))
    M = mix_controller(P, pi)
    assert M.num_states == P.num_states
    k = np.diff(M.row_start)
    assert np.all(k[M.owner == Owner.CONTROLLER] == 1)
    assert np.array_equal(k[M.owner != Owner.CONTROLLER], np.diff(P.row_start)[P.owner != Owner.CONTROLLER])
    sums = np.add.reduceat(M.probability, M.entry_start[:-1])
    assert np.allclose(sums, 1.0)
    assert np.array_equal(np.asarray(M.letter) >= 0, P.game.letter[M.base_entry] >= 0)


def test_distribution_validation_names_the_state():
    P = load_problem("examples/robot_intruder.smg", formula='F "goal"').product
    with pytest.raises(StrategyError, match="one entry per product choice"):
        validate_distribution(P, np.zeros(3))
    pi = _dirichlet(P, np.random.default_rng(1))
    pi[0] = -0.5
    with pytest.raises(StrategyError, match=r"product state 0 \(game state 0: state 0 \[s=0\]"):
        validate_distribution(P, pi)


SPEC = data_file("small_3x3.toml").read_text()


@pytest.mark.requires_stormpy
@pytest.mark.parametrize("noise", [0.1, 0.5])
def test_randomised_controller_matches_storm_on_the_induced_mdp(tmp_path, noise):
    """Storm checks the ORIGINAL LTL formula on the MDP induced by a randomised controller (the
    optimal one, mixed with uniform noise) with its own automaton and MDP analysis; ours: the
    product's DRA and end components."""
    spec = tmp_path / "small.toml"
    spec.write_text(SPEC)
    problem = load_problem(spec)
    P = problem.product
    sigma = solve_game(P).controller
    ctrl = np.flatnonzero(P.owner == Owner.CONTROLLER)
    pi = np.zeros(P.num_choices)
    pi[P.row_start[ctrl] + sigma[ctrl]] = 1.0 - noise
    pi[P.owner[P.choice_state] == Owner.CONTROLLER] += noise / 4
    ours = evaluate_randomised_controller(P, pi).values
    M = mix_controller(P, pi)
    storm = check_controller(M, np.where(M.owner == Owner.CONTROLLER, 0, -1), problem.objective.text)
    chk = storm.checked & (P.owner == Owner.CONTROLLER)
    assert chk.sum() == problem.model.grid.layout.num_cells
    assert np.max(np.abs(storm.values[chk] - ours[chk])) < 1e-6
    assert np.ptp(ours[chk]) > 0.5  # not a trivial all-0 or all-1 comparison
    # the noise costs something against the strongest attacker
    assert np.all(ours[chk] <= evaluate_controller(P, sigma).values[chk] + 1e-9)


@pytest.mark.requires_stormpy
def test_coin_policy_matches_storm_on_a_prism_game():
    problem = load_problem("examples/robot_intruder.smg", formula='F "goal"')
    P = problem.product
    pi = _dirichlet(P, np.random.default_rng(3))
    ours = evaluate_randomised_controller(P, pi).values
    M = mix_controller(P, pi)
    storm = check_controller(M, np.where(M.owner == Owner.CONTROLLER, 0, -1), problem.objective.text)
    n0 = P.index.encode(0, P.dra.initial)
    r = P.row_start[n0]
    assert storm.checked[n0]
    # waiting retries: north before south, then 3/4 against the blocking intruder
    assert storm.values[n0] == pytest.approx(ours[n0], abs=1e-9)
    assert ours[n0] == pytest.approx(0.75 * pi[r] / (pi[r] + pi[r + 1]), abs=1e-9)
