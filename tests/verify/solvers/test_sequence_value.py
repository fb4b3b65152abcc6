"""An independent check of the task-sequence value 0.298917 (README, ``secplan solve sequence``).

The value is the game value at the initial product state (cell (3, 1), automaton initial). Two
checks by other code, one for each bound of the certificate:

- **Lower bound, nothing of ours but the game**: Storm reads the *original LTL formula*
  (translated by Storm's bundled Spot, not by our translator), builds its own product with the
  MDP that the exact optimal controller induces, does its own end-component analysis and
  computes ``Pmin`` = 0.298917: whatever the attacker does, the controller wins with that.
- **Upper bound**: Storm's ``Pmax`` on the MDP that the exact optimal attacker induces, of our
  product's Rabin condition (mark labels; Storm's end components and reachability, not ours)
  = 0.298917: whatever the controller does, it wins with no more. (Storm's ``Pmax`` of the
  original formula on that MDP agrees too, but takes over two minutes: Storm's LP min-max
  method is used here since its interval iteration stalls on both MDPs, see
  docs/semantics.md §9.)

Together: the value is 0.298917, by code that shares only the game with the solver.
"""

import numpy as np
import pytest

from secplan.verify.problem.problem import initial_product_state, load_problem
from secplan.verify.solvers import solve_game

pytestmark = [pytest.mark.requires_stormpy, pytest.mark.slow]


def test_sequence_value_is_confirmed_by_storm_from_both_sides():
    from secplan.verify.storm import check_attacker, check_controller

    problem = load_problem("sequence")
    P = problem.product
    sol = solve_game(P)
    assert sol.status == "certified"
    n0 = initial_product_state(problem)
    assert round(float(sol.values[n0]), 6) == 0.298917
    only = np.zeros(P.num_states, dtype=bool)
    only[n0] = True

    low = check_controller(P, sol.controller, problem.objective.text, states=only, minmax="lp")
    assert low.checked[n0]
    assert round(float(low.values[n0]), 6) == 0.298917
    assert abs(low.values[n0] - sol.values[n0]) <= 1e-9

    up = check_attacker(P, sol.attacker, None, states=only, minmax="lp")
    assert up.checked[n0]
    assert round(float(up.values[n0]), 6) == 0.298917
    assert abs(up.values[n0] - sol.values[n0]) <= 1e-9
