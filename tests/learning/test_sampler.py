"""The sampling environment: frequencies, rewards and discounts (Prop. 1), resets, and the
paper's attacker-turn skipping on hand-made automata."""

import numpy as np
import pytest

from secplan.learning.sampler import IN_B, IN_C, PLAIN, Discounts, ProductEnvironment
from secplan.learning.random_stream import SplitMix64
from secplan.models.game import Owner
from secplan.models.grid import GridWorld, compile_grid
from secplan.verify.automata.dra import DRA, fin_bit, inf_bit
from secplan_testkit.learning import random_dra, small_grid


def _one_state_dra(ap, marks_of):
    return DRA.from_function(ap, 1, 0, 1, lambda q, l: (0, marks_of(l)))


def test_sampling_frequencies_match_the_game_probabilities():
    gg = compile_grid(GridWorld((3, 3), slip=0.3))
    game, lay = gg.game, gg.layout
    env = ProductEnvironment.build(game, _one_state_dra(game.ap, lambda l: 0))
    rng = np.random.default_rng(42)
    n = 40000
    # nature state at the centre, controller N, attacker E: E 0.7, N 0.15, S 0.15
    s = lay.nature_state((1, 1), "N", "E")
    counts: dict[int, int] = {}
    for _ in range(n):
        t = env.step(s, 0, 0, rng)
        counts[t.state] = counts.get(t.state, 0) + 1
    expected = {lay.controller_state((1, 2)): 0.7, lay.controller_state((0, 1)): 0.15, lay.controller_state((2, 1)): 0.15}
    assert set(counts) == set(expected)
    chi2 = sum((counts[k] - n * p) ** 2 / (n * p) for k, p in expected.items())
    assert chi2 < 13.8  # chi-square, 2 degrees of freedom, p = 0.001
    # the same with the SplitMix64 stream the learners use, at a corner (merged masses)
    s = lay.nature_state((0, 0), "N", "N")  # N blocked: stay 0.7, E 0.15, W blocked -> stay 0.15
    g = SplitMix64(5)
    stay = sum(env.step(s, 0, 0, g).state == lay.controller_state((0, 0)) for _ in range(n))
    p = 0.85
    assert abs(stay - n * p) < 3.3 * np.sqrt(n * p * (1 - p))


def test_rewards_and_discounts_follow_prop_1():
    gg = small_grid()
    game, lay = gg.game, gg.layout
    # marks: letter with b -> C and B (counts as C), with c -> B, with attack -> C, else none
    def marks(l):
        if "b" in l:
            return fin_bit(0) | inf_bit(0)
        if "c" in l:
            return inf_bit(0)
        if "attack" in l:
            return fin_bit(0)
        return 0

    env = ProductEnvironment.build(game, _one_state_dra(game.ap, marks))
    d = Discounts(0.95, 0.8, 0.6)
    rng = np.random.default_rng(0)
    # silent controller move
    t = env.step(lay.controller_state((1, 1)), 0, 0, rng, d)
    assert (t.reward, t.discount, t.lettered) == (0.0, 1.0, False)
    assert t.state == lay.attacker_state((1, 1), 0)
    cases = [((0, 0), 0, 0, (0.0, 0.6)), ((2, 2), 0, 0, (1 - 0.8, 0.8)), ((1, 1), 0, 1, (0.0, 0.6)), ((1, 1), 2, 2, (0.0, 0.95))]
    for cell, a, b, (r, disc) in cases:
        t = env.step(lay.nature_state(cell, a, b), 0, 0, rng, d)
        assert t.lettered and t.reward == pytest.approx(r) and t.discount == disc
    assert env.entry_class.shape == (1, 1, len(game.letters))
    classes = {frozenset(l): int(env.entry_class[0, 0, k]) for k, l in enumerate(game.letters)}
    assert classes[frozenset({"b"})] == IN_C and classes[frozenset({"c"})] == IN_B and classes[frozenset()] == PLAIN


def test_reset_is_uniform_over_cells_and_automaton_states():
    gg = small_grid()
    env = ProductEnvironment.build(gg.game, random_dra(gg.game.ap, 3, 1, seed=0))
    g = SplitMix64(1)
    draws = [env.reset(g) for _ in range(9000)]
    cells = np.bincount([s for s, _ in draws], minlength=9)
    qs = np.bincount([q for _, q in draws], minlength=3)
    assert all(gg.game.owner[s] == Owner.CONTROLLER for s, _ in draws)
    assert cells.min() > 850 and cells.max() < 1150 and qs.min() > 2850
    assert env.reset(g, start=(4, 2)) == (4, 2)
    with pytest.raises(ValueError, match="start"):
        env.reset(g, start=(4, 7))


def test_attacker_skip_when_every_attack_completes_the_ids():
    gg = small_grid()
    game, lay = gg.game, gg.layout
    # q0 --attack--> q1 (accepting sink: B on every letter); otherwise stay in q0
    dra = DRA.from_function(game.ap, 2, 0, 1, lambda q, l: (1, inf_bit(0)) if q == 1 or "attack" in l else (0, 0))
    env = ProductEnvironment.build(game, dra)
    assert env.accepting_sinks.tolist() == [False, True]
    skip, forced = env.attacker_skip()
    att = np.flatnonzero(game.owner == Owner.ATTACKER)
    assert skip[att].all()  # every attack completes the IDS from q0, and q1 is already won
    for s in att:
        assert forced[s] == lay.control_action[s]  # the no-attack choice a' = a
    assert not skip[game.owner != Owner.ATTACKER].any()


def test_attacker_skip_only_where_the_ids_completes():
    gg = small_grid()
    game, lay = gg.game, gg.layout
    # an attack completes the IDS only in cells labelled b
    dra = DRA.from_function(
        game.ap, 2, 0, 1, lambda q, l: (1, inf_bit(0)) if q == 1 or ("attack" in l and "b" in l) else (0, 0)
    )
    env = ProductEnvironment.build(game, dra)
    skip, _ = env.attacker_skip()
    att = np.flatnonzero(game.owner == Owner.ATTACKER)
    cells = [lay.cell_of(s) for s in att]
    assert [bool(skip[s, 0]) for s in att] == [c == (0, 0) for c in cells]
    assert skip[att, 1].all()
    # attack and anomaly needed: some attack can always avoid an anomaly, so never skipped from q0
    dra2 = DRA.from_function(
        game.ap, 2, 0, 1, lambda q, l: (1, inf_bit(0)) if q == 1 or {"attack", "anomaly"} <= l else (0, 0)
    )
    skip2, _ = ProductEnvironment.build(game, dra2).attacker_skip()
    assert not skip2[att, 0].any() and skip2[att, 1].all()
    # no sink at all (C on the loop of q1): nothing is skipped
    dra3 = DRA.from_function(game.ap, 2, 0, 1, lambda q, l: (1, fin_bit(0) | inf_bit(0)) if q == 1 or "attack" in l else (0, 0))
    assert not ProductEnvironment.build(game, dra3).attacker_skip()[0].any()
