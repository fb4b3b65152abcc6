"""The controller's side of the product game as a Gymnasium environment, against a fixed attacker.

One :meth:`ControllerEnv.step` is one controller decision: the controller's choice, then the
fixed attacker's choices and nature's moves (sampled with the learner's sampler,
:func:`secplan.learning.envs.rollout.advance`) until the controller's next state. The observation is the
controller's view of :class:`secplan.learning.envs.observation.ObservationLayout` (``[row, column, q]``
on grids, ``[s, q]`` otherwise); ``info["action_mask"]`` marks the legal actions. The reward is
the Prop. 1 surrogate of the entries of the step and ``info["discount"]`` their discount, so
that ``sum_t (prod_{k<t} discount_k) reward_t`` is the surrogate return (whose optimum is the
satisfaction probability as the discounts tend to 1). An episode truncates after ``max_steps``
time steps (lettered entries: rounds of the grid game); it never terminates, except that an
illegal action (possible where states have fewer choices than the action space) forfeits: the
episode terminates with reward 0, the controller's worst surrogate value.

The fixed attacker (:func:`attacker_strategy`): ``"none"`` (the no-attack choice everywhere),
``"optimal"`` (the exact solver's optimal attacker, :func:`secplan.verify.solvers.solve_game`), a
strategy directory (its attacker array, :mod:`secplan.verify.problem.strategy_io`) or an array over
product states.

References
----------
Towers et al., "Gymnasium: a standard interface for reinforcement learning environments", 2024;
Bozkurt, Wang, Pajic, ICRA 2021, Proposition 1.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from secplan.learning.sampler import Discounts, ProductEnvironment
from secplan.learning.envs.aec import Renderer, setup_episodes
from secplan.learning.envs.observation import ObservationLayout
from secplan.learning.envs.rollout import advance
from secplan.models.game import Owner
from secplan.verify.problem.problem import Problem, load_problem
from secplan.verify.problem.strategies import lift_game_strategy, validate_strategy
from secplan.verify.problem.strategy_io import load_strategy
from secplan.verify.solvers import solve_game

__all__ = ["ATTACKERS", "attacker_strategy", "ControllerEnv", "make_controller_env"]

ATTACKERS = ("none", "optimal")
"""Named attackers; anything else is a strategy directory."""


def attacker_strategy(problem: Problem, attacker: str | os.PathLike[str] | ArrayLike) -> NDArray[np.int64]:
    """The fixed attacker as an int64 strategy over product states.

    Parameters
    ----------
    problem : the loaded problem
    attacker : ``"none"``, ``"optimal"``, a strategy directory, or an array over product states

    Raises
    ------
    ValueError
        ``"none"`` on a model without a no-attack choice (no ``attack`` proposition), a strategy
        directory without an attacker, an array that is not an attacker strategy.

    Examples
    --------
    >>> from secplan.verify.problem.problem import load_problem
    >>> p = load_problem("surveillance")
    >>> a = attacker_strategy(p, "none")
    >>> n = p.product.index.encode(p.model.grid.layout.attacker_state((2, 3), "E"), 0)
    >>> int(a[n])                                      # the attacker replays E: no attack
    2
    """
    P = problem.product
    if isinstance(attacker, str) and attacker == "none":
        forced = ProductEnvironment.build(P.game, P.dra).attacker_skip()[1]
        missing = (P.game.owner == Owner.ATTACKER) & (forced < 0)
        if missing.any():
            s = int(np.flatnonzero(missing)[0])
            raise ValueError(f"attacker 'none': {P.game.state_name(s)} has no choice without the proposition 'attack'")
        return lift_game_strategy(P, forced, Owner.ATTACKER)
    if isinstance(attacker, str) and attacker == "optimal":
        return np.asarray(solve_game(P).attacker, dtype=np.int64)
    if isinstance(attacker, (str, os.PathLike)):
        sf = load_strategy(attacker, P)
        if sf.attacker is None:
            raise ValueError(f"{attacker}: the strategy file has no attacker strategy")
        return sf.attacker
    return validate_strategy(P, attacker, Owner.ATTACKER)


class ControllerEnv(gymnasium.Env):
    """Gymnasium environment of the controller against a fixed attacker strategy.

    Parameters
    ----------
    problem : :func:`secplan.verify.problem.problem.load_problem` of any model and objective
    attacker : int64 (N,) attacker strategy over product states (:func:`attacker_strategy`)
    max_steps, discounts, pair, start : as in :class:`secplan.learning.envs.aec.ProductGameEnv`
    render_mode : None or ``"rgb_array"`` (needs ``renderer``)
    renderer : draws a state (``secplan.reports.envs`` provides the grid drawing)

    Examples
    --------
    >>> from secplan.verify.problem.problem import load_problem
    >>> p = load_problem("surveillance")
    >>> env = ControllerEnv(p, attacker_strategy(p, "none"), max_steps=5, start="initial")
    >>> obs, info = env.reset(seed=0)
    >>> obs.tolist(), info["action_mask"].tolist()
    ([2, 3, 0], [1, 1, 1, 1])
    >>> obs, reward, terminated, truncated, info = env.step(2)   # E: one round, to (2, 4)
    >>> obs.tolist(), reward, info["discount"], terminated, truncated
    ([2, 4, 2], 0.0, 0.999, False, False)
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}
    # set by setup_episodes
    layout: ObservationLayout
    sampler: ProductEnvironment
    discounts: Discounts
    max_steps: int
    pair: int
    starts: NDArray[np.int64]
    renderer: Renderer | None
    action_space: spaces.Discrete

    def __init__(
        self,
        problem: Problem,
        attacker: ArrayLike,
        max_steps: int | None = None,
        discounts: Discounts | None = None,
        pair: int = 0,
        start: str = "random",
        render_mode: str | None = None,
        renderer: Renderer | None = None,
    ) -> None:
        P = problem.product
        self.problem = problem
        self.attacker = validate_strategy(P, attacker, Owner.ATTACKER)
        setup_episodes(self, problem, discounts, max_steps, pair, start, render_mode, renderer)
        self.observation_space = spaces.MultiDiscrete(self.layout.nvec(Owner.CONTROLLER))
        self.action_space = spaces.Discrete(self.layout.num_actions(Owner.CONTROLLER))
        self.state_index = -1
        self.steps = 0

    def _obs(self) -> NDArray[np.int64]:
        return self.layout.observe(self.state_index, Owner.CONTROLLER)

    def _info(self, discount: float, steps: int, **extra: Any) -> dict[str, Any]:
        n = self.state_index
        mask = np.zeros(self.action_space.n, dtype=np.int8)
        if self.layout.product.owner[n] == Owner.CONTROLLER:
            mask[:] = self.layout.mask(n)
        return {"discount": float(discount), "steps": int(steps), "product_state": int(n), "action_mask": mask, **extra}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        n = None if options is None else options.get("state")
        if n is None:
            n = int(self.starts[int(self.np_random.integers(self.starts.size))])
        n = int(n)
        if not 0 <= n < self.layout.product.num_states or self.layout.product.owner[n] != Owner.CONTROLLER:
            raise ValueError(f"start state {n} is not a controller state of the product")
        self.state_index = n
        self.steps = 0
        return self._obs(), self._info(1.0, 0)

    def step(self, action: int):
        P = self.layout.product
        n = self.state_index
        k = int(P.row_start[n + 1] - P.row_start[n])
        if not 0 <= int(action) < k:
            return self._obs(), 0.0, True, False, self._info(0.0, 0, illegal_action=True)
        s, q = P.index.decode(n)
        choice = int(action)
        reward, discount, steps = 0.0, 1.0, 0
        while True:
            move = advance(self.sampler, s, q, choice, self.np_random, self.max_steps - self.steps - steps,
                           self.discounts, self.pair)
            reward += discount * move.reward
            discount *= move.discount
            steps += move.steps
            s, q = move.state, move.aut_state
            n = int(P.index.encode(s, q))
            if P.owner[n] != Owner.ATTACKER or self.steps + steps >= self.max_steps:
                break
            choice = int(self.attacker[n])
        self.state_index = n
        self.steps += steps
        truncated = self.steps >= self.max_steps
        return self._obs(), float(reward), False, truncated, self._info(discount, steps)

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is None or self.renderer is None:  # (a render mode has a renderer)
            return None
        return self.renderer(self.layout, self.state_index)


def make_controller_env(
    model: str | os.PathLike[str] | Problem = "surveillance",
    attacker: str | os.PathLike[str] | ArrayLike = "none",
    *,
    ids: str = "paper",
    formula: str | None = None,
    controller: str | None = None,
    **kwargs: Any,
) -> ControllerEnv:
    """A :class:`ControllerEnv` of MODEL (anything ``secplan`` reads, or a loaded problem)
    against ``attacker`` (:func:`attacker_strategy`); ``kwargs`` go to the environment."""
    problem = model if isinstance(model, Problem) else load_problem(model, ids=ids, formula=formula, controller=controller)
    return ControllerEnv(problem, attacker_strategy(problem, attacker), **kwargs)
