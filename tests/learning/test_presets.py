"""Presets and the new schedules: ``paper`` is the old default bit for bit; the schedules the
reference loop and the kernel read are the config's; kernel = reference for every new option."""

import hashlib

import numpy as np
import pytest

from secplan.learning.config import PRESETS, MinimaxQConfig
from secplan.learning.sampler import Discounts, ProductEnvironment
from secplan.learning.kernel import run_fast
from secplan.learning.minimax_q import new_values, run_reference
from secplan.learning.random_stream import stream_state
from secplan.verify.problem.problem import load_problem
from secplan_testkit.learning import nature_cycle_game, random_dra, small_grid

# sha256 prefixes of the tables of the code before presets existed (commit f9751fc, run with
# the same calls): the paper preset must reproduce them bit for bit
OLD_TABLES = [
    ("sequence", dict(episodes=12), "5b435ad5c5974f7c", 14438018925548686557),
    ("surveillance", dict(episodes=12, counterfactual=True), "1197d0dc7921a800", 15073358987073853934),
    ("sequence", dict(episodes=6, anneal_from=Discounts(0.99, 0.9, 0.8), anneal_episodes=4, skip_attacker=True),
     "38215bc520b16b1f", 11550666213949141435),
]


@pytest.mark.parametrize("case,changes,digest,stream", OLD_TABLES)
def test_paper_preset_reproduces_the_old_tables_bit_for_bit(case, changes, digest, stream):
    prob = load_problem(case)
    env = ProductEnvironment.build(prob.product.game, prob.product.dra)
    cfg = MinimaxQConfig.preset("paper", **changes)
    assert cfg.replace(preset_name="") == MinimaxQConfig(**changes)
    v = new_values(env, cfg)
    assert run_fast(env, cfg, v, stream_state(np.random.SeedSequence(7))) == stream
    assert hashlib.sha256(v.tobytes()).hexdigest()[:16] == digest


def test_presets_and_overrides():
    c = MinimaxQConfig.preset("certified")
    assert c.counterfactual and c.anneal == "geometric" and c.extract == "progress" and c.snapshots == (1e-5,)
    assert c.anneal_episodes_used == c.episodes
    d = MinimaxQConfig.preset("certified", alpha_end=0.01, extract="lex")
    assert d.alpha_end == 0.01 and d.extract == "lex" and d.counterfactual
    assert MinimaxQConfig.from_dict(d.to_dict()) == d
    assert set(PRESETS) == {"paper", "certified"}
    with pytest.raises(ValueError, match="preset"):
        MinimaxQConfig.preset("fast")
    with pytest.raises(ValueError, match="snapshot"):
        MinimaxQConfig(extract="lex")


def test_schedules_follow_their_definitions():
    c = MinimaxQConfig(episodes=1000, anneal_from=Discounts(0.999, 0.99, 0.9), final=Discounts(1 - 1e-6, 0.999, 0.99),
                       anneal="geometric", alpha_end=0.005, alpha_floor_at=0.75, epsilon_floor_at=0.5,
                       snapshots=(1e-5, 1e-7))
    a, e, d = c.schedule(0, 1001)
    k = np.arange(1001)
    assert np.allclose(a, np.maximum(0.5 - k * (0.495 / 750), 0.005), rtol=0, atol=1e-15)
    assert a[751] == 0.005 and a[749] > 0.005 and e[501] == 0.05 and e[499] > 0.05  # (rounding: +-1 episode)
    # log(1 - gamma) linear from log(1e-3) to log(1e-6); then the final discounts
    w = np.minimum(k / 1000, 1.0)
    assert np.allclose(np.log(1 - d[:, 0]), np.log(1e-3) + (np.log(1e-6) - np.log(1e-3)) * w, atol=1e-9)
    assert np.allclose(np.log(1 - d[:, 2]), np.log(0.1) + (np.log(0.01) - np.log(0.1)) * w, atol=1e-9)
    assert d[1000].tolist() == [1 - 1e-6, 0.999, 0.99]
    # the scalar methods are the same floats
    for j in (0, 1, 333, 749, 750, 999, 1000, 5000):
        assert c.alpha(j) == (a[j] if j <= 1000 else 0.005) and c.epsilon(j) == (e[j] if j <= 1000 else 0.05)
        g = c.discounts(j)
        if j <= 1000:
            assert [g.gamma, g.gamma_B, g.gamma_C] == d[j].tolist()
    # 1 - gamma passes 1e-5 two thirds of the way; 1e-7 never (snapshot at the end)
    assert c.snapshot_episodes() == [int(np.flatnonzero(1 - d[:, 0] <= 1e-5)[0]), 1000]
    assert abs(c.snapshot_episodes()[0] - 667) <= 1
    lin = c.replace(anneal="linear")
    assert np.allclose(lin.schedule(0, 1001)[2][:, 1], 0.99 + (0.999 - 0.99) * w)


NEW_OPTIONS = [
    dict(anneal_from=Discounts(0.9, 0.8, 0.7), anneal="geometric", final=Discounts(0.999, 0.99, 0.9)),
    dict(alpha_floor_at=0.5, alpha_end=0.01, epsilon_floor_at=0.3, counterfactual=True),
    dict(counterfactual=True, anneal_from=Discounts(0.9, 0.8, 0.7), anneal="geometric", skip_attacker=True,
         snapshots=(0.01,), extract="lex"),
    dict(counterfactual=True, direct_moves=False, random_ties=False, multi_pair=True),
]


@pytest.mark.parametrize("options", NEW_OPTIONS)
def test_reference_and_kernel_agree_for_the_new_options(options):
    gg = small_grid()
    pairs = 2 if options.get("multi_pair") else 1
    dra = random_dra(gg.game.ap, 4, pairs, seed=3)
    env = ProductEnvironment.build(gg.game, dra)
    cfg = MinimaxQConfig(episodes=12, steps=200, **options)
    v1, v2 = new_values(env, cfg), new_values(env, cfg)
    seen1 = np.zeros(gg.game.num_entries, dtype=np.uint8)
    seen2 = seen1.copy()
    s1 = run_reference(env, cfg, v1, stream_state(11), seen=seen1)
    mid = run_fast(env, cfg, v2, stream_state(11), 0, 5, seen2)  # in two parts, as a resumed run
    s2 = run_fast(env, cfg, v2, mid, 5, 12, seen2)
    assert s1 == s2 and np.count_nonzero(v1) > 50
    assert np.array_equal(v1, v2) and np.array_equal(seen1, seen2) and seen1.sum() > 10


def test_counterfactual_kernel_equals_reference_where_a_choice_returns_to_its_state():
    """The vectorised replay falls back to the sequential order when the pending choice belongs
    to the current state (a self-loop; never on a grid)."""
    game = nature_cycle_game()
    dra = random_dra(game.ap, 3, 1, seed=5)
    env = ProductEnvironment.build(game, dra)
    cfg = MinimaxQConfig(episodes=30, steps=50, counterfactual=True, anneal_from=Discounts(0.9, 0.9, 0.9),
                         anneal="geometric")
    v1, v2 = new_values(env, cfg), new_values(env, cfg)
    assert run_reference(env, cfg, v1, 99) == run_fast(env, cfg, v2, 99)
    assert np.array_equal(v1, v2)
