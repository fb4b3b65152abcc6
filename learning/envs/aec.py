"""The product game as a PettingZoo AEC environment: controller against attacker, nature inside.

Agents ``"controller"`` and ``"attacker"`` act where they own the product state; nature's moves
are sampled inside :meth:`ProductGameEnv.step` (:func:`secplan.learning.envs.rollout.advance`, the
learner's sampler). Observations are ``{"observation": int64 vector, "action_mask": int8}``
(:class:`secplan.learning.envs.observation.ObservationLayout`). Rewards are the Prop. 1 surrogate of
the entries after the move, zero-sum (the attacker gets the negative), and
``infos[agent]["discount"]`` is the move's discount (1 for a silent move), so that
``sum_t (prod_{k<t} discount_k) reward_t`` is the surrogate return the minimax-Q learner
estimates. An episode truncates after ``max_steps`` time steps (lettered entries: rounds of the
grid game). An illegal action forfeits: the episode terminates, the offender gets its worst
surrogate value (controller 0, attacker -1: the controller's sure win).

References
----------
Terry et al., "PettingZoo: Gym for multi-agent reinforcement learning", NeurIPS 2021 (the AEC
model); Bozkurt, Wang, Pajic, ICRA 2021, Definition 3 and Proposition 1.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from pettingzoo import AECEnv

from secplan.learning.sampler import Discounts, ProductEnvironment
from secplan.learning.envs.observation import ObservationLayout
from secplan.learning.envs.rollout import advance
from secplan.models.game import Owner
from secplan.verify.problem.problem import Problem

__all__ = ["AGENTS", "Renderer", "start_states", "setup_episodes", "ProductGameEnv"]

AGENTS = ("controller", "attacker")
OWNER_OF = {"controller": Owner.CONTROLLER, "attacker": Owner.ATTACKER}

Renderer = Callable[[ObservationLayout, int], NDArray[np.uint8]]
"""``renderer(layout, product_state) -> (H, W, 3) uint8``: draws a state (for ``rgb_array``)."""


def start_states(problem: Problem, start: str) -> NDArray[np.int64]:
    """Product states an episode may start from: ``"random"``, ``"cells"`` or ``"initial"``
    (see :class:`ProductGameEnv`)."""
    P = problem.product
    q0 = P.dra.initial
    ctrl = np.flatnonzero(P.owner == Owner.CONTROLLER)
    if start == "random":
        return ctrl
    if start == "cells":
        return ctrl[P.index.aut_state[ctrl] == q0]
    if start == "initial":
        return np.array([P.index.encode(int(problem.model.game.initial[0]), q0)], dtype=np.int64)
    raise ValueError(f"start must be 'random', 'cells' or 'initial', not {start!r}")


def setup_episodes(env: Any, problem: Problem, discounts: Discounts | None, max_steps: int | None, pair: int,
                   start: str, render_mode: str | None, renderer: Renderer | None) -> None:
    """What both environments set up the same way, checked: ``env.layout`` (observations),
    ``env.sampler`` (the learner's sampler of the product), ``env.discounts`` (default: the
    model's), ``env.max_steps`` (default: the model's T), ``env.pair``, ``env.starts``,
    ``env.render_mode`` and ``env.renderer``."""
    P = problem.product
    hyper = problem.model.hyper
    env.layout = ObservationLayout.of(problem)
    env.sampler = ProductEnvironment.build(P.game, P.dra)
    env.discounts = discounts if discounts is not None else Discounts(hyper.gamma, hyper.gamma_B, hyper.gamma_C)
    env.max_steps = int(max_steps if max_steps is not None else hyper.steps)
    if env.max_steps < 1:
        raise ValueError(f"max_steps must be at least 1, not {env.max_steps}")
    if not 0 <= pair < max(P.num_pairs, 1):
        raise ValueError(f"pair {pair} does not exist: the automaton has {P.num_pairs} pair(s)")
    env.pair = int(pair)
    env.starts = start_states(problem, start)
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")
    if render_mode is not None and renderer is None:
        raise ValueError("render_mode='rgb_array' needs a renderer (secplan.reports.envs provides the grid one)")
    env.render_mode = render_mode
    env.renderer = renderer


class ProductGameEnv(AECEnv):
    """PettingZoo AEC environment of a problem's product game.

    Parameters
    ----------
    problem : :func:`secplan.verify.problem.problem.load_problem` of any model and objective
    max_steps : time steps before truncation (default: the model's episode length)
    discounts : Prop. 1 discounts (default: the model's)
    pair : the Rabin pair whose surrogate is paid
    start : ``"random"`` (every controller state of the product, the automaton in any state it
        can be in there), ``"cells"`` (every controller game state, automaton initial) or
        ``"initial"`` (the model's initial state); ``reset(options={"state": n})`` starts at
        product state n
    render_mode : None or ``"rgb_array"`` (needs ``renderer``)
    renderer : draws a state, see :data:`Renderer`

    Examples
    --------
    >>> from secplan.verify.problem.problem import load_problem
    >>> env = ProductGameEnv(load_problem("surveillance"), max_steps=3, start="initial")
    >>> env.reset(seed=0)
    >>> env.agent_selection, env.observe("controller")["observation"].tolist()
    ('controller', [2, 3, 0])
    >>> env.step(2)                                   # E: the attacker's turn, silent
    >>> env.agent_selection, env.observe("attacker")["observation"].tolist(), env.infos["attacker"]["discount"]
    ('attacker', [2, 3, 0, 2], 1.0)
    >>> env.step(2)                                   # no attack: nature moves, one time step
    >>> env.agent_selection, env.infos["controller"]["discount"], env.rewards
    ('controller', 0.999, {'controller': 0.0, 'attacker': -0.0})
    """

    metadata = {"name": "secplan_product_game_v0", "render_modes": ["rgb_array"], "is_parallelizable": False}

    def __init__(
        self,
        problem: Problem,
        max_steps: int | None = None,
        discounts: Discounts | None = None,
        pair: int = 0,
        start: str = "random",
        render_mode: str | None = None,
        renderer: Renderer | None = None,
    ) -> None:
        super().__init__()
        self.problem = problem
        setup_episodes(self, problem, discounts, max_steps, pair, start, render_mode, renderer)
        self.possible_agents = list(AGENTS)
        self.observation_spaces = {
            a: spaces.Dict({
                "observation": spaces.MultiDiscrete(self.layout.nvec(OWNER_OF[a])),
                "action_mask": spaces.Box(0, 1, (self.layout.num_actions(OWNER_OF[a]),), dtype=np.int8),
            })
            for a in AGENTS
        }
        self.action_spaces = {a: spaces.Discrete(self.layout.num_actions(OWNER_OF[a])) for a in AGENTS}
        self.state_index = -1
        self.steps = 0

    def observation_space(self, agent: str) -> spaces.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self.action_spaces[agent]

    # -- helpers -----------------------------------------------------------------------------
    def _agent_of(self, n: int) -> str:
        owner = int(self.layout.product.owner[n])
        return "attacker" if owner == Owner.ATTACKER else "controller"

    def _info(self, n: int, discount: float, steps: int) -> dict[str, Any]:
        return {"discount": float(discount), "steps": int(steps), "product_state": int(n),
                "action_mask": self.layout.mask(n)}

    def observe(self, agent: str) -> dict[str, NDArray[Any]]:
        n = self.state_index
        obs = self.layout.observe(n, OWNER_OF[agent])
        mine = self.layout.product.owner[n] == OWNER_OF[agent]
        k = self.layout.num_actions(OWNER_OF[agent])
        mask = np.zeros(k, dtype=np.int8)
        if mine:
            mask[:] = self.layout.mask(n)[:k]
        return {"observation": obs, "action_mask": mask}

    # -- the AEC API -------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> None:
        if seed is not None or not hasattr(self, "np_random"):
            self.np_random = np.random.default_rng(seed)
        n = None if options is None else options.get("state")
        if n is None:
            n = int(self.starts[int(self.np_random.integers(self.starts.size))])
        n = int(n)
        if not 0 <= n < self.layout.product.num_states or self.layout.product.owner[n] == Owner.NATURE:
            raise ValueError(f"start state {n} is not a player state of the product")
        self.agents = list(AGENTS)
        self.state_index = n
        self.steps = 0
        self.rewards = {a: 0.0 for a in self.agents}
        self._cumulative_rewards = {a: 0.0 for a in self.agents}
        self.terminations = {a: False for a in self.agents}
        self.truncations = {a: False for a in self.agents}
        self.infos = {a: self._info(n, 1.0, 0) for a in self.agents}
        self.agent_selection = self._agent_of(n)

    def step(self, action: int | None) -> None:
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            self._was_dead_step(action)
            return
        n = self.state_index
        P = self.layout.product
        k = int(P.row_start[n + 1] - P.row_start[n])
        self._cumulative_rewards[agent] = 0.0
        if action is None or not 0 <= int(action) < k:
            # an illegal move forfeits: the offender gets its worst surrogate value
            win = 0.0 if agent == "controller" else 1.0
            self.rewards = {"controller": win, "attacker": -win}
            self.terminations = {a: True for a in self.agents}
            self.infos = {a: dict(self._info(n, 0.0, 0), illegal_action=True) for a in self.agents}
            self._accumulate_rewards()
            return
        s, q = P.index.decode(n)
        move = advance(self.sampler, s, q, int(action), self.np_random, self.max_steps - self.steps,
                       self.discounts, self.pair)
        self.steps += move.steps
        self.state_index = int(P.index.encode(move.state, move.aut_state))
        r = float(move.reward)
        self.rewards = {"controller": r, "attacker": -r}
        self.infos = {a: self._info(self.state_index, move.discount, move.steps) for a in self.agents}
        if self.steps >= self.max_steps:
            self.truncations = {a: True for a in self.agents}
        if P.owner[self.state_index] != Owner.NATURE:
            self.agent_selection = self._agent_of(self.state_index)
        self._accumulate_rewards()

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is None:
            return None
        return self.renderer(self.layout, self.state_index)

    def close(self) -> None:
        pass
