"""The exact (rational) check of a certificate (verify.evaluation.exact) against the float solver and
brute force on small random games."""

from __future__ import annotations

import numpy as np
import pytest

from secplan.models.game import Owner
from secplan.models.sparse import row_values
from secplan.verify.evaluation import evaluate_controller
from secplan.verify.evaluation.exact import certify_exact
from secplan.verify.problem.problem import load_problem
from secplan.verify.solvers.game import solve_game
from secplan_testkit.qualitative_oracle import random_product


@pytest.mark.parametrize("seed", range(30))
def test_the_solvers_strategies_are_certified_exactly(seed):
    rng = np.random.default_rng(1000 + seed)
    P = random_product(rng, int(rng.integers(3, 9)), num_pairs=1 + seed % 2)
    sol = solve_game(P)
    if sol.parity is not None and sol.status != "certified":
        pytest.skip("several pairs: the memoryless projection is not optimal everywhere")
    ex = certify_exact(P, sol.controller, sol.attacker)
    assert ex.status == "certified", ex.failures
    assert np.max(np.abs(np.array([float(v) for v in ex.values]) - sol.values)) <= 1e-9


def test_a_worse_choice_at_one_state_is_refused():
    """Switching the optimal controller at one state to a choice whose value (under the game
    value) is lower by more than 1e-6 makes it strictly suboptimal there; the exact check must
    refuse the pair (with the new controller's best-responding attacker). Random games are
    scanned until 20 have such a choice (most random games have none: values 0 and 1 tie)."""
    found = 0
    for seed in range(3000, 4000):
        rng = np.random.default_rng(seed)
        P = random_product(rng, int(rng.integers(3, 9)), max_choices=3)
        sol = solve_game(P)
        q = row_values(P, sol.values)
        rows = [r for s in np.flatnonzero(P.owner == Owner.CONTROLLER)
                for r in range(P.row_start[s], P.row_start[s + 1]) if q[r] < sol.values[s] - 1e-6]
        if not rows:
            continue
        r = rows[int(rng.integers(len(rows)))]
        s = int(np.searchsorted(P.row_start, r, side="right") - 1)
        sigma = sol.controller.copy()
        sigma[s] = r - P.row_start[s]
        ev = evaluate_controller(P, sigma)
        assert ev.values[s] < sol.values[s] - 1e-7
        ex = certify_exact(P, sigma, ev.strategy)
        assert ex.status == "gap" and ex.failures, seed
        found += 1
        if found == 20:
            break
    assert found == 20


@pytest.mark.parametrize("seed", range(30))
def test_a_random_controller_passes_exactly_when_it_is_optimal(seed):
    rng = np.random.default_rng(2000 + seed)
    P = random_product(rng, int(rng.integers(3, 9)))
    sol = solve_game(P)
    k = np.diff(P.row_start)
    sigma = np.where(P.owner == Owner.CONTROLLER, rng.integers(0, 1 << 20, P.num_states) % k, -1)
    ev = evaluate_controller(P, sigma)
    ex = certify_exact(P, sigma, ev.strategy)
    if np.all(ev.values >= sol.values - 1e-9):  # this sigma happens to be optimal: certified as well
        assert ex.status == "certified"
    else:
        assert ex.status == "gap" and ex.failures


def test_large_products_are_refused_with_the_limit_named():
    P = load_problem("surveillance").product
    with pytest.raises(ValueError, match="max_states"):
        certify_exact(P, np.full(P.num_states, -1), np.full(P.num_states, -1))
