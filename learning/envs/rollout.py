"""One move of a player followed by nature, sampled with the learner's sampler.

Both environments (:mod:`secplan.learning.envs.aec`, :mod:`secplan.learning.envs.controller`) move the same way:
the player's choice is taken with :meth:`secplan.learning.sampler.ProductEnvironment.step`, then
nature's single choices are taken until a player state is reached or the episode's budget of
time steps (lettered entries, one round of the grid game each) is spent. The rewards of the
entries are the Prop. 1 surrogate, summed with the discounts of the entries before them, so the
return of an episode is the surrogate's discounted return whatever the grouping of entries into
moves.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Proposition 1 (rewards and discounts on transitions).
"""

from __future__ import annotations

from dataclasses import dataclass

from secplan.learning.sampler import Discounts, ProductEnvironment, UniformSource
from secplan.models.game import Owner

__all__ = ["Move", "advance"]


@dataclass(frozen=True)
class Move:
    """Where a move (and nature after it) ended and what it paid.

    Attributes
    ----------
    state, aut_state : the game and automaton state reached (a player state unless the budget
        ran out at a nature state)
    reward : sum of the entries' rewards, each discounted by the entries before it in the move
    discount : product of the entries' discounts
    steps : lettered entries taken (time steps)
    """

    state: int
    aut_state: int
    reward: float
    discount: float
    steps: int


def advance(
    env: ProductEnvironment,
    state: int,
    aut_state: int,
    choice: int,
    rng: UniformSource,
    budget: int,
    discounts: Discounts = Discounts(),
    pair: int = 0,
) -> Move:
    """Take local ``choice`` at ``(state, aut_state)``, then nature until a player state or until
    ``budget`` lettered entries were taken.

    Examples
    --------
    >>> import numpy as np
    >>> from secplan.verify.problem.problem import load_problem
    >>> p = load_problem("surveillance")
    >>> env = ProductEnvironment.build(p.model.game, p.objective.dra)
    >>> s = p.model.grid.layout.controller_state((2, 3))
    >>> m = advance(env, s, 0, 0, np.random.default_rng(0), budget=10)   # N: attacker's turn
    >>> m.steps, m.reward, int(p.model.game.owner[m.state])
    (0, 0.0, 1)
    >>> m = advance(env, m.state, 0, 0, np.random.default_rng(0), budget=10)   # attack: N
    >>> m.steps, int(p.model.game.owner[m.state]), m.discount
    (1, 0, 0.999)
    """
    owner = env.game.owner
    reward, discount, steps = 0.0, 1.0, 0
    s, q, c = int(state), int(aut_state), int(choice)
    while True:
        t = env.step(s, q, c, rng, discounts, pair)
        reward += discount * t.reward
        discount *= t.discount
        steps += int(t.lettered)
        s, q, c = t.state, t.aut_state, 0
        if owner[s] != Owner.NATURE or steps >= budget:
            return Move(s, q, reward, discount, steps)
