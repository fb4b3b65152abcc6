"""The Gymnasium and PettingZoo environments: API checkers, sampling against the game's
probabilities (chi-square), the surrogate's rewards and discounts, forfeits and rendering."""

import warnings
from collections import Counter, defaultdict

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test
from scipy.stats import chi2, chisquare

from secplan.models.game import Owner
from secplan.models.grid import ACTIONS, move_distribution
from secplan.verify.problem.problem import load_problem
from secplan.verify.problem.strategy_io import write_strategy
from secplan.learning.sampler import Discounts
from secplan.learning.envs import ControllerEnv, ProductGameEnv, attacker_strategy, make_controller_env
import secplan.reports.envs as registered

MODELS = [
    ("surveillance", {}),
    ("sequence", {}),
    ("examples/goal_trap.toml", {}),
    ("examples/robot_intruder.smg", {"formula": 'F "goal"'}),
    ("tests/models/data/two_players.smg", {"formula": "GF true"}),
]


@pytest.fixture(scope="module")
def problems():
    return {m: load_problem(m, **kw) for m, kw in MODELS}


@pytest.mark.parametrize("model", [m for m, _ in MODELS])
def test_pettingzoo_api_test_passes(problems, model, capsys):
    env = ProductGameEnv(problems[model], max_steps=40)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "different action space sizes", "all zeros": informative only
        api_test(env, num_cycles=300)
    assert "Passed API test" in capsys.readouterr().out


@pytest.mark.parametrize("model", [m for m, _ in MODELS])
def test_gymnasium_check_env_passes(problems, model):
    p = problems[model]
    attacker = "none" if p.model.grid is not None else "optimal"
    env = ControllerEnv(p, attacker_strategy(p, attacker), max_steps=40)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checker's warnings are failures here
        check_env(env, skip_render_check=True)


def test_registered_ids_make_checked_and_rendered_envs():
    for env_id in ("secplan/Surveillance-v0", "secplan/Sequence-v0"):
        env = gymnasium.make(env_id, render_mode="rgb_array", max_steps=10)
        check_env(env.unwrapped)
        obs, _ = env.reset(seed=3)
        img = env.render()
        assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3 and img.std() > 0
    env = gymnasium.make("secplan/Controller-v0", model="examples/robot_intruder.smg", formula='F "goal"',
                         attacker="optimal", render_mode="rgb_array")
    check_env(env.unwrapped)
    assert registered.ENV_IDS["secplan/Surveillance-v0"] == "surveillance"
    with pytest.raises(ValueError, match="needs model"):
        gymnasium.make("secplan/Controller-v0")


def _start(p, cell, q=None):
    layout = p.model.grid.layout
    return int(p.product.index.encode(layout.controller_state(cell), p.product.dra.initial if q is None else q))


def test_one_round_matches_the_move_distribution_chi_square(problems):
    """From (2,3) the controller plays N; with no attack nature moves by N, with the attacker
    replaying S by S (0.8 intended, 0.1 each perpendicular)."""
    p = problems["surveillance"]
    world = p.model.grid.world
    layout = p.model.grid.layout
    P = p.product
    n0 = _start(p, (2, 3))
    replay_south = np.where(P.owner == Owner.ATTACKER, 1, -1)
    for attacker, moved_by in ((attacker_strategy(p, "none"), "N"), (replay_south, "S")):
        env = ControllerEnv(p, attacker, max_steps=5)
        env.reset(seed=11)
        counts = Counter()
        for _ in range(4000):
            env.reset(options={"state": n0})
            obs, *_ = env.step(ACTIONS.index("N"))
            counts[(int(obs[0]), int(obs[1]))] += 1
        dist = move_distribution(world, (2, 3), moved_by)
        cells = sorted(dist)
        assert set(counts) <= set(cells)
        observed = np.array([counts[c] for c in cells])
        expected = np.array([dist[c] for c in cells]) * observed.sum()
        assert chisquare(observed, expected).pvalue > 1e-3, (moved_by, observed, expected)
    assert layout.controller_state((2, 3)) == P.index.decode(n0)[0]


def test_many_steps_match_the_game_chi_square(problems):
    """Random play for 20000 steps: the successor cells of every (cell, action) follow the
    game's probabilities (one pooled chi-square test)."""
    p = problems["sequence"]
    world = p.model.grid.world
    env = ControllerEnv(p, attacker_strategy(p, "none"), max_steps=200, start="cells")
    rng = np.random.default_rng(5)
    obs, _ = env.reset(seed=5)
    counts: dict[tuple, Counter] = defaultdict(Counter)
    for _ in range(20000):
        a = int(rng.integers(4))
        nxt, _, term, trunc, _ = env.step(a)
        counts[(int(obs[0]), int(obs[1]), a)][(int(nxt[0]), int(nxt[1]))] += 1
        obs = nxt
        if term or trunc:
            obs, _ = env.reset()
    stat, df = 0.0, 0
    for (r, c, a), cnt in counts.items():
        dist = move_distribution(world, (r, c), ACTIONS[a])
        assert set(cnt) <= set(dist)
        total = sum(cnt.values())
        if total < 50:
            continue
        for cell, prob in dist.items():
            stat += (cnt[cell] - total * prob) ** 2 / (total * prob)
        df += len(dist) - 1
    assert df > 100
    assert chi2.sf(stat, df) > 1e-3, (stat, df)


def test_aec_samples_nature_inside_chi_square(problems):
    """robot_intruder: north reaches the intruder (s=1) with probability 1/4, the goal (s=2)
    otherwise; the intruder's pass then goes to s=2 or s=4 with probability 1/2 each."""
    p = problems["examples/robot_intruder.smg"]
    P = p.product
    env = ProductGameEnv(p, max_steps=10)
    env.reset(seed=2)
    n0 = int(P.index.encode(0, P.dra.initial))
    first, second = Counter(), Counter()
    for _ in range(4000):
        env.reset(options={"state": n0})
        env.step(0)  # north
        s = int(env.observe("controller")["observation"][0])
        first[s] += 1
        if env.agent_selection == "attacker":
            assert s == 1
            env.step(1)  # pass
            second[int(env.observe("attacker")["observation"][0])] += 1
    assert set(first) == {1, 2} and set(second) == {2, 4}
    assert chisquare([first[1], first[2]], np.array([0.25, 0.75]) * sum(first.values())).pvalue > 1e-3
    assert chisquare([second[2], second[4]]).pvalue > 1e-3


def test_rewards_are_the_zero_sum_surrogate_with_the_discount_in_infos(problems):
    p = problems["surveillance"]
    d = Discounts(0.999, 0.99, 0.9)
    env = ProductGameEnv(p, max_steps=2000, discounts=d, start="random")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    seen = Counter()
    for _ in range(4000):
        agent = env.agent_selection
        mask = env.observe(agent)["action_mask"]
        env.step(int(rng.choice(np.flatnonzero(mask))))
        r, disc = env.rewards["controller"], env.infos["controller"]["discount"]
        assert env.rewards["attacker"] == -r
        assert env.infos["attacker"]["discount"] == disc
        if agent == "controller":
            assert (r, disc) == (0.0, 1.0)  # the controller's move is silent
        else:
            assert (r, disc) in [(0.0, 0.999), (0.0, 0.9), (pytest.approx(0.01), 0.99)]
            seen[disc] += 1
        if env.truncations["controller"]:
            env.reset()
    assert seen[0.99] > 0 and seen[0.999] > 0


def test_truncation_after_max_steps_counts_rounds(problems):
    env = make_controller_env(problems["surveillance"], "none", max_steps=7)
    env.reset(seed=0)
    flags = [env.step(0)[3] for _ in range(7)]
    assert flags == [False] * 6 + [True]
    aec = ProductGameEnv(problems["surveillance"], max_steps=3)
    aec.reset(seed=0)
    moves = 0
    for agent in aec.agent_iter():
        _, _, term, trunc, _ = aec.last()
        aec.step(None if term or trunc else 0)
        moves += 1
    assert moves == 2 * 3 + 2  # three rounds of two moves, then one dead step per agent


def test_illegal_action_forfeits(problems):
    p = problems["examples/robot_intruder.smg"]
    env = ControllerEnv(p, attacker_strategy(p, "optimal"))
    n2 = int(p.product.index.encode(2, p.product.dra.initial))
    env.reset(seed=0, options={"state": n2})  # the goal state has one choice
    obs, reward, terminated, truncated, info = env.step(2)
    assert (reward, terminated, truncated, info["illegal_action"]) == (0.0, True, False, True)
    aec = ProductGameEnv(p)
    aec.reset(seed=0, options={"state": int(p.product.index.encode(1, p.product.dra.initial))})
    assert aec.agent_selection == "attacker"
    aec.step(5)
    assert aec.terminations == {"controller": True, "attacker": True}
    assert aec.rewards == {"controller": 1.0, "attacker": -1.0}


def test_attacker_none_needs_an_attack_proposition(problems):
    with pytest.raises(ValueError, match="no choice without the proposition 'attack'"):
        attacker_strategy(problems["examples/robot_intruder.smg"], "none")


def test_render_needs_a_renderer(problems):
    with pytest.raises(ValueError, match="needs a renderer"):
        ProductGameEnv(problems["surveillance"], render_mode="rgb_array")
    env = registered.make_game_env("examples/robot_intruder.smg", formula='F "goal"', render_mode="rgb_array")
    env.reset(seed=0)
    assert env.render().shape[2] == 3


def test_attacker_from_a_strategy_file(problems, tmp_path):
    p = problems["surveillance"]
    P = p.product
    ctrl = np.where(P.owner == Owner.CONTROLLER, 0, -1)
    att = np.where(P.owner == Owner.ATTACKER, 3, -1)
    d = write_strategy(tmp_path / "s", P, ctrl, att, model="surveillance", formula=p.objective.text, source="test")
    assert np.array_equal(attacker_strategy(p, d), att)
    env = make_controller_env(p, d, max_steps=3)
    env.reset(seed=0, options={"state": _start(p, (2, 3))})
    obs, *_ = env.step(0)  # N, replayed as W by the file's attacker: (2,2) with probability 0.8
    assert (int(obs[0]), int(obs[1])) in set(move_distribution(p.model.grid.world, (2, 3), "W"))
    write_strategy(tmp_path / "c", P, ctrl, None, model="surveillance", formula=p.objective.text, source="test")
    with pytest.raises(ValueError, match="has no attacker strategy"):
        attacker_strategy(p, tmp_path / "c")
