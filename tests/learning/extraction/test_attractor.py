"""The loop-safe ``progress`` extraction: a game where the greedy controller of a learned table
collapses into a loop (near-ties in a transient mode at discount 1) is learned correctly; the
expected value comes from the exact solver."""

import numpy as np
import pytest

from secplan.learning.config import MinimaxQConfig
from secplan.learning.sampler import Discounts
from secplan.learning.extraction.greedy import greedy_strategies
from secplan.learning.extraction.attractor import progress_controller
from secplan.learning.run import learn
from secplan.models.game import GameBuilder, Owner
from secplan.verify.automata.dra import DRA, inf_bit
from secplan.verify.evaluation import evaluate_controller
from secplan.verify.problem.product import build_product
from secplan.verify.solvers import solve_game


def _ring_product(n=3):
    """A ring of n controller states; each can pass to the next ("swap", first choice) or "try":
    0.9 to the goal g, 0.1 to a dead end. Objective F g (two automaton states; B only after g)."""
    b = GameBuilder(ap=["g"])
    ring = [b.add_state(Owner.CONTROLLER, f"c{i}") for i in range(n)]
    goal = b.add_state(Owner.CONTROLLER, "goal")
    dead = b.add_state(Owner.CONTROLLER, "dead")
    roll = [b.add_state(Owner.NATURE, f"n{i}") for i in range(n)]
    for i, c in enumerate(ring):
        b.add_choice(c, "swap", {ring[(i + 1) % n]: 1.0}, letter=())
        b.add_choice(c, "try", {roll[i]: 1.0})
        b.add_choice(roll[i], "roll", [(goal, 0.9, {"g"}), (dead, 0.1, ())])
    b.add_choice(goal, "stay", {goal: 1.0}, letter={"g"})
    b.add_choice(dead, "stay", {dead: 1.0}, letter=())
    game = b.build(initial=ring[0])
    dra = DRA.from_function(("g",), 2, 0, 1, lambda q, l: (1, inf_bit(0)) if (q == 1 or "g" in l) else (0, 0))
    return build_product(game, dra, initial=np.arange(game.num_states)), ring


def test_progress_extraction_learns_the_game_where_greedy_collapses(tmp_path):
    P, ring = _ring_product()
    q0 = P.index.table[:, P.dra.initial]
    exact = np.asarray(solve_game(P).values)[q0[ring]]
    assert np.allclose(exact, 0.9)  # from the exact solver
    cfg = MinimaxQConfig(episodes=200, steps=64, final=Discounts(1.0, 0.99, 0.9), counterfactual=True,
                         alpha_end=0.01, alpha_floor_at=0.8, extract="progress")
    collapsed = 0
    for seed in range(3):
        res = learn(P, tmp_path / str(seed), cfg, seed=seed, checkpoints=1)
        greedy = res.worst_case["greedy"][ring]
        collapsed += int(np.all(greedy == 0.0))
        # loop-safe: the exact value from every state of the ring, whatever the near-ties
        assert np.allclose(res.worst_case["progress"][ring], exact, atol=1e-9), seed
        L = evaluate_controller(P, res.controllers["progress"]).values
        assert np.allclose(L[q0[ring]], exact, atol=1e-9)
    assert collapsed >= 2  # the collapse does happen: greedy swaps forever (certified 0)


def test_progress_extraction_reads_only_the_sampled_graph():
    P, ring = _ring_product(2)
    table = np.zeros((1, P.dra.num_states, P.game.num_choices))
    table[0, :, :] = 0.9  # exact ties everywhere in the transient mode
    greedy = greedy_strategies(P, table)[0]
    # nothing sampled: no progress can be shown, the greedy choice stays
    none = np.zeros(P.game.num_entries, dtype=np.uint8)
    assert np.array_equal(progress_controller(P, table, none), greedy)
    # everything sampled: at least one ring state tries, and no cycle among the ring states
    ctrl = progress_controller(P, table)
    n = [int(P.index.table[s, P.dra.initial]) for s in ring]
    assert sorted(ctrl[n].tolist()) in ([0, 1], [1, 1])
    L = evaluate_controller(P, ctrl).values
    assert np.allclose(L[n], 0.9)
    with pytest.raises(ValueError, match="seen"):
        progress_controller(P, table, np.zeros(3, dtype=np.uint8))
