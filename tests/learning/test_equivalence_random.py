"""Hypothesis: on random small turn-based games (player choices with distributions, nature
chains, silent entries, one or two Rabin pairs, with or without skipping, linear or geometric
annealing, floored schedules and counterfactual updates) the kernel and the reference loop leave
the same table and the same sampled graph from the same stream."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from secplan.learning.config import MinimaxQConfig
from secplan.learning.sampler import Discounts, ProductEnvironment
from secplan.learning.kernel import run_fast
from secplan.learning.minimax_q import new_values, run_reference
from secplan.models.game import GameBuilder, Owner
from secplan_testkit.learning import random_dra

pytestmark = pytest.mark.slow


@st.composite
def games(draw):
    owners = [Owner.CONTROLLER] + draw(st.lists(st.sampled_from(list(Owner)), min_size=1, max_size=5))
    n = len(owners)
    nature = [i for i, o in enumerate(owners) if o == Owner.NATURE]
    b = GameBuilder(ap=["p", "attack"])
    for o in owners:
        b.add_state(o)
    letters = [(), ("p",), ("attack",), ("p", "attack")]
    for s, o in enumerate(owners):
        k = 1 if o == Owner.NATURE else draw(st.integers(1, 3))
        for c in range(k):
            m = draw(st.integers(1, min(3, n)))
            succ = draw(st.lists(st.integers(0, n - 1), min_size=m, max_size=m, unique=True))
            w = draw(st.lists(st.integers(1, 5), min_size=m, max_size=m))
            entries = []
            for t, wt in zip(succ, w):
                # silent only from a player into a nature state: no silent cycles
                silent = o != Owner.NATURE and t in nature and draw(st.booleans())
                entries.append((t, wt / sum(w), None if silent else letters[draw(st.integers(0, 3))]))
            b.add_choice(s, f"a{c}", entries)
    return b.build(initial=0)


@given(games(), st.integers(1, 3), st.integers(1, 2), st.booleans(), st.sampled_from(["", "linear", "geometric"]),
       st.booleans(), st.booleans(), st.integers(0, 2**63))
def test_kernel_equals_reference_on_random_games(game, nq, pairs, skip, anneal, floors, counterfactual, seed):
    dra = random_dra(game.ap, nq, pairs, seed=seed % 1000)
    env = ProductEnvironment.build(game, dra)
    extra = dict(anneal_from=Discounts(0.5, 0.6, 0.4), anneal_episodes=3 if anneal == "linear" else 0,
                 anneal=anneal) if anneal else {}
    if floors:
        extra.update(alpha_end=0.01, alpha_floor_at=0.6, epsilon_floor_at=0.4)
    cfg = MinimaxQConfig(episodes=5, steps=25, skip_attacker=skip, multi_pair=pairs > 1, counterfactual=counterfactual,
                         alpha_decay=0.05, epsilon_decay=0.05, **extra)
    v1, v2 = new_values(env, cfg), new_values(env, cfg)
    seen1 = np.zeros(game.num_entries, dtype=np.uint8)
    seen2 = seen1.copy()
    s1 = run_reference(env, cfg, v1, seed, seen=seen1)
    s2 = run_fast(env, cfg, v2, seed, seen=seen2)
    assert s1 == s2
    assert np.array_equal(v1, v2) and np.array_equal(seen1, seen2)
