"""The fast kernel and the reference loop: same stream, same Q-table; convergence to the
surrogate values computed by exact value iteration."""

import numpy as np
import pytest

from secplan.learning.config import MinimaxQConfig
from secplan.learning.sampler import Discounts, ProductEnvironment
from secplan.learning.kernel import run_fast, splitmix_stream
from secplan.learning.minimax_q import new_values, run_reference
from secplan.learning.random_stream import SplitMix64, stream_state
from secplan.models.game import Owner
from secplan_testkit.learning import nature_cycle_game, random_dra, small_grid, surrogate_values


def test_stream_identical_in_python_and_numba():
    state = stream_state(2024)
    g = SplitMix64(state)
    py = [g.random() for _ in range(1000)]
    nb = splitmix_stream(np.uint64(state), 1000)
    assert py == nb.tolist()
    # Vigna's reference outputs from state 0 (splitmix64.c)
    g0 = SplitMix64(0)
    assert [g0.next() for _ in range(3)] == [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]


@pytest.mark.parametrize(
    "options",
    [
        dict(),
        dict(skip_attacker=True),
        dict(direct_moves=False, random_ties=False),
        dict(counterfactual=True, skip_attacker=True),
        dict(multi_pair=True, anneal_from=Discounts(0.9, 0.8, 0.7), anneal_episodes=5),
    ],
)
def test_reference_and_kernel_give_the_same_table_on_a_grid(options):
    gg = small_grid()
    pairs = 2 if options.get("multi_pair") else 1
    dra = random_dra(gg.game.ap, 4, pairs, seed=3)
    env = ProductEnvironment.build(gg.game, dra)
    cfg = MinimaxQConfig(episodes=12, steps=200, **options)
    v1, v2 = new_values(env, cfg), new_values(env, cfg)
    s1 = run_reference(env, cfg, v1, stream_state(11))
    s2 = run_fast(env, cfg, v2, stream_state(11))
    assert s1 == s2
    assert np.count_nonzero(v1) > 50  # the run did learn something
    assert np.array_equal(v1, v2)


def test_reference_and_kernel_agree_with_nature_cycles_and_split_runs():
    game = nature_cycle_game()
    dra = random_dra(game.ap, 3, 1, seed=5)
    env = ProductEnvironment.build(game, dra)
    assert env.nature_cycles
    cfg = MinimaxQConfig(episodes=30, steps=50)
    v1, v2 = new_values(env, cfg), new_values(env, cfg)
    s1 = run_reference(env, cfg, v1, 99)
    # the kernel in two halves (as a resumed run does)
    mid = run_fast(env, cfg, v2, 99, 0, 13)
    s2 = run_fast(env, cfg, v2, mid, 13, 30)
    assert s1 == s2 and np.array_equal(v1, v2)


def test_kernel_converges_to_the_surrogate_values():
    """On a 2 x 2 grid with a 3-state automaton whose edges carry C and B marks, the kernel's
    Q-values at every (player choice, automaton state) match exact value iteration of the
    surrogate (Prop. 1) within 0.03."""
    gg = small_grid((2, 2))
    dra = random_dra(gg.game.ap, 3, 1, seed=8)
    disc = Discounts(0.9, 0.8, 0.7)
    P, V, Qr = surrogate_values(gg.game, dra, disc.gamma, disc.gamma_B, disc.gamma_C)
    assert 0.05 < V.max() and V.min() < V.max() - 0.05  # the instance is not trivial
    env = ProductEnvironment.build(gg.game, dra)
    cfg = MinimaxQConfig(
        episodes=3000, steps=256, final=disc, alpha_start=0.3, alpha_end=0.005, alpha_decay=1e-4,
        epsilon_start=1.0, epsilon_end=1.0,  # uniform exploration of both players
    )
    values = new_values(env, cfg)
    run_fast(env, cfg, values, stream_state(1))
    player = np.isin(P.owner[P.choice_state], [Owner.CONTROLLER, Owner.ATTACKER])
    learned = values[0, P.index.aut_state[P.choice_state], P.base_row]
    err = np.abs(learned - Qr)[player]
    assert err.max() < 0.03, err.max()


def test_two_worker_threads_deal_the_episodes_round_robin_on_their_own_streams():
    """Hogwild! workers share the table without locks, so the table itself depends on thread
    timing (not bit-reproducible: no convergence bound is asserted here). What is deterministic:
    under uniform exploration (epsilon 1) a worker's samples never read the table, so worker w
    runs episodes w, w + 2, ... on its own stream exactly as one worker runs its share alone: the
    same final stream state and, together, the same sampled entries. And every write is a convex
    combination of the old value and a target R + D * v with R + D <= 1 (rewards 1 - gamma_B with
    discount gamma_B), so whatever the interleaving the shared table stays in [0, 1]."""
    gg = small_grid((2, 2))
    dra = random_dra(gg.game.ap, 3, 1, seed=8)
    env = ProductEnvironment.build(gg.game, dra)
    common = dict(steps=256, final=Discounts(0.9, 0.8, 0.7), alpha_start=0.3, alpha_end=0.005, alpha_decay=1e-4,
                  epsilon_start=1.0, epsilon_end=1.0)
    cfg = MinimaxQConfig(episodes=301, threads=2, **common)
    values = new_values(env, cfg)
    seen = np.zeros(env.game.num_entries, dtype=np.uint8)
    states = [stream_state(c) for c in np.random.SeedSequence(1).spawn(2)]
    out = run_fast(env, cfg, values, states, seen=seen)
    assert isinstance(out, list) and len(out) == 2 and out != states
    alone_seen = np.zeros_like(seen)
    for w, share in enumerate((151, 150)):  # episodes 0, 2, ..., 300 and 1, 3, ..., 299
        alone = MinimaxQConfig(episodes=share, **common)
        assert run_fast(env, alone, new_values(env, alone), states[w], seen=alone_seen) == out[w]
    assert np.array_equal(seen, alone_seen) and seen.sum() > 10
    assert np.count_nonzero(values) > 20 and values.min() >= 0.0 and values.max() <= 1.0


def test_one_worker_thread_is_the_single_stream_kernel():
    """``threads=1`` with a list of one stream state: the same table and stream as the plain call."""
    gg = small_grid((2, 2))
    dra = random_dra(gg.game.ap, 3, 1, seed=8)
    env = ProductEnvironment.build(gg.game, dra)
    cfg = MinimaxQConfig(episodes=200, steps=128, threads=1)
    v1, v2 = new_values(env, cfg), new_values(env, cfg)
    assert run_fast(env, cfg, v1, [stream_state(5)]) == [run_fast(env, cfg, v2, stream_state(5))]
    assert np.count_nonzero(v1) > 20 and np.array_equal(v1, v2)


def test_counterfactual_updates_converge_faster():
    """Counterfactual replay from every automaton state: with 1000 episodes its largest error
    is under 0.015 and under half the plain learner's from the same stream."""
    gg = small_grid((2, 2))
    dra = random_dra(gg.game.ap, 3, 1, seed=8)
    disc = Discounts(0.9, 0.8, 0.7)
    P, V, Qr = surrogate_values(gg.game, dra, disc.gamma, disc.gamma_B, disc.gamma_C)
    env = ProductEnvironment.build(gg.game, dra)
    player = np.isin(P.owner[P.choice_state], [Owner.CONTROLLER, Owner.ATTACKER])
    err = {}
    for cf in (False, True):
        cfg = MinimaxQConfig(
            episodes=1000, steps=256, final=disc, alpha_start=0.3, alpha_end=0.005, alpha_decay=3e-4,
            epsilon_start=1.0, epsilon_end=1.0, counterfactual=cf,
        )
        values = new_values(env, cfg)
        run_fast(env, cfg, values, stream_state(1))
        learned = values[0, P.index.aut_state[P.choice_state], P.base_row]
        err[cf] = np.abs(learned - Qr)[player].max()
    assert err[True] < 0.015 and err[True] < 0.5 * err[False], err
